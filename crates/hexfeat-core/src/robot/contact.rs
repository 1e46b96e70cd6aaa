//! Ground contact of a descending leg from its servos' goal-vs-actual error (Mrva 2015).
//!
//! While a leg is lowered towards the ground, its servos follow their goals with a small
//! error; when the foot meets the ground, the femur and tibia servos can no longer follow
//! and their error grows. [`ContactDetector`] is fed one sample `(t, goal, actual)` of
//! the watched servos at a time and decides, per sample:
//!
//! 1. the error of servo `j` is `e_j = actual_j - goal_j` (in the servo's unit);
//! 2. baseline: with `baseline_samples = k > 0`, the first `k` samples of the descent only
//!    measure the free-swinging leg's error, `b_j` = their mean (no decision is made on
//!    them); with `k = 0`, `b_j = 0`;
//! 3. a sample is *over* when `max_j |e_j - b_j| > threshold`;
//! 4. contact is declared at the sample that completes a run of consecutive over samples
//!    at least `persistence` samples long and spanning at least `persistence_s` seconds
//!    (from the run's first sample to this one); a sample that is not over ends the run;
//! 5. the outcome then stays [`ContactOutcome::Contact`] until [`ContactDetector::reset`].
//!
//! The caller ends a descent without contact with [`ContactDetector::end_descent`]
//! (the leg reached its reach limit): the outcome becomes [`ContactOutcome::NoGround`].

use crate::error::{check_finite, try_zeroed, Error, Result};

/// Most servos a [`ContactDetector`] watches: far beyond one leg (2 or 3), it keeps
/// the per-servo buffers of a mistyped count from taking the machine's memory.
pub const MAX_CONTACT_SERVOS: usize = 100_000;

/// Settings of a [`ContactDetector`].
#[derive(Debug, Clone, PartialEq)]
pub struct ContactConfig {
    /// Error above the baseline that counts as over, in the servo's unit (> 0).
    pub threshold: f64,
    /// Consecutive over samples needed for contact (>= 1).
    pub persistence: usize,
    /// Minimum time from the first to the last sample of the over run, seconds (>= 0).
    pub persistence_s: f64,
    /// Samples at the start of a descent averaged into the baseline (0: no baseline).
    pub baseline_samples: usize,
    /// Number of servos per sample (1 ..= [`MAX_CONTACT_SERVOS`]), e.g. 2 for a leg's
    /// femur and tibia.
    pub n_servos: usize,
}

impl ContactConfig {
    /// Check every field (`Config` error naming the field).
    pub fn validate(&self) -> Result<()> {
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(Error::config(
                "threshold",
                self.threshold,
                "must be finite and > 0 (servo units)",
            ));
        }
        if self.persistence == 0 {
            return Err(Error::config("persistence", 0, "must be >= 1 sample"));
        }
        if !(self.persistence_s.is_finite() && self.persistence_s >= 0.0) {
            return Err(Error::config(
                "persistence_s",
                self.persistence_s,
                "must be finite and >= 0 s",
            ));
        }
        if self.n_servos == 0 || self.n_servos > MAX_CONTACT_SERVOS {
            return Err(Error::config(
                "n_servos",
                self.n_servos,
                format!("must be between 1 and {MAX_CONTACT_SERVOS}"),
            ));
        }
        Ok(())
    }
}

/// What the detector says after a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactOutcome {
    /// No decision yet: the leg is still descending.
    Searching,
    /// The foot is on the ground: confirmed at `t` (the sample completing the run),
    /// the run of over samples began at `onset_t`.
    Contact { t: f64, onset_t: f64 },
    /// The descent ended at `t` (reach limit) without contact.
    NoGround { t: f64 },
}

/// Streaming ground-contact detector for one leg's descent (module docs).
#[derive(Debug, Clone)]
pub struct ContactDetector {
    config: ContactConfig,
    baseline_sum: Vec<f64>,
    baseline_n: usize,
    baseline: Vec<f64>,
    last_t: Option<f64>,
    n_pushed: usize,
    run_len: usize,
    run_start: f64,
    outcome: ContactOutcome,
}

