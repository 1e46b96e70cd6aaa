//! Arguments from Python, read one way each: arrays as slices, scalars as numbers,
//! and heavy work run without the GIL.

use numpy::ndarray::Dimension;
use numpy::{
    Element, PyArrayDyn, PyArrayMethods, PyReadonlyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyOverflowError;
use pyo3::marker::Ungil;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt};

use crate::errors::{shape_error, BindResult};

/// Work items (rows, query points) above which a call releases the GIL: below it,
/// releasing and re-taking the GIL costs more than the work.
const DETACH_ROWS: usize = 256;

/// Run `work` of `rows` items, without the GIL when there are enough of them, so that
/// other Python threads run meanwhile. Pass `usize::MAX` for work that is always heavy.
pub fn release_gil<T, F>(py: Python<'_>, rows: usize, work: F) -> T
where
    F: Ungil + FnOnce() -> T,
    T: Ungil,
{
    if rows > DETACH_ROWS {
        py.detach(work)
    } else {
        work()
    }
}

/// The data of a read-only array argument `arg` (float64, or int64 for indices),
/// which must be C-contiguous (the Python layer makes it so).
pub fn slice<'a, T: Element, D: Dimension>(
    arg: &str,
    a: &'a PyReadonlyArray<'_, T, D>,
) -> BindResult<&'a [T]> {
    // `as_slice` also takes a Fortran-ordered array, whose data it would read in
    // the wrong order: only C order passes.
    if !a.is_c_contiguous() {
        return Err(shape_error(arg, "must be a C-contiguous array"));
    }
    a.as_slice()
        .map_err(|_| shape_error(arg, "must be a C-contiguous array"))
}

/// Arrays of at most this many values are copied by [`Values::of`], larger ones
/// borrowed: 32 KB, a few microseconds to copy at most.
pub const COPY_MAX: usize = 1 << 12;

/// The values of a float64 array argument: a copy when small, made under the GIL, so
/// that a stream's chunk of a few rows skips NumPy's borrow bookkeeping (registering
/// and releasing a shared borrow in its global table took about a quarter of the
/// binding's cost of a 0.1-s tick, docs/performance.md); a read-only borrow otherwise.
/// The same values either way.
pub enum Values<'py> {
    Copied(Vec<f64>),
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
}

impl<'py> Values<'py> {
    /// The values of `a`; `None` unless it is C-contiguous and aligned (`as_slice`
    /// also takes a Fortran-ordered array, whose values it would read in the wrong
    /// order), or when Rust code holds it mutably borrowed.
    pub fn of(a: &Bound<'py, PyArrayDyn<f64>>) -> Option<Self> {
        if !a.is_c_contiguous() {
            return None;
        }
        if a.len() <= COPY_MAX {
            return a.to_vec().ok().map(Values::Copied);
        }
        let r = a.try_readonly().ok()?;
        r.as_slice().ok()?;
        Some(Values::Borrowed(r))
    }

    pub fn as_slice(&self) -> &[f64] {
        match self {
            Values::Copied(v) => v,
            // aligned and contiguous: checked by `of`
            Values::Borrowed(r) => r.as_slice().unwrap_or_default(),
        }
    }
}

/// A Python bool or a NumPy boolean (scalar or 0-d array), which would otherwise
/// pass as 0 or 1.
fn is_bool(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<PyBool>() || numpy_kind(v).is_some_and(|k| k == "b")
}

/// The dtype kind of a NumPy scalar or 0-d array (`None` for anything else).
fn numpy_kind(v: &Bound<'_, PyAny>) -> Option<String> {
    let ndim: usize = v.getattr("ndim").ok()?.extract().ok()?;
    if ndim != 0 {
        return Some("array".into());
    }
    v.getattr("dtype")
        .ok()?
        .getattr("kind")
        .ok()?
        .extract()
        .ok()
}

/// A real number: a Python int or float, or a NumPy integer or float scalar (or 0-d
/// array). Bools, strings, complex numbers, sequences and arrays are refused; the
/// error is the reason, for the caller to attach to the argument's name.
pub fn real_number(v: &Bound<'_, PyAny>) -> Result<f64, String> {
    // The common case first: a Python float (exactly, not a subclass such as a NumPy
    // scalar) is read directly, without the attribute look-ups below, which raise and
    // discard an AttributeError for plain Python numbers (about 1 µs per argument).
    if let Ok(f) = v.cast_exact::<PyFloat>() {
        return Ok(f.value());
    }
    let plain = (v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>()) && !is_bool(v);
    let numpy = numpy_kind(v).is_some_and(|k| matches!(k.as_str(), "i" | "u" | "f"));
    if !(plain || numpy) {
        return Err("must be a real number".into());
    }
    v.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(v.py()) {
            format!("too large: at most {:e}", f64::MAX)
        } else {
            "must be a real number".into()
        }
    })
}

/// A Python int or a NumPy integer scalar (or 0-d array); not a bool.
pub fn is_integer(v: &Bound<'_, PyAny>) -> bool {
    let plain = v.is_instance_of::<PyInt>() && !is_bool(v);
    plain || numpy_kind(v).is_some_and(|k| matches!(k.as_str(), "i" | "u"))
}

/// A non-negative integer: a Python int or a NumPy integer. Bools and floats (even
/// whole ones) are refused; the error is the reason.
pub fn count_number(v: &Bound<'_, PyAny>) -> Result<usize, String> {
    if !is_integer(v) {
        return Err("must be an integer".into());
    }
    let negative = v.lt(0).map_err(|_| "must be an integer".to_string())?;
    if negative {
        return Err("must not be negative".into());
    }
    v.extract::<usize>()
        .map_err(|_| format!("too large: at most {}", usize::MAX))
}

/// A real-number argument `arg` other than a config field: a bad one is a shape error.
pub fn real_arg(arg: &str, v: &Bound<'_, PyAny>) -> BindResult<f64> {
    real_number(v).map_err(|reason| shape_error(arg, format!("{reason}, got {}", repr(v))))
}

/// A count argument `arg` other than a config field: a bad one is a shape error.
pub fn count_arg(arg: &str, v: &Bound<'_, PyAny>) -> BindResult<usize> {
    count_number(v).map_err(|reason| shape_error(arg, format!("{reason}, got {}", repr(v))))
}

/// The repr of a Python value, for error messages.
pub fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".into())
}
