//! Bindings of the phase-bin and spectrum blocks over any channels (docs/math.md §1),
//! used by `hexfeat.featureset.PhaseBins` and `Spectrum`.

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::args::{release_gil, slice};
use crate::errors::BindResult;

/// `C * n_bins * 5` phase-bin statistics of `x` (`(n, C)`, float64, C order) with the
/// phase `phase_deg` (`(n,)` degrees).
#[pyfunction(name = "phase_bin_block")]
pub fn phase_bin_block_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    phase_deg: PyReadonlyArray1<'py, f64>,
    n_bins: usize,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let n_channels = x.shape()[1];
    let flat = slice("x", &x)?;
    let phase = slice("phase_deg", &phase_deg)?;
    let out = release_gil(py, flat.len(), || {
        hexfeat_core::phase_bin_block(flat, n_channels, phase, n_bins)
    })?;
    Ok(out.into_pyarray(py))
}

/// `C * (n_bins + 5)` frequency-block values of `x` (`(n, C)`, float64, C order)
/// sampled at `fs` Hz.
#[pyfunction(name = "spectrum_block")]
pub fn spectrum_block_py<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    n_bins: usize,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let n_channels = x.shape()[1];
    let flat = slice("x", &x)?;
    // The plan is kept per thread: with the GIL released it would be per caller thread
    // as well, so releasing is safe and lets threads overlap.
    let out = release_gil(py, flat.len(), || {
        hexfeat_core::spectrum_block(flat, n_channels, fs, n_bins)
    })?;
    Ok(out.into_pyarray(py))
}
