//! Binding of body leveling (docs/math.md §4).

use numpy::ndarray::{Array2, Ix1, Ix2};
use numpy::{IntoPyArray, PyArray, PyReadonlyArray2, PyUntypedArrayMethods};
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
    let rows: Vec<[f64; 3]> = flat.chunks_exact(3).map(|r| [r[0], r[1], r[2]]).collect();
    let r = hexfeat_core::level_body(&rows, height_m)
        .map_err(|e| nonfinite_at(e, &[("feet", feet.shape())]))?;
    let rot = Array2::from_shape_fn((3, 3), |(i, j)| r.rotation[(i, j)]);
    let out = Array2::from_shape_fn((rows.len(), 3), |(i, j)| r.feet[i][j]);
    Ok((
        rot.into_pyarray(py),
        r.translation
            .iter()
            .copied()
            .collect::<Vec<_>>()
            .into_pyarray(py),
        out.into_pyarray(py),
        r.plane.to_vec().into_pyarray(py),
    ))
}
