//! Bindings of the period features of Hoffmann et al. 2014 (docs/math.md §3):
//! `period_features`, `period_features_batch`, `period_feature_names`.

use hexfeat_core::period::{Segment, N_PERIOD_FEATURES};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use crate::args::{release_gil, slice};
use crate::errors::{shape_error, BindResult};

fn indices(arg: &str, a: &PyReadonlyArray1<'_, i64>) -> BindResult<Vec<usize>> {
    slice(arg, a)?
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            usize::try_from(v).map_err(|_| {
                shape_error(
                    &format!("{arg}[{i}]"),
                    format!("must not be negative, got {v}"),
                )
            })
        })
        .collect()
}

/// The `n_channels * 19` features of one period `x` (`(n, n_channels)`, or `(n,)` for
/// one channel; float64, C order).
#[pyfunction(name = "period_features")]
pub fn period_features_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    fs: f64,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let n_channels = match x.shape() {
        [_] => 1,
        [_, c] => *c,
        other => {
            return Err(shape_error(
                "x",
                format!("expected a 1-D or 2-D array, got shape {other:?}"),
            ))
        }
    };
    let flat = slice("x", &x)?;
    let out = release_gil(py, flat.len(), || {
        hexfeat_core::period_features(flat, n_channels, fs)
    })?;
    // a small result: one copy into a NumPy-owned array is cheaper than handing over the Vec
    Ok(PyArray1::from_slice(py, &out))
}

/// Channels up to which [`period_features_fast_py`] builds its result on the stack.
const FAST_CHANNELS: usize = 8;

/// [`period_features_py`] of an `x` that is already a C-contiguous float64 1-D or 2-D
/// array and an `fs` that is a Python float, read in place (the core makes every other
/// check, as for any input); None for anything else, which the caller converts and
/// checks on the general path.
#[pyfunction(name = "period_features_fast")]
pub fn period_features_fast_py<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
) -> BindResult<Option<Bound<'py, PyArray1<f64>>>> {
    let Ok(fs) = fs.cast_exact::<PyFloat>() else {
        return Ok(None);
    };
    let Ok(a) = x.cast::<numpy::PyArrayDyn<f64>>() else {
        return Ok(None);
    };
    let n_channels = match a.shape() {
        [_] => 1,
        [_, c] => *c,
        _ => return Ok(None),
    };
    // `as_slice` takes Fortran order too: only C order is the core's layout
    if !a.is_c_contiguous() {
        return Ok(None);
    }
    let Ok(r) = a.try_readonly() else {
        return Ok(None);
    };
    let Ok(flat) = r.as_slice() else {
        return Ok(None);
    };
    let fs = fs.value();
    if n_channels <= FAST_CHANNELS {
        let mut buf = [0.0f64; FAST_CHANNELS * N_PERIOD_FEATURES];
        let out = &mut buf[..n_channels * N_PERIOD_FEATURES];
        if flat.len() > 256 {
            py.detach(|| hexfeat_core::period_features_into(flat, n_channels, fs, out))?;
        } else {
            hexfeat_core::period_features_into(flat, n_channels, fs, out)?;
        }
        return Ok(Some(PyArray1::from_slice(py, out)));
    }
    let out = release_gil(py, flat.len(), || {
        hexfeat_core::period_features(flat, n_channels, fs)
    })?;
    Ok(Some(PyArray1::from_slice(py, &out)))
}

/// Features of the periods `x[starts[i] : starts[i] + lengths[i]]`, `(n_periods, C * 19)`.
#[pyfunction(name = "period_features_batch")]
pub fn period_features_batch_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    starts: PyReadonlyArray1<'py, i64>,
    lengths: PyReadonlyArray1<'py, i64>,
) -> BindResult<Bound<'py, PyArray2<f64>>> {
    let n_channels = x.shape()[1];
    let flat = slice("x", &x)?;
    let s = indices("starts", &starts)?;
    let l = indices("length", &lengths)?;
    if s.len() != l.len() {
        return Err(shape_error(
            "length",
            format!(
                "expected one length per start ({}), got {}",
                s.len(),
                l.len()
            ),
        ));
    }
    let segments: Vec<Segment> = s
        .into_iter()
        .zip(l)
        .map(|(start, length)| Segment { start, length })
        .collect();
    let n_periods = segments.len();
    let out = release_gil(py, usize::MAX, || {
        hexfeat_core::period_features_batch(flat, n_channels, fs, &segments)
    })?;
    let x = Array2::from_shape_vec((n_periods, n_channels * N_PERIOD_FEATURES), out)
        .map_err(|e| shape_error("x", e))?;
    Ok(x.into_pyarray(py))
}

/// Feature names `CHANNEL.FEATURE`, 19 per channel, channel after channel.
#[pyfunction(name = "period_feature_names")]
pub fn period_feature_names_py(channel_names: Vec<String>) -> Vec<String> {
    hexfeat_core::period_feature_names(&channel_names)
}
