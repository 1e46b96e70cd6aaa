//! Bindings of the streaming classifier (`hexfeat.StreamingClassifier` wraps it).

use hexfeat_core::model::extras::ModelExtras;
use hexfeat_core::streaming::fusion::{Post, PostStage};
use hexfeat_core::streaming::{Outcome, StreamOptions, StreamingClassifier, WindowResult};
use hexfeat_core::{Classifier, FeatureConfig, SavedModel, Smoothing, WindowExtractor};
use numpy::{IntoPyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use crate::args::{count_arg, real_arg, release_gil, slice};
use crate::errors::{nonfinite_at, BindError, BindResult, ModelError};

/// The core model and its feature config of a native model object.
///
/// Every exported model has a model file (`to_json`), which names its kind; this is
/// the one place that turns a Python model into a core [`Classifier`].
pub fn core_model(
    model: &Bound<'_, PyAny>,
) -> BindResult<(Box<dyn Classifier>, FeatureConfig, ModelExtras)> {
    let text: String = model
        .call_method0("to_json")
        .and_then(|t| t.extract())
        .map_err(|_| {
            BindError::Py(ModelError::new_err(format!(
                "model: expected a hexfeat model (LinearOvoSvm, KernelOvoSvm or GaussianNaiveBayes), got {}",
                crate::args::repr(model)
            )))
        })?;
    let file = SavedModel::from_json(&text, "<model>")?;
    let Some(config) = file.config else {
        return Err(BindError::Py(ModelError::new_err(
            "model: has no feature config (it was not trained on hexfeat window features), so the stream cannot know its windows",
        )));
    };
    Ok((Box::new(file.model), config, file.extras))
}

/// The post-processing stage of a stream over `model` with `extras` (probabilities,
/// the unknown rule, the Bayes filter), and whether the engine must keep features.
pub(crate) fn post_stage(
    model: &dyn Classifier,
    extras: ModelExtras,
    unknown: Option<bool>,
    fusion: Option<(f64, f64)>,
    keep_features: bool,
) -> BindResult<(Option<PostStage>, bool)> {
    let unknown = unknown.unwrap_or(extras.novelty.is_some());
    let stage = PostStage::new(model, extras, unknown, fusion, keep_features)?;
    let keep = keep_features || stage.as_ref().is_some_and(PostStage::needs_features);
    Ok((stage, keep))
}

/// The results of a push or finish after the stage, as tuples.
pub(crate) fn staged<'py>(
    py: Python<'py>,
    model: &dyn Classifier,
    stage: Option<&mut PostStage>,
    mut out: Vec<WindowResult>,
) -> PyResult<Bound<'py, PyList>> {
    let posts = stage.map(|s| s.apply(model, &mut out));
    results_with(py, out, posts)
}

/// A streaming classifier over a native model (private; `hexfeat.StreamingClassifier`
/// wraps it).
#[pyclass(name = "StreamingClassifier", module = "hexfeat._native")]
pub struct PyStreamingClassifier {
    inner: StreamingClassifier,
    stage: Option<PostStage>,
}

/// One result as a tuple: `(index, n_windows, t_start, t_end, class, smoothed,
/// scores, reason, message, features, post)`, `post` None or `(proba, novelty,
/// unknown, fused class)`.
fn result_tuple<'py>(
    py: Python<'py>,
    r: WindowResult,
    post: Option<Post>,
) -> PyResult<Bound<'py, PyTuple>> {
    let features = r.features.map(|f| f.into_pyarray(py));
    let post = match post {
        Some(p) => Some(
            (
                (!p.proba.is_empty()).then(|| p.proba.into_pyarray(py)),
                p.novelty,
                p.unknown,
                p.fused,
            )
                .into_pyobject(py)?,
        ),
        None => None,
    };
    match r.outcome {
        Outcome::Classified {
            class,
            scores,
            smoothed,
        } => (
            r.index,
            r.n_windows,
            r.t_start,
            r.t_end,
            Some(class),
            Some(smoothed),
            Some(scores.into_pyarray(py)),
            None::<&str>,
            None::<String>,
            features,
            post,
        )
            .into_pyobject(py),
        Outcome::Skipped(reason) => (
            r.index,
            r.n_windows,
            r.t_start,
            r.t_end,
            None::<usize>,
            None::<usize>,
            None::<Bound<'py, numpy::PyArray1<f64>>>,
            Some(reason.kind()),
            Some(reason.to_string()),
            features,
            None::<Bound<'py, PyTuple>>,
        )
            .into_pyobject(py),
    }
}

fn results_with<'py>(
    py: Python<'py>,
    out: Vec<WindowResult>,
    posts: Option<Vec<Option<Post>>>,
) -> PyResult<Bound<'py, PyList>> {
    let mut posts = posts.map(Vec::into_iter);
    let items = out
        .into_iter()
        .map(|r| {
            let post = posts.as_mut().and_then(Iterator::next).flatten();
            result_tuple(py, r, post)
        })
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

