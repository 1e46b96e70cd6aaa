//! What every native model class shares, stated once: the common `#[pymethods]`
//! ([`model_pymethods!`]), labels to and from Python, the feature-set description, and
//! reading a model file of any format.

use std::collections::BTreeMap;

use hexfeat_core::model::model_file::DEFAULT_MAX_BYTES;
use hexfeat_core::{AnyModel, FeatureConfig, Label, SavedModel, Scaler};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::args::{count_arg, is_integer, release_gil, repr, slice};
use crate::errors::{os_error, shape_error, BindError, BindResult, ModelError};
use crate::features::PyFeatureConfig;

/// The `#[pymethods]` of a native model class: what every model class offers (its
/// `classes`, `n_features`, scaler, description — `config`, `feature_names`,
/// `feature_set`, `metadata` — and `to_json`), stated once, then the class's own methods.
///
/// `description` names the field holding the description and the file (a [`SavedModel`]
/// or a [`ModelFile`]: both have the fields `config`, `feature_names`, `feature_set`,
/// `metadata` and a `to_json`); `model` is the path to the core model (with `classes()`,
/// `n_features()`, `scaler()` and `check_width`). A `rows(x)` helper (the row count and
/// data of a 2-D `X` of the model's width) is added to the class. With
/// `saved: AnyModel::Variant => FORMAT` (a class over a [`SavedModel`], `model` one
/// field), the class gets `from_saved` (its constructor from a saved model of that
/// variant; another is an error naming the format `FORMAT`), `saved()`, `from_json` and
/// `load`; with also `new(args...) |scaler| body`, its `#[new]`: `args` (`name: Type`
/// or `name: Type = value`, one token), then the arguments every model takes (`scaler_mean`,
/// `scaler_scale`, `config`, `feature_names`, `feature_set`, `metadata`), the body
/// building the core model as its [`AnyModel`] variant (a `hexfeat_core::Result`) from
/// `args` and the checked scaler bound to `scaler`. The prediction methods
/// (`predict_indices`, `predict_index`, `predict_one`) use the core model's
/// `check_width`, `predict_indices` and [`PredictOne::predict_one`] (a model's own
/// `predict_one` shadows the trait's); `row_cost`, a method of the core model giving the
/// work of one row (the kernel SVM's `n_sv`), decides when a batch releases the GIL
/// (rows × cost; without it, rows).
macro_rules! model_pymethods {
    (
        $class:ident {
            description: $desc:ident,
            model: $model:ident $(. $sub:ident)*
            $(, saved: AnyModel::$variant:ident => $format:ident)?
            $(, row_cost: $cost:ident)?
            $(, new($($arg:ident: $ty:ty $(= $default:tt)?),* $(,)?) |$scaler:ident| $body:block)?
            $(,)?
        }
        $($methods:tt)*
    ) => {
        impl $class {
            /// The row count and data of a 2-D feature argument `X` of the model's width.
            #[allow(dead_code)]
            fn rows<'a>(
                &self,
                x: &'a ::numpy::PyReadonlyArray2<'_, f64>,
            ) -> $crate::errors::BindResult<(usize, &'a [f64])> {
                use ::numpy::PyUntypedArrayMethods;
                self.$model$(.$sub)*.check_width(x.shape()[1])?;
                Ok((x.shape()[0], $crate::args::slice("X", x)?))
            }

            /// `(predict_proba, novelty_score)` of `rows` row-major rows `xs` of the
            /// model's width: the one computation of `proba_and_novelty` and its
            /// one-vector fast path `proba_and_novelty_one`.
            #[allow(clippy::type_complexity)]
            fn proba_novelty_of<'py>(
                &self,
                py: ::pyo3::Python<'py>,
                rows: usize,
                xs: &[f64],
            ) -> $crate::errors::BindResult<(
                ::pyo3::Bound<'py, ::numpy::PyArray2<f64>>,
                Option<::pyo3::Bound<'py, ::numpy::PyArray1<f64>>>,
            )> {
                use ::numpy::IntoPyArray;
                let model = &self.$model$(.$sub)*;
                let extras = &self.$desc.extras;
                let (p, s) = $crate::args::release_gil(py, rows.saturating_mul(model.n_features()), || {
                    ::hexfeat_core::model::extras::proba_and_novelty(model, extras, xs)
                })?;
                let p = $crate::model_common::matrix(py, "X", rows, model.classes().len(), p)?;
                Ok((p, s.map(|s| s.into_pyarray(py))))
            }

            $(
            /// The Python object of a saved model of this class's variant.
            pub(crate) fn from_saved(
                saved: ::hexfeat_core::SavedModel,
                path: &str,
            ) -> $crate::errors::BindResult<Self> {
                match &saved.model {
                    ::hexfeat_core::AnyModel::$variant(m) => Ok($class {
                        $model: m.clone(),
                        $desc: saved,
                    }),
                    _ => Err($crate::model_common::wrong_kind(
                        path,
                        ::hexfeat_core::model::model_file::$format,
                        &saved,
                    )),
                }
            }

            /// The saved model (the predictor with its description and extras).
            #[allow(dead_code)]
            pub(crate) fn saved(&self) -> &::hexfeat_core::SavedModel {
                &self.$desc
            }
            )?
        }

        #[::pyo3::pymethods]
        impl $class {
            $(
            #[new]
            #[pyo3(signature = ($($arg $(= $default)?,)* scaler_mean=None, scaler_scale=None, config=None, feature_names=None, feature_set=None, metadata=None))]
            #[allow(clippy::too_many_arguments)]
            fn new(
                $($arg: $ty,)*
                scaler_mean: Option<::numpy::PyReadonlyArray1<'_, f64>>,
                scaler_scale: Option<::numpy::PyReadonlyArray1<'_, f64>>,
                config: Option<&$crate::features::PyFeatureConfig>,
                feature_names: Option<Vec<String>>,
                feature_set: Option<&str>,
                metadata: Option<::std::collections::BTreeMap<String, String>>,
            ) -> $crate::errors::BindResult<Self> {
                let $scaler = $crate::model_common::scaler_from(scaler_mean, scaler_scale)?;
                let model: ::hexfeat_core::AnyModel =
                    (|| -> $crate::errors::BindResult<_> { Ok($body?) })()?;
                let saved = $crate::model_common::describe(
                    model,
                    config,
                    feature_names,
                    feature_set,
                    metadata,
                )?;
                Self::from_saved(saved, "<new model>")
            }
            )?

            /// Class labels (int or str) in `classes_` order.
            #[getter]
            fn classes<'py>(
                &self,
                py: ::pyo3::Python<'py>,
            ) -> ::pyo3::PyResult<Vec<::pyo3::Bound<'py, ::pyo3::PyAny>>> {
                $crate::model_common::labels_to_py(py, self.$model$(.$sub)*.classes())
            }

            #[getter]
            fn n_features(&self) -> usize {
                self.$model$(.$sub)*.n_features()
            }

            #[getter]
            fn scaler_mean<'py>(
                &self,
                py: ::pyo3::Python<'py>,
            ) -> Option<::pyo3::Bound<'py, ::numpy::PyArray1<f64>>> {
                use ::numpy::IntoPyArray;
                self.$model$(.$sub)*.scaler().map(|s| s.mean.clone().into_pyarray(py))
            }

            #[getter]
            fn scaler_scale<'py>(
                &self,
                py: ::pyo3::Python<'py>,
            ) -> Option<::pyo3::Bound<'py, ::numpy::PyArray1<f64>>> {
                use ::numpy::IntoPyArray;
                self.$model$(.$sub)*.scaler().map(|s| s.scale.clone().into_pyarray(py))
            }

            #[getter]
            fn config(
                &self,
            ) -> $crate::errors::BindResult<Option<$crate::features::PyFeatureConfig>> {
                match &self.$desc.config {
                    Some(c) => Ok(Some($crate::features::PyFeatureConfig::from_config(
                        c.clone(),
                    )?)),
                    None => Ok(None),
                }
            }

            #[getter]
            fn feature_names(&self) -> Vec<String> {
                self.$desc.feature_names.clone()
            }

            /// The feature set's description as JSON text (None without one).
            #[getter]
            fn feature_set(&self) -> Option<String> {
                $crate::model_common::feature_set_text(self.$desc.feature_set.as_ref())
            }

            #[getter]
            fn metadata(&self) -> ::std::collections::BTreeMap<String, String> {
                self.$desc.metadata.clone()
            }

            /// The model file's text.
            fn to_json(&self) -> $crate::errors::BindResult<String> {
                Ok(self.$desc.to_json()?)
            }

            /// Whether the model gives probabilities: its own or its calibration map's.
            #[getter]
            fn has_proba(&self) -> bool {
                use ::hexfeat_core::Classifier;
                self.$desc.extras.calibration.is_some() || self.$model$(.$sub)*.scores_are_proba()
            }

            /// Whether the model file carries a calibration map.
            #[getter]
            fn has_calibration(&self) -> bool {
                self.$desc.extras.calibration.is_some()
            }

            /// The novelty threshold (None without a novelty score).
            #[getter]
            fn novelty_threshold(&self) -> Option<f64> {
                self.$desc.extras.novelty.as_ref().map(|n| n.threshold())
            }

            /// Class probabilities `(n, n_classes)` of `X`: the calibration map's when
            /// the file carries one, else the model's own.
            fn calibrated_proba<'py>(
                &self,
                py: ::pyo3::Python<'py>,
                x: ::numpy::PyReadonlyArray2<'py, f64>,
            ) -> $crate::errors::BindResult<::pyo3::Bound<'py, ::numpy::PyArray2<f64>>> {
                use ::numpy::PyUntypedArrayMethods;
                let model = &self.$model$(.$sub)*;
                model.check_width(x.shape()[1])?;
                let rows = x.shape()[0];
                let xs = $crate::args::slice("X", &x)?;
                let extras = &self.$desc.extras;
                let p = $crate::args::release_gil(py, rows.saturating_mul(model.n_features()), || {
                    ::hexfeat_core::model::extras::predict_proba(model, extras, xs)
                })?;
                $crate::model_common::matrix(py, "X", rows, model.classes().len(), p)
            }

            /// `(predict_proba, novelty_score)` of `X` in one call (the novelty score
            /// None when the model carries none): what a robot asks of each window.
            #[allow(clippy::type_complexity)]
            fn proba_and_novelty<'py>(
                &self,
                py: ::pyo3::Python<'py>,
                x: ::numpy::PyReadonlyArray2<'py, f64>,
            ) -> $crate::errors::BindResult<(
                ::pyo3::Bound<'py, ::numpy::PyArray2<f64>>,
                Option<::pyo3::Bound<'py, ::numpy::PyArray1<f64>>>,
            )> {
                use ::numpy::PyUntypedArrayMethods;
                self.$model$(.$sub)*.check_width(x.shape()[1])?;
                self.proba_novelty_of(py, x.shape()[0], $crate::args::slice("X", &x)?)
            }

            /// `proba_and_novelty` of one feature vector `x` (probabilities `(1,
            /// n_classes)`, novelty `(1,)` or None) if it is a C-contiguous float64 1-D
            /// array of the model's width (borrowed, no copy), else None (the caller
            /// takes the general path). The same computation as `proba_and_novelty`.
            #[allow(clippy::type_complexity)]
            fn proba_and_novelty_one<'py>(
                &self,
                py: ::pyo3::Python<'py>,
                x: &::pyo3::Bound<'py, ::pyo3::PyAny>,
            ) -> $crate::errors::BindResult<Option<(
                ::pyo3::Bound<'py, ::numpy::PyArray2<f64>>,
                Option<::pyo3::Bound<'py, ::numpy::PyArray1<f64>>>,
            )>> {
                let n = self.$model$(.$sub)*.n_features();
                let Some(r) = $crate::model_common::one_vector(x, n) else {
                    return Ok(None);
                };
                Ok(Some(self.proba_novelty_of(py, 1, $crate::args::slice("X", &r)?)?))
            }

            /// Novelty scores `(n,)` of `X` (larger is stranger).
            fn novelty_score<'py>(
                &self,
                py: ::pyo3::Python<'py>,
                x: ::numpy::PyReadonlyArray2<'py, f64>,
            ) -> $crate::errors::BindResult<::pyo3::Bound<'py, ::numpy::PyArray1<f64>>> {
                use ::numpy::{IntoPyArray, PyUntypedArrayMethods};
                let model = &self.$model$(.$sub)*;
                model.check_width(x.shape()[1])?;
                let rows = x.shape()[0];
                let xs = $crate::args::slice("X", &x)?;
                let extras = &self.$desc.extras;
                let s = $crate::args::release_gil(py, rows.saturating_mul(model.n_features()), || {
                    ::hexfeat_core::model::extras::novelty_score(extras, xs)
                })?;
                Ok(s.into_pyarray(py))
            }

            /// Predicted class indices (into `classes`) of `X`.
            fn predict_indices<'py>(
                &self,
                py: ::pyo3::Python<'py>,
                x: ::numpy::PyReadonlyArray2<'py, f64>,
            ) -> $crate::errors::BindResult<::pyo3::Bound<'py, ::numpy::PyArray1<usize>>> {
                #[allow(unused_imports)]
                use ::hexfeat_core::Classifier;
                use ::numpy::{IntoPyArray, PyUntypedArrayMethods};
                let model = &self.$model$(.$sub)*;
                model.check_width(x.shape()[1])?;
                let rows = x.shape()[0];
                let xs = $crate::args::slice("X", &x)?;
                #[allow(unused_mut)]
                let mut work = rows;
                $(work = work.saturating_mul(model.$cost());)?
                let idx = $crate::args::release_gil(py, work, || model.predict_indices(xs))?;
                Ok(idx.into_pyarray(py))
            }

            /// Predicted class index of one feature vector `x` (1-D float64, C-contiguous).
            fn predict_index(
                &self,
                x: ::numpy::PyReadonlyArray1<'_, f64>,
            ) -> $crate::errors::BindResult<usize> {
                #[allow(unused_imports)]
                use ::hexfeat_core::Classifier;
                let model = &self.$model$(.$sub)*;
                let xs = $crate::args::slice("X", &x)?;
                model.check_width(xs.len())?;
                let i = model.predict_indices(xs)?;
                i.first()
                    .copied()
                    .ok_or_else(|| $crate::errors::shape_error("X", "no row"))
            }

            /// The class index of `x` if it is a C-contiguous float64 1-D array of the
            /// model's width (borrowed, no copy), else None (the caller takes the general
            /// path).
            fn predict_one(
                &self,
                x: &::pyo3::Bound<'_, ::pyo3::PyAny>,
            ) -> $crate::errors::BindResult<Option<usize>> {
                #[allow(unused_imports)]
                use $crate::model_common::PredictOne;
                let model = &self.$model$(.$sub)*;
                let Some(r) = $crate::model_common::one_vector(x, model.n_features()) else {
                    return Ok(None);
                };
                Ok(Some(model.predict_one($crate::args::slice("X", &r)?)?))
            }

            $(
            #[doc = concat!("Parse a model file's text (of the ", stringify!($variant), " model's format); `path` labels error messages.")]
            #[staticmethod]
            #[pyo3(signature = (text, path="<string>"))]
            fn from_json(text: &str, path: &str) -> $crate::errors::BindResult<Self> {
                Self::from_saved(::hexfeat_core::SavedModel::from_json(text, path)?, path)
            }

            /// Read a model file of at most `max_bytes` bytes (None: 256 MiB).
            #[staticmethod]
            #[pyo3(signature = (path, max_bytes=None))]
            fn load(
                py: ::pyo3::Python<'_>,
                path: &str,
                max_bytes: Option<&::pyo3::Bound<'_, ::pyo3::PyAny>>,
            ) -> $crate::errors::BindResult<Self> {
                Self::from_saved($crate::model_common::read_saved(py, path, max_bytes)?, path)
            }
            )?

            $($methods)*
        }
    };
}
pub(crate) use model_pymethods;

