//! Bindings of the linear one-vs-one SVM predictor and its model file.

use std::collections::BTreeMap;

use hexfeat_core::model::model_file::DEFAULT_MAX_BYTES;
use hexfeat_core::{FeatureConfig, LinearOvoSvm, ModelFile, Scaler};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{count_arg, release_gil, slice};
use crate::errors::{os_error, shape_error, BindResult};
use crate::features::PyFeatureConfig;
use crate::model_common::labels_from_py;

/// A linear one-vs-one SVM with its scaler, feature config and names (private;
/// `hexfeat.LinearOvoSvm` wraps it).
#[pyclass(frozen, name = "LinearOvoSvm", module = "hexfeat._native")]
pub struct PyLinearOvoSvm {
    pub(crate) model: ModelFile,
}

crate::model_common::model_pymethods! {
    PyLinearOvoSvm {
        description: model,
        model: model.svm,
    }

    #[new]
    #[pyo3(signature = (classes, coef, intercept, scaler_mean=None, scaler_scale=None, config=None, feature_names=None, metadata=None, feature_set=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        classes: &Bound<'_, PyAny>,
        coef: PyReadonlyArray2<'_, f64>,
        intercept: PyReadonlyArray1<'_, f64>,
        scaler_mean: Option<PyReadonlyArray1<'_, f64>>,
        scaler_scale: Option<PyReadonlyArray1<'_, f64>>,
        config: Option<&PyFeatureConfig>,
        feature_names: Option<Vec<String>>,
        metadata: Option<BTreeMap<String, String>>,
        feature_set: Option<&str>,
    ) -> BindResult<Self> {
        let classes = labels_from_py(classes)?;
        let n_features = coef.shape()[1];
        let coef = slice("coef", &coef)?.to_vec();
        let intercept = slice("intercept", &intercept)?.to_vec();
        let scaler = match (scaler_mean, scaler_scale) {
            (Some(m), Some(s)) => Some(Scaler {
                mean: slice("scaler_mean", &m)?.to_vec(),
                scale: slice("scaler_scale", &s)?.to_vec(),
            }),
            (None, None) => None,
            _ => {
                return Err(shape_error(
                    "scaler_mean",
                    "scaler_mean and scaler_scale come together",
                ))
            }
        };
        let svm = LinearOvoSvm::new(classes, n_features, coef, intercept, scaler)?;
        let config: Option<FeatureConfig> = config.map(|c| c.config().clone());
        let feature_names = match (feature_names, &config) {
            (Some(names), _) => names,
            (None, Some(c)) => hexfeat_core::Layout::new(c).names(),
            (None, None) => (0..n_features).map(|i| format!("x{i}")).collect(),
        };
        let model = ModelFile::new(svm, config, feature_names, metadata.unwrap_or_default())?
            .with_feature_set(crate::model_common::feature_set_from(feature_set)?)?;
        Ok(PyLinearOvoSvm { model })
    }

    #[getter]
    fn n_pairs(&self) -> usize {
        self.model.svm.n_pairs()
    }

    #[getter]
    fn pairs(&self) -> Vec<(usize, usize)> {
        self.model.svm.pairs().to_vec()
    }

    #[getter]
    fn coef<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let svm = &self.model.svm;
        let a = Array2::from_shape_vec((svm.n_pairs(), svm.n_features()), svm.coef().to_vec())
            .map_err(|e| shape_error("coef", e))?;
        Ok(a.into_pyarray(py))
    }

    #[getter]
    fn intercept<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.model.svm.intercept().to_vec().into_pyarray(py)
    }

    /// Decision values `(n, n_pairs)` of `X` (2-D float64, C-contiguous).
    fn decision_function<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let (rows, xs) = self.rows(&x)?;
        let svm = &self.model.svm;
        let d = release_gil(py, rows, || svm.decision_function(xs))?;
        let a =
            Array2::from_shape_vec((rows, svm.n_pairs()), d).map_err(|e| shape_error("X", e))?;
        Ok(a.into_pyarray(py))
    }

    /// Parse a model file's text; `path` labels error messages.
    #[staticmethod]
    #[pyo3(signature = (text, path="<string>"))]
    fn from_json(text: &str, path: &str) -> BindResult<Self> {
        Ok(PyLinearOvoSvm {
            model: ModelFile::from_json(text, path)?,
        })
    }

    /// Read a model file of at most `max_bytes` bytes (None: 256 MiB).
    #[staticmethod]
    #[pyo3(signature = (path, max_bytes=None))]
    fn load(py: Python<'_>, path: &str, max_bytes: Option<&Bound<'_, PyAny>>) -> BindResult<Self> {
        let max_bytes = match max_bytes {
            Some(v) => count_arg("max_bytes", v)? as u64,
            None => DEFAULT_MAX_BYTES,
        };
        let file = std::fs::File::open(path).map_err(|e| os_error(&e, path))?;
        let model = release_gil(py, usize::MAX, || ModelFile::read(file, path, max_bytes))?;
        Ok(PyLinearOvoSvm { model })
    }
}

impl PyLinearOvoSvm {
    /// The Python object of a model read from a file.
    pub(crate) fn from_model(model: ModelFile) -> Self {
        PyLinearOvoSvm { model }
    }
}
