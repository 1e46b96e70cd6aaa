//! Online classification: servo samples pushed as they arrive, one result per window,
//! equal bit for bit to the offline path ([`WindowExtractor::recording`] and the
//! model's scores) on the same windows.
//!
//! ## The rule of exact equality
//!
//! Windows start where the offline path starts them: `t_m = t_first + m * hop`, with
//! `t_first` the latest first timestamp over the servos (the first pushed row), and
//! window `m` exists once `t_m + W <= t_last` (the earliest newest timestamp over the
//! servos). Like the offline path, the stream computes on the offsets `x - t_first`
//! and `m * hop` (never on a rounded `t_m`), so Unix timestamps give the features of
//! the same times shifted to start at 0. The features of a window depend on samples outside it only through the
//! PCHIP interpolant (the gait phase is found on the interpolated goal of the window's
//! own grid): on the grid `t_m + k / fs`, `k = 0..N`, the grid point `k` lies in the
//! interval `[x_i, x_{i+1})` and the cubic of that interval uses the slopes of knots
//! `i` and `i + 1`, which use their neighbours. So a window depends on the knots
//! `lo - 1 ..= hi + 2`, where `lo` holds the first grid point and `hi` the last, and
//! a window is computed once every servo has **two samples later than its last grid
//! point** `t_m + (N - 1) / fs` (and `t_m + W <= t_last`): later samples cannot change
//! it. The end of a recording uses PCHIP's one-sided end slope: [`StreamingClassifier::finish`]
//! computes the windows still waiting as the offline path does on the recording that
//! ends with the last pushed sample. Pushes followed by `finish` give the offline
//! windows, features and scores, bit for bit, in any chunking.
//!
//! ## Memory
//!
//! The buffer keeps the rows from knot `lo - 1` of the next window on: at most the
//! samples of one window span `W` plus four, in a ring whose capacity doubles when it
//! is full and never shrinks (so after the first window it stays put for a steady
//! sample rate). The rows buffered plus a chunk's rows must not exceed the stream's
//! row cap ([`MAX_BUFFERED_ROWS`] unless [`StreamingClassifier::set_max_rows`] lowers
//! it): such a chunk is refused before anything of it is ingested (split it, or, when
//! a servo's clock lags the others and keeps the windows waiting, fix the clock).
//!
//! ## Outcomes
//!
//! Refused chunks (an error, nothing of the chunk ingested): wrong shapes, a
//! non-finite timestamp, a timestamp not later than the previous one unless the whole
//! row repeats the previous row exactly (a duplicate: dropped and counted), a chunk
//! that would take the buffer past the row cap. Skipped
//! windows (a result with a [`SkipReason`]): see its variants.

use std::collections::VecDeque;
use std::fmt;

use crate::error::{check_finite, Error, Result};
use crate::features::servo_log::{chunk_shape, ServoLog};
use crate::features::window::{
    check_stream_hop, window_offset, window_origin, WindowExtractor, WindowScratch,
};
use crate::model::classifier::Classifier;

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

/// Settings of a stream besides the model and the features.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamOptions {
    /// Seconds between window starts.
    pub hop: f64,
    /// Longest interval between two samples a window may span (None: one window).
    pub max_gap: Option<f64>,
    pub smoothing: Option<Smoothing>,
    /// Return each window's feature vector with its result.
    pub keep_features: bool,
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

/// Rows `[t (1 or S), goal (S), actual (S)]` in a ring.
#[derive(Debug, Default)]
struct Rows {
    width: usize,
    data: Vec<f64>,
    cap: usize,
    head: usize,
    len: usize,
}

impl Rows {
    fn row(&self, i: usize) -> &[f64] {
        let r = (self.head + i) % self.cap;
        &self.data[r * self.width..(r + 1) * self.width]
    }

    fn push(&mut self, parts: [&[f64]; 3]) -> Result<()> {
        if self.len == self.cap {
            self.grow()?;
        }
        let r = (self.head + self.len) % self.cap;
        let w = self.width;
        let mut at = r * w;
        for p in parts {
            self.data[at..at + p.len()].copy_from_slice(p);
            at += p.len();
        }
        self.len += 1;
        Ok(())
    }