impl ContactDetector {
    /// A detector in the searching state; errors if `config` is invalid.
    pub fn new(config: ContactConfig) -> Result<Self> {
        config.validate()?;
        let n = config.n_servos;
        // Within the bound, a machine that cannot hold the buffers gets an error, not
        // an abort.
        let baseline_sum = try_zeroed("n_servos", "the baseline sums", n)?;
        let baseline = try_zeroed("n_servos", "the baseline", n)?;
        Ok(ContactDetector {
            config,
            baseline_sum,
            baseline_n: 0,
            baseline,
            last_t: None,
            n_pushed: 0,
            run_len: 0,
            run_start: 0.0,
            outcome: ContactOutcome::Searching,
        })
    }

    /// The settings.
    pub fn config(&self) -> &ContactConfig {
        &self.config
    }

    /// The current outcome.
    pub fn outcome(&self) -> ContactOutcome {
        self.outcome
    }

    /// The baseline `b_j` (zeros until the baseline samples are in, or with none).
    pub fn baseline(&self) -> &[f64] {
        &self.baseline
    }

    /// Start a new descent: forget the baseline, the run and the outcome.
    pub fn reset(&mut self) {
        self.baseline_sum.iter_mut().for_each(|v| *v = 0.0);
        self.baseline.iter_mut().for_each(|v| *v = 0.0);
        self.baseline_n = 0;
        self.last_t = None;
        self.n_pushed = 0;
        self.run_len = 0;
        self.run_start = 0.0;
        self.outcome = ContactOutcome::Searching;
    }

    /// Feed one sample: time `t` (s, strictly increasing within a descent) and the
    /// goal and actual positions of the `n_servos` servos. Once the outcome is not
    /// `Searching`, samples are ignored (after validation) and the outcome is returned.
    pub fn push(&mut self, t: f64, goal: &[f64], actual: &[f64]) -> Result<ContactOutcome> {
        let n = self.config.n_servos;
        for (arg, v) in [("goal", goal), ("actual", actual)] {
            if v.len() != n {
                return Err(Error::shape(
                    arg,
                    format!("{n} values (one per servo)"),
                    format!("{} values", v.len()),
                ));
            }
            check_finite(arg, v)?;
        }
        check_finite("t", &[t])?;
        if let Some(prev) = self.last_t {
            if t <= prev {
                return Err(Error::NotIncreasing {
                    arg: "t".into(),
                    index: self.n_pushed,
                    prev,
                    next: t,
                    column: String::new(),
                });
            }
        }
        self.last_t = Some(t);
        self.n_pushed += 1;
        if self.outcome != ContactOutcome::Searching {
            return Ok(self.outcome);
        }
        if self.baseline_n < self.config.baseline_samples {
            for ((s, g), a) in self.baseline_sum.iter_mut().zip(goal).zip(actual) {
                *s += a - g;
            }
            self.baseline_n += 1;
            if self.baseline_n == self.config.baseline_samples {
                let k = self.baseline_n as f64;
                for (b, s) in self.baseline.iter_mut().zip(&self.baseline_sum) {
                    *b = s / k;
                }
            }
            return Ok(self.outcome);
        }
        let over = goal
            .iter()
            .zip(actual)
            .zip(&self.baseline)
            .any(|((g, a), b)| (a - g - b).abs() > self.config.threshold);
        if !over {
            self.run_len = 0;
            return Ok(self.outcome);
        }
        if self.run_len == 0 {
            self.run_start = t;
        }
        self.run_len += 1;
        if self.run_len >= self.config.persistence
            && t - self.run_start >= self.config.persistence_s
        {
            self.outcome = ContactOutcome::Contact {
                t,
                onset_t: self.run_start,
            };
        }
        Ok(self.outcome)
    }

