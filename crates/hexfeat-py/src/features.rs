//! Bindings of the feature pipeline: `FeatureConfig`, `pchip`, `gait_phase`,
//! `window_features`, `recording_features`, `window_error`.

use std::sync::Arc;

use hexfeat_core::phase::{gait_phase_into, PhaseScratch};
use hexfeat_core::{FeatureConfig, PhaseErrors, ServoLog, WindowExtractor, WindowScratch};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::args::{count_number, real_arg, real_number, release_gil, repr, slice};
use crate::errors::{nonfinite_at, shape_error, BindError, BindResult};

/// A 2-D and a 1-D float64 array returned together.
type MatrixAndVector<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// The feature configuration of docs/math.md §1, with its planned extractor.
#[pyclass(frozen, eq, name = "FeatureConfig", module = "hexfeat")]
pub struct PyFeatureConfig {
    pub extractor: Arc<WindowExtractor>,
}

impl PartialEq for PyFeatureConfig {
    fn eq(&self, other: &Self) -> bool {
        self.extractor.config() == other.extractor.config()
    }
}

/// A field of [`FeatureConfig`] as read from a Python argument.
trait ConfigField: Sized {
    fn from_py(field: &str, v: &Bound<'_, PyAny>) -> BindResult<Self>;
}

fn config_error(field: &str, v: &Bound<'_, PyAny>, reason: String) -> BindError {
    BindError::Core(hexfeat_core::Error::Config {
        field: field.into(),
        value: repr(v),
        reason,
    })
}

impl ConfigField for usize {
    fn from_py(field: &str, v: &Bound<'_, PyAny>) -> BindResult<Self> {
        count_number(v).map_err(|reason| config_error(field, v, reason))
    }
}

impl ConfigField for f64 {
    fn from_py(field: &str, v: &Bound<'_, PyAny>) -> BindResult<Self> {
        real_number(v).map_err(|reason| config_error(field, v, reason))
    }
}

impl PyFeatureConfig {
    pub fn from_config(config: FeatureConfig) -> BindResult<Self> {
        Ok(PyFeatureConfig {
            extractor: Arc::new(WindowExtractor::new(config)?),
        })
    }

    pub fn config(&self) -> &FeatureConfig {
        self.extractor.config()
    }
}

/// The `FeatureConfig` class, given its fields once (name and type, in constructor
/// order): the constructor, the getters and [`PyFeatureConfig::fields`] (behind
/// `to_dict`, `__repr__` and pickling) all come from this one list; `derived` are
/// read-only getters of the core's methods of the same name.
macro_rules! feature_config_class {
    (
        fields: $($field:ident: $ty:ty),*;
        derived: $($(#[doc = $doc:literal])* $derived:ident: $dty:ty),* $(,)?
    ) => {
        impl PyFeatureConfig {
            /// `(name, value)` of every field, in constructor order.
            fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<(&'static str, Bound<'py, PyAny>)>> {
                let c = self.config();
                Ok(vec![$((stringify!($field), c.$field.into_pyobject(py)?.into_any())),*])
            }
        }

        #[pymethods]
        impl PyFeatureConfig {
            #[new]
            #[pyo3(signature = ($($field = None),*))]
            fn new($($field: Option<&Bound<'_, PyAny>>),*) -> BindResult<Self> {
                let d = FeatureConfig::default();
                let config = FeatureConfig {
                    $($field: match $field {
                        Some(v) => <$ty as ConfigField>::from_py(stringify!($field), v)?,
                        None => d.$field,
                    }),*
                };
                config.validate()?;
                Self::from_config(config)
            }

            $(
                #[getter]
                fn $field(&self) -> $ty {
                    self.config().$field
                }
            )*

            $(
                $(#[doc = $doc])*
                #[getter]
                fn $derived(&self) -> $dty {
                    self.config().$derived()
                }
            )*

            /// Feature names in layout order.
            fn feature_names(&self) -> Vec<String> {
                self.extractor.layout().names()
            }

            /// The fields as a dict (the form stored in model files).
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                for (name, value) in self.fields(py)? {
                    d.set_item(name, value)?;
                }
                Ok(d)
            }

            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                let parts: Vec<String> = self
                    .fields(py)?
                    .into_iter()
                    .map(|(name, value)| format!("{name}={}", repr(&value)))
                    .collect();
                Ok(format!("FeatureConfig({})", parts.join(", ")))
            }

            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
                let py = slf.py();
                let values = slf.get().fields(py)?.into_iter().map(|(_, v)| v);
                (slf.get_type(), PyTuple::new(py, values)?).into_pyobject(py)
            }
        }
    };
}

feature_config_class!(
    fields:
    n_servos: usize,
    fs: f64,
    gait_period: f64,
    cycles_per_window: usize,
    n_phase_bins: usize,
    n_freq_bins: usize,
    phase_servo: usize;
    derived:
    /// Length of the feature vector, `S * (5B + K + 5)`.
    n_features: usize,
    /// Window length `W = cycles_per_window * gait_period`, seconds.
    window_s: f64,
    /// Grid points per window, `N = round(W * fs)`.
    n_grid: usize,
    /// Minimum spacing of gait minima `D`, in grid samples.
    min_spacing: usize,
);

/// A servo log from the `t`, `goal`, `actual` arguments; a non-finite value of `goal`
/// or `actual` is reported at its `[row, column]`.
fn servo_log(
    t: &PyReadonlyArrayDyn<'_, f64>,
    goal: &PyReadonlyArrayDyn<'_, f64>,
    actual: &PyReadonlyArrayDyn<'_, f64>,
) -> BindResult<ServoLog> {
    ServoLog::from_row_major(
        slice("t", t)?,
        t.shape(),
        slice("goal", goal)?,
        goal.shape(),
        slice("actual", actual)?,
        actual.shape(),
    )
    .map_err(|e| {
        let shapes = [
            ("t", t.shape()),
            ("goal", goal.shape()),
            ("actual", actual.shape()),
        ];
        nonfinite_at(e, &shapes)
    })
}

/// PCHIP interpolation of `(x, y)` at `xq` (1-D float64, C-contiguous).
#[pyfunction(name = "pchip")]
pub fn pchip_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    xq: PyReadonlyArray1<'py, f64>,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let (x, y, xq) = (slice("x", &x)?, slice("y", &y)?, slice("xq", &xq)?);
    let out = release_gil(py, xq.len(), || hexfeat_core::pchip::pchip(x, y, xq))?;
    Ok(out.into_pyarray(py))
}

/// Gait phase in degrees of every sample of `g` (NaN where unused).
#[pyfunction(name = "gait_phase")]
pub fn gait_phase_py<'py>(
    py: Python<'py>,
    g: PyReadonlyArray1<'py, f64>,
    config: &PyFeatureConfig,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let g = slice("g", &g)?;
    hexfeat_core::error::check_finite("g", g)?;
    let c = config.config();
    let mut phase = vec![0.0; g.len()];
    release_gil(py, g.len(), || {
        gait_phase_into(
            g,
            c.min_spacing(),
            c.period_samples(),
            &mut PhaseScratch::default(),
            &mut phase,
        )
    })?;
    Ok(phase.into_pyarray(py))
}

