//! Bindings of the leg kinematics and of batch body leveling.

use hexfeat_core::kinematics::{Hexapod, LegGeometry};
use hexfeat_core::Error as CoreError;
use numpy::ndarray::{Array1, Array2, Array3, Ix2, Ix3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{real_arg, release_gil, slice};
use crate::errors::BindResult;
use crate::leveling::Leveled;

fn shape(arg: &str, expected: impl Into<String>, got: impl Into<String>) -> CoreError {
    CoreError::Shape {
        arg: arg.to_owned(),
        expected: expected.into(),
        got: got.into(),
    }
}

/// A robot of legs (private; `hexfeat.Hexapod` wraps it).
#[pyclass(frozen, name = "Hexapod", module = "hexfeat._native")]
pub struct PyHexapod {
    inner: Hexapod,
}

impl PyHexapod {
    fn leg(&self, leg: usize) -> BindResult<&LegGeometry> {
        let n = self.inner.n_legs();
        self.inner.legs().get(leg).ok_or_else(|| {
            CoreError::Config {
                field: "leg".into(),
                value: leg.to_string(),
                reason: format!("must be a leg index in 0..{n}"),
            }
            .into()
        })
    }

    fn check_stances(&self, arg: &str, a: &PyReadonlyArray3<'_, f64>) -> BindResult<()> {
        let s = a.shape();
        let k = self.inner.n_legs();
        if s[1] != k || s[2] != 3 {
            return Err(shape(
                arg,
                format!("shape (n, {k}, 3)"),
                format!("({}, {}, {})", s[0], s[1], s[2]),
            )
            .into());
        }
        Ok(())
    }
}

fn check_triples(arg: &str, a: &PyReadonlyArray2<'_, f64>) -> BindResult<()> {
    let s = a.shape();
    if s[1] != 3 {
        return Err(shape(arg, "shape (n, 3)", format!("({}, {})", s[0], s[1])).into());
    }
    Ok(())
}

#[pymethods]
impl PyHexapod {
    /// Legs from their names, mounts `(k, 3)`, yaws `(k,)`, lengths `(k, 3)` (coxa,
    /// femur, tibia) and joint limits `(k, 3, 2)`.
    #[new]
    fn new(
        names: Vec<String>,
        mount_xyz: PyReadonlyArray2<'_, f64>,
        mount_yaw: PyReadonlyArray1<'_, f64>,
        lengths: PyReadonlyArray2<'_, f64>,
        limits: PyReadonlyArray3<'_, f64>,
    ) -> BindResult<Self> {
        let k = names.len();
        let want = [
            ("mount_xyz", mount_xyz.shape().to_vec(), vec![k, 3]),
            ("mount_yaw", mount_yaw.shape().to_vec(), vec![k]),
            ("lengths", lengths.shape().to_vec(), vec![k, 3]),
            ("limits", limits.shape().to_vec(), vec![k, 3, 2]),
        ];
        for (arg, got, expected) in want {
            if got != expected {
                return Err(shape(arg, format!("shape {expected:?}"), format!("{got:?}")).into());
            }
        }
        let (m, y, l, lim) = (
            mount_xyz.as_array(),
            mount_yaw.as_array(),
            lengths.as_array(),
            limits.as_array(),
        );
        let mut legs = Vec::with_capacity(k);
        for (i, name) in names.into_iter().enumerate() {
            let limits = [0, 1, 2].map(|j| [lim[[i, j, 0]], lim[[i, j, 1]]]);
            legs.push(LegGeometry::new(
                name,
                [m[[i, 0]], m[[i, 1]], m[[i, 2]]],
                y[i],
                l[[i, 0]],
                l[[i, 1]],
                l[[i, 2]],
                limits,
            )?);
        }
        Ok(PyHexapod {
            inner: Hexapod::new(legs)?,
        })
    }

    /// The simulator's PhantomX Mark II.
    #[staticmethod]
    fn phantomx() -> Self {
        PyHexapod {
            inner: Hexapod::phantomx(),
        }
    }

    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.legs().iter().map(|l| l.name.clone()).collect()
    }

    #[getter]
    fn mount_xyz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let legs = self.inner.legs();
        Array2::from_shape_fn((legs.len(), 3), |(i, j)| legs[i].mount_xyz[j]).into_pyarray(py)
    }

    #[getter]
    fn mount_yaw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let legs = self.inner.legs();
        Array1::from_iter(legs.iter().map(|l| l.mount_yaw)).into_pyarray(py)
    }

    #[getter]
    fn lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let legs = self.inner.legs();
        Array2::from_shape_fn((legs.len(), 3), |(i, j)| {
            [legs[i].coxa, legs[i].femur, legs[i].tibia][j]
        })
        .into_pyarray(py)
    }

    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let legs = self.inner.legs();
        Array3::from_shape_fn((legs.len(), 3, 2), |(i, j, b)| legs[i].limits[j][b]).into_pyarray(py)
    }

    /// Foot tips `(n, k, 3)` of joint angles `(n, k, 3)`.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        angles: PyReadonlyArray3<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray3<f64>>> {
        self.check_stances("angles", &angles)?;
        let dims = (angles.shape()[0], angles.shape()[1], 3);
        let a = slice("angles", &angles)?;
        let out = release_gil(py, a.len() / 3, || self.inner.fk_batch(a))?;
        Ok(Array3::from_shape_vec(dims, out)
            .map_err(|e| shape("angles", "a consistent shape", e.to_string()))?
            .into_pyarray(py))
    }

    /// Joint angles `(n, k, 3)` putting the feet at `targets` `(n, k, 3)`.
    fn ik<'py>(
        &self,
        py: Python<'py>,
        targets: PyReadonlyArray3<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray3<f64>>> {
        self.check_stances("targets", &targets)?;
        let dims = (targets.shape()[0], targets.shape()[1], 3);
        let p = slice("targets", &targets)?;
        let out = release_gil(py, p.len() / 3, || self.inner.ik_batch(p))?;
        Ok(Array3::from_shape_vec(dims, out)
            .map_err(|e| shape("targets", "a consistent shape", e.to_string()))?
            .into_pyarray(py))
    }

    /// Foot tips `(n, 3)` of leg `leg` for joint angles `(n, 3)`.
    fn leg_fk<'py>(
        &self,
        py: Python<'py>,
        leg: usize,
        angles: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let geometry = self.leg(leg)?;
        check_triples("angles", &angles)?;
        let n = angles.shape()[0];
        let a = slice("angles", &angles)?;
        let out = release_gil(py, a.len() / 3, || geometry.fk_batch(a))?;
        Ok(Array2::from_shape_vec((n, 3), out)
            .map_err(|e| shape("angles", "a consistent shape", e.to_string()))?
            .into_pyarray(py))
    }

    /// Joint angles `(n, 3)` putting the foot of leg `leg` at `targets` `(n, 3)`.
    fn leg_ik<'py>(
        &self,
        py: Python<'py>,
        leg: usize,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let geometry = self.leg(leg)?;
        check_triples("targets", &targets)?;
        let n = targets.shape()[0];
        let p = slice("targets", &targets)?;
        let out = release_gil(py, p.len() / 3, || geometry.ik_batch(p))?;
        Ok(Array2::from_shape_vec((n, 3), out)
            .map_err(|e| shape("targets", "a consistent shape", e.to_string()))?
            .into_pyarray(py))
    }
}

