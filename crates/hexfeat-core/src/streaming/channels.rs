//! The multi-channel stream: samples of several sensors pushed as they arrive (any
//! chunk size, sensors in any order, one sensor or several per push), a result for
//! every window of the window rule, equal bit for bit to the offline path
//! (`FeatureSet.transform_recording`, or `cut_windows` + the feature set + the model;
//! [`crate::features::window_rule`]).
//!
//! ## The rule of exact equality
//!
//! One window rule for every feature set (docs/architecture.md "The window rule"):
//! `t0` is the latest first timestamp over the sensors (known once every sensor has
//! sent a sample); window `m` starts at `t_m = t0 + m·hop`, exists once `t_m + W <=
//! t_last` (every sensor has a sample that late), and is its own grid `t_m + k / rate`,
//! `k = 0 .. N`, `N` = [`crate::features::config::grid_points`], interpolated on the
//! offsets `t - t_ref` of [`grid_origin`]. A PCHIP value on interval `[x_i, x_{i+1})`
//! depends on the knots `i - 1 ..= i + 2`, so a window is computed once every sensor
//! has **two samples later than its last grid point**; [`ChannelStream::finish`]
//! computes the windows that exist over the samples pushed, where the offline path uses
//! PCHIP's end slopes. A servo log streams through this engine as sensors `goal` and
//! `actual` (the servo face, `streaming::servo`).
//!
//! ## The gap rule
//!
//! One rule for sensors pushed one by one and servo rows: a window is skipped with
//! reason `gap` when two consecutive samples of a sensor that it depends on (the knots
//! `lo - 1 ..= hi + 2`) are more than `max_gap` apart. The first such sensor (in the
//! sensors' order) and its first such interval `x_k .. x_{k+1}` give the result, and
//! it stands for every window from this one that starts before `x_{k+2}`, the second
//! sample after the gap (those windows all depend on the gap), when `x_{k+2}` is one of
//! the samples the window had to wait for: every sensor's samples up to two after its
//! last grid point and one at or after `t_m + W` (for servo rows, the rows holding
//! them, as a row carries every sensor); otherwise, and always when `x_{k+2}` has not
//! come, it stands for this window alone. At [`ChannelStream::finish`] every sample
//! pushed counts. So a result never depends on how the samples were chunked or
//! interleaved.
//!
//! ## Memory
//!
//! Each sensor keeps its samples from one before the interval holding the next
//! window's first grid point on: about one window per sensor. While a sensor is silent
//! (or has not started) no window completes and the others' samples wait: each sensor
//! holds at most `max_rows` samples ([`DEFAULT_MAX_ROWS`]), and a chunk that would take
//! its sensor past that is refused whole, naming the sensors the windows wait for.
//!
//! ## Outcomes
//!
//! Refused chunks (an error, the stream unchanged): an unknown sensor, a wrong shape,
//! a non-finite value, a sample not later than its sensor's last one (other than an
//! exact duplicate of it, dropped and counted), more samples than `max_rows`. Skipped
//! windows: `gap` (two samples of a sensor the window depends on more than `max_gap`
//! apart; one result for every window over the gap), `phase` (an empty phase bin, or a
//! reference without a minimum), `overflow` (finite samples whose interpolant,
//! features or scores are not finite); later windows are computed as usual.

use std::fmt;

use crate::error::{Error, Refusal, Result};
use crate::features::config::{grid_points, MAX_GRID};
use crate::features::featureset::{FeatureScratch, FeatureSetSpec};
use crate::features::pchip::{Hermite, Located};
use crate::features::window::{window_offset as rule_offset, window_origin, MAX_WINDOWS};
use crate::model::classifier::Classifier;
use crate::streaming::{
    Outcome, SkipReason, Smoother, Smoothing, WindowResult, MAX_BUFFERED_ROWS, MIN_ROW_CAP,
};

/// Samples one sensor may hold while windows wait: 2^22, 70 minutes of a 1 kHz sensor.
pub const DEFAULT_MAX_ROWS: usize = 1 << 22;

