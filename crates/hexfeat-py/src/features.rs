//! Bindings of the feature pipeline: `FeatureConfig`, `pchip`, `gait_phase`,
//! `window_features`, `recording_features`, `window_error`.

use std::sync::Arc;

use hexfeat_core::phase::{gait_phase_into, PhaseScratch};
use hexfeat_core::{FeatureConfig, PhaseErrors, ServoLog, WindowExtractor, WindowScratch};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::{shape_error, BindError, BindResult};

/// A 2-D and a 1-D float64 array returned together.
type MatrixAndVector<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// The feature configuration of spec §1, with its planned extractor.
#[pyclass(frozen, eq, name = "FeatureConfig", module = "hexfeat")]
pub struct PyFeatureConfig {
    pub extractor: Arc<WindowExtractor>,
}

impl PartialEq for PyFeatureConfig {
    fn eq(&self, other: &Self) -> bool {
        self.extractor.config() == other.extractor.config()
    }
}

fn config_error(field: &str, value: &Bound<'_, PyAny>, reason: &str) -> BindError {
    BindError::Core(hexfeat_core::Error::Config {
        field: field.into(),
        value: value
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into()),
        reason: reason.into(),
    })
}

/// A non-negative integer argument (bools and floats are refused).
fn count(field: &str, v: &Bound<'_, PyAny>) -> BindResult<usize> {
    if v.is_instance_of::<pyo3::types::PyBool>() || v.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(config_error(field, v, "must be an integer"));
    }
    let i: i64 = v
        .extract()
        .map_err(|_| config_error(field, v, "must be an integer"))?;
    usize::try_from(i).map_err(|_| config_error(field, v, "must not be negative"))
}

/// A real-number argument (bools and strings are refused).
fn real(field: &str, v: &Bound<'_, PyAny>) -> BindResult<f64> {
    if v.is_instance_of::<pyo3::types::PyBool>() || v.is_instance_of::<pyo3::types::PyString>() {
        return Err(config_error(field, v, "must be a number"));
    }
    v.extract()
        .map_err(|_| config_error(field, v, "must be a number"))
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

#[pymethods]
impl PyFeatureConfig {
    #[new]
    #[pyo3(signature = (n_servos=None, fs=None, gait_period=None, cycles_per_window=None, n_phase_bins=None, n_freq_bins=None, phase_servo=None))]
    fn new(
        n_servos: Option<&Bound<'_, PyAny>>,
        fs: Option<&Bound<'_, PyAny>>,
        gait_period: Option<&Bound<'_, PyAny>>,
        cycles_per_window: Option<&Bound<'_, PyAny>>,
        n_phase_bins: Option<&Bound<'_, PyAny>>,
        n_freq_bins: Option<&Bound<'_, PyAny>>,
        phase_servo: Option<&Bound<'_, PyAny>>,
    ) -> BindResult<Self> {
        let d = FeatureConfig::default();
        let int = |field: &str, v: Option<&Bound<'_, PyAny>>, default: usize| match v {
            Some(v) => count(field, v),
            None => Ok(default),
        };
        let float = |field: &str, v: Option<&Bound<'_, PyAny>>, default: f64| match v {
            Some(v) => real(field, v),
            None => Ok(default),
        };
        let config = FeatureConfig::new(
            int("n_servos", n_servos, d.n_servos)?,
            float("fs", fs, d.fs)?,
            float("gait_period", gait_period, d.gait_period)?,
            int("cycles_per_window", cycles_per_window, d.cycles_per_window)?,
            int("n_phase_bins", n_phase_bins, d.n_phase_bins)?,
            int("n_freq_bins", n_freq_bins, d.n_freq_bins)?,
            int("phase_servo", phase_servo, d.phase_servo)?,
        )?;
        Self::from_config(config)
    }

    #[getter]
    fn n_servos(&self) -> usize {
        self.config().n_servos
    }
    #[getter]
    fn fs(&self) -> f64 {
        self.config().fs
    }
    #[getter]
    fn gait_period(&self) -> f64 {
        self.config().gait_period
    }
    #[getter]
    fn cycles_per_window(&self) -> usize {
        self.config().cycles_per_window
    }
    #[getter]
    fn n_phase_bins(&self) -> usize {
        self.config().n_phase_bins
    }
    #[getter]
    fn n_freq_bins(&self) -> usize {
        self.config().n_freq_bins
    }
    #[getter]
    fn phase_servo(&self) -> usize {
        self.config().phase_servo
    }
    /// Length of the feature vector, `S * (5B + K + 5)`.
    #[getter]
    fn n_features(&self) -> usize {
        self.config().n_features()
    }
    /// Window length `W = cycles_per_window * gait_period`, seconds.
    #[getter]
    fn window_s(&self) -> f64 {
        self.config().window_s()
    }
    /// Grid points per window, `N = round(W * fs)`.
    #[getter]
    fn n_grid(&self) -> usize {
        self.config().n_grid()
    }
    /// Minimum spacing of gait minima `D`, in grid samples.
    #[getter]
    fn min_spacing(&self) -> usize {
        self.config().min_spacing()
    }

    /// Feature names in layout order.
    fn feature_names(&self) -> Vec<String> {
        self.extractor.layout().names()
    }

    /// The fields as a dict (the form stored in model files).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let c = self.config();
        let d = pyo3::types::PyDict::new(py);
        d.set_item("n_servos", c.n_servos)?;
        d.set_item("fs", c.fs)?;
        d.set_item("gait_period", c.gait_period)?;
        d.set_item("cycles_per_window", c.cycles_per_window)?;
        d.set_item("n_phase_bins", c.n_phase_bins)?;
        d.set_item("n_freq_bins", c.n_freq_bins)?;
        d.set_item("phase_servo", c.phase_servo)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let c = self.config();
        format!(
            "FeatureConfig(n_servos={}, fs={:?}, gait_period={:?}, cycles_per_window={}, n_phase_bins={}, n_freq_bins={}, phase_servo={})",
            c.n_servos, c.fs, c.gait_period, c.cycles_per_window, c.n_phase_bins, c.n_freq_bins, c.phase_servo
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let c = slf.get().config().clone();
        let args = (
            c.n_servos,
            c.fs,
            c.gait_period,
            c.cycles_per_window,
            c.n_phase_bins,
            c.n_freq_bins,
            c.phase_servo,
        );
        (slf.get_type(), args).into_pyobject(py)
    }
}