/// `(rotation (n, 3, 3), translation (n, 3), leveled feet (n, k, 3), plane (n, 3))`.
#[pyfunction(name = "level_body_batch")]
pub fn level_body_batch_py<'py>(
    py: Python<'py>,
    feet: PyReadonlyArray3<'py, f64>,
    height_m: &Bound<'py, PyAny>,
) -> BindResult<Leveled<'py, Ix3, Ix2>> {
    // As `level_body`: a height that is not a real number is an error naming it.
    let height_m = real_arg("height_m", height_m)?;
    let s = feet.shape().to_vec();
    if s[2] != 3 {
        return Err(shape(
            "feet",
            "shape (n_stances, n_feet, 3) of x, y, z",
            format!("({}, {}, {})", s[0], s[1], s[2]),
        )
        .into());
    }
    let p = slice("feet", &feet)?;
    let r = release_gil(py, p.len() / 3, || {
        hexfeat_core::level_body_batch(p, s[0], s[1], height_m)
    })?;
    let n = s[0];
    let bad = |e: numpy::ndarray::ShapeError| shape("feet", "a consistent shape", e.to_string());
    Ok((
        Array3::from_shape_vec((n, 3, 3), r.rotation)
            .map_err(bad)?
            .into_pyarray(py),
        Array2::from_shape_vec((n, 3), r.translation)
            .map_err(bad)?
            .into_pyarray(py),
        Array3::from_shape_vec((n, s[1], 3), r.feet)
            .map_err(bad)?
            .into_pyarray(py),
        Array2::from_shape_vec((n, 3), r.plane)
            .map_err(bad)?
            .into_pyarray(py),
    ))
}