/// `(t_ref, frac)`: the origin the grid is interpolated from, `t0 = t_ref + frac` with
/// `t_ref` the whole seconds of `t0`; the grid `t0 + k / rate` is computed as `frac + k
/// / rate` on the offsets `t - t_ref`, as the offline resampling computes it
/// ([`crate::features::resample`], [`crate::features::window::window_origin`]): exact for Unix times.
#[inline]
pub fn grid_origin(t0: f64) -> (f64, f64) {
    window_origin(t0)
}

/// One sensor of a stream: its name and channel names.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    pub name: String,
    pub channels: Vec<String>,
}

/// Settings of a multi-channel stream besides the model and the feature set.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelStreamOptions {
    /// Window length, seconds.
    pub window_s: f64,
    /// Seconds between window starts.
    pub hop: f64,
    /// Longest interval between two samples of a sensor a window may span (None: one
    /// window).
    pub max_gap: Option<f64>,
    pub smoothing: Option<Smoothing>,
    /// Return each window's feature vector with its result.
    pub keep_features: bool,
    /// Most samples one sensor holds while windows wait (4 ..= [`MAX_BUFFERED_ROWS`]).
    pub max_rows: usize,
}

/// The state a push or finish may change (see [`ChannelStream::restore`]): each
/// changed sensor's `(index, rows, first)`.
#[derive(Debug, Clone)]
struct Saved {
    sensors: Vec<(usize, usize, Option<f64>)>,
    t0: Option<f64>,
    next: usize,
    duplicates: u64,
    seen: Vec<usize>,
}

/// One sensor's samples still needed: times `t` and row-major `x` (`t.len() × c`);
/// `base` counts the samples dropped before `t[0]`.
#[derive(Debug, Default, Clone)]
pub(super) struct Buffer {
    pub(super) c: usize,
    pub(super) t: Vec<f64>,
    pub(super) x: Vec<f64>,
    first: Option<f64>,
    pub(super) base: usize,
}

impl Buffer {
    fn len(&self) -> usize {
        self.t.len()
    }

    /// Samples with `t - t_ref <= q` (the interval rule of the interpolant on the
    /// offsets at grid point `q`).
    fn upto(&self, t_ref: f64, q: f64) -> usize {
        self.t.partition_point(|&v| v - t_ref <= q)
    }

    fn after(&self, t_ref: f64, q: f64) -> usize {
        self.len() - self.upto(t_ref, q)
    }

    /// Forget the samples no window from grid point `q` on depends on (keep one sample
    /// before the interval holding `q`).
    fn drop_before(&mut self, t_ref: f64, q: f64) {
        let j = self.upto(t_ref, q).saturating_sub(2);
        if j > 0 {
            self.t.drain(..j);
            self.x.drain(..j * self.c);
            self.base += j;
        }
    }
}

/// Buffers of one window's computation.
#[derive(Debug, Default)]
struct WindowScratch {
    rel: Vec<f64>,
    column: Vec<f64>,
    values: Vec<f64>,
    located: Located,
    hermite: Hermite,
    window: Vec<f64>,
    features: Vec<f64>,
    feature: FeatureScratch,
    /// The servo rows' path (`channels/window.rs`, `servo_interpolate`).
    column_actual: Vec<f64>,
    hermite_actual: Hermite,
    error: Vec<f64>,
    gait_goal: Vec<f64>,
    servo: crate::features::window::WindowScratch,
}

/// Servo `s`'s goal and actual channels of a servo-error block: `(sensor, column)` of
/// each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct ServoChannels {
    pub(super) goal: (usize, usize),
    pub(super) actual: (usize, usize),
}

/// Samples of several sensors pushed as they arrive, classified window by window with
/// any feature-set model (see the module docs).
pub struct ChannelStream {
    model: Box<dyn Classifier>,
    spec: FeatureSetSpec,
    sensors: Vec<SensorSpec>,
    rate: f64,
    window_s: f64,
    hop: f64,
    n: usize,
    max_gap: f64,
    max_rows: usize,
    smoothing: Option<Smoothing>,
    keep_features: bool,
    buffers: Vec<Buffer>,
    t0: Option<f64>,
    next: usize,
    finished: bool,
    duplicates: u64,
    smoother: Smoother,
    scratch: WindowScratch,
    /// The servos of the set's (first) servo-error block: the `stalled` rule.
    pub(super) servos: Vec<ServoChannels>,
    /// Rows pushed whole by the servo face (`streaming::servo`): the servo rule
    /// `non_finite`, the gap reason named by servo, and rows as the unit of `seen`.
    pub(super) servo_rows: bool,
    /// Per sensor, the samples (counted from the stream's start) the last computed
    /// window had to wait for: the gap rule's samples that had come.
    pub(super) seen: Vec<usize>,
}