thread_local! {
    static SCRATCH: std::cell::RefCell<WindowScratch> = std::cell::RefCell::new(WindowScratch::default());
}

/// Features of the window starting at `t_start`.
#[pyfunction(name = "window_features")]
pub fn window_features_py<'py>(
    py: Python<'py>,
    t: PyReadonlyArrayDyn<'py, f64>,
    goal: PyReadonlyArrayDyn<'py, f64>,
    actual: PyReadonlyArrayDyn<'py, f64>,
    t_start: &Bound<'py, PyAny>,
    config: &PyFeatureConfig,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let t_start = real_arg("t_start", t_start)?;
    let log = servo_log(&t, &goal, &actual)?;
    let ex = &config.extractor;
    let mut out = vec![0.0; ex.n_features()];
    // One window is tens of microseconds, the GIL's release and re-take well under one:
    // always release it, so that Python threads extracting windows run at once.
    release_gil(py, usize::MAX, || {
        SCRATCH.with(|s| ex.window_into(&log, t_start, &mut s.borrow_mut(), &mut out))
    })?;
    Ok(out.into_pyarray(py))
}

/// All windows of a recording: `(X (n_windows, n_features), starts (n_windows,))`.
#[pyfunction(name = "recording_features")]
#[pyo3(signature = (t, goal, actual, config, hop, skip_phase_errors=false))]
pub fn recording_features_py<'py>(
    py: Python<'py>,
    t: PyReadonlyArrayDyn<'py, f64>,
    goal: PyReadonlyArrayDyn<'py, f64>,
    actual: PyReadonlyArrayDyn<'py, f64>,
    config: &PyFeatureConfig,
    hop: &Bound<'py, PyAny>,
    skip_phase_errors: bool,
) -> BindResult<MatrixAndVector<'py>> {
    let hop = real_arg("hop", hop)?;
    let log = servo_log(&t, &goal, &actual)?;
    let ex = Arc::clone(&config.extractor);
    let mode = if skip_phase_errors {
        PhaseErrors::Skip
    } else {
        PhaseErrors::Raise
    };
    // Always heavy: releasing the GIL costs far less than one window.
    let result = release_gil(py, usize::MAX, || ex.recording(&log, hop, mode))?;
    let rows = result.starts.len();
    let x = Array2::from_shape_vec((rows, result.n_features), result.features)
        .map_err(|e| shape_error("X", e))?;
    Ok((x.into_pyarray(py), result.starts.into_pyarray(py)))
}

/// The servo error on the window grid, `(N, S)`, and the gait phase, `(N,)`.
#[pyfunction(name = "window_error")]
pub fn window_error_py<'py>(
    py: Python<'py>,
    t: PyReadonlyArrayDyn<'py, f64>,
    goal: PyReadonlyArrayDyn<'py, f64>,
    actual: PyReadonlyArrayDyn<'py, f64>,
    t_start: &Bound<'py, PyAny>,
    config: &PyFeatureConfig,
) -> BindResult<MatrixAndVector<'py>> {
    let t_start = real_arg("t_start", t_start)?;
    let log = servo_log(&t, &goal, &actual)?;
    let (error, phase) = config.extractor.window_error_and_phase(&log, t_start)?;
    let n = phase.len();
    let s = log.n_servos();
    // column-major (servo blocks) to row-major (N, S)
    let e = Array2::from_shape_fn((n, s), |(k, j)| error[j * n + k]);
    Ok((e.into_pyarray(py), phase.into_pyarray(py)))
}
