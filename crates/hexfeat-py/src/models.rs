//! Bindings of the kernel SVM and Gaussian naive Bayes predictors, and `load_model`,
//! which reads a model file of any format.

use std::collections::BTreeMap;

use hexfeat_core::{AnyModel, GaussianNaiveBayes, Kernel, KernelOvoSvm, ModelFile, SavedModel};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::boosting::PyGradientBoostedTrees;
use crate::errors::{shape_error, BindError, BindResult, ModelError};
use crate::features::PyFeatureConfig;
use crate::logistic::PyLogisticRegression;
use crate::model_common::{
    describe, labels_from_py, matrix, model_pymethods, read_saved, scaler_from, wrong_kind,
};
use crate::svm::PyLinearOvoSvm;

/// A kernel one-vs-one SVM (`SVC`) with its scaler and feature description (private;
/// `hexfeat.KernelOvoSvm` wraps it).
#[pyclass(frozen, name = "KernelOvoSvm", module = "hexfeat._native")]
pub struct PyKernelOvoSvm {
    pub(crate) saved: SavedModel,
    pub(crate) svm: KernelOvoSvm,
}

impl PyKernelOvoSvm {
    fn from_saved(saved: SavedModel, path: &str) -> BindResult<Self> {
        match &saved.model {
            AnyModel::Kernel(svm) => Ok(PyKernelOvoSvm {
                svm: svm.clone(),
                saved,
            }),
            _ => Err(wrong_kind(
                path,
                hexfeat_core::model::model_file::KERNEL_FORMAT,
                &saved,
            )),
        }
    }

    fn rows<'a>(&self, x: &'a PyReadonlyArray2<'_, f64>) -> BindResult<(usize, &'a [f64])> {
        self.svm.check_width(x.shape()[1])?;
        Ok((x.shape()[0], slice("X", x)?))
    }
}

model_pymethods! {
    PyKernelOvoSvm {
        description: saved,
        model: svm,
        from_saved: from_saved,
    }

    #[new]
    #[pyo3(signature = (classes, kernel, support_vectors, n_support, dual_coef, intercept, gamma=0.0, coef0=0.0, degree=3, scaler_mean=None, scaler_scale=None, config=None, feature_names=None, feature_set=None, metadata=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        classes: &Bound<'_, PyAny>,
        kernel: &str,
        support_vectors: PyReadonlyArray2<'_, f64>,
        n_support: Vec<usize>,
        dual_coef: PyReadonlyArray2<'_, f64>,
        intercept: PyReadonlyArray1<'_, f64>,
        gamma: f64,
        coef0: f64,
        degree: u32,
        scaler_mean: Option<PyReadonlyArray1<'_, f64>>,
        scaler_scale: Option<PyReadonlyArray1<'_, f64>>,
        config: Option<&PyFeatureConfig>,
        feature_names: Option<Vec<String>>,
        feature_set: Option<&str>,
        metadata: Option<BTreeMap<String, String>>,
    ) -> BindResult<Self> {
        let classes = labels_from_py(classes)?;
        let kernel = match kernel {
            "rbf" => Kernel::Rbf { gamma },
            "linear" => Kernel::Linear,
            "poly" => Kernel::Poly {
                gamma,
                coef0,
                degree,
            },
            "sigmoid" => Kernel::Sigmoid { gamma, coef0 },
            other => {
                return Err(BindError::Py(ModelError::new_err(format!(
                    "kernel: expected 'rbf', 'linear', 'poly' or 'sigmoid', got {other:?}"
                ))))
            }
        };
        let n_features = support_vectors.shape()[1];
        let svm = KernelOvoSvm::new(
            classes,
            n_features,
            kernel,
            slice("support_vectors", &support_vectors)?.to_vec(),
            n_support,
            slice("dual_coef", &dual_coef)?.to_vec(),
            slice("intercept", &intercept)?.to_vec(),
            scaler_from(scaler_mean, scaler_scale)?,
        )?;
        let saved = describe(
            AnyModel::Kernel(svm.clone()),
            config,
            feature_names,
            feature_set,
            metadata,
        )?;
        Ok(PyKernelOvoSvm { saved, svm })
    }

    #[getter]
    fn n_pairs(&self) -> usize {
        self.svm.n_pairs()
    }

    #[getter]
    fn pairs(&self) -> Vec<(usize, usize)> {
        self.svm.pairs().to_vec()
    }

    /// The kernel's name: "rbf", "linear", "poly" or "sigmoid".
    #[getter]
    fn kernel(&self) -> &'static str {
        match self.svm.kernel() {
            Kernel::Rbf { .. } => "rbf",
            Kernel::Linear => "linear",
            Kernel::Poly { .. } => "poly",
            Kernel::Sigmoid { .. } => "sigmoid",
        }
    }

    /// The kernel's gamma (0.0 for the linear kernel).
    #[getter]
    fn gamma(&self) -> f64 {
        match *self.svm.kernel() {
            Kernel::Rbf { gamma } | Kernel::Poly { gamma, .. } | Kernel::Sigmoid { gamma, .. } => {
                gamma
            }
            Kernel::Linear => 0.0,
        }
    }

    #[getter]
    fn coef0(&self) -> f64 {
        match *self.svm.kernel() {
            Kernel::Poly { coef0, .. } | Kernel::Sigmoid { coef0, .. } => coef0,
            _ => 0.0,
        }
    }

    #[getter]
    fn degree(&self) -> u32 {
        match *self.svm.kernel() {
            Kernel::Poly { degree, .. } => degree,
            _ => 3,
        }
    }

    #[getter]
    fn support_vectors<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.svm;
        matrix(
            py,
            "support_vectors",
            s.n_sv(),
            s.n_features(),
            s.support_vectors().to_vec(),
        )
    }

    #[getter]
    fn n_support(&self) -> Vec<usize> {
        self.svm.n_support().to_vec()
    }

    #[getter]
    fn dual_coef<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.svm;
        matrix(
            py,
            "dual_coef",
            s.classes().len() - 1,
            s.n_sv(),
            s.dual_coef().to_vec(),
        )
    }

    #[getter]
    fn intercept<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.svm.intercept().to_vec().into_pyarray(py)
    }

    /// Decision values `(n, n_pairs)` of `X` (2-D float64, C-contiguous).
    fn decision_function<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let (rows, xs) = self.rows(&x)?;
        let svm = &self.svm;
        // every row costs n_sv kernel values: worth releasing the GIL from a few rows on
        let d = release_gil(py, rows.saturating_mul(svm.n_sv()), || {
            svm.decision_function(xs)
        })?;
        matrix(py, "X", rows, svm.n_pairs(), d)
    }

    /// Predicted class indices (into `classes`) of `X`.
    fn predict_indices<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray1<usize>>> {
        let (rows, xs) = self.rows(&x)?;
        let svm = &self.svm;
        let idx = release_gil(py, rows.saturating_mul(svm.n_sv()), || {
            svm.predict_indices(xs)
        })?;
        Ok(idx.into_pyarray(py))
    }

    /// Predicted class index of one feature vector `x` (1-D float64, C-contiguous).
    fn predict_index(&self, x: PyReadonlyArray1<'_, f64>) -> BindResult<usize> {
        let xs = slice("X", &x)?;
        self.svm.check_width(xs.len())?;
        let i = self.svm.predict_indices(xs)?;
        i.first().copied().ok_or_else(|| shape_error("X", "no row"))
    }

    /// The class index of `x` if it is a C-contiguous float64 1-D array of the model's
    /// width (borrowed, no copy), else None (the caller takes the general path).
    fn predict_one(&self, x: &Bound<'_, PyAny>) -> BindResult<Option<usize>> {
        let Some(r) = crate::model_common::one_vector(x, self.svm.n_features()) else {
            return Ok(None);
        };
        let i = self.svm.predict_indices(slice("X", &r)?)?;
        Ok(i.first().copied())
    }
}

