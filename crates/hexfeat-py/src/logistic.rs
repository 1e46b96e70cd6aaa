//! Binding of the logistic regression predictor (`hexfeat.LogisticClassifier` wraps it).

use std::collections::BTreeMap;

use hexfeat_core::{AnyModel, LogisticRegression, SavedModel};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::errors::BindResult;
use crate::features::PyFeatureConfig;
use crate::model_common::{
    describe, labels_from_py, matrix, model_pymethods, scaler_from, wrong_kind,
};

/// A logistic regression (`LogisticRegression`) with its scaler and feature description
/// (private; `hexfeat.LogisticClassifier` wraps it).
#[pyclass(frozen, name = "LogisticRegression", module = "hexfeat._native")]
pub struct PyLogisticRegression {
    saved: SavedModel,
    pub(crate) lr: LogisticRegression,
}

impl PyLogisticRegression {
    pub(crate) fn from_saved(saved: SavedModel, path: &str) -> BindResult<Self> {
        match &saved.model {
            AnyModel::Logistic(lr) => Ok(PyLogisticRegression {
                lr: lr.clone(),
                saved,
            }),
            _ => Err(wrong_kind(
                path,
                hexfeat_core::model::model_file::LOGISTIC_FORMAT,
                &saved,
            )),
        }
    }

    pub(crate) fn saved(&self) -> &SavedModel {
        &self.saved
    }

    fn rows<'a>(&self, x: &'a PyReadonlyArray2<'_, f64>) -> BindResult<(usize, &'a [f64])> {
        self.lr.check_width(x.shape()[1])?;
        Ok((x.shape()[0], slice("X", x)?))
    }
}

model_pymethods! {
    PyLogisticRegression {
        description: saved,
        model: lr,
        from_saved: from_saved,
    }

    #[new]
    #[pyo3(signature = (classes, coef, intercept, scaler_mean=None, scaler_scale=None, config=None, feature_names=None, feature_set=None, metadata=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        classes: &Bound<'_, PyAny>,
        coef: PyReadonlyArray2<'_, f64>,
        intercept: PyReadonlyArray1<'_, f64>,
        scaler_mean: Option<PyReadonlyArray1<'_, f64>>,
        scaler_scale: Option<PyReadonlyArray1<'_, f64>>,
        config: Option<&PyFeatureConfig>,
        feature_names: Option<Vec<String>>,
        feature_set: Option<&str>,
        metadata: Option<BTreeMap<String, String>>,
    ) -> BindResult<Self> {
        let classes = labels_from_py(classes)?;
        let lr = LogisticRegression::new(
            classes,
            coef.shape()[1],
            slice("coef", &coef)?.to_vec(),
            slice("intercept", &intercept)?.to_vec(),
            scaler_from(scaler_mean, scaler_scale)?,
        )?;
        let saved = describe(
            AnyModel::Logistic(lr.clone()),
            config,
            feature_names,
            feature_set,
            metadata,
        )?;
        Ok(PyLogisticRegression { saved, lr })
    }

    #[getter]
    fn coef<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let lr = &self.lr;
        matrix(py, "coef", lr.n_decisions(), lr.n_features(), lr.coef().to_vec())
    }

    #[getter]
    fn intercept<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.lr.intercept().to_vec().into_pyarray(py)
    }

    /// Decision values `(n, R)` of `X` (R = 1 for two classes, else one per class).
    fn decision_function<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let (rows, xs) = self.rows(&x)?;
        let lr = &self.lr;
        let d = release_gil(py, rows, || lr.decision_function(xs))?;
        matrix(py, "X", rows, lr.n_decisions(), d)
    }

    /// Class probabilities `(n, n_classes)` of `X`.
    fn predict_proba<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let (rows, xs) = self.rows(&x)?;
        let lr = &self.lr;
        let p = release_gil(py, rows, || lr.predict_proba(xs))?;
        matrix(py, "X", rows, lr.classes().len(), p)
    }
}