fn slice<'a>(arg: &str, a: &'a PyReadonlyArrayDyn<'_, f64>) -> BindResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| shape_error(arg, "must be a C-contiguous array"))
}

fn servo_log(
    t: &PyReadonlyArrayDyn<'_, f64>,
    goal: &PyReadonlyArrayDyn<'_, f64>,
    actual: &PyReadonlyArrayDyn<'_, f64>,
) -> BindResult<ServoLog> {
    Ok(ServoLog::from_row_major(
        slice("t", t)?,
        t.shape(),
        slice("goal", goal)?,
        goal.shape(),
        slice("actual", actual)?,
        actual.shape(),
    )?)
}

/// PCHIP interpolation of `(x, y)` at `xq` (1-D float64, C-contiguous).
#[pyfunction(name = "pchip")]
pub fn pchip_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    xq: PyReadonlyArray1<'py, f64>,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let x = x
        .as_slice()
        .map_err(|_| shape_error("x", "must be C-contiguous"))?;
    let y = y
        .as_slice()
        .map_err(|_| shape_error("y", "must be C-contiguous"))?;
    let xq = xq
        .as_slice()
        .map_err(|_| shape_error("xq", "must be C-contiguous"))?;
    Ok(hexfeat_core::pchip::pchip(x, y, xq)?.into_pyarray(py))
}

/// Gait phase in degrees of every sample of `g` (NaN where unused).
#[pyfunction(name = "gait_phase")]
pub fn gait_phase_py<'py>(
    py: Python<'py>,
    g: PyReadonlyArray1<'py, f64>,
    config: &PyFeatureConfig,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let g = g
        .as_slice()
        .map_err(|_| shape_error("g", "must be C-contiguous"))?;
    hexfeat_core::error::check_finite("g", g)?;
    let c = config.config();
    let mut phase = vec![0.0; g.len()];
    gait_phase_into(
        g,
        c.min_spacing(),
        c.period_samples(),
        &mut PhaseScratch::default(),
        &mut phase,
    )?;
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
    t_start: f64,
    config: &PyFeatureConfig,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let log = servo_log(&t, &goal, &actual)?;
    let ex = &config.extractor;
    let mut out = vec![0.0; ex.n_features()];
    SCRATCH.with(|s| ex.window_into(&log, t_start, &mut s.borrow_mut(), &mut out))?;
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
    hop: f64,
    skip_phase_errors: bool,
) -> BindResult<MatrixAndVector<'py>> {
    let log = servo_log(&t, &goal, &actual)?;
    let ex = Arc::clone(&config.extractor);
    let mode = if skip_phase_errors {
        PhaseErrors::Skip
    } else {
        PhaseErrors::Raise
    };
    // Always without the GIL: releasing it costs far less than one window.
    let result = py.detach(|| ex.recording(&log, hop, mode))?;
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
    t_start: f64,
    config: &PyFeatureConfig,
) -> BindResult<MatrixAndVector<'py>> {
    let log = servo_log(&t, &goal, &actual)?;
    let (error, phase) = config.extractor.window_error_and_phase(&log, t_start)?;
    let n = phase.len();
    let s = log.n_servos();
    // column-major (servo blocks) to row-major (N, S)
    let e = Array2::from_shape_fn((n, s), |(k, j)| error[j * n + k]);
    Ok((e.into_pyarray(py), phase.into_pyarray(py)))
}

/// Readonly 2-D view helper for the SVM bindings.
pub fn slice2<'a>(arg: &str, a: &'a PyReadonlyArray2<'_, f64>) -> BindResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| shape_error(arg, "must be a C-contiguous array"))
}
