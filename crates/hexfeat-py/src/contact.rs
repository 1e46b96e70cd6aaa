//! Binding of the streaming ground-contact detector.

use hexfeat_core::{ContactConfig, ContactDetector, ContactOutcome, Error as CoreError};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::args::slice;
use crate::errors::BindResult;

/// `(state, t, onset_t)`: state `"searching"`, `"contact"` or `"no_ground"`.
type Outcome = (&'static str, Option<f64>, Option<f64>);

fn outcome(o: ContactOutcome) -> Outcome {
    match o {
        ContactOutcome::Searching => ("searching", None, None),
        ContactOutcome::Contact { t, onset_t } => ("contact", Some(t), Some(onset_t)),
        ContactOutcome::NoGround { t } => ("no_ground", Some(t), None),
    }
}

fn count(field: &str, v: i64) -> Result<usize, CoreError> {
    usize::try_from(v).map_err(|_| CoreError::Config {
        field: field.to_owned(),
        value: v.to_string(),
        reason: "must be a count >= 0".into(),
    })
}

/// Ground-contact detector of one leg (private; `hexfeat.ContactDetector` wraps it).
#[pyclass(name = "ContactDetector", module = "hexfeat._native")]
pub struct PyContactDetector {
    inner: ContactDetector,
}

#[pymethods]
impl PyContactDetector {
    #[new]
    fn new(
        threshold: f64,
        persistence: i64,
        persistence_s: f64,
        baseline_samples: i64,
        n_servos: i64,
    ) -> BindResult<Self> {
        let config = ContactConfig {
            threshold,
            persistence: count("persistence", persistence)?,
            persistence_s,
            baseline_samples: count("baseline_samples", baseline_samples)?,
            n_servos: count("n_servos", n_servos)?,
        };
        Ok(PyContactDetector {
            inner: ContactDetector::new(config)?,
        })
    }

    #[getter]
    fn threshold(&self) -> f64 {
        self.inner.config().threshold
    }

    #[getter]
    fn persistence(&self) -> usize {
        self.inner.config().persistence
    }

    #[getter]
    fn persistence_s(&self) -> f64 {
        self.inner.config().persistence_s
    }

    #[getter]
    fn baseline_samples(&self) -> usize {
        self.inner.config().baseline_samples
    }

    #[getter]
    fn n_servos(&self) -> usize {
        self.inner.config().n_servos
    }

    #[getter]
    fn baseline<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.baseline().to_vec().into_pyarray(py)
    }

    #[getter]
    fn outcome(&self) -> Outcome {
        outcome(self.inner.outcome())
    }

    fn push(
        &mut self,
        t: f64,
        goal: PyReadonlyArray1<'_, f64>,
        actual: PyReadonlyArray1<'_, f64>,
    ) -> BindResult<Outcome> {
        let o = self
            .inner
            .push(t, slice("goal", &goal)?, slice("actual", &actual)?)?;
        Ok(outcome(o))
    }

    fn end_descent(&mut self, t: f64) -> BindResult<Outcome> {
        Ok(outcome(self.inner.end_descent(t)?))
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}