impl fmt::Debug for ChannelStream {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ChannelStream")
            .field("sensors", &self.sensors)
            .field("rate", &self.rate)
            .field("window_s", &self.window_s)
            .field("hop", &self.hop)
            .field("max_gap", &self.max_gap)
            .field("smoothing", &self.smoothing)
            .finish_non_exhaustive()
    }
}

fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::config(
            field,
            v,
            "must be a positive finite duration in seconds",
        ))
    }
}

impl ChannelStream {
    /// A stream classifying the windows of `spec` over `sensors` (their channels in
    /// order are the spec's channels) with `model`, whose feature width must be the
    /// spec's. The grid rate is the spec's.
    pub fn new(
        model: Box<dyn Classifier>,
        spec: FeatureSetSpec,
        sensors: Vec<SensorSpec>,
        options: ChannelStreamOptions,
    ) -> Result<Self> {
        let ChannelStreamOptions {
            window_s,
            hop,
            max_gap,
            smoothing,
            keep_features,
            max_rows,
        } = options;
        let window_s = positive("window_s", window_s)?;
        let hop = positive("hop_s", hop)?;
        if window_s / hop >= MAX_WINDOWS as f64 {
            return Err(Error::config(
                "hop_s",
                hop,
                format!(
                    "gives more than {MAX_WINDOWS} windows per window of {window_s} s (at least {} s)",
                    window_s / MAX_WINDOWS as f64
                ),
            ));
        }
        let max_gap = positive("max_gap", max_gap.unwrap_or(window_s))?;
        if let Some(Smoothing::Majority(k) | Smoothing::SumScores(k)) = smoothing {
            if k == 0 {
                return Err(Error::config(
                    "smoothing",
                    k,
                    "must smooth over at least 1 window",
                ));
            }
        }
        if !(4..=MAX_BUFFERED_ROWS).contains(&max_rows) {
            return Err(Error::config(
                "max_rows",
                max_rows,
                format!("expected an integer from 4 to {MAX_BUFFERED_ROWS} (samples per sensor)"),
            ));
        }
        if sensors.is_empty() {
            return Err(Error::refused(
                Refusal::Input,
                "sensors",
                "expected one or more sensors",
            ));
        }
        for (i, s) in sensors.iter().enumerate() {
            if s.channels.is_empty() {
                return Err(Error::refused(
                    Refusal::Shape,
                    format!("sensors[{i}]"),
                    format!("sensor {:?} has no channel", s.name),
                ));
            }
            if sensors[..i].iter().any(|o| o.name == s.name) {
                return Err(Error::refused(
                    Refusal::Input,
                    "sensors",
                    format!("duplicate sensor name {:?}", s.name),
                ));
            }
        }
        let n_channels: usize = sensors.iter().map(|s| s.channels.len()).sum();
        if n_channels != spec.n_channels() {
            return Err(Error::shape(
                "sensors",
                format!("the {} channels of the feature set", spec.n_channels()),
                format!("{n_channels} channels"),
            ));
        }
        if model.n_features() != spec.n_features() {
            return Err(Error::model(
                "model",
                format!(
                    "takes {} features, but its feature set gives {}",
                    model.n_features(),
                    spec.n_features()
                ),
            ));
        }
        let rate = spec.rate_hz();
        let servos = servo_layout(&spec, &sensors);
        let n_f = grid_points(window_s, rate);
        if n_f.is_nan() || n_f < 2.0 {
            return Err(Error::config(
                "window_s",
                window_s,
                format!("is fewer than 2 samples at {rate} Hz"),
            ));
        }
        if n_f > MAX_GRID as f64 {
            return Err(Error::config(
                "window_s",
                window_s,
                format!("gives more than {MAX_GRID} grid samples at {rate} Hz"),
            ));
        }
        let n = n_f as usize;
        spec.check_window(n)?;
        let buffers: Vec<Buffer> = sensors
            .iter()
            .map(|s| Buffer {
                c: s.channels.len(),
                ..Buffer::default()
            })
            .collect();
        let n_features = spec.n_features();
        Ok(ChannelStream {
            servos,
            servo_rows: false,
            seen: vec![0; buffers.len()],
            model,
            spec,
            sensors,
            rate,
            window_s,
            hop,
            n,
            max_gap,
            max_rows,
            smoothing,
            keep_features,
            buffers,
            t0: None,
            next: 0,
            finished: false,
            duplicates: 0,
            smoother: Smoother::default(),
            scratch: WindowScratch {
                features: vec![0.0; n_features],
                ..WindowScratch::default()
            },
        })
    }