#[pymethods]
impl PyStreamingClassifier {
    #[new]
    #[pyo3(signature = (model, hop=None, max_gap=None, smoothing=None, smoothing_k=None, keep_features=false, max_rows=None, unknown=None, fusion=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        hop: Option<&Bound<'_, PyAny>>,
        max_gap: Option<&Bound<'_, PyAny>>,
        smoothing: Option<&str>,
        smoothing_k: Option<&Bound<'_, PyAny>>,
        keep_features: bool,
        max_rows: Option<&Bound<'_, PyAny>>,
        unknown: Option<bool>,
        fusion: Option<(f64, f64)>,
    ) -> BindResult<Self> {
        let (model, config, extras) = core_model(model)?;
        let (stage, keep_features) =
            post_stage(model.as_ref(), extras, unknown, fusion, keep_features)?;
        let hop = match hop {
            Some(h) => real_arg("hop", h)?,
            None => config.gait_period,
        };
        let max_gap = max_gap.map(|g| real_arg("max_gap", g)).transpose()?;
        let k = smoothing_k.map(|k| count_arg("smoothing", k)).transpose()?;
        let smoothing = match (smoothing, k) {
            (None, _) => None,
            (Some("majority"), Some(k)) => Some(Smoothing::Majority(k)),
            (Some("sum"), Some(k)) => Some(Smoothing::SumScores(k)),
            (Some(other), _) => {
                return Err(BindError::Core(hexfeat_core::Error::Config {
                    field: "smoothing".into(),
                    value: format!("{other:?}"),
                    reason: "expected 'majority' or 'sum' with a window count".into(),
                }))
            }
        };
        let extractor = WindowExtractor::new(config)?;
        let max_rows = max_rows.map(|r| count_arg("max_rows", r)).transpose()?;
        let mut inner = StreamingClassifier::new(
            model,
            extractor,
            StreamOptions {
                hop,
                max_gap,
                smoothing,
                keep_features,
            },
        )?;
        if let Some(rows) = max_rows {
            inner.set_max_rows(rows)?;
        }
        Ok(PyStreamingClassifier { inner, stage })
    }

    /// Push a chunk; returns the results it completed as tuples.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        t: PyReadonlyArrayDyn<'py, f64>,
        goal: PyReadonlyArrayDyn<'py, f64>,
        actual: PyReadonlyArrayDyn<'py, f64>,
    ) -> BindResult<Bound<'py, PyList>> {
        let (ts, gs, as_) = (
            slice("t", &t)?,
            slice("goal", &goal)?,
            slice("actual", &actual)?,
        );
        let (t_shape, g_shape, a_shape) = (t.shape(), goal.shape(), actual.shape());
        let inner = &mut self.inner;
        // Always without the GIL: a push that completes a window costs ~20 us, releasing
        // the GIL well under 1 us, and other Python threads run meanwhile.
        let out = release_gil(py, usize::MAX, || {
            inner.push(ts, t_shape, gs, g_shape, as_, a_shape)
        })
        .map_err(|e| nonfinite_at(e, &[("t", t_shape), ("goal", g_shape), ("actual", a_shape)]))?;
        Ok(staged(py, self.inner.model(), self.stage.as_mut(), out)?)
    }

    /// The windows still waiting, as the offline path computes them at the end of a
    /// recording.
    fn finish<'py>(&mut self, py: Python<'py>) -> BindResult<Bound<'py, PyList>> {
        let out = self.inner.finish()?;
        Ok(staged(py, self.inner.model(), self.stage.as_mut(), out)?)
    }

    fn reset(&mut self) {
        self.inner.reset();
        if let Some(s) = &mut self.stage {
            s.reset();
        }
    }

    /// Whether the stream fuses windows with the Bayes filter.
    #[getter]
    fn fuses(&self) -> bool {
        self.stage.as_ref().is_some_and(PostStage::fuses)
    }

    #[getter]
    fn hop(&self) -> f64 {
        self.inner.hop()
    }

    #[getter]
    fn max_gap(&self) -> f64 {
        self.inner.max_gap()
    }

    #[getter]
    fn max_rows(&self) -> usize {
        self.inner.max_rows()
    }

    #[getter]
    fn window_s(&self) -> f64 {
        self.inner.extractor().config().window_s()
    }

    #[getter]
    fn buffered_rows(&self) -> usize {
        self.inner.buffered_rows()
    }

    #[getter]
    fn capacity_rows(&self) -> usize {
        self.inner.capacity_rows()
    }

    #[getter]
    fn duplicates(&self) -> u64 {
        self.inner.duplicates()
    }

    #[getter]
    fn next_window_start(&self) -> Option<f64> {
        self.inner.next_window_start()
    }
}