    /// The descent ended at `t` (the leg reached its reach limit): `NoGround` unless
    /// contact was already found, whose outcome is kept.
    pub fn end_descent(&mut self, t: f64) -> Result<ContactOutcome> {
        check_finite("t", &[t])?;
        if self.outcome == ContactOutcome::Searching {
            self.outcome = ContactOutcome::NoGround { t };
        }
        Ok(self.outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detector(threshold: f64, persistence: usize, baseline: usize) -> ContactDetector {
        ContactDetector::new(ContactConfig {
            threshold,
            persistence,
            persistence_s: 0.0,
            baseline_samples: baseline,
            n_servos: 1,
        })
        .unwrap()
    }

    #[test]
    fn contact_fires_on_the_sample_completing_the_run() {
        let mut d = detector(5.0, 2, 0);
        let errors = [1.0, 6.0, 2.0, 6.0, 7.0, 8.0];
        let out: Vec<_> = errors
            .iter()
            .enumerate()
            .map(|(i, e)| d.push(i as f64, &[0.0], &[*e]).unwrap())
            .collect();
        assert!(out[..4].iter().all(|o| *o == ContactOutcome::Searching));
        let fired = ContactOutcome::Contact {
            t: 4.0,
            onset_t: 3.0,
        };
        assert_eq!(out[4], fired);
        assert_eq!(out[5], fired);
        assert_eq!(d.end_descent(9.0).unwrap(), fired);
    }

    #[test]
    fn baseline_is_subtracted_and_reset_forgets_it() {
        let mut d = detector(3.0, 1, 2);
        // baseline (4 + 6) / 2 = 5: an error of 7 is 2 over it, of 8.5 is 3.5
        for (t, e, want) in [(0.0, 4.0, true), (1.0, 6.0, true), (2.0, 7.0, true)] {
            assert_eq!(
                d.push(t, &[0.0], &[e]).unwrap() == ContactOutcome::Searching,
                want
            );
        }
        assert_eq!(d.baseline(), &[5.0]);
        assert!(matches!(
            d.push(3.0, &[10.0], &[18.5]).unwrap(),
            ContactOutcome::Contact { t, .. } if t == 3.0
        ));
        d.reset();
        assert_eq!(d.outcome(), ContactOutcome::Searching);
        assert_eq!(
            d.push(0.0, &[0.0], &[100.0]).unwrap(),
            ContactOutcome::Searching
        );
        assert_eq!(
            d.end_descent(0.5).unwrap(),
            ContactOutcome::NoGround { t: 0.5 }
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut d = detector(1.0, 1, 0);
        assert!(matches!(
            d.push(0.0, &[0.0, 1.0], &[0.0]),
            Err(Error::Shape { .. })
        ));
        assert!(matches!(
            d.push(f64::NAN, &[0.0], &[0.0]),
            Err(Error::NonFinite { .. })
        ));
        d.push(1.0, &[0.0], &[0.0]).unwrap();
        assert!(matches!(
            d.push(1.0, &[0.0], &[0.0]),
            Err(Error::NotIncreasing { .. })
        ));
        let bad = ContactConfig {
            threshold: 0.0,
            persistence: 1,
            persistence_s: 0.0,
            baseline_samples: 0,
            n_servos: 1,
        };
        assert!(matches!(
            ContactDetector::new(bad),
            Err(Error::Config { .. })
        ));
    }

    #[test]
    fn servo_counts_beyond_the_bound_are_config_errors_not_allocations() {
        let config = |n_servos| ContactConfig {
            threshold: 1.0,
            persistence: 1,
            persistence_s: 0.0,
            baseline_samples: 0,
            n_servos,
        };
        for n in [0, MAX_CONTACT_SERVOS + 1, 1_000_000_000_000, usize::MAX] {
            let err = ContactDetector::new(config(n)).unwrap_err();
            assert!(
                matches!(&err, Error::Config { field, .. } if field == "n_servos"),
                "{err}"
            );
            assert!(err.to_string().contains("between 1 and 100000"), "{err}");
        }
        let d = ContactDetector::new(config(MAX_CONTACT_SERVOS)).unwrap();
        assert_eq!(d.baseline().len(), MAX_CONTACT_SERVOS);
    }
}
