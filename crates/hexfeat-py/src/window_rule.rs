//! Bindings of the window rule over a recording's raw samples
//! (`hexfeat_core::window_rule`): the windows stacked, and a feature set's features of
//! every window.

use hexfeat_core::recording::PhaseErrors;
use hexfeat_core::resample::SensorSamples;
use hexfeat_core::window_rule::{feature_set_windows, rule_windows, WindowRule};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::channel_stream::{raised, PyFeatureSetSpec};
use crate::errors::{shape_error, BindResult};

/// A 2-D and a 1-D float64 array returned together.
type MatrixAndVector<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);
/// The stacked windows, their starts and their rows' grid times.
type WindowsAndTimes<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

fn sensors<'a>(
    times: &'a [PyReadonlyArray1<'_, f64>],
    data: &'a [PyReadonlyArray2<'_, f64>],
) -> BindResult<Vec<SensorSamples<'a>>> {
    if times.len() != data.len() {
        return Err(shape_error(
            "data",
            format!(
                "one data array per times array ({}), got {}",
                times.len(),
                data.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(times.len());
    for (i, (t, d)) in times.iter().zip(data).enumerate() {
        out.push(SensorSamples {
            t: slice(&format!("times[{i}]"), t)?,
            data: slice(&format!("data[{i}]"), d)?,
            n_channels: d.shape()[1],
        });
    }
    Ok(out)
}

/// The windows of the rule, stacked: `(x (count * n, C), starts (count,), t (count *
/// n,))`, `t` each row's grid time `starts[m] + k / rate`.
#[pyfunction(name = "rule_windows")]
pub fn rule_windows_py<'py>(
    py: Python<'py>,
    times: Vec<PyReadonlyArray1<'py, f64>>,
    data: Vec<PyReadonlyArray2<'py, f64>>,
    window_s: f64,
    hop_s: f64,
    rate_hz: f64,
) -> BindResult<WindowsAndTimes<'py>> {
    let sensors = sensors(&times, &data)?;
    let rule = WindowRule::new(window_s, hop_s, rate_hz)?;
    let w = release_gil(py, usize::MAX, || rule_windows(&sensors, &rule))?;
    let rows = w.starts.len() * w.n;
    let x = Array2::from_shape_vec((rows, w.n_channels), w.x).map_err(|e| shape_error("x", e))?;
    Ok((
        x.into_pyarray(py),
        w.starts.into_pyarray(py),
        w.times.into_pyarray(py),
    ))
}

/// The channels `patterns` select among `channels` (indices), as
/// `hexfeat.features.featureset.resolve` selects them (`hexfeat_core::channel_pattern`,
/// what a Rust program resolves a model file's feature set with).
#[pyfunction(name = "resolve_channels")]
pub fn resolve_channels_py(patterns: Vec<String>, channels: Vec<String>) -> BindResult<Vec<usize>> {
    Ok(hexfeat_core::features::channel_pattern::resolve(
        &patterns, &channels,
    )?)
}

/// The features of `spec` over every window of the rule: `(X (n_windows, n_features),
/// starts (n_windows,))`.
#[pyfunction(name = "feature_set_windows")]
#[pyo3(signature = (spec, times, data, window_s, hop_s, skip_phase_errors=false))]
pub fn feature_set_windows_py<'py>(
    py: Python<'py>,
    spec: &PyFeatureSetSpec,
    times: Vec<PyReadonlyArray1<'py, f64>>,
    data: Vec<PyReadonlyArray2<'py, f64>>,
    window_s: f64,
    hop_s: f64,
    skip_phase_errors: bool,
) -> BindResult<MatrixAndVector<'py>> {
    let sensors = sensors(&times, &data)?;
    let mode = if skip_phase_errors {
        PhaseErrors::Skip
    } else {
        PhaseErrors::Raise
    };
    let spec = &spec.spec;
    let result = release_gil(py, usize::MAX, || {
        feature_set_windows(spec, &sensors, window_s, hop_s, mode)
    })
    .map_err(raised)?;
    let x = Array2::from_shape_vec((result.starts.len(), result.n_features), result.features)
        .map_err(|e| shape_error("X", e))?;
    Ok((x.into_pyarray(py), result.starts.into_pyarray(py)))
}
