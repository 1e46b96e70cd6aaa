//! Binding of the per-gait model (`hexfeat.PerGaitModel` wraps it): one native model
//! of another format, or one class, per gait code.

use std::collections::BTreeMap;

use hexfeat_core::model::per_gait::{check_no_gait, PerGait, Route};
use hexfeat_core::SavedModel;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::errors::{BindError, BindResult, ModelError};
use crate::model_common::{labels_from_py, labels_to_py, model_pymethods};
use crate::models::{py_model_of, saved_of};

/// A gait's route as Python gives it: `(model, constant)`, one of them None.
type PyRoute<'py> = (Option<Bound<'py, PyAny>>, Option<Bound<'py, PyAny>>);
/// A gait as Python gives it: `(gait code, model, constant)`.
type PyGait<'py> = (f64, Option<Bound<'py, PyAny>>, Option<Bound<'py, PyAny>>);
/// A route as Python receives it: `(native model, constant)`, one of them None.
type RouteOut<'py> = (Option<Py<PyAny>>, Option<Bound<'py, PyAny>>);

/// A per-gait model with the description of its features besides the gait column
/// (private; `hexfeat.PerGaitModel` wraps it).
#[pyclass(frozen, name = "PerGaitModel", module = "hexfeat._native")]
pub struct PyPerGaitModel {
    pub(crate) saved: SavedModel,
    pub(crate) pg: PerGait<SavedModel>,
}

fn route_from(field: &str, route: PyRoute<'_>) -> BindResult<Route<SavedModel>> {
    match route {
        (Some(m), None) => Ok(Route::Model(saved_of(&format!("{field}.model"), &m)?)),
        (None, Some(c)) => {
            let py = c.py();
            let mut labels = labels_from_py(PyList::new(py, [c])?.as_any())?;
            Ok(Route::Constant(labels.remove(0)))
        }
        _ => Err(BindError::Py(ModelError::new_err(format!(
            "{field}: give a model or a constant (the one class of the gait), exactly one"
        )))),
    }
}

fn route_to_py<'py>(py: Python<'py>, route: &Route<SavedModel>) -> BindResult<RouteOut<'py>> {
    Ok(match route {
        Route::Model(m) => (Some(py_model_of(py, m.clone(), "<gait model>")?), None),
        Route::Constant(c) => (None, labels_to_py(py, std::slice::from_ref(c))?.pop()),
    })
}

model_pymethods! {
    PyPerGaitModel {
        description: saved,
        model: pg,
        saved: AnyModel::PerGait => PER_GAIT_FORMAT,
    }

    /// `gaits`: `(gait code, model, constant)` per gait, a native model of another
    /// format or the one class of a gait whose samples were all of it; `pooled`:
    /// `(model, constant)` for gait codes no gait has (None: such a row is an error).
    /// The features are described as the gaits' models describe them (all alike);
    /// `feature_names` is needed only when no gait has a model.
    #[new]
    #[pyo3(signature = (gait_column, gaits, pooled=None, feature_names=None, metadata=None))]
    fn new(
        gait_column: usize,
        gaits: Vec<PyGait<'_>>,
        pooled: Option<PyRoute<'_>>,
        feature_names: Option<Vec<String>>,
        metadata: Option<BTreeMap<String, String>>,
    ) -> BindResult<Self> {
        let mut routes = Vec::with_capacity(gaits.len());
        for (i, (code, model, constant)) in gaits.into_iter().enumerate() {
            routes.push((code, route_from(&format!("gaits[{i}]"), (model, constant))?));
        }
        let pooled = pooled.map(|p| route_from("pooled", p)).transpose()?;
        let first = routes
            .iter()
            .map(|(_, r)| r)
            .chain(pooled.as_ref())
            .find_map(|r| match r {
                Route::Model(m) => Some(m),
                Route::Constant(_) => None,
            });
        let (config, names, feature_set) = match (first, feature_names) {
            (Some(m), names) => (
                m.config.clone(),
                names.unwrap_or_else(|| m.feature_names.clone()),
                m.feature_set.clone(),
            ),
            (None, Some(names)) => (None, names, None),
            (None, None) => {
                return Err(BindError::Py(ModelError::new_err(
                    "feature_names: needed when no gait has a model (they name the features besides the gait column)",
                )))
            }
        };
        let saved = SavedModel::per_gait(
            gait_column,
            routes,
            pooled,
            config,
            names,
            feature_set,
            metadata.unwrap_or_default(),
        )?;
        Self::from_saved(saved, "<per-gait model>")
    }

    /// The column of `X` holding the gait code.
    #[getter]
    fn gait_column(&self) -> usize {
        self.pg.gait_column()
    }

    /// `(gait code, model, constant)` per gait, in the file's order.
    #[getter]
    #[allow(clippy::type_complexity)]
    fn gaits<'py>(
        &self,
        py: Python<'py>,
    ) -> BindResult<Vec<(f64, Option<Py<PyAny>>, Option<Bound<'py, PyAny>>)>> {
        self.pg
            .gaits()
            .map(|(code, r)| {
                let (m, c) = route_to_py(py, r)?;
                Ok((code, m, c))
            })
            .collect()
    }

    /// `(model, constant)` for gait codes no gait has (None: such a row is an error).
    #[getter]
    #[allow(clippy::type_complexity)]
    fn pooled<'py>(
        &self,
        py: Python<'py>,
    ) -> BindResult<Option<RouteOut<'py>>> {
        self.pg.pooled().map(|r| route_to_py(py, r)).transpose()
    }
}

/// `_native.check_gait(model, gait)`: the core's gait rule
/// (`hexfeat_core::model::per_gait`) for any object as a model — a native
/// `PerGaitModel` needs the code of the gait a recording is walked in (one of its
/// codes), anything else (named by its Python type; None: no model) takes none.
/// Returns the code.
#[pyfunction(name = "check_gait")]
#[pyo3(signature = (model, gait))]
pub fn check_gait_py(model: &Bound<'_, PyAny>, gait: Option<f64>) -> BindResult<Option<f64>> {
    if let Ok(m) = model.cast::<PyPerGaitModel>() {
        return Ok(Some(m.get().pg.check_gait(gait)?));
    }
    let name = if model.is_none() {
        None
    } else {
        Some(format!("a {}", model.get_type().name()?))
    };
    check_no_gait(gait, name.as_deref())?;
    Ok(None)
}