/// One row's class for [`model_pymethods!`]'s `predict_one`: the first of
/// `predict_indices`, for every core model (the linear SVM's own `predict_one`, which
/// does not allocate, shadows it).
pub(crate) trait PredictOne {
    /// The class index of one feature vector `x` of the model's width.
    fn predict_one(&self, x: &[f64]) -> BindResult<usize>;
}

impl<T: hexfeat_core::Classifier> PredictOne for T {
    fn predict_one(&self, x: &[f64]) -> BindResult<usize> {
        let i = self.predict_indices(x)?;
        i.first().copied().ok_or_else(|| shape_error("X", "no row"))
    }
}

/// The optional scaler from its two arrays (both or neither).
pub(crate) fn scaler_from(
    mean: Option<PyReadonlyArray1<'_, f64>>,
    scale: Option<PyReadonlyArray1<'_, f64>>,
) -> BindResult<Option<Scaler>> {
    match (mean, scale) {
        (Some(m), Some(s)) => Ok(Some(Scaler {
            mean: slice("scaler_mean", &m)?.to_vec(),
            scale: slice("scaler_scale", &s)?.to_vec(),
        })),
        (None, None) => Ok(None),
        _ => Err(shape_error(
            "scaler_mean",
            "scaler_mean and scaler_scale come together",
        )),
    }
}

