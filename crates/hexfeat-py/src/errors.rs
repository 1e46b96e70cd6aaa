//! Error mapping: core errors become the Python exceptions of `hexfeat.errors`.
//!
//! The hierarchy is defined in Python (`python/hexfeat/errors.py`) because its classes
//! inherit from both `HexfeatError` and `ValueError`; the bindings import it.

use hexfeat_core::error::Refusal;
use hexfeat_core::Error as CoreError;
use pyo3::prelude::*;

pyo3::import_exception!(hexfeat.errors, InputError);
pyo3::import_exception!(hexfeat.errors, NonFiniteError);
pyo3::import_exception!(hexfeat.errors, ShapeError);
pyo3::import_exception!(hexfeat.errors, TimestampError);
pyo3::import_exception!(hexfeat.errors, ConfigError);
pyo3::import_exception!(hexfeat.errors, WindowError);
pyo3::import_exception!(hexfeat.errors, GaitPhaseError);
pyo3::import_exception!(hexfeat.errors, EmptyPhaseBinError);
pyo3::import_exception!(hexfeat.errors, ModelError);
pyo3::import_exception!(hexfeat.errors, ModelFormatError);

/// An error on its way to Python: from the core, or already a Python exception.
pub enum BindError {
    Core(CoreError),
    Py(PyErr),
}

/// The result type of every binding.
pub type BindResult<T> = Result<T, BindError>;

impl From<CoreError> for BindError {
    fn from(e: CoreError) -> Self {
        BindError::Core(e)
    }
}

impl From<PyErr> for BindError {
    fn from(e: PyErr) -> Self {
        BindError::Py(e)
    }
}

impl From<BindError> for PyErr {
    fn from(e: BindError) -> PyErr {
        match e {
            BindError::Py(err) => err,
            BindError::Core(err) => {
                let msg = err.to_string();
                match err {
                    CoreError::NonFinite { .. } => NonFiniteError::new_err(msg),
                    CoreError::Shape { .. } => ShapeError::new_err(msg),
                    CoreError::NotIncreasing { .. } | CoreError::TooFewSamples { .. } => {
                        TimestampError::new_err(msg)
                    }
                    CoreError::Config { .. } => ConfigError::new_err(msg),
                    CoreError::OutOfSpan { .. } | CoreError::NoWindow { .. } => {
                        WindowError::new_err(msg)
                    }
                    CoreError::NoGaitCycle { .. } => GaitPhaseError::new_err(msg),
                    CoreError::EmptyPhaseBin { .. } => EmptyPhaseBinError::new_err(msg),
                    CoreError::Model { .. } => ModelError::new_err(msg),
                    CoreError::ModelFormat { .. } => ModelFormatError::new_err(msg),
                    CoreError::Io { .. } => pyo3::exceptions::PyOSError::new_err(msg),
                    CoreError::NonFiniteOutput { .. } => NonFiniteError::new_err(msg),
                    // Collinear feet have the right shape: their values are what is wrong.
                    CoreError::CollinearFeet { .. } => InputError::new_err(msg),
                    CoreError::Refused { kind, .. } => match kind {
                        Refusal::Input => InputError::new_err(msg),
                        Refusal::Shape => ShapeError::new_err(msg),
                        Refusal::NonFinite => NonFiniteError::new_err(msg),
                        Refusal::Timestamp => TimestampError::new_err(msg),
                    },
                    CoreError::OutOfMemory { .. } => pyo3::exceptions::PyMemoryError::new_err(msg),
                }
            }
        }
    }
}

/// A shape error for an argument, raised from the bindings themselves.
pub fn shape_error(arg: &str, what: impl std::fmt::Display) -> BindError {
    BindError::Py(ShapeError::new_err(format!("{arg}: {what}")))
}

/// `e`, with a non-finite value of a row-major 2-D argument located as
/// `arg[row, column]` rather than by its flat index; `shapes` are the arguments' shapes.
pub fn nonfinite_at(e: CoreError, shapes: &[(&str, &[usize])]) -> BindError {
    if let CoreError::NonFinite { arg, index, value } = &e {
        let shape = shapes.iter().find(|(a, _)| a == arg).map(|(_, s)| *s);
        if let Some(&[_, cols]) = shape {
            if let Some(row) = index.checked_div(cols) {
                let col = index % cols;
                return BindError::Py(NonFiniteError::new_err(format!(
                    "{arg}: non-finite value {value} at {arg}[{row}, {col}]"
                )));
            }
        }
    }
    BindError::Core(e)
}

/// An `OSError` for `path` that Python turns into its subclass (`FileNotFoundError`,
/// `PermissionError`, ...) from the error number.
pub fn os_error(e: &std::io::Error, path: &str) -> BindError {
    let errno = e.raw_os_error().unwrap_or(0);
    BindError::Py(pyo3::exceptions::PyOSError::new_err((
        errno,
        e.to_string(),
        path.to_owned(),
    )))
}
