//! `load_model` and friends: a model file of any format as its native Python class.

use hexfeat_core::{AnyModel, SavedModel};
use pyo3::prelude::*;

use crate::errors::BindResult;
use crate::model_common::read_saved;
use crate::models::py_model_of;
use crate::per_gait::PyPerGaitModel;

/// The native model a `SavedModel` holds, as its Python class.
pub(crate) fn into_py_model(
    py: Python<'_>,
    saved: SavedModel,
    path: &str,
) -> BindResult<Py<PyAny>> {
    match saved.model {
        AnyModel::PerGait(_) => {
            Ok(Py::new(py, PyPerGaitModel::from_saved(saved, path)?)?.into_any())
        }
        _ => py_model_of(py, saved, path),
    }
}

/// The model of file text `text` carrying the calibration map and novelty score of the
/// JSON objects `calibration` and `novelty` (`docs/model-format.md`; None: none).
#[pyfunction(name = "model_with_extras")]
#[pyo3(signature = (text, calibration=None, novelty=None))]
pub fn model_with_extras_py(
    py: Python<'_>,
    text: &str,
    calibration: Option<&str>,
    novelty: Option<&str>,
) -> BindResult<Py<PyAny>> {
    use hexfeat_core::model::extras::ModelExtras;
    let saved = SavedModel::from_json(text, "<model>")?;
    let extras = ModelExtras::from_json(calibration, novelty, &saved.model)?;
    let saved = saved.with_extras(extras)?;
    into_py_model(py, saved, "<model>")
}

/// Read a model file of any format (at most `max_bytes` bytes, None: 256 MiB): a
/// `LinearOvoSvm`, `KernelOvoSvm`, `GaussianNaiveBayes`, `LogisticRegression`,
/// `GradientBoostedTrees` or `PerGaitModel`.
#[pyfunction(name = "load_model")]
#[pyo3(signature = (path, max_bytes=None))]
pub fn load_model_py(
    py: Python<'_>,
    path: &str,
    max_bytes: Option<&Bound<'_, PyAny>>,
) -> BindResult<Py<PyAny>> {
    let saved = read_saved(py, path, max_bytes)?;
    into_py_model(py, saved, path)
}

/// Parse a model file's text of any format; `path` labels error messages.
#[pyfunction(name = "model_from_json")]
#[pyo3(signature = (text, path="<string>"))]
pub fn model_from_json_py(py: Python<'_>, text: &str, path: &str) -> BindResult<Py<PyAny>> {
    into_py_model(py, SavedModel::from_json(text, path)?, path)
}