/// The model with its description, names defaulting to the config's or `x0..`.
pub(crate) fn describe(
    model: AnyModel,
    config: Option<&PyFeatureConfig>,
    feature_names: Option<Vec<String>>,
    feature_set: Option<&str>,
    metadata: Option<BTreeMap<String, String>>,
) -> BindResult<SavedModel> {
    use hexfeat_core::Classifier;
    let n = model.n_features();
    let config: Option<FeatureConfig> = config.map(|c| c.config().clone());
    let names = match (feature_names, &config) {
        (Some(names), _) => names,
        (None, Some(c)) => hexfeat_core::Layout::new(c).names(),
        (None, None) => (0..n).map(|i| format!("x{i}")).collect(),
    };
    Ok(SavedModel::new(
        model,
        config,
        names,
        feature_set_from(feature_set)?,
        metadata.unwrap_or_default(),
    )?)
}

pub(crate) fn wrong_kind(path: &str, want: &str, got: &SavedModel) -> BindError {
    BindError::Py(crate::errors::ModelFormatError::new_err(format!(
        "model file {path}: format is {:?}, expected {want:?} (hexfeat.load_model reads any model file)",
        got.model.format()
    )))
}

/// A row-major `(rows, cols)` matrix as a NumPy array.
pub(crate) fn matrix<'py>(
    py: Python<'py>,
    arg: &str,
    rows: usize,
    cols: usize,
    v: Vec<f64>,
) -> BindResult<Bound<'py, numpy::PyArray2<f64>>> {
    use numpy::IntoPyArray;
    let a = numpy::ndarray::Array2::from_shape_vec((rows, cols), v)
        .map_err(|e| crate::errors::shape_error(arg, e))?;
    Ok(a.into_pyarray(py))
}

