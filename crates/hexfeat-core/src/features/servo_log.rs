//! A validated servo recording: timestamps, goal and actual positions.

use crate::error::{check_finite, Error, Result};
use crate::features::pchip::check_increasing;

/// Timestamps and positions of `S` servos over `n` samples, stored column by column.
///
/// Built from row-major `(n, S)` arrays as NumPy hands them over. Timestamps are either
/// shared, shape `(n,)`, or one column per servo, shape `(n, S)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoLog {
    n_samples: usize,
    n_servos: usize,
    per_servo_times: bool,
    times: Vec<f64>,
    goal: Vec<f64>,
    actual: Vec<f64>,
}

/// `(n, S, per_servo_times)` of row-major timestamps `t` of shape `(n,)` or `(n, S)`
/// and positions `goal`, `actual` of shape `(n, S)`; an error names the argument whose
/// shape (or number of values) disagrees. With `servos`, `S` must be that (a stream's
/// model), else at least one. Shared by [`ServoLog::from_row_major`] and the streaming
/// classifier's chunks.
pub(crate) fn chunk_shape(
    (t, t_shape): (&[f64], &[usize]),
    (goal, goal_shape): (&[f64], &[usize]),
    (actual, actual_shape): (&[f64], &[usize]),
    servos: Option<usize>,
) -> Result<(usize, usize, bool)> {
    let (n, s) = match (goal_shape, servos) {
        (&[n, s], None) if s > 0 => (n, s),
        (&[n, s], Some(want)) if s == want => (n, s),
        (&[_, 0], None) => {
            return Err(Error::shape(
                "goal",
                "at least one servo column",
                "shape (n, 0)",
            ))
        }
        (other, None) => {
            return Err(Error::shape(
                "goal",
                "a 2-D array of shape (n_samples, n_servos)",
                format!("shape {}", shape_str(other)),
            ))
        }
        (other, Some(want)) => {
            return Err(Error::shape(
                "goal",
                format!("a 2-D array of shape (n, {want}) (the model's n_servos)"),
                format!("shape {}", shape_str(other)),
            ))
        }
    };
    if actual_shape != goal_shape {
        return Err(Error::shape(
            "actual",
            format!("shape {} (the shape of goal)", shape_str(goal_shape)),
            format!("shape {}", shape_str(actual_shape)),
        ));
    }
    let per_servo_times = match t_shape {
        &[tn] if tn == n => false,
        &[tn, ts] if tn == n && ts == s => true,
        other => {
            return Err(Error::shape(
                "t",
                format!(
                    "shape ({n},) or ({n}, {s}) to match goal {}",
                    shape_str(goal_shape)
                ),
                format!("shape {}", shape_str(other)),
            ))
        }
    };
    let sizes = [
        (t, "t", t_shape),
        (goal, "goal", goal_shape),
        (actual, "actual", actual_shape),
    ];
    for (data, arg, shape) in sizes {
        if data.len() != shape.iter().product::<usize>() {
            return Err(Error::shape(
                arg,
                format!("{} values", shape.iter().product::<usize>()),
                format!("{}", data.len()),
            ));
        }
    }
    Ok((n, s, per_servo_times))
}

pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Copy row-major `(n, s)` data into column-major order.
fn to_columns(data: &[f64], n: usize, s: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * s];
    for (i, row) in data.chunks_exact(s).enumerate() {
        for (j, &v) in row.iter().enumerate() {
            out[j * n + i] = v;
        }
    }
    out
}