    fn grow(&mut self) -> Result<()> {
        // `push` refuses a chunk that would pass the row cap before ingesting it, so the
        // ring never needs more than the cap.
        let cap = (self.cap * 2).max(16);
        let mut data = Vec::new();
        data.try_reserve_exact(cap * self.width)
            .map_err(|_| Error::OutOfMemory {
                arg: "t".into(),
                what: format!("the stream buffer of {cap} samples"),
                bytes: (cap * self.width * 8) as u128,
            })?;
        for i in 0..self.len {
            data.extend_from_slice(self.row(i));
        }
        data.resize(cap * self.width, 0.0);
        self.data = data;
        self.cap = cap;
        self.head = 0;
        Ok(())
    }

    fn pop_front(&mut self) {
        self.head = (self.head + 1) % self.cap;
        self.len -= 1;
    }

    fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }
}

/// The interval `i` of `[x_i, x_{i+1})` holding grid point `q` of the window starting
/// `off` seconds after `t0`, as the window grid locates it (the last interval also
/// holds `x[n-1]`); `x.len() >= 2`.
fn interval(x: &[f64], t0: f64, off: f64, q: f64) -> usize {
    crate::features::pchip::interval_at(x, t0, off, q)
}

/// Samples pushed as they arrive, classified window by window (see the module docs).
pub struct StreamingClassifier {
    model: Box<dyn Classifier>,
    extractor: WindowExtractor,
    hop: f64,
    max_gap: f64,
    smoothing: Option<Smoothing>,
    keep_features: bool,
    n_servos: usize,
    window_s: f64,
    /// The last grid point relative to the window start, as the grid computes it.
    q_last: f64,
    per_servo: Option<bool>,
    rows: Rows,
    last: Vec<f64>,
    t_first: Option<f64>,
    next: usize,
    finished: bool,
    log: ServoLog,
    scratch: WindowScratch,
    features: Vec<f64>,
    smoother: Smoother,
    duplicates: u64,
    max_rows: usize,
}