/// A Gaussian naive Bayes model (`GaussianNB`) with its scaler and feature description
/// (private; `hexfeat.GaussianNaiveBayes` wraps it).
#[pyclass(frozen, name = "GaussianNaiveBayes", module = "hexfeat._native")]
pub struct PyGaussianNaiveBayes {
    pub(crate) saved: SavedModel,
    pub(crate) nb: GaussianNaiveBayes,
}

impl PyGaussianNaiveBayes {
    fn from_saved(saved: SavedModel, path: &str) -> BindResult<Self> {
        match &saved.model {
            AnyModel::NaiveBayes(nb) => Ok(PyGaussianNaiveBayes {
                nb: nb.clone(),
                saved,
            }),
            _ => Err(wrong_kind(
                path,
                hexfeat_core::model::model_file::NAIVE_BAYES_FORMAT,
                &saved,
            )),
        }
    }

    fn rows<'a>(&self, x: &'a PyReadonlyArray2<'_, f64>) -> BindResult<(usize, &'a [f64])> {
        self.nb.check_width(x.shape()[1])?;
        Ok((x.shape()[0], slice("X", x)?))
    }

    fn per_class<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        f: fn(&GaussianNaiveBayes, &[f64]) -> hexfeat_core::Result<Vec<f64>>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let (rows, xs) = self.rows(&x)?;
        let nb = &self.nb;
        let out = release_gil(py, rows, || f(nb, xs))?;
        matrix(py, "X", rows, nb.classes().len(), out)
    }
}

