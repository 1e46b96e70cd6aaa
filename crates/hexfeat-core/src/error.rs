//! The error type of the core: every way bad input or a bad model is reported.
//!
//! Each variant names the argument that was wrong so that the Python layer can
//! raise an exception whose message a user can act on.

use thiserror::Error;

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, Error>;

/// A float as a message shows it: plain for ordinary magnitudes, in exponent form for
/// huge or tiny ones (`1e308`, not 309 digits).
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `s` shortened as by [`short`] when it is a long decimal number; other text as it is.
fn short_str(s: String) -> String {
    match s.parse::<f64>() {
        Ok(v) if s.len() > 17 => short(v),
        _ => s,
    }
}

/// The kind of a [`Error::Refused`] argument: what was wrong with it (the bindings
/// raise the matching exception class).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// An unknown name or a value of the wrong kind.
    Input,
    /// A wrong shape, or more samples than a buffer may hold.
    Shape,
    /// A NaN or an infinity.
    NonFinite,
    /// A timestamp out of time order.
    Timestamp,
}

/// Everything that can go wrong in hexfeat-core.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An input array holds NaN or an infinity.
    #[error("{arg}: non-finite value {value} at index {index}")]
    NonFinite {
        arg: String,
        index: usize,
        value: f64,
    },
    /// An array has the wrong shape.
    #[error("{arg}: expected {expected}, got {got}")]
    Shape {
        arg: String,
        expected: String,
        got: String,
    },
    /// Timestamps are not strictly increasing.
    #[error("{arg}: timestamps must be strictly increasing, but {arg}[{index}] = {} follows {}{column}", short(*next), short(*prev))]
    NotIncreasing {
        arg: String,
        index: usize,
        prev: f64,
        next: f64,
        column: String,
    },
    /// Fewer samples than the operation needs.
    #[error("{arg}: at least {needed} samples are needed, got {got}")]
    TooFewSamples {
        arg: String,
        needed: usize,
        got: usize,
    },
    /// A configuration value is out of range.
    #[error("{field}: {reason} (got {value})")]
    Config {
        field: String,
        value: String,
        reason: String,
    },
    /// A query or grid point lies outside the time span of a signal.
    #[error("{arg}: {what} {} lies outside the data span [{}, {}]{column}", short(*value), short(*lo), short(*hi))]
    OutOfSpan {
        arg: String,
        what: String,
        value: f64,
        lo: f64,
        hi: f64,
        column: String,
    },
    /// A recording is shorter than one window.
    #[error("{arg}: the recording spans {span} s, shorter than one window of {window} s")]
    NoWindow { arg: String, span: f64, window: f64 },
    /// No minimum of the reference servo's goal in a window.
    #[error(
        "{arg}: no gait cycle: the reference servo's goal has no local minimum in the window{at}"
    )]
    NoGaitCycle { arg: String, at: String },
    /// A phase bin received no sample.
    #[error("{arg}: phase bin {bin} of {n_bins} received no sample{at}")]
    EmptyPhaseBin {
        arg: String,
        bin: usize,
        n_bins: usize,
        at: String,
    },
    /// A model does not fit its input or is internally inconsistent.
    #[error("{arg}: {reason}")]
    Model { arg: String, reason: String },
    /// A model file cannot be read: wrong format or version, truncated, or edited.
    #[error("model file {path}: {reason}")]
    ModelFormat { path: String, reason: String },
    /// An I/O error while reading or writing a file.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
    /// Finite input gave a non-finite result (an overflow in double precision).
    #[error("{arg}: {what} is not finite ({value}); {cause}")]
    NonFiniteOutput {
        arg: String,
        what: String,
        value: f64,
        cause: String,
    },
    /// The feet's xy positions lie on a line (relative to their spread): no plane.
    #[error("{arg}: the xy positions of the feet are collinear{detail}; the plane through them is not determined")]
    CollinearFeet { arg: String, detail: String },
    /// An argument refused with a message of its own (a stream's chunk: its shape,
    /// values or time order), naming the argument and, for an array, the element.
    #[error("{arg}: {reason}")]
    Refused {
        kind: Refusal,
        arg: String,
        reason: String,
    },
    /// An output of legitimate size could not be allocated on this machine.
    #[error("{arg}: cannot allocate {what} ({bytes} bytes): out of memory")]
    OutOfMemory {
        arg: String,
        what: String,
        bytes: u128,
    },
}

impl Error {
    pub(crate) fn shape(arg: &str, expected: impl Into<String>, got: impl Into<String>) -> Self {
        Error::Shape {
            arg: arg.to_owned(),
            expected: expected.into(),
            got: got.into(),
        }
    }

    pub(crate) fn config(field: &str, value: impl ToString, reason: impl Into<String>) -> Self {
        Error::Config {
            field: field.to_owned(),
            value: short_str(value.to_string()),
            reason: reason.into(),
        }
    }

    pub(crate) fn refused(
        kind: Refusal,
        arg: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Refused {
            kind,
            arg: arg.into(),
            reason: reason.into(),
        }
    }

    pub(crate) fn model(arg: &str, reason: impl Into<String>) -> Self {
        Error::Model {
            arg: arg.to_owned(),
            reason: reason.into(),
        }
    }

    /// Attach the window start to errors raised inside one window.
    pub(crate) fn in_window(self, t_start: f64) -> Self {
        let at = format!(" starting at t = {t_start} s");
        match self {
            Error::NoGaitCycle { arg, .. } => Error::NoGaitCycle { arg, at },
            Error::EmptyPhaseBin {
                arg, bin, n_bins, ..
            } => Error::EmptyPhaseBin {
                arg,
                bin,
                n_bins,
                at,
            },
            other => other,
        }
    }
}

/// The index of the first value of `v` that is not finite: one pass that vectorises
/// (an OR of flags), the position only on failure.
pub(crate) fn first_non_finite(v: &[f64]) -> Option<usize> {
    if v.iter().fold(false, |bad, x| bad | !x.is_finite()) {
        v.iter().position(|x| !x.is_finite())
    } else {
        None
    }
}

/// Check that every value of `values` is finite.
pub fn check_finite(arg: &str, values: &[f64]) -> Result<()> {
    match first_non_finite(values) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            arg: arg.to_owned(),
            index,
            value: values[index],
        }),
    }
}

/// A zeroed vector of `len` values, or [`Error::OutOfMemory`] instead of an abort
/// when the allocator refuses (or `len` values do not fit in the address space).
pub fn try_zeroed(arg: &str, what: &str, len: usize) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| Error::OutOfMemory {
        arg: arg.to_owned(),
        what: format!("{what} of {len} values"),
        bytes: len as u128 * std::mem::size_of::<f64>() as u128,
    })?;
    v.resize(len, 0.0);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impossible_allocations_are_errors_not_aborts() {
        // More bytes than the address space holds: refused deterministically.
        let err = try_zeroed("X", "the feature matrix", usize::MAX / 2).unwrap_err();
        assert!(matches!(err, Error::OutOfMemory { .. }), "{err}");
        assert!(err.to_string().starts_with("X: cannot allocate"), "{err}");
        assert_eq!(try_zeroed("X", "m", 3).unwrap(), vec![0.0; 3]);
    }
}
