//! Bindings of the phase-bin and spectrum blocks over any channels (docs/math.md §1),
//! used by `hexfeat.features.featureset.PhaseBins` and `Spectrum`; the gravity-aligned
//! channels of one window (§5, `hexfeat.features.invariant.gravity_aligned`); resampling several
//! sensors onto one grid and the multi-channel window rule.

use hexfeat_core::resample::SensorSamples;
use hexfeat_core::Segment;
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::channel_stream::PyFeatureSetSpec;
use crate::errors::{shape_error, BindResult};

/// `C * n_bins * 5` phase-bin statistics of `x` (`(n, C)`, float64, C order) with the
/// phase `phase_deg` (`(n,)` degrees).
#[pyfunction(name = "phase_bin_block")]
pub fn phase_bin_block_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    phase_deg: PyReadonlyArray1<'py, f64>,
    n_bins: usize,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let n_channels = x.shape()[1];
    let flat = slice("x", &x)?;
    let phase = slice("phase_deg", &phase_deg)?;
    let out = release_gil(py, flat.len(), || {
        hexfeat_core::phase_bin_block(flat, n_channels, phase, n_bins)
    })?;
    Ok(out.into_pyarray(py))
}

/// `C * (n_bins + 5)` frequency-block values of `x` (`(n, C)`, float64, C order)
/// sampled at `fs` Hz.
#[pyfunction(name = "spectrum_block")]
pub fn spectrum_block_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    n_bins: usize,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let n_channels = x.shape()[1];
    let flat = slice("x", &x)?;
    // The plan is kept per thread: with the GIL released it would be per caller thread
    // as well, so releasing is safe and lets threads overlap.
    let out = release_gil(py, flat.len(), || {
        hexfeat_core::spectrum_block(flat, n_channels, fs, n_bins)
    })?;
    Ok(out.into_pyarray(py))
}

/// The gravity-aligned channels of one window `x` (`(n, C)`, float64, C order):
/// `channels` the accelerometer's 3 columns then, optionally, the gyroscope's 3;
/// `(n, len(channels))` (`hexfeat_core::features::gravity::gravity_aligned_into`).
#[pyfunction(name = "gravity_aligned")]
pub fn gravity_aligned_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    channels: Vec<usize>,
) -> BindResult<Bound<'py, PyArray2<f64>>> {
    let n_channels = x.shape()[1];
    let flat = slice("x", &x)?;
    let mut out = Vec::new();
    hexfeat_core::features::gravity::gravity_aligned_into(flat, n_channels, &channels, &mut out)?;
    let n = out.len() / channels.len().max(1);
    let a = Array2::from_shape_vec((n, channels.len()), out).map_err(|e| shape_error("x", e))?;
    Ok(a.into_pyarray(py))
}

/// The grid times and the channels on it.
type OnGrid<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Every channel of the sensors `(t_i (n_i,), data_i (n_i, C_i))` on the grid
/// `t0 + k / rate_hz` of their common span (`hexfeat_core::resample`): `(t (N,),
/// x (N, sum C_i))`, channels in parallel with the GIL released.
#[pyfunction(name = "resample_sensors")]
pub fn resample_sensors_py<'py>(
    py: Python<'py>,
    times: Vec<PyReadonlyArray1<'py, f64>>,
    data: Vec<PyReadonlyArray2<'py, f64>>,
    rate_hz: f64,
) -> BindResult<OnGrid<'py>> {
    if times.len() != data.len() {
        return Err(shape_error(
            "data",
            format!(
                "one data array per times array ({}), got {}",
                times.len(),
                data.len()
            ),
        ));
    }
    let mut sensors = Vec::with_capacity(times.len());
    for (i, (t, d)) in times.iter().zip(&data).enumerate() {
        sensors.push(SensorSamples {
            t: slice(&format!("times[{i}]"), t)?,
            data: slice(&format!("data[{i}]"), d)?,
            n_channels: d.shape()[1],
        });
    }
    let rows: usize = sensors.iter().map(|s| s.t.len()).sum();
    let grid = release_gil(py, rows, || {
        hexfeat_core::resample::resample(&sensors, rate_hz)
    })?;
    let n = grid.t.len();
    let x =
        Array2::from_shape_vec((n, grid.n_channels), grid.x).map_err(|e| shape_error("x", e))?;
    Ok((grid.t.into_pyarray(py), x.into_pyarray(py)))
}

/// Grid points of a window of `window_s` seconds at `rate_hz`, `N = round(W · fs)` with
/// halves away from zero (`hexfeat_core::features::config::grid_points`, the one
/// statement of the rule; NaN for a NaN input).
#[pyfunction(name = "grid_points")]
pub fn grid_points_py(window_s: f64, rate_hz: f64) -> f64 {
    hexfeat_core::features::config::grid_points(window_s, rate_hz)
}

/// The feature vectors of the windows `x[starts[i] : starts[i] + lengths[i]]` of a
/// recording on the grid (`x` `(N, spec.n_channels)`, float64, C order) through the
/// native blocks of `spec`: `(n_windows, spec.n_features)`, the windows in parallel with
/// the GIL released (`hexfeat_core::feature_set_segments`). A set with a Python
/// (external) block is refused: its windows would each wait for the GIL.
#[pyfunction(name = "feature_set_segments")]
pub fn feature_set_segments_py<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyFeatureSetSpec>,
    x: PyReadonlyArray2<'py, f64>,
    starts: PyReadonlyArray1<'py, i64>,
    lengths: PyReadonlyArray1<'py, i64>,
) -> BindResult<Bound<'py, PyArray2<f64>>> {
    let spec = &spec.get().spec;
    if spec
        .blocks()
        .iter()
        .any(|b| matches!(b, hexfeat_core::Block::External { .. }))
    {
        return Err(shape_error(
            "spec",
            "has a Python block: compute its windows with FeatureSet.transform",
        ));
    }
    if x.shape()[1] != spec.n_channels() {
        return Err(shape_error(
            "x",
            format!(
                "expected {} channels, got shape ({}, {})",
                spec.n_channels(),
                x.shape()[0],
                x.shape()[1]
            ),
        ));
    }
    let flat = slice("x", &x)?;
    let starts = slice("starts", &starts)?;
    let lengths = slice("lengths", &lengths)?;
    if starts.len() != lengths.len() {
        return Err(shape_error(
            "lengths",
            format!(
                "expected one length per start ({}), got {}",
                starts.len(),
                lengths.len()
            ),
        ));
    }
    let mut segments = Vec::with_capacity(starts.len());
    for (i, (&s, &l)) in starts.iter().zip(lengths).enumerate() {
        let (Ok(start), Ok(length)) = (usize::try_from(s), usize::try_from(l)) else {
            return Err(shape_error(
                &format!("starts[{i}]"),
                format!("start and length must not be negative, got {s} and {l}"),
            ));
        };
        segments.push(Segment { start, length });
    }
    let n = segments.len();
    let out = release_gil(py, usize::MAX, || {
        hexfeat_core::feature_set_segments(spec, flat, &segments)
    })?;
    let x = Array2::from_shape_vec((n, spec.n_features()), out).map_err(|e| shape_error("x", e))?;
    Ok(x.into_pyarray(py))
}
