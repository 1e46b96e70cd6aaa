//! Binding of body leveling (docs/math.md §4).

use numpy::ndarray::{ArrayView2, Ix1, Ix2};
use numpy::{
    PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods, ToPyArray,
};
use pyo3::prelude::*;

use crate::args::{real_arg, slice};
use crate::errors::{nonfinite_at, shape_error, BindResult};

/// Rotation, translation, leveled feet and plane returned together: of one stance
/// (`M` = `Ix2`, `V` = `Ix1`) or of many (`Ix3`, `Ix2`: one more leading axis).
pub(crate) type Leveled<'py, M = Ix2, V = Ix1> = (
    Bound<'py, PyArray<f64, M>>,
    Bound<'py, PyArray<f64, V>>,
    Bound<'py, PyArray<f64, M>>,
    Bound<'py, PyArray<f64, V>>,
);

/// `(rotation (3, 3), translation (3,), leveled feet (n, 3), plane (a, b, c))`.
#[pyfunction(name = "level_body")]
pub fn level_body_py<'py>(
    py: Python<'py>,
    feet: PyReadonlyArray2<'py, f64>,
    height_m: &Bound<'py, PyAny>,
) -> BindResult<Leveled<'py>> {
    leveled(py, slice("feet", &feet)?, feet.shape(), height_m)
}

/// [`level_body_py`] of `feet` that is already a C-contiguous float64 2-D array, read in
/// place with the same checks; None for anything else, which the caller converts and
/// checks on the general path.
#[pyfunction(name = "level_body_fast")]
pub fn level_body_fast_py<'py>(
    py: Python<'py>,
    feet: &Bound<'py, PyAny>,
    height_m: &Bound<'py, PyAny>,
) -> BindResult<Option<Leveled<'py>>> {
    let Ok(a) = feet.cast::<PyArray2<f64>>() else {
        return Ok(None);
    };
    // `as_slice` takes Fortran order too: only C order is the rows
    if !a.is_c_contiguous() {
        return Ok(None);
    }
    let Ok(r) = a.try_readonly() else {
        return Ok(None);
    };
    let Ok(flat) = r.as_slice() else {
        return Ok(None);
    };
    leveled(py, flat, r.shape(), height_m).map(Some)
}

/// The leveling of the row-major feet `flat` of shape `shape` (checked to be `(n, 3)`).
fn leveled<'py>(
    py: Python<'py>,
    flat: &[f64],
    shape: &[usize],
    height_m: &Bound<'py, PyAny>,
) -> BindResult<Leveled<'py>> {
    let height_m = real_arg("height_m", height_m)?;
    if shape[1] != 3 {
        return Err(shape_error(
            "feet",
            format!("expected shape (n, 3) of x, y, z, got (n, {})", shape[1]),
        ));
    }
    // The rows in place (the shape is (n, 3), so there is no remainder); the results
    // copied once into arrays NumPy owns.
    let (rows, _) = flat.as_chunks::<3>();
    let r = hexfeat_core::level_body(rows, height_m)
        .map_err(|e| nonfinite_at(e, &[("feet", shape)]))?;
    let rot: [f64; 9] = std::array::from_fn(|k| r.rotation[(k / 3, k % 3)]);
    let rot = ArrayView2::from_shape((3, 3), &rot[..]).map_err(|e| shape_error("feet", e))?;
    let out = ArrayView2::from_shape((rows.len(), 3), r.feet.as_flattened())
        .map_err(|e| shape_error("feet", e))?;
    Ok((
        rot.to_pyarray(py),
        PyArray1::from_slice(py, r.translation.as_slice()),
        out.to_pyarray(py),
        PyArray1::from_slice(py, &r.plane),
    ))
}