    pub fn model(&self) -> &dyn Classifier {
        self.model.as_ref()
    }

    pub fn spec(&self) -> &FeatureSetSpec {
        &self.spec
    }

    pub fn sensors(&self) -> &[SensorSpec] {
        &self.sensors
    }

    pub fn rate_hz(&self) -> f64 {
        self.rate
    }

    pub fn window_s(&self) -> f64 {
        self.window_s
    }

    pub fn hop(&self) -> f64 {
        self.hop
    }

    pub fn max_gap(&self) -> f64 {
        self.max_gap
    }

    pub fn max_rows(&self) -> usize {
        self.max_rows
    }

    /// Set the cap of samples per sensor (`4 ..= MAX_BUFFERED_ROWS`, and not below the
    /// samples a sensor holds now; a `Config` error on `max_rows` otherwise).
    pub fn set_max_rows(&mut self, rows: usize) -> Result<()> {
        let held = self.buffers.iter().map(Buffer::len).max().unwrap_or(0);
        if !(MIN_ROW_CAP..=MAX_BUFFERED_ROWS).contains(&rows) || rows < held {
            return Err(Error::config(
                "max_rows",
                rows,
                format!(
                    "must be between {} and {MAX_BUFFERED_ROWS} rows (and not below the {held} buffered)",
                    MIN_ROW_CAP.max(held)
                ),
            ));
        }
        self.max_rows = rows;
        Ok(())
    }

    /// Whether [`ChannelStream::finish`] ended the stream (pushing needs a reset).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The most samples one sensor holds now.
    pub fn held_rows(&self) -> usize {
        self.buffers.iter().map(Buffer::len).max().unwrap_or(0)
    }

    /// Replace the sensors and the feature set (the same model and window) of a stream
    /// that holds no sample, for rows pushed whole ([`ChannelStream::push_rows`]).
    pub(crate) fn relayout(
        &mut self,
        spec: FeatureSetSpec,
        sensors: Vec<SensorSpec>,
        servo_rows: bool,
    ) -> Result<()> {
        let n_channels: usize = sensors.iter().map(|s| s.channels.len()).sum();
        if n_channels != spec.n_channels() || spec.n_features() != self.spec.n_features() {
            return Err(Error::shape(
                "sensors",
                format!("the {} channels of the feature set", spec.n_channels()),
                format!("{n_channels} channels"),
            ));
        }
        spec.check_window(self.n)?;
        let servos = servo_layout(&spec, &sensors);
        self.buffers = sensors
            .iter()
            .map(|s| Buffer {
                c: s.channels.len(),
                ..Buffer::default()
            })
            .collect();
        self.seen = vec![0; self.buffers.len()];
        self.servos = servos;
        self.servo_rows = servo_rows;
        self.spec = spec;
        self.sensors = sensors;
        self.reset();
        Ok(())
    }

    pub fn smoothing(&self) -> Option<Smoothing> {
        self.smoothing
    }

    /// Grid samples per window.
    pub fn window_samples(&self) -> usize {
        self.n
    }

    /// Exact duplicate rows dropped since the last reset.
    pub fn duplicates(&self) -> u64 {
        self.duplicates
    }

    /// Samples held now, per sensor (in the sensors' order).
    pub fn buffered_rows(&self) -> Vec<usize> {
        self.buffers.iter().map(Buffer::len).collect()
    }