model_pymethods! {
    PyGaussianNaiveBayes {
        description: saved,
        model: nb,
        from_saved: from_saved,
    }

    #[new]
    #[pyo3(signature = (classes, theta, var, class_prior, scaler_mean=None, scaler_scale=None, config=None, feature_names=None, feature_set=None, metadata=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        classes: &Bound<'_, PyAny>,
        theta: PyReadonlyArray2<'_, f64>,
        var: PyReadonlyArray2<'_, f64>,
        class_prior: PyReadonlyArray1<'_, f64>,
        scaler_mean: Option<PyReadonlyArray1<'_, f64>>,
        scaler_scale: Option<PyReadonlyArray1<'_, f64>>,
        config: Option<&PyFeatureConfig>,
        feature_names: Option<Vec<String>>,
        feature_set: Option<&str>,
        metadata: Option<BTreeMap<String, String>>,
    ) -> BindResult<Self> {
        let classes = labels_from_py(classes)?;
        let n_features = theta.shape()[1];
        if var.shape() != theta.shape() {
            return Err(shape_error(
                "var",
                format!(
                    "expected the shape of theta {:?}, got {:?}",
                    theta.shape(),
                    var.shape()
                ),
            ));
        }
        let nb = GaussianNaiveBayes::new(
            classes,
            n_features,
            slice("theta", &theta)?.to_vec(),
            slice("var", &var)?.to_vec(),
            slice("class_prior", &class_prior)?.to_vec(),
            scaler_from(scaler_mean, scaler_scale)?,
        )?;
        let saved = describe(
            AnyModel::NaiveBayes(nb.clone()),
            config,
            feature_names,
            feature_set,
            metadata,
        )?;
        Ok(PyGaussianNaiveBayes { saved, nb })
    }

    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let nb = &self.nb;
        matrix(
            py,
            "theta",
            nb.classes().len(),
            nb.n_features(),
            nb.theta().to_vec(),
        )
    }

    #[getter]
    fn var<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        let nb = &self.nb;
        matrix(
            py,
            "var",
            nb.classes().len(),
            nb.n_features(),
            nb.var().to_vec(),
        )
    }

    #[getter]
    fn class_prior<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.nb.class_prior().to_vec().into_pyarray(py)
    }

    /// Class probabilities `(n, n_classes)` of `X`.
    fn predict_proba<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        self.per_class(py, x, GaussianNaiveBayes::predict_proba)
    }

    /// Log class probabilities `(n, n_classes)` of `X`.
    fn predict_log_proba<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        self.per_class(py, x, GaussianNaiveBayes::predict_log_proba)
    }

    /// Joint log likelihoods `(n, n_classes)` of `X`.
    fn joint_log_likelihood<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray2<f64>>> {
        self.per_class(py, x, GaussianNaiveBayes::joint_log_likelihood)
    }

    /// Predicted class indices (into `classes`) of `X`.
    fn predict_indices<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray1<usize>>> {
        let (rows, xs) = self.rows(&x)?;
        let nb = &self.nb;
        let idx = release_gil(py, rows, || nb.predict_indices(xs))?;
        Ok(idx.into_pyarray(py))
    }

    /// Predicted class index of one feature vector `x` (1-D float64, C-contiguous).
    fn predict_index(&self, x: PyReadonlyArray1<'_, f64>) -> BindResult<usize> {
        let xs = slice("X", &x)?;
        self.nb.check_width(xs.len())?;
        let i = self.nb.predict_indices(xs)?;
        i.first().copied().ok_or_else(|| shape_error("X", "no row"))
    }

    /// The class index of `x` if it is a C-contiguous float64 1-D array of the model's
    /// width (borrowed, no copy), else None (the caller takes the general path).
    fn predict_one(&self, x: &Bound<'_, PyAny>) -> BindResult<Option<usize>> {
        let Some(r) = crate::model_common::one_vector(x, self.nb.n_features()) else {
            return Ok(None);
        };
        let i = self.nb.predict_indices(slice("X", &r)?)?;
        Ok(i.first().copied())
    }
}

/// The native model a `SavedModel` holds, as its Python class.
fn into_py_model(py: Python<'_>, saved: SavedModel, path: &str) -> BindResult<Py<PyAny>> {
    Ok(match saved.model {
        AnyModel::Kernel(_) => Py::new(py, PyKernelOvoSvm::from_saved(saved, path)?)?.into_any(),
        AnyModel::NaiveBayes(_) => {
            Py::new(py, PyGaussianNaiveBayes::from_saved(saved, path)?)?.into_any()
        }
        AnyModel::Logistic(_) => {
            Py::new(py, PyLogisticRegression::from_saved(saved, path)?)?.into_any()
        }
        AnyModel::Boosting(_) => {
            Py::new(py, PyGradientBoostedTrees::from_saved(saved, path)?)?.into_any()
        }
        AnyModel::Linear(svm) => {
            let file = ModelFile::new(svm, saved.config, saved.feature_names, saved.metadata)?
                .with_feature_set(saved.feature_set)?
                .with_extras(saved.extras)?;
            Py::new(py, PyLinearOvoSvm::from_model(file))?.into_any()
        }
    })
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
/// `LinearOvoSvm`, `KernelOvoSvm`, `GaussianNaiveBayes`, `LogisticRegression` or
/// `GradientBoostedTrees`.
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
