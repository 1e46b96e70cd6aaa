//! Bindings of the one stream engine (`hexfeat.StreamingClassifier` wraps it): its
//! servo face and any feature set over named sensors, one class.

use hexfeat_core::model::extras::ModelExtras;
use hexfeat_core::streaming::channels::{
    ChannelStream, ChannelStreamOptions, SensorChunk, SensorSpec, DEFAULT_MAX_ROWS,
};
use hexfeat_core::streaming::fusion::{Post, PostStage};
use hexfeat_core::streaming::{Outcome, StreamOptions, StreamingClassifier, WindowResult};
use hexfeat_core::{AnyModel, Classifier, FeatureConfig, SavedModel, Smoothing, WindowExtractor};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::args::{count_arg, real_arg, release_gil, slice, Values};
use crate::boosting::PyGradientBoostedTrees;
use crate::channel_stream::{
    core_model as channel_model, raised, stream_classifier, PyFeatureSetSpec,
};
use crate::errors::{nonfinite_at, BindError, BindResult, ModelError};
use crate::logistic::PyLogisticRegression;
use crate::models::{PyGaussianNaiveBayes, PyKernelOvoSvm};
use crate::per_gait::PyPerGaitModel;
use crate::svm::PyLinearOvoSvm;

/// The core model and its feature config of a native model object.
///
/// A native model object is cloned ([`channel_model`]: no trip through its file, whose
/// text is written and read again per stream otherwise: ~0.2 MB for a naive Bayes of
/// Best's 660 features, twice that with a novelty score, milliseconds a stream); any
/// other object with a model file (`to_json`), which names its kind, is read from it.
pub fn core_model(model: &Bound<'_, PyAny>) -> BindResult<(AnyModel, FeatureConfig, ModelExtras)> {
    let (core, config, extras) = match native_config(model) {
        Some(config) => {
            let (core, extras) = channel_model(model)?;
            (core, config, extras)
        }
        None => {
            let text: String = model
                .call_method0("to_json")
                .and_then(|t| t.extract())
                .map_err(|_| {
                    BindError::Py(ModelError::new_err(format!(
                        "model: expected a native hexfeat model (LinearOvoSvm, KernelOvoSvm, GaussianNaiveBayes, LogisticRegression, GradientBoostedTrees or PerGaitModel), got {}",
                        crate::args::repr(model)
                    )))
                })?;
            let file = SavedModel::from_json(&text, "<model>")?;
            (file.model, file.config, file.extras)
        }
    };
    let Some(config) = config else {
        return Err(BindError::Py(ModelError::new_err(
            "model: has no feature config (it was not trained on hexfeat window features), so the stream cannot know its windows",
        )));
    };
    Ok((core, config, extras))
}

