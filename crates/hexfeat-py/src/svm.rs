//! Bindings of the linear one-vs-one SVM predictor and its model file.

use std::collections::BTreeMap;

use hexfeat_core::{FeatureConfig, Label, LinearOvoSvm, ModelFile, Scaler};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors::{shape_error, BindResult};
use crate::features::{slice2, PyFeatureConfig};

/// Rows above which prediction releases the GIL.
const DETACH_ROWS: usize = 256;

/// A linear one-vs-one SVM with its scaler, feature config and names (private;
/// `hexfeat.LinearOvoSvm` wraps it).
#[pyclass(frozen, name = "OvoSvm", module = "hexfeat._native")]
pub struct PyOvoSvm {
    model: ModelFile,
}

fn labels_from_py(classes: &Bound<'_, PyAny>) -> PyResult<Vec<Label>> {
    let mut out = Vec::new();
    for item in classes.try_iter()? {
        let item = item?;
        if let Ok(s) = item.extract::<String>() {
            out.push(Label::Str(s));
        } else if let Ok(i) = item.extract::<i64>() {
            out.push(Label::Int(i));
        } else {
            return Err(crate::errors::ModelError::new_err(format!(
                "classes: labels must be integers or strings, got {}",
                item.repr()?
            )));
        }
    }
    Ok(out)
}

#[pymethods]
impl PyOvoSvm {
    #[new]
    #[pyo3(signature = (classes, coef, intercept, scaler_mean=None, scaler_scale=None, config=None, feature_names=None, metadata=None))]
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
    ) -> BindResult<Self> {
        let classes = labels_from_py(classes)?;
        let n_features = coef.shape()[1];
        let coef = slice2("coef", &coef)?.to_vec();
        let intercept = intercept
            .as_slice()
            .map_err(|_| shape_error("intercept", "must be C-contiguous"))?
            .to_vec();
        let scaler = match (scaler_mean, scaler_scale) {
            (Some(m), Some(s)) => Some(Scaler {
                mean: m
                    .as_slice()
                    .map_err(|_| shape_error("scaler_mean", "must be C-contiguous"))?
                    .to_vec(),
                scale: s
                    .as_slice()
                    .map_err(|_| shape_error("scaler_scale", "must be C-contiguous"))?
                    .to_vec(),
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
        let model = ModelFile::new(svm, config, feature_names, metadata.unwrap_or_default())?;
        Ok(PyOvoSvm { model })
    }

    /// Class labels (int or str) in `classes_` order.
    #[getter]
    fn classes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.model
            .svm
            .classes()
            .iter()
            .map(|l| match l {
                Label::Int(i) => Ok(i.into_pyobject(py)?.into_any()),
                Label::Str(s) => Ok(s.into_pyobject(py)?.into_any()),
            })
            .collect()
    }

    #[getter]
    fn n_features(&self) -> usize {
        self.model.svm.n_features()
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

    #[getter]
    fn scaler_mean<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.model
            .svm
            .scaler()
            .map(|s| s.mean.clone().into_pyarray(py))
    }

    #[getter]
    fn scaler_scale<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.model
            .svm
            .scaler()
            .map(|s| s.scale.clone().into_pyarray(py))
    }

    #[getter]
    fn config(&self) -> BindResult<Option<PyFeatureConfig>> {
        match &self.model.config {
            Some(c) => Ok(Some(PyFeatureConfig::from_config(c.clone())?)),
            None => Ok(None),
        }
    }

    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.model.feature_names.clone()
    }

    #[getter]
    fn metadata(&self) -> BTreeMap<String, String> {
        self.model.metadata.clone()
    }

    /// Decision values `(n, n_pairs)` of `X` (2-D float64, C-contiguous).
    fn decision_function<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        self.check_width(x.shape()[1])?;
        let rows = x.shape()[0];
        let xs = slice2("X", &x)?;
        let svm = &self.model.svm;
        let d = if rows > DETACH_ROWS {
            py.detach(|| svm.decision_function(xs))
        } else {
            svm.decision_function(xs)
        }?;
        let a =
            Array2::from_shape_vec((rows, svm.n_pairs()), d).map_err(|e| shape_error("X", e))?;
        Ok(a.into_pyarray(py))
    }

    /// Predicted class indices (into `classes`) of `X`.
    fn predict_indices<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray1<usize>>> {
        self.check_width(x.shape()[1])?;
        let rows = x.shape()[0];
        let xs = slice2("X", &x)?;
        let svm = &self.model.svm;
        let idx = if rows > DETACH_ROWS {
            py.detach(|| svm.predict_indices(xs))
        } else {
            svm.predict_indices(xs)
        }?;
        Ok(idx.into_pyarray(py))
    }

    /// Predicted class index of one feature vector `x` (1-D float64, C-contiguous).
    fn predict_index(&self, x: PyReadonlyArray1<'_, f64>) -> BindResult<usize> {
        let xs = x
            .as_slice()
            .map_err(|_| shape_error("X", "must be C-contiguous"))?;
        self.check_width(xs.len())?;
        Ok(self.model.svm.predict_indices(xs)?[0])
    }

    /// The model file's text.
    fn to_json(&self) -> BindResult<String> {
        Ok(self.model.to_json()?)
    }

    /// Parse a model file's text; `path` labels error messages.
    #[staticmethod]
    #[pyo3(signature = (text, path="<string>"))]
    fn from_json(text: &str, path: &str) -> BindResult<Self> {
        Ok(PyOvoSvm {
            model: ModelFile::from_json(text, path)?,
        })
    }
}

impl PyOvoSvm {
    /// `got` features per row must be the model's feature count.
    fn check_width(&self, got: usize) -> BindResult<()> {
        let want = self.model.svm.n_features();
        if got != want {
            return Err(crate::errors::BindError::Core(hexfeat_core::Error::Model {
                arg: "X".into(),
                reason: format!("the model expects {want} features per row, got {got}"),
            }));
        }
        Ok(())
    }
}
