//! Binding of the logistic regression predictor (`hexfeat.LogisticClassifier` wraps it).

use hexfeat_core::{AnyModel, LogisticRegression, SavedModel};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::errors::BindResult;
use crate::model_common::{labels_from_py, matrix, model_pymethods};

/// A logistic regression (`LogisticRegression`) with its scaler and feature description
/// (private; `hexfeat.LogisticClassifier` wraps it).
#[pyclass(frozen, name = "LogisticRegression", module = "hexfeat._native")]
pub struct PyLogisticRegression {
    saved: SavedModel,
    pub(crate) lr: LogisticRegression,
}

model_pymethods! {
    PyLogisticRegression {
        description: saved,
        model: lr,
        saved: AnyModel::Logistic => LOGISTIC_FORMAT,
        new(
            classes: &Bound<'_, PyAny>,
            coef: PyReadonlyArray2<'_, f64>,
            intercept: PyReadonlyArray1<'_, f64>,
        ) |scaler| {
            LogisticRegression::new(
                labels_from_py(classes)?,
                coef.shape()[1],
                slice("coef", &coef)?.to_vec(),
                slice("intercept", &intercept)?.to_vec(),
                scaler,
            )
            .map(AnyModel::Logistic)
        },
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
