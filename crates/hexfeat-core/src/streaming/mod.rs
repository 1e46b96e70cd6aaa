//! Online classification: samples pushed as they arrive, one result per window, equal
//! bit for bit to the offline path on the same windows. One engine,
//! [`channels::ChannelStream`] (any feature set over named sensors; a set with a
//! servo-error block by the window rule); [`StreamingClassifier`] is its servo face
//! (rows `(t, goal, actual)` as sensors `goal` and `actual`, `streaming/servo.rs`);
//! [`fusion`] the stage after it (probabilities, the unknown rule, the Bayes filter).
//! This module holds what they share: the results, the skip reasons, the smoothing.

use std::collections::VecDeque;
use std::fmt;

/// Most rows the buffer holds while waiting for a window (e.g. a servo whose clock
/// lags the others keeps `t_last` back): 16.7 M rows, the default row cap.
pub const MAX_BUFFERED_ROWS: usize = 1 << 24;

/// The smallest row cap [`StreamingClassifier::set_max_rows`] takes.
pub const MIN_ROW_CAP: usize = 4;

/// Smoothing of the class over the last `k` classified windows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Smoothing {
    /// The class most of the last `k` windows chose; a tie goes to the tied class
    /// chosen most recently.
    Majority(usize),
    /// The model's choice from the sum of the last `k` windows' scores (added oldest
    /// first).
    SumScores(usize),
}

/// Why a window was skipped instead of classified.
#[derive(Debug, Clone, PartialEq)]
pub enum SkipReason {
    /// The gait phase could not be found (no gait cycle, an empty phase bin): the robot
    /// stands still or stumbles. The offline path with `PhaseErrors::Skip` leaves the
    /// same windows out.
    Phase(String),
    /// Two consecutive samples of `servo` the window depends on are more than the
    /// stream's `max_gap` apart (default: one window). One result stands for all
    /// `n_windows` consecutive windows across the gap, reported as soon as the two
    /// samples after the gap have arrived (some of them may end later than the
    /// newest sample then).
    Gap { servo: usize, from: f64, to: f64 },
    /// A goal or actual reading of `servo` at time `t` that the window depends on is
    /// NaN or infinite.
    NonFinite { servo: usize, t: f64 },
    /// The actual position of `servo` is the same number at every sample of the
    /// window: a frozen sensor or a servo that no longer answers.
    Stalled { servo: usize },
    /// Finite readings whose features or scores overflow double precision.
    Overflow(String),
    /// Two consecutive samples of the multi-channel stream's `sensor` that the window
    /// depends on are more than `max_gap` apart (see [`SkipReason::Gap`]).
    SensorGap {
        sensor: String,
        from: f64,
        to: f64,
        max_gap: f64,
    },
}

impl SkipReason {
    /// A short name of the reason: `phase`, `gap`, `non_finite`, `stalled`, `overflow`.
    pub fn kind(&self) -> &'static str {
        match self {
            SkipReason::Phase(_) => "phase",
            SkipReason::Gap { .. } | SkipReason::SensorGap { .. } => "gap",
            SkipReason::NonFinite { .. } => "non_finite",
            SkipReason::Stalled { .. } => "stalled",
            SkipReason::Overflow(_) => "overflow",
        }
    }
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SkipReason::Phase(m) | SkipReason::Overflow(m) => write!(f, "{m}"),
            SkipReason::Gap { servo, from, to } => write!(
                f,
                "servo {servo} has no samples between t = {from} s and t = {to} s ({} s)",
                to - from
            ),
            SkipReason::NonFinite { servo, t } => {
                write!(f, "servo {servo} has a non-finite reading at t = {t} s")
            }
            SkipReason::SensorGap {
                sensor,
                from,
                to,
                max_gap,
            } => write!(
                f,
                "sensor '{sensor}': {:.3} s between two samples (max_gap {max_gap:?} s, from t = {from} s to t = {to} s)",
                to - from
            ),
            SkipReason::Stalled { servo } => write!(
                f,
                "the actual position of servo {servo} does not change over the window"
            ),
        }
    }
}

/// What became of a window.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// `class` is the window's own choice from `scores`; `smoothed` the class after
    /// smoothing (equal to `class` without smoothing).
    Classified {
        class: usize,
        scores: Vec<f64>,
        smoothed: usize,
    },
    Skipped(SkipReason),
}

/// One result: a window (or, for a gap, `n_windows` consecutive skipped windows).
#[derive(Debug, Clone, PartialEq)]
pub struct WindowResult {
    /// Index `m` of the (first) window: it starts at `t_first + m * hop`.
    pub index: usize,
    pub n_windows: usize,
    /// Start of the (first) window, seconds.
    pub t_start: f64,
    /// End of the (last) window, `t_start + W` for one window.
    pub t_end: f64,
    pub outcome: Outcome,
    /// The feature vector, when the stream keeps features.
    pub features: Option<Vec<f64>>,
}

/// The smoothing of a stream's classes over its last classified windows (shared by
/// the servo and the multi-channel streams).
#[derive(Debug, Default, Clone)]
pub(crate) struct Smoother {
    history: VecDeque<(usize, Vec<f64>)>,
    sum: Vec<f64>,
}

impl Smoother {
    pub(crate) fn clear(&mut self) {
        self.history.clear();
    }

    /// The class after smoothing, with this window's `class` and `scores` added to the
    /// history (`choose`: the model's class of a row of scores).
    pub(crate) fn smooth(
        &mut self,
        smoothing: Option<Smoothing>,
        class: usize,
        scores: &[f64],
        choose: impl Fn(&[f64]) -> usize,
    ) -> usize {
        let k = match smoothing {
            None => return class,
            Some(Smoothing::Majority(k) | Smoothing::SumScores(k)) => k,
        };
        let mut slot = if self.history.len() >= k {
            self.history.pop_front().map(|(_, v)| v).unwrap_or_default()
        } else {
            Vec::new()
        };
        slot.clear();
        slot.extend_from_slice(scores);
        self.history.push_back((class, slot));
        match smoothing {
            Some(Smoothing::SumScores(_)) => {
                self.sum.clear();
                self.sum.resize(scores.len(), 0.0);
                for (_, v) in &self.history {
                    for (a, b) in self.sum.iter_mut().zip(v) {
                        *a += b;
                    }
                }
                choose(&self.sum)
            }
            _ => {
                let count = |c: usize| self.history.iter().filter(|(h, _)| *h == c).count();
                let best = self
                    .history
                    .iter()
                    .map(|(c, _)| count(*c))
                    .max()
                    .unwrap_or(0);
                // Newest first: the tied class chosen most recently.
                self.history
                    .iter()
                    .rev()
                    .map(|(c, _)| *c)
                    .find(|&c| count(c) == best)
                    .unwrap_or(class)
            }
        }
    }
}

pub mod channels;
pub mod fusion;
mod servo;

pub use servo::{StreamOptions, StreamingClassifier};

#[cfg(test)]
mod tests;