    /// Samples each sensor's buffer holds without growing.
    pub fn capacity_rows(&self) -> Vec<usize> {
        self.buffers.iter().map(|b| b.t.capacity()).collect()
    }

    /// Start time of the next window (None until every sensor has sent a sample).
    pub fn next_window_start(&self) -> Option<f64> {
        self.t0.map(|t0| self.start_time(t0, self.next))
    }

    /// Start time of window `m`: `t0 + m·hop`.
    fn start_time(&self, t0: f64, m: usize) -> f64 {
        t0 + m as f64 * self.hop
    }

    /// Window `m`'s first grid point on the offsets `t - t_ref` ([`grid_origin`]).
    fn first_q(&self, t0: f64, m: usize) -> f64 {
        let (_, frac) = grid_origin(t0);
        rule_offset(frac, m, self.hop)
    }

    /// The index of the sensor called `name`.
    pub fn sensor_index(&self, name: &str) -> Result<usize> {
        self.sensors
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| {
                let names: Vec<String> = self
                    .sensors
                    .iter()
                    .map(|s| format!("'{}'", s.name))
                    .collect();
                Error::refused(
                    Refusal::Input,
                    "sensor",
                    format!("unknown sensor '{name}' (sensors: [{}])", names.join(", ")),
                )
            })
    }

    /// Forget every sample and result.
    pub fn reset(&mut self) {
        for b in &mut self.buffers {
            b.t.clear();
            b.x.clear();
            b.first = None;
            b.base = 0;
        }
        self.seen.iter_mut().for_each(|s| *s = 0);
        self.t0 = None;
        self.next = 0;
        self.finished = false;
        self.smoother.clear();
        self.duplicates = 0;
    }

    /// End of the recording: the windows still waiting, computed as the offline path
    /// computes them on the recording that ends with the last pushed samples. Pushing
    /// again needs a [`ChannelStream::reset`].
    pub fn finish(&mut self) -> Result<Vec<WindowResult>> {
        let mut out = Vec::new();
        if !self.finished {
            let saved = self.save(std::iter::empty());
            let mut history = None;
            if let Err(e) = self.advance(&mut out, true, &mut history) {
                self.restore(saved, history);
                return Err(e);
            }
            self.trim();
            self.finished = true;
        }
        Ok(out)
    }

    /// Compute every window that is complete (or, `at_end`, that exists; see
    /// `channels/rule.rs`). `history` receives the smoothing history before the first
    /// window computed, to undo the call; samples are not dropped here
    /// ([`ChannelStream::trim`]).
    fn advance(
        &mut self,
        out: &mut Vec<WindowResult>,
        at_end: bool,
        history: &mut Option<Smoother>,
    ) -> Result<()> {
        if self.buffers.iter().any(|b| b.first.is_none()) {
            return Ok(());
        }
        let t0 = match self.t0 {
            Some(t0) => t0,
            None => {
                let t0 = self
                    .buffers
                    .iter()
                    .filter_map(|b| b.first)
                    .fold(f64::NEG_INFINITY, f64::max);
                self.t0 = Some(t0);
                t0
            }
        };
        self.advance_rule(t0, out, at_end, history)
    }

    /// Compute window `self.next`, push its result and move past it (past every window
    /// a gap result stands for); the smoothing history before the first window of a
    /// call goes to `history`, to undo the call.
    fn emit(
        &mut self,
        t0: f64,
        out: &mut Vec<WindowResult>,
        history: &mut Option<Smoother>,
    ) -> Result<()> {
        if history.is_none() && self.smoothing.is_some() {
            *history = Some(self.smoother.clone());
        }
        let r = self.window(t0)?;
        self.next += r.n_windows;
        out.push(r);
        Ok(())
    }

    pub(super) fn skipped(
        &self,
        t0: f64,
        m: usize,
        count: usize,
        t_start: f64,
        reason: SkipReason,
    ) -> WindowResult {
        let t_last = self.start_time(t0, m + count - 1);
        WindowResult {
            index: m,
            n_windows: count,
            t_start,
            t_end: t_last + self.window_s,
            outcome: Outcome::Skipped(reason),
            features: None,
        }
    }
}

mod push;
pub use push::SensorChunk;
use rule::servo_layout;
mod rule;
#[cfg(test)]
mod tests;
mod window;