impl ServoLog {
    /// Validate and store a recording.
    ///
    /// `t_shape` is `[n]` or `[n, S]`; `goal_shape` and `actual_shape` are `[n, S]`; the
    /// slices are row-major. Errors name the argument: shapes that disagree, fewer than
    /// two samples, non-finite values, timestamps not strictly increasing.
    pub fn from_row_major(
        t: &[f64],
        t_shape: &[usize],
        goal: &[f64],
        goal_shape: &[usize],
        actual: &[f64],
        actual_shape: &[usize],
    ) -> Result<Self> {
        let (n, s, per_servo_times) = chunk_shape(
            (t, t_shape),
            (goal, goal_shape),
            (actual, actual_shape),
            None,
        )?;
        if n < 2 {
            return Err(Error::TooFewSamples {
                arg: "t".into(),
                needed: 2,
                got: n,
            });
        }
        // Row-major like goal and actual, so the bindings can name the sample t[row, col].
        check_finite("t", t)?;
        check_finite("goal", goal)?;
        check_finite("actual", actual)?;
        let times = if per_servo_times {
            let cols = to_columns(t, n, s);
            for (j, col) in cols.chunks_exact(n).enumerate() {
                check_increasing("t", col, Some(j))?;
            }
            cols
        } else {
            check_increasing("t", t, None)?;
            t.to_vec()
        };
        Ok(ServoLog {
            n_samples: n,
            n_servos: s,
            per_servo_times,
            times,
            goal: to_columns(goal, n, s),
            actual: to_columns(actual, n, s),
        })
    }

    /// Number of samples `n`.
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// Number of servos `S`.
    pub fn n_servos(&self) -> usize {
        self.n_servos
    }

    /// Whether each servo has its own timestamps.
    pub fn per_servo_times(&self) -> bool {
        self.per_servo_times
    }

    /// Timestamps of servo `s`.
    pub fn times(&self, s: usize) -> &[f64] {
        if self.per_servo_times {
            &self.times[s * self.n_samples..(s + 1) * self.n_samples]
        } else {
            &self.times
        }
    }

    /// Goal positions of servo `s`.
    pub fn goal(&self, s: usize) -> &[f64] {
        &self.goal[s * self.n_samples..(s + 1) * self.n_samples]
    }

    /// Actual positions of servo `s`.
    pub fn actual(&self, s: usize) -> &[f64] {
        &self.actual[s * self.n_samples..(s + 1) * self.n_samples]
    }

    /// `(t_first, t_last)`: the latest first and the earliest last timestamp over servos.
    pub fn common_span(&self) -> (f64, f64) {
        let mut first = f64::NEG_INFINITY;
        let mut last = f64::INFINITY;
        for s in 0..self.n_servos {
            let t = self.times(s);
            first = first.max(t[0]);
            last = last.min(t[t.len() - 1]);
        }
        (first, last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_span() {
        let t = [0.0, 1.0, 0.5, 1.5, 1.0, 2.0];
        let g = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let log = ServoLog::from_row_major(&t, &[3, 2], &g, &[3, 2], &g, &[3, 2]).unwrap();
        assert_eq!(log.times(1), &[1.0, 1.5, 2.0]);
        assert_eq!(log.goal(0), &[1.0, 3.0, 5.0]);
        assert_eq!(log.common_span(), (1.0, 1.0));
    }

    #[test]
    fn errors_name_arguments() {
        let g = [1.0, 2.0, 3.0, 4.0];
        let e = ServoLog::from_row_major(&[0.0, 1.0], &[2], &g, &[2, 2], &g, &[2, 1]).unwrap_err();
        assert!(e.to_string().starts_with("actual"), "{e}");
        let e =
            ServoLog::from_row_major(&[0.0, 1.0, 2.0], &[3], &g, &[2, 2], &g, &[2, 2]).unwrap_err();
        assert!(e.to_string().starts_with("t:"), "{e}");
        let e = ServoLog::from_row_major(&[1.0, 1.0], &[2], &g, &[2, 2], &g, &[2, 2]).unwrap_err();
        assert!(matches!(e, Error::NotIncreasing { .. }));
        let bad = [1.0, f64::INFINITY, 3.0, 4.0];
        let e =
            ServoLog::from_row_major(&[0.0, 1.0], &[2], &g, &[2, 2], &bad, &[2, 2]).unwrap_err();
        assert!(matches!(e, Error::NonFinite { index: 1, .. }));
    }
}
