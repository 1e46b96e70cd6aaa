//! Bindings of the feature set over resolved channels (`FeatureSet.native_spec`) and
//! its blocks, the Python extractor among them.

use std::cell::RefCell;
use std::sync::Arc;

use hexfeat_core::error::Refusal;
use hexfeat_core::model::extras::ModelExtras;
use hexfeat_core::{AnyModel, Block, Classifier, ExternalBlock, FeatureScratch, FeatureSetSpec};
use numpy::{
    IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::args::{release_gil, slice};
use crate::boosting::PyGradientBoostedTrees;
use crate::errors::{BindError, BindResult, GaitPhaseError, ModelError, NonFiniteError};
use crate::features::PyFeatureConfig;
use crate::logistic::PyLogisticRegression;
use crate::models::{PyGaussianNaiveBayes, PyKernelOvoSvm};
use crate::per_gait::PyPerGaitModel;
use crate::svm::PyLinearOvoSvm;

thread_local! {
    /// The Python exception of an external block, raised again once the core returns
    /// (the block runs on the caller's thread, with the GIL taken back for the call).
    static PY_ERROR: RefCell<Option<PyErr>> = const { RefCell::new(None) };
}

/// A core error as the binding raises it: the Python exception of an external block
/// when one caused it.
pub(crate) fn raised(e: hexfeat_core::Error) -> BindError {
    match PY_ERROR.with(|slot| slot.borrow_mut().take()) {
        Some(err) => BindError::Py(err),
        None => BindError::Core(e),
    }
}

/// A Python extractor the core does not have: `f(x)` with the window `x` `(n, C)` (every
/// channel of the set) gives its `(width,)` features (`FeatureSet.native_spec` builds
/// it from the extractor's `transform`).
#[derive(Debug)]
struct PyBlock {
    f: Py<PyAny>,
}

impl ExternalBlock for PyBlock {
    fn features(&self, x: &[f64], n_channels: usize, out: &mut [f64]) -> hexfeat_core::Result<()> {
        Python::attach(|py| {
            let n = x.len() / n_channels.max(1);
            let called = PyArray1::from_slice(py, x)
                .reshape([n, n_channels])
                .and_then(|a| self.f.call1(py, (a,)))
                .and_then(|v| {
                    let a: PyReadonlyArray1<'_, f64> = v.extract(py)?;
                    match a.as_slice() {
                        Ok(v) if v.len() == out.len() => {
                            out.copy_from_slice(v);
                            Ok(())
                        }
                        _ => Err(ModelError::new_err(format!(
                            "feature set: an extractor gave {} features for a window, its names say {}",
                            a.len(),
                            out.len()
                        ))),
                    }
                });
            let Err(err) = called else {
                return Ok(());
            };
            let msg = err.value(py).to_string();
            if err.is_instance_of::<GaitPhaseError>(py) {
                return Err(hexfeat_core::Error::NoGaitCycle {
                    arg: "feature set".into(),
                    at: format!(" ({msg})"),
                });
            }
            if err.is_instance_of::<NonFiniteError>(py) {
                return Err(hexfeat_core::Error::NonFiniteOutput {
                    arg: "feature set".into(),
                    what: msg,
                    value: f64::NAN,
                    cause: "an extractor's features overflow".into(),
                });
            }
            PY_ERROR.with(|slot| *slot.borrow_mut() = Some(err));
            Err(hexfeat_core::Error::Refused {
                kind: Refusal::Input,
                arg: "feature set".into(),
                reason: msg,
            })
        })
    }
}

/// One block from its tuple: `("PeriodStats", channels)`, `("PhaseBins", channels,
/// reference, n_bins, gait_period_s)`, `("Spectrum", channels, n_bins)`,
/// `("GravityAligned", channels)`, `("Demeaned", channels)`, `("SpeedNormalised",
/// channels, speed, floor_mps)`, `("VibrationPerSpeed", channels, speed, floor_mps)` or `("ServoError", goal, actual, config)`.
fn core_block(i: usize, b: &Bound<'_, PyTuple>) -> BindResult<Block> {
    let bad = || {
        BindError::Core(hexfeat_core::Error::Config {
            field: format!("blocks[{i}]"),
            value: crate::args::repr(b),
            reason: "expected ('PeriodStats', channels), ('PhaseBins', channels, reference, n_bins, gait_period_s), ('Spectrum', channels, n_bins), ('GravityAligned', channels), ('Demeaned', channels), ('SpeedNormalised', channels, speed, floor_mps), ('VibrationPerSpeed', channels, speed, floor_mps) or ('ServoError', goal, actual, config)".into(),
        })
    };
    let kind: String = b.get_item(0).and_then(|k| k.extract()).map_err(|_| bad())?;
    let channels: Vec<usize> = b.get_item(1).and_then(|c| c.extract()).map_err(|_| bad())?;
    let block = match (kind.as_str(), b.len()) {
        ("PeriodStats", 2) => Block::PeriodStats { channels },
        ("GravityAligned", 2) => Block::GravityAligned { channels },
        ("Demeaned", 2) => Block::Demeaned { channels },
        ("VibrationPerSpeed", 4) => {
            let speed: Vec<usize> = b.get_item(2).and_then(|v| v.extract()).map_err(|_| bad())?;
            let floor_mps: f64 = b.get_item(3).and_then(|v| v.extract()).map_err(|_| bad())?;
            Block::VibrationPerSpeed {
                channels,
                speed,
                floor_mps,
            }
        }
        ("SpeedNormalised", 4) => {
            let speed: Vec<usize> = b.get_item(2).and_then(|v| v.extract()).map_err(|_| bad())?;
            let floor_mps: f64 = b.get_item(3).and_then(|v| v.extract()).map_err(|_| bad())?;
            Block::SpeedNormalised {
                channels,
                speed,
                floor_mps,
            }
        }
        ("PhaseBins", 5) => {
            let reference: usize = b.get_item(2).and_then(|v| v.extract()).map_err(|_| bad())?;
            let n_bins: usize = b.get_item(3).and_then(|v| v.extract()).map_err(|_| bad())?;
            let gait_period_s: f64 = b.get_item(4).and_then(|v| v.extract()).map_err(|_| bad())?;
            Block::PhaseBins {
                channels,
                reference,
                n_bins,
                gait_period_s,
            }
        }
        ("Spectrum", 3) => {
            let n_bins: usize = b.get_item(2).and_then(|v| v.extract()).map_err(|_| bad())?;
            Block::Spectrum { channels, n_bins }
        }
        ("ServoError", 4) => {
            let actual: Vec<usize> = b.get_item(2).and_then(|v| v.extract()).map_err(|_| bad())?;
            let config = b.get_item(3).map_err(|_| bad())?;
            let config = config.cast::<PyFeatureConfig>().map_err(|_| bad())?;
            Block::ServoError {
                goal: channels,
                actual,
                extractor: Arc::clone(&config.get().extractor),
            }
        }
        _ => return Err(bad()),
    };
    Ok(block)
}

/// `("External", f, width)`, or one of the core's blocks ([`core_block`]).
fn block(i: usize, b: &Bound<'_, PyTuple>) -> BindResult<Block> {
    let kind: Option<String> = b.get_item(0).and_then(|k| k.extract()).ok();
    if kind.as_deref() != Some("External") || b.len() != 3 {
        return core_block(i, b);
    }
    let f = b.get_item(1)?;
    let width: usize = b.get_item(2)?.extract()?;
    if !f.is_callable() {
        return Err(crate::errors::shape_error(
            &format!("blocks[{i}]"),
            "an external block needs a callable",
        ));
    }
    let block = Block::External {
        width,
        block: Arc::new(PyBlock { f: f.unbind() }),
    };
    Ok(block)
}

/// The core model of a native model object, cloned (no trip through its file).
pub(crate) fn core_model(model: &Bound<'_, PyAny>) -> BindResult<(AnyModel, ModelExtras)> {
    if let Ok(m) = model.cast::<PyKernelOvoSvm>() {
        let m = m.get();
        return Ok((AnyModel::Kernel(m.svm.clone()), m.saved.extras.clone()));
    }
    if let Ok(m) = model.cast::<PyGaussianNaiveBayes>() {
        let m = m.get();
        return Ok((AnyModel::NaiveBayes(m.nb.clone()), m.saved.extras.clone()));
    }
    if let Ok(m) = model.cast::<PyLogisticRegression>() {
        let m = m.get();
        return Ok((AnyModel::Logistic(m.lr.clone()), m.saved().extras.clone()));
    }
    if let Ok(m) = model.cast::<PyGradientBoostedTrees>() {
        let m = m.get();
        return Ok((AnyModel::Boosting(m.gb.clone()), m.saved().extras.clone()));
    }
    if let Ok(m) = model.cast::<PyLinearOvoSvm>() {
        let m = m.get();
        return Ok((
            AnyModel::Linear(m.model.svm.clone()),
            m.model.extras.clone(),
        ));
    }
    if let Ok(m) = model.cast::<PyPerGaitModel>() {
        let m = m.get();
        return Ok((AnyModel::PerGait(m.pg.clone()), m.saved.extras.clone()));
    }
    Err(BindError::Py(ModelError::new_err(format!(
        "model: expected a native hexfeat model (LinearOvoSvm, KernelOvoSvm, GaussianNaiveBayes, LogisticRegression, GradientBoostedTrees or PerGaitModel), got {}",
        crate::args::repr(model)
    ))))
}

/// The classifier a stream runs for `model` in gait `gait`: the core's gait rule
/// ([`AnyModel::for_gait`]: a per-gait model's model of that one gait, the features
/// alone; a per-gait model without `gait`, or `gait` with another model, is an error
/// naming `gait`).
pub(crate) fn stream_classifier(
    model: AnyModel,
    gait: Option<f64>,
) -> BindResult<Box<dyn Classifier>> {
    Ok(model.for_gait(gait)?)
}

/// A feature set over resolved channel indices (`FeatureSet.native_spec` builds it).
#[pyclass(name = "FeatureSetSpec", module = "hexfeat._native", frozen)]
pub struct PyFeatureSetSpec {
    pub(crate) spec: FeatureSetSpec,
}

#[pymethods]
impl PyFeatureSetSpec {
    #[new]
    fn new(blocks: Vec<Bound<'_, PyTuple>>, n_channels: usize, rate_hz: f64) -> BindResult<Self> {
        let blocks = blocks
            .iter()
            .enumerate()
            .map(|(i, b)| block(i, b))
            .collect::<BindResult<Vec<_>>>()?;
        Ok(PyFeatureSetSpec {
            spec: FeatureSetSpec::new(blocks, n_channels, rate_hz)?,
        })
    }

    #[getter]
    fn n_features(&self) -> usize {
        self.spec.n_features()
    }

    #[getter]
    fn n_channels(&self) -> usize {
        self.spec.n_channels()
    }

    #[getter]
    fn rate_hz(&self) -> f64 {
        self.spec.rate_hz()
    }

    /// The feature vector of one window `x` (`(n, n_channels)`, float64, C order).
    fn window<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        if x.shape()[1] != self.spec.n_channels() {
            return Err(crate::errors::shape_error(
                "x",
                format!(
                    "expected {} channels, got shape ({}, {})",
                    self.spec.n_channels(),
                    x.shape()[0],
                    x.shape()[1]
                ),
            ));
        }
        let flat = slice("x", &x)?;
        let spec = &self.spec;
        let mut out = vec![0.0; spec.n_features()];
        release_gil(py, flat.len(), || {
            spec.window_into(flat, &mut FeatureScratch::default(), &mut out)
        })
        .map_err(raised)?;
        Ok(out.into_pyarray(py))
    }
}