/// The feature config of a native model object (`None`: not a native model).
fn native_config(model: &Bound<'_, PyAny>) -> Option<Option<FeatureConfig>> {
    if let Ok(m) = model.cast::<PyLinearOvoSvm>() {
        return Some(m.get().model.config.clone());
    }
    if let Ok(m) = model.cast::<PyKernelOvoSvm>() {
        return Some(m.get().saved.config.clone());
    }
    if let Ok(m) = model.cast::<PyGaussianNaiveBayes>() {
        return Some(m.get().saved.config.clone());
    }
    if let Ok(m) = model.cast::<PyLogisticRegression>() {
        return Some(m.get().saved().config.clone());
    }
    if let Ok(m) = model.cast::<PyGradientBoostedTrees>() {
        return Some(m.get().saved().config.clone());
    }
    if let Ok(m) = model.cast::<PyPerGaitModel>() {
        return Some(m.get().saved.config.clone());
    }
    None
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

/// The stream engine's two faces: servo rows, or samples of named sensors.
enum Engine {
    Servo(StreamingClassifier),
    Sensors(ChannelStream),
}

/// The one stream over a native model (private; `hexfeat.StreamingClassifier` wraps
/// it): `ChannelStream(model, spec, sensors, ...)` for any feature set over named
/// sensors, `ChannelStream.servo(model, ...)` for servo rows (the same engine over
/// `[ServoError]`).
#[pyclass(name = "ChannelStream", module = "hexfeat._native")]
pub struct PyChannelStream {
    inner: Engine,
    stage: Option<PostStage>,
}

/// `smoothing` and `smoothing_k` as the core's smoothing.
fn smoothing_of(smoothing: Option<&str>, k: Option<usize>) -> BindResult<Option<Smoothing>> {
    match (smoothing, k) {
        (None, _) => Ok(None),
        (Some("majority"), Some(k)) => Ok(Some(Smoothing::Majority(k))),
        (Some("sum"), Some(k)) => Ok(Some(Smoothing::SumScores(k))),
        (Some(other), _) => Err(BindError::Core(hexfeat_core::Error::Config {
            field: "smoothing".into(),
            value: format!("{other:?}"),
            reason: "expected 'majority' or 'sum' with a window count".into(),
        })),
    }
}

impl PyChannelStream {
    fn engine(&self) -> &ChannelStream {
        match &self.inner {
            Engine::Servo(s) => s.engine(),
            Engine::Sensors(s) => s,
        }
    }
}

#[pymethods]
impl PyChannelStream {
    #[new]
    #[pyo3(signature = (model, spec, sensors, window_s, hop, max_gap=None, smoothing=None, smoothing_k=None, keep_features=false, max_rows=None, unknown=None, fusion=None, gait=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        spec: &PyFeatureSetSpec,
        sensors: Vec<(String, Vec<String>)>,
        window_s: f64,
        hop: f64,
        max_gap: Option<f64>,
        smoothing: Option<&str>,
        smoothing_k: Option<usize>,
        keep_features: bool,
        max_rows: Option<usize>,
        unknown: Option<bool>,
        fusion: Option<(f64, f64)>,
        gait: Option<f64>,
    ) -> BindResult<Self> {
        let (model, extras) = channel_model(model)?;
        let model = stream_classifier(model, gait)?;
        let (stage, keep_features) =
            post_stage(model.as_ref(), extras, unknown, fusion, keep_features)?;
        let smoothing = smoothing_of(smoothing, smoothing_k)?;
        let sensors = sensors
            .into_iter()
            .map(|(name, channels)| SensorSpec { name, channels })
            .collect();
        let inner = ChannelStream::new(
            model,
            spec.spec.clone(),
            sensors,
            ChannelStreamOptions {
                window_s,
                hop,
                max_gap,
                smoothing,
                keep_features,
                max_rows: max_rows.unwrap_or(DEFAULT_MAX_ROWS),
            },
        )?;
        Ok(PyChannelStream {
            inner: Engine::Sensors(inner),
            stage,
        })
    }

    /// The stream of servo rows over a model with a feature config (its windows).
    #[staticmethod]
    #[pyo3(signature = (model, hop=None, max_gap=None, smoothing=None, smoothing_k=None, keep_features=false, max_rows=None, unknown=None, fusion=None, gait=None))]
    #[allow(clippy::too_many_arguments)]
    fn servo(
        model: &Bound<'_, PyAny>,
        hop: Option<&Bound<'_, PyAny>>,
        max_gap: Option<&Bound<'_, PyAny>>,
        smoothing: Option<&str>,
        smoothing_k: Option<&Bound<'_, PyAny>>,
        keep_features: bool,
        max_rows: Option<&Bound<'_, PyAny>>,
        unknown: Option<bool>,
        fusion: Option<(f64, f64)>,
        gait: Option<f64>,
    ) -> BindResult<Self> {
        let (model, config, extras) = core_model(model)?;
        let model = stream_classifier(model, gait)?;
        let (stage, keep_features) =
            post_stage(model.as_ref(), extras, unknown, fusion, keep_features)?;
        let hop = match hop {
            Some(h) => real_arg("hop", h)?,
            None => config.gait_period,
        };
        let max_gap = max_gap.map(|g| real_arg("max_gap", g)).transpose()?;
        let k = smoothing_k.map(|k| count_arg("smoothing", k)).transpose()?;
        let smoothing = smoothing_of(smoothing, k)?;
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
        Ok(PyChannelStream {
            inner: Engine::Servo(inner),
            stage,
        })
    }

    /// Push samples of one sensor; returns the results they completed as tuples.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        sensor: &str,
        t: &Bound<'py, PyArrayDyn<f64>>,
        data: &Bound<'py, PyArrayDyn<f64>>,
    ) -> BindResult<Bound<'py, PyList>> {
        let Engine::Sensors(inner) = &mut self.inner else {
            return Err(crate::errors::shape_error(
                "sensor",
                "a servo stream takes rows: push_rows(t, goal, actual)",
            ));
        };
        let s = inner.sensor_index(sensor)?;
        if t.ndim() != 1 {
            return Err(crate::errors::shape_error(
                "t",
                format!("expected a 1-D array, got {} dimensions", t.ndim()),
            ));
        }
        let contiguous =
            |arg: &str| crate::errors::shape_error(arg, "must be a C-contiguous array");
        let tv = Values::of(t).ok_or_else(|| contiguous("t"))?;
        let dv = Values::of(data).ok_or_else(|| contiguous("data"))?;
        let (ts, ds) = (tv.as_slice(), dv.as_slice());
        let shape = data.shape();
        // Always without the GIL: a push that completes a window costs tens of
        // microseconds, the release well under one, and other Python threads run.
        let out = release_gil(py, usize::MAX, || inner.push(s, ts, ds, shape)).map_err(raised)?;
        Ok(staged(py, inner.model(), self.stage.as_mut(), out)?)
    }

    /// Push samples of several sensors in one call, `{sensor: (t, data)}` (float64
    /// C-contiguous arrays; anything else is a `TypeError`, on which the Python class
    /// converts and checks the arguments and calls again), as one transaction; returns
    /// the results they completed as tuples.
    fn push_many<'py>(
        &mut self,
        py: Python<'py>,
        chunks: &Bound<'py, PyDict>,
    ) -> BindResult<Bound<'py, PyList>> {
        let Engine::Sensors(inner) = &mut self.inner else {
            return Err(crate::errors::shape_error(
                "chunks",
                "a servo stream takes rows: push_rows(t, goal, actual)",
            ));
        };
        let convert = || BindError::Py(PyTypeError::new_err("chunks: float64 arrays expected"));
        let mut held = Vec::with_capacity(chunks.len());
        for (key, value) in chunks.iter() {
            let name = key.cast::<PyString>().map_err(|_| convert())?;
            let name = name.to_str()?;
            let sensor = inner.sensor_index(name).map_err(|_| {
                let names: Vec<String> = inner
                    .sensors()
                    .iter()
                    .map(|s| format!("'{}'", s.name))
                    .collect();
                BindError::Core(hexfeat_core::Error::Refused {
                    kind: hexfeat_core::error::Refusal::Input,
                    arg: "chunks".into(),
                    reason: format!("unknown sensor '{name}' (sensors: [{}])", names.join(", ")),
                })
            })?;
            let pair = value
                .cast::<PyTuple>()
                .ok()
                .filter(|p| p.len() == 2)
                .ok_or_else(convert)?;
            let t = pair
                .get_item(0)?
                .cast_into::<PyArrayDyn<f64>>()
                .map_err(|_| convert())?;
            let d = pair
                .get_item(1)?
                .cast_into::<PyArrayDyn<f64>>()
                .map_err(|_| convert())?;
            if t.ndim() != 1 {
                return Err(crate::errors::shape_error(
                    &format!("chunks['{name}'].t"),
                    format!("expected a 1-D array, got {} dimensions", t.ndim()),
                ));
            }
            held.push((sensor, t, d));
        }
        // C order only (`Values::of`); a small chunk copied, not borrowed
        let values = held
            .iter()
            .map(|(_, t, d)| Values::of(t).zip(Values::of(d)).ok_or_else(convert))
            .collect::<BindResult<Vec<_>>>()?;
        let parts: Vec<SensorChunk<'_>> = held
            .iter()
            .zip(&values)
            .map(|((sensor, _, d), (t, x))| SensorChunk {
                sensor: *sensor,
                t: t.as_slice(),
                data: x.as_slice(),
                shape: d.shape(),
            })
            .collect();
        let out = release_gil(py, usize::MAX, || inner.push_many(&parts)).map_err(raised)?;
        Ok(staged(py, inner.model(), self.stage.as_mut(), out)?)
    }

    /// Push servo rows (`t` `(n,)` or `(n, S)`, `goal`/`actual` `(n, S)`); returns the
    /// results they completed as tuples.
    fn push_rows<'py>(
        &mut self,
        py: Python<'py>,
        t: PyReadonlyArrayDyn<'py, f64>,
        goal: PyReadonlyArrayDyn<'py, f64>,
        actual: PyReadonlyArrayDyn<'py, f64>,
    ) -> BindResult<Bound<'py, PyList>> {
        let Engine::Servo(inner) = &mut self.inner else {
            return Err(crate::errors::shape_error(
                "t",
                "a stream of named sensors takes push(sensor, t, data)",
            ));
        };
        let (ts, gs, as_) = (
            slice("t", &t)?,
            slice("goal", &goal)?,
            slice("actual", &actual)?,
        );
        let (t_shape, g_shape, a_shape) = (t.shape(), goal.shape(), actual.shape());
        let out = release_gil(py, usize::MAX, || {
            inner.push(ts, t_shape, gs, g_shape, as_, a_shape)
        })
        .map_err(|e| nonfinite_at(e, &[("t", t_shape), ("goal", g_shape), ("actual", a_shape)]))?;
        Ok(staged(py, inner.model(), self.stage.as_mut(), out)?)
    }

    /// The windows still waiting, as the offline path computes them at the end of a
    /// recording.
    fn finish<'py>(&mut self, py: Python<'py>) -> BindResult<Bound<'py, PyList>> {
        let (out, model) = match &mut self.inner {
            Engine::Servo(s) => (s.finish()?, s.model()),
            Engine::Sensors(s) => {
                let out = release_gil(py, usize::MAX, || s.finish()).map_err(raised)?;
                (out, s.model())
            }
        };
        Ok(staged(py, model, self.stage.as_mut(), out)?)
    }

    fn reset(&mut self) {
        match &mut self.inner {
            Engine::Servo(s) => s.reset(),
            Engine::Sensors(s) => s.reset(),
        }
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
    fn window_s(&self) -> f64 {
        self.engine().window_s()
    }

    #[getter]
    fn hop(&self) -> f64 {
        self.engine().hop()
    }

    #[getter]
    fn max_gap(&self) -> f64 {
        self.engine().max_gap()
    }

    #[getter]
    fn rate_hz(&self) -> f64 {
        self.engine().rate_hz()
    }

    #[getter]
    fn max_rows(&self) -> usize {
        self.engine().max_rows()
    }

    #[getter]
    fn duplicates(&self) -> u64 {
        self.engine().duplicates()
    }

    /// Samples each sensor holds now.
    #[getter]
    fn buffered_rows(&self) -> Vec<usize> {
        self.engine().buffered_rows()
    }

    /// Samples each sensor's buffer holds without growing.
    #[getter]
    fn capacity_rows(&self) -> Vec<usize> {
        self.engine().capacity_rows()
    }

    #[getter]
    fn next_window_start(&self) -> Option<f64> {
        self.engine().next_window_start()
    }
}