/// The fast path of one-vector prediction: `x` borrowed, not copied, when it is a
/// C-contiguous float64 1-D array of `width` values; `None` for anything else (also a
/// wrong width), which the general path then converts and checks with its errors.
pub(crate) fn one_vector<'py>(
    x: &Bound<'py, PyAny>,
    width: usize,
) -> Option<PyReadonlyArray1<'py, f64>> {
    let a = x.cast::<PyArray1<f64>>().ok()?;
    let r = a.try_readonly().ok()?;
    (r.as_slice().ok()?.len() == width).then_some(r)
}

/// Labels as Python ints and strs.
pub(crate) fn labels_to_py<'py>(
    py: Python<'py>,
    labels: &[Label],
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    labels
        .iter()
        .map(|l| match l {
            Label::Int(i) => Ok(i.into_pyobject(py)?.into_any()),
            Label::Str(s) => Ok(s.into_pyobject(py)?.into_any()),
        })
        .collect()
}

/// The labels `classes`: Python or NumPy strings or (non-bool) integers. Whether they
/// are all of one kind is checked by the core, for files too.
pub(crate) fn labels_from_py(classes: &Bound<'_, PyAny>) -> BindResult<Vec<Label>> {
    let refuse = |item: &Bound<'_, PyAny>, why: &str| {
        BindError::Py(ModelError::new_err(format!(
            "classes: labels must be all integers or all strings, {why} {}",
            repr(item)
        )))
    };
    let mut out = Vec::new();
    for item in classes.try_iter()? {
        let item = item?;
        if item.is_instance_of::<PyString>() {
            out.push(Label::Str(item.extract()?));
        } else if !is_integer(&item) {
            return Err(refuse(&item, "got"));
        } else {
            let i = item.extract().map_err(|_| refuse(&item, "too large:"))?;
            out.push(Label::Int(i));
        }
    }
    Ok(out)
}

