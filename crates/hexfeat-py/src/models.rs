//! Bindings of the kernel SVM and Gaussian naive Bayes predictors, and `load_model`,
//! which reads a model file of any format.

use hexfeat_core::{AnyModel, GaussianNaiveBayes, Kernel, KernelOvoSvm, ModelFile, SavedModel};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::boosting::PyGradientBoostedTrees;
use crate::errors::{shape_error, BindError, BindResult, ModelError};
use crate::logistic::PyLogisticRegression;
use crate::model_common::{labels_from_py, matrix, model_pymethods, wrong_kind};
use crate::svm::PyLinearOvoSvm;

/// A kernel one-vs-one SVM (`SVC`) with its scaler and feature description (private;
/// `hexfeat.KernelOvoSvm` wraps it).
#[pyclass(frozen, name = "KernelOvoSvm", module = "hexfeat._native")]
pub struct PyKernelOvoSvm {
    pub(crate) saved: SavedModel,
    pub(crate) svm: KernelOvoSvm,
}

model_pymethods! {
    PyKernelOvoSvm {
        description: saved,
        model: svm,
        saved: AnyModel::Kernel => KERNEL_FORMAT,
        row_cost: n_sv,
        new(
            classes: &Bound<'_, PyAny>,
            kernel: &str,
            support_vectors: PyReadonlyArray2<'_, f64>,
            n_support: Vec<usize>,
            dual_coef: PyReadonlyArray2<'_, f64>,
            intercept: PyReadonlyArray1<'_, f64>,
            gamma: f64 = 0.0,
            coef0: f64 = 0.0,
            degree: u32 = 3,
        ) |scaler| {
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
            KernelOvoSvm::new(
                classes,
                support_vectors.shape()[1],
                kernel,
                slice("support_vectors", &support_vectors)?.to_vec(),
                n_support,
                slice("dual_coef", &dual_coef)?.to_vec(),
                slice("intercept", &intercept)?.to_vec(),
                scaler,
            )
            .map(AnyModel::Kernel)
        },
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
}

/// A Gaussian naive Bayes model (`GaussianNB`) with its scaler and feature description
/// (private; `hexfeat.GaussianNaiveBayes` wraps it).
#[pyclass(frozen, name = "GaussianNaiveBayes", module = "hexfeat._native")]
pub struct PyGaussianNaiveBayes {
    pub(crate) saved: SavedModel,
    pub(crate) nb: GaussianNaiveBayes,
}

impl PyGaussianNaiveBayes {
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
        saved: AnyModel::NaiveBayes => NAIVE_BAYES_FORMAT,
        new(
            classes: &Bound<'_, PyAny>,
            theta: PyReadonlyArray2<'_, f64>,
            var: PyReadonlyArray2<'_, f64>,
            class_prior: PyReadonlyArray1<'_, f64>,
        ) |scaler| {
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
            GaussianNaiveBayes::new(
                classes,
                n_features,
                slice("theta", &theta)?.to_vec(),
                slice("var", &var)?.to_vec(),
                slice("class_prior", &class_prior)?.to_vec(),
                scaler,
            )
            .map(AnyModel::NaiveBayes)
        },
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
}

/// The native model a `SavedModel` of one predictor holds, as its Python class (a
/// per-gait model is [`crate::any_model::into_py_model`]'s).
pub(crate) fn py_model_of(py: Python<'_>, saved: SavedModel, path: &str) -> BindResult<Py<PyAny>> {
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
        AnyModel::PerGait(_) => return Err(wrong_kind(path, "a single model", &saved)),
    })
}

/// The saved model (predictor, description, extras) of a native model object of one
/// predictor, cloned; anything else is an error naming `arg`.
pub(crate) fn saved_of(arg: &str, model: &Bound<'_, PyAny>) -> BindResult<SavedModel> {
    if let Ok(m) = model.cast::<PyKernelOvoSvm>() {
        return Ok(m.get().saved.clone());
    }
    if let Ok(m) = model.cast::<PyGaussianNaiveBayes>() {
        return Ok(m.get().saved.clone());
    }
    if let Ok(m) = model.cast::<PyLogisticRegression>() {
        return Ok(m.get().saved().clone());
    }
    if let Ok(m) = model.cast::<PyGradientBoostedTrees>() {
        return Ok(m.get().saved().clone());
    }
    if let Ok(m) = model.cast::<PyLinearOvoSvm>() {
        return Ok(SavedModel::from(m.get().model.clone()));
    }
    Err(BindError::Py(ModelError::new_err(format!(
        "{arg}: expected a native hexfeat model of one predictor (LinearOvoSvm, KernelOvoSvm, GaussianNaiveBayes, LogisticRegression or GradientBoostedTrees), got {}",
        crate::args::repr(model)
    ))))
}
