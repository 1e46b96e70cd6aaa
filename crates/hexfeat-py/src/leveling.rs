//! Binding of body leveling (docs/math.md §4).

use numpy::ndarray::{ArrayView2, Ix1, Ix2};
use numpy::{PyArray, PyArray1, PyReadonlyArray2, PyUntypedArrayMethods, ToPyArray};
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
    let height_m = real_arg("height_m", height_m)?;
    if feet.shape()[1] != 3 {
        return Err(shape_error(
            "feet",
            format!(
                "expected shape (n, 3) of x, y, z, got (n, {})",
                feet.shape()[1]
            ),
        ));
    }
    let flat = slice("feet", &feet)?;
    // The rows in place (the shape is (n, 3), so there is no remainder); the results
    // copied once into arrays NumPy owns.
    let (rows, _) = flat.as_chunks::<3>();
    let r = hexfeat_core::level_body(rows, height_m)
        .map_err(|e| nonfinite_at(e, &[("feet", feet.shape())]))?;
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