/// The feature-set description from its JSON text.
pub fn feature_set_from(text: Option<&str>) -> BindResult<Option<serde_json::Value>> {
    text.map(|t| {
        serde_json::from_str(t).map_err(|e| {
            BindError::Py(ModelError::new_err(format!(
                "feature_set: not valid JSON: {e}"
            )))
        })
    })
    .transpose()
}

/// The feature-set description as JSON text.
pub fn feature_set_text(v: Option<&serde_json::Value>) -> Option<String> {
    v.map(serde_json::Value::to_string)
}

pub(crate) fn max_bytes_arg(max_bytes: Option<&Bound<'_, PyAny>>) -> BindResult<u64> {
    match max_bytes {
        Some(v) => Ok(count_arg("max_bytes", v)? as u64),
        None => Ok(DEFAULT_MAX_BYTES),
    }
}

pub(crate) fn read_saved(
    py: Python<'_>,
    path: &str,
    max_bytes: Option<&Bound<'_, PyAny>>,
) -> BindResult<SavedModel> {
    let max_bytes = max_bytes_arg(max_bytes)?;
    let file = std::fs::File::open(path).map_err(|e| os_error(&e, path))?;
    Ok(release_gil(py, usize::MAX, || {
        SavedModel::read(file, path, max_bytes)
    })?)
}