impl fmt::Debug for StreamingClassifier {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("StreamingClassifier")
            .field("config", self.extractor.config())
            .field("hop", &self.hop)
            .field("max_gap", &self.max_gap)
            .field("smoothing", &self.smoothing)
            .field("buffered", &self.rows.len)
            .finish_non_exhaustive()
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl StreamingClassifier {
    /// A stream classifying the windows of `extractor`'s config with `model`, whose
    /// feature width must be the config's.
    pub fn new(
        model: Box<dyn Classifier>,
        extractor: WindowExtractor,
        options: StreamOptions,
    ) -> Result<Self> {
        let StreamOptions {
            hop,
            max_gap,
            smoothing,
            keep_features,
        } = options;
        let window_s = extractor.config().window_s();
        check_stream_hop(hop, window_s)?;
        let max_gap = max_gap.unwrap_or(window_s);
        if !(max_gap.is_finite() && max_gap > 0.0) {
            return Err(Error::config(
                "max_gap",
                max_gap,
                "must be a positive finite duration in seconds",
            ));
        }
        if let Some(Smoothing::Majority(k) | Smoothing::SumScores(k)) = smoothing {
            if k == 0 {
                return Err(Error::config(
                    "smoothing",
                    k,
                    "must smooth over at least 1 window",
                ));
            }
        }
        if model.n_features() != extractor.n_features() {
            return Err(Error::model(
                "model",
                format!(
                    "takes {} features, but its feature config gives {}",
                    model.n_features(),
                    extractor.n_features()
                ),
            ));
        }
        let config = extractor.config();
        let n_servos = config.n_servos;
        let n_grid = config.n_grid();
        let q_last = (n_grid - 1) as f64 / config.fs;
        let n_features = extractor.n_features();
        Ok(StreamingClassifier {
            model,
            hop,
            max_gap,
            smoothing,
            keep_features,
            n_servos,
            window_s,
            q_last,
            per_servo: None,
            rows: Rows::default(),
            last: Vec::new(),
            t_first: None,
            next: 0,
            finished: false,
            log: ServoLog::empty(n_servos, false),
            scratch: WindowScratch::default(),
            features: vec![0.0; n_features],
            smoother: Smoother::default(),
            duplicates: 0,
            max_rows: MAX_BUFFERED_ROWS,
            extractor,
        })
    }

    /// The row cap: most rows buffered while waiting for windows.
    pub fn max_rows(&self) -> usize {
        self.max_rows
    }

    /// Set the row cap (`MIN_ROW_CAP ..= MAX_BUFFERED_ROWS`; `Config` error on
    /// `max_rows` otherwise, or below the rows buffered now). A chunk that would take
    /// the buffer past it is refused whole.
    pub fn set_max_rows(&mut self, rows: usize) -> Result<()> {
        if !(MIN_ROW_CAP..=MAX_BUFFERED_ROWS).contains(&rows) || rows < self.rows.len {
            return Err(Error::config(
                "max_rows",
                rows,
                format!(
                    "must be between {} and {MAX_BUFFERED_ROWS} rows (and not below the {} buffered)",
                    MIN_ROW_CAP.max(self.rows.len),
                    self.rows.len
                ),
            ));
        }
        self.max_rows = rows;
        Ok(())
    }

    pub fn model(&self) -> &dyn Classifier {
        self.model.as_ref()
    }

    pub fn extractor(&self) -> &WindowExtractor {
        &self.extractor
    }

    pub fn hop(&self) -> f64 {
        self.hop
    }

    pub fn max_gap(&self) -> f64 {
        self.max_gap
    }

    pub fn smoothing(&self) -> Option<Smoothing> {
        self.smoothing
    }

    /// Rows buffered now.
    pub fn buffered_rows(&self) -> usize {
        self.rows.len
    }

    /// Rows the ring holds without growing.
    pub fn capacity_rows(&self) -> usize {
        self.rows.cap
    }

    /// Duplicate rows dropped since the last reset.
    pub fn duplicates(&self) -> u64 {
        self.duplicates
    }

    /// Start of the next window to come (None before the first sample).
    pub fn next_window_start(&self) -> Option<f64> {
        self.t_first.map(|t0| t0 + self.next as f64 * self.hop)
    }

    /// Forget every sample and result (the buffer's capacity is kept).
    pub fn reset(&mut self) {
        self.per_servo = None;
        self.rows.clear();
        self.last.clear();
        self.t_first = None;
        self.next = 0;
        self.finished = false;
        self.smoother.clear();
        self.duplicates = 0;
    }

    /// Push `n` rows: `t` of shape `(n,)` (shared) or `(n, S)` (per servo; the same
    /// for every chunk of a stream), `goal` and `actual` `(n, S)`, row-major. Returns
    /// the results completed by them, in window order. A refused chunk changes nothing.
    pub fn push(
        &mut self,
        t: &[f64],
        t_shape: &[usize],
        goal: &[f64],
        goal_shape: &[usize],
        actual: &[f64],
        actual_shape: &[usize],
    ) -> Result<Vec<WindowResult>> {
        if self.finished {
            return Err(Error::config(
                "push",
                "after finish()",
                "the stream has ended; call reset() to start a new one",
            ));
        }
        let s = self.n_servos;
        let (n, _, per) = chunk_shape(
            (t, t_shape),
            (goal, goal_shape),
            (actual, actual_shape),
            Some(s),
        )?;
        if let Some(p) = self.per_servo.filter(|&p| p != per) {
            let shape = |per: bool| if per { "(n, S)" } else { "(n,)" };
            let want = format!("timestamps of shape {} like the earlier chunks", shape(p));
            return Err(Error::shape(
                "t",
                format!("{want} of this stream (reset() to change)"),
                format!("shape {}", shape(per)),
            ));
        }
        let tw = if per { s } else { 1 };
        if n == 0 {
            return Ok(Vec::new());
        }
        check_finite("t", t)?;
        let n_dup = self.check_order(t, goal, actual, tw)?;
        // The cap is checked on the whole chunk before any of it is ingested: a chunk
        // refused half-way would leave some rows and windows behind.
        let n_new = n - n_dup;
        if self.rows.len + n_new > self.max_rows {
            return Err(Error::shape(
                "t",
                format!(
                    "at most {} samples buffered while waiting for windows (the buffered samples plus the chunk's; split the chunk, or check that no servo's clock lags the others)",
                    self.max_rows
                ),
                format!(
                    "{} buffered and {n_new} new samples; nothing of this chunk was ingested",
                    self.rows.len
                ),
            ));
        }
        // Ingest.
        if self.per_servo.is_none() {
            self.per_servo = Some(per);
            self.rows.width = tw + 2 * s;
            self.log = ServoLog::empty(s, per);
        }
        let mut out = Vec::new();
        for i in 0..n {
            let row = [
                &t[i * tw..(i + 1) * tw],
                &goal[i * s..(i + 1) * s],
                &actual[i * s..(i + 1) * s],
            ];
            if self.is_duplicate(row) {
                self.duplicates += 1;
                continue;
            }
            self.rows.push(row)?;
            self.last.clear();
            for p in row {
                self.last.extend_from_slice(p);
            }
            if self.t_first.is_none() {
                self.t_first = Some(row[0].iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)));
            }
            self.advance(&mut out, false)?;
        }
        Ok(out)
    }

    /// End of the recording: the windows still waiting, computed as the offline path
    /// computes them on the recording that ends with the last pushed sample. Pushing
    /// again needs a [`StreamingClassifier::reset`].
    pub fn finish(&mut self) -> Result<Vec<WindowResult>> {
        let mut out = Vec::new();
        if !self.finished {
            self.advance(&mut out, true)?;
            self.finished = true;
        }
        Ok(out)
    }

    /// Whether `row` repeats the last ingested row exactly.
    fn is_duplicate(&self, row: [&[f64]; 3]) -> bool {
        if self.last.is_empty() {
            return false;
        }
        let mut at = 0;
        row.iter().all(|p| {
            let same = same_bits(p, &self.last[at..at + p.len()]);
            at += p.len();
            same
        })
    }

    /// Every row later than the one before it (or an exact repeat of it); the number
    /// of exact repeats (the rows ingestion drops).
    fn check_order(&self, t: &[f64], goal: &[f64], actual: &[f64], tw: usize) -> Result<usize> {
        let s = self.n_servos;
        let n = t.len() / tw;
        let mut n_dup = 0;
        for i in 0..n {
            let cur_t = &t[i * tw..(i + 1) * tw];
            let (prev_t, prev_g, prev_a, from_chunk): (&[f64], &[f64], &[f64], bool) = if i > 0 {
                (
                    &t[(i - 1) * tw..i * tw],
                    &goal[(i - 1) * s..i * s],
                    &actual[(i - 1) * s..i * s],
                    true,
                )
            } else if !self.last.is_empty() {
                (
                    &self.last[..tw],
                    &self.last[tw..tw + s],
                    &self.last[tw + s..],
                    false,
                )
            } else {
                continue;
            };
            let Some(j) = (0..tw).find(|&j| cur_t[j] <= prev_t[j]) else {
                continue;
            };
            let duplicate = same_bits(cur_t, prev_t)
                && same_bits(&goal[i * s..(i + 1) * s], prev_g)
                && same_bits(&actual[i * s..(i + 1) * s], prev_a);
            if duplicate {
                n_dup += 1;
                continue;
            }
            let servo = if tw > 1 {
                format!(" (servo {j})")
            } else {
                String::new()
            };
            let prev = if from_chunk {
                "the row before"
            } else {
                "the last sample of the previous chunk"
            };
            return Err(Error::NotIncreasing {
                arg: "t".into(),
                index: i,
                prev: prev_t[j],
                next: cur_t[j],
                column: format!(
                    "{servo}, {prev}: a late, out-of-order or repeated-time sample (only exact duplicate rows are dropped); nothing of this chunk was ingested"
                ),
            });
        }
        Ok(n_dup)
    }

    fn row_t(&self, row: &[f64], s: usize) -> f64 {
        if self.per_servo == Some(true) {
            row[s]
        } else {
            row[0]
        }
    }

    /// The earliest timestamp of row `i` over the servos.
    fn row_t_min(&self, i: usize) -> f64 {
        let row = self.rows.row(i);
        (0..self.n_servos).fold(f64::INFINITY, |m, s| m.min(self.row_t(row, s)))
    }

    fn start(&self, t_first: f64, m: usize) -> f64 {
        t_first + m as f64 * self.hop
    }

    /// Start of window `m` relative to `t_ref` of [`window_origin`]: the grids and the
    /// window rule work on the timestamps as `x - t_ref` (exact for Unix times), as
    /// the offline path does.
    fn offset(&self, frac: f64, m: usize) -> f64 {
        window_offset(frac, m, self.hop)
    }

    /// Compute every window that is complete (or, `at_end`, that exists).
    fn advance(&mut self, out: &mut Vec<WindowResult>, at_end: bool) -> Result<()> {
        let Some(t_first) = self.t_first else {
            return Ok(());
        };
        let origin = window_origin(t_first);
        let (t_ref, frac) = origin;
        loop {
            let len = self.rows.len;
            if len < 2 {
                return Ok(());
            }
            let off = self.offset(frac, self.next);
            let t_last = self.row_t_min(len - 1);
            // `window_count`'s rule, on the same offsets
            if off + self.window_s > t_last - t_ref {
                return Ok(());
            }
            if !at_end {
                let row = self.rows.row(len - 2);
                let late = |s: usize| (self.row_t(row, s) - t_ref) - off > self.q_last;
                if !(0..self.n_servos).all(late) {
                    return Ok(());
                }
            }
            self.window(t_first, origin, out)?;
            self.drop_old(origin);
        }
    }

    /// Drop rows before knot `lo - 1` of the next window.
    fn drop_old(&mut self, (t_ref, frac): (f64, f64)) {
        let off = self.offset(frac, self.next);
        while self.rows.len > 3 {
            let row = self.rows.row(2);
            // the predicate of `interval` at the next window's first grid point
            if (0..self.n_servos).all(|s| (self.row_t(row, s) - t_ref) - off <= 0.0) {
                self.rows.pop_front();
            } else {
                break;
            }
        }
    }

    /// Fill the log with the buffered rows, column by column.
    fn fill_log(&mut self) {
        let n = self.rows.len;
        let s = self.n_servos;
        let tw = self.rows.width - 2 * s;
        let rows = &self.rows;
        let (times, goal, actual) = self.log.refill(n);
        for j in 0..tw {
            times.extend((0..n).map(|r| rows.row(r)[j]));
        }
        for j in 0..s {
            goal.extend((0..n).map(|r| rows.row(r)[tw + j]));
        }
        for j in 0..s {
            actual.extend((0..n).map(|r| rows.row(r)[tw + s + j]));
        }
    }

    /// The reason to skip the window `off` seconds after `t_ref`, if any; a gap also
    /// gives the time of the sample after its end (windows starting before it all span
    /// the gap).
    fn check_window(&self, t_ref: f64, off: f64) -> Option<(SkipReason, Option<f64>)> {
        let log = &self.log;
        let n = log.n_samples();
        let range = |s: usize| {
            let x = log.times(s);
            let lo = interval(x, t_ref, off, 0.0);
            let hi = interval(x, t_ref, off, self.q_last);
            (lo, hi, lo.saturating_sub(1), (hi + 2).min(n - 1))
        };
        for s in 0..self.n_servos {
            let x = log.times(s);
            let (_, _, a, b) = range(s);
            if let Some(k) = (a..b).find(|&k| x[k + 1] - x[k] > self.max_gap) {
                let after = x.get(k + 2).copied();
                return Some((
                    SkipReason::Gap {
                        servo: s,
                        from: x[k],
                        to: x[k + 1],
                    },
                    after,
                ));
            }
        }
        for s in 0..self.n_servos {
            let (x, g, act) = (log.times(s), log.goal(s), log.actual(s));
            let (_, _, a, b) = range(s);
            if let Some(k) = (a..=b).find(|&k| !(g[k].is_finite() && act[k].is_finite())) {
                return Some((SkipReason::NonFinite { servo: s, t: x[k] }, None));
            }
        }
        for s in 0..self.n_servos {
            let act = log.actual(s);
            let (lo, hi, _, _) = range(s);
            let own = &act[lo..=(hi + 1).min(n - 1)];
            if own.iter().all(|v| v.to_bits() == own[0].to_bits()) {
                return Some((SkipReason::Stalled { servo: s }, None));
            }
        }
        None
    }

    /// Compute window `self.next` (at `t_first + m hop`, computed on the offsets of
    /// `origin`, [`window_origin`]) and advance past it.
    fn window(
        &mut self,
        t_first: f64,
        (t_ref, frac): (f64, f64),
        out: &mut Vec<WindowResult>,
    ) -> Result<()> {
        let m = self.next;
        let t_m = self.start(t_first, m);
        let off = self.offset(frac, m);
        self.fill_log();
        if let Some((reason, after_gap)) = self.check_window(t_ref, off) {
            let mut end = m + 1;
            if let Some(after) = after_gap {
                // Windows starting before the sample after the gap all span it.
                // Reported at once: they span the gap whatever samples come later.
                let skip = |k: usize| self.offset(frac, k) < after - t_ref;
                let mut step = 1;
                while skip(end + step - 1) {
                    end += step;
                    step *= 2;
                }
                // skip(end - 1) holds; find the first k in end..end+step-1 where it fails.
                let (mut lo, mut hi) = (end, end + step - 1);
                while lo < hi {
                    let mid = lo + (hi - lo) / 2;
                    if skip(mid) {
                        lo = mid + 1;
                    } else {
                        hi = mid;
                    }
                }
                end = lo;
            }
            out.push(WindowResult {
                index: m,
                n_windows: end - m,
                t_start: t_m,
                t_end: self.start(t_first, end - 1) + self.window_s,
                outcome: Outcome::Skipped(reason),
                features: None,
            });
            self.next = end;
            return Ok(());
        }
        self.next = m + 1;
        let computed = self
            .extractor
            .window_into_at(&self.log, t_ref, off, &mut self.scratch, &mut self.features)
            .and_then(|()| self.model.scores(&self.features));
        let outcome = match computed {
            Ok(scores) => {
                let class = self.model.choose(&scores);
                let smoothed = self.smooth(class, &scores);
                Outcome::Classified {
                    class,
                    scores,
                    smoothed,
                }
            }
            Err(e @ (Error::NoGaitCycle { .. } | Error::EmptyPhaseBin { .. })) => {
                Outcome::Skipped(SkipReason::Phase(e.to_string()))
            }
            Err(e @ (Error::NonFiniteOutput { .. } | Error::Model { .. })) => {
                Outcome::Skipped(SkipReason::Overflow(e.to_string()))
            }
            Err(e) => return Err(e),
        };
        let features = match (&outcome, self.keep_features) {
            (Outcome::Classified { .. }, true) => Some(self.features.clone()),
            _ => None,
        };
        out.push(WindowResult {
            index: m,
            n_windows: 1,
            t_start: t_m,
            t_end: t_m + self.window_s,
            outcome,
            features,
        });
        Ok(())
    }

    /// The class after smoothing, with this window's result added to the history.
    fn smooth(&mut self, class: usize, scores: &[f64]) -> usize {
        let model = self.model.as_ref();
        self.smoother
            .smooth(self.smoothing, class, scores, |s| model.choose(s))
    }
}

pub mod channels;
pub mod fusion;

#[cfg(test)]
mod tests;
