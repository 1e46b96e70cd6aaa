//! The multi-channel stream: samples of several sensors pushed as they arrive (any
//! chunk size, sensors in any order), a result for every window of the common grid,
//! equal bit for bit to the offline path (`cut_windows` + the feature set + the model,
//! `hexfeat.features.channels` and [`crate::features::resample`]).
//!
//! ## The rule of exact equality
//!
//! The grid is `t0 + k / rate`, `t0` the latest first timestamp over the sensors
//! (known once every sensor has sent a sample); it is interpolated as `frac + k / rate`
//! on the offsets `t - t_ref` of [`grid_origin`]. Window `m` is the `n = round(W rate)`
//! grid samples from [`ChannelStream::start`]. A PCHIP value on interval `[x_i,
//! x_{i+1})` depends on the knots `i - 1 ..= i + 2`, so a window is computed once every
//! sensor has **two samples later than its last grid point**; [`ChannelStream::finish`]
//! computes the windows up to the end of the recording (the earliest last sample over
//! the sensors), where the offline path uses PCHIP's end slopes.
//!
//! A feature set with a servo-error block is cut by the window rule instead
//! ([`crate::features::window_rule`], docs/architecture.md): window `m` starts at `t0 +
//! m·hop`, exists once `t_m + W <= t_last` (every sensor has a sample that late) and is
//! computed on its own grid `t_m + k / rate` once every sensor has two samples later
//! than its last grid point; equal bit for bit to `FeatureSet.transform_recording`, and
//! so a servo log streams through this engine as sensors `goal` and `actual`.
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
use crate::features::featureset::{FeatureScratch, FeatureSetSpec};
use crate::features::pchip::{Hermite, Located};
use crate::features::resample::{grid_count, window_offset};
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
    seen: usize,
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
    offsets: Vec<f64>,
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
    /// Cut by the window rule (`features::window_rule`: window `m` at `t0 + m·hop`,
    /// each on its own grid), for a set with a servo-error block; else the common grid.
    rule: bool,
    /// The servos of the set's (first) servo-error block: the `stalled` rule.
    pub(super) servos: Vec<ServoChannels>,
    /// Rows pushed whole by the servo face ([`ChannelStream::push_rows`]): the servo
    /// rules (`gap` per servo, `non_finite`), and `seen`, the rows the servo stream had
    /// received when it computed the last window (every sensor then holds the same rows).
    pub(super) servo_rows: bool,
    pub(super) seen: usize,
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
        let (rule, servos) = servo_layout(&spec, &sensors);
        // N = round(W fs): the one rule (halves away from zero) on the window rule, to
        // even on the common grid (Python's `round` in `cut_windows(grid="common")`).
        let n_f = if rule {
            crate::features::config::grid_points(window_s, rate)
        } else {
            (window_s * rate).round_ties_even()
        };
        if n_f.is_nan() || n_f < 2.0 {
            return Err(Error::config(
                "window_s",
                window_s,
                format!("is fewer than 2 samples at {rate} Hz"),
            ));
        }
        if n_f > crate::features::config::MAX_GRID as f64 {
            return Err(Error::config(
                "window_s",
                window_s,
                format!(
                    "gives more than {} grid samples at {rate} Hz",
                    crate::features::config::MAX_GRID
                ),
            ));
        }
        let n = n_f as usize;
        spec.check_window(n)?;
        let buffers = sensors
            .iter()
            .map(|s| Buffer {
                c: s.channels.len(),
                ..Buffer::default()
            })
            .collect();
        let n_features = spec.n_features();
        Ok(ChannelStream {
            rule,
            servos,
            servo_rows: false,
            seen: 0,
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
        let (rule, servos) = servo_layout(&spec, &sensors);
        self.buffers = sensors
            .iter()
            .map(|s| Buffer {
                c: s.channels.len(),
                ..Buffer::default()
            })
            .collect();
        self.rule = rule;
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

    /// Whether the stream cuts by the window rule (a set with a servo-error block).
    pub fn window_rule(&self) -> bool {
        self.rule
    }

    /// Start time of window `m`: `t0 + m·hop` (the rule) or its grid sample's time.
    fn start_time(&self, t0: f64, m: usize) -> f64 {
        if self.rule {
            t0 + m as f64 * self.hop
        } else {
            t0 + self.start(t0, m) as f64 / self.rate
        }
    }

    /// Window `m`'s first grid point on the offsets `t - t_ref` ([`grid_origin`]).
    fn first_q(&self, t0: f64, m: usize) -> f64 {
        let (_, frac) = grid_origin(t0);
        if self.rule {
            rule_offset(frac, m, self.hop)
        } else {
            frac + self.start(t0, m) as f64 / self.rate
        }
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
        self.seen = 0;
        self.t0 = None;
        self.next = 0;
        self.finished = false;
        self.smoother.clear();
        self.duplicates = 0;
    }

    /// Grid sample of window `m`'s first point, `round(m hop rate)` (the window rule of
    /// [`crate::features::resample::window_offsets`], as `cut_windows` gives it).
    pub fn start(&self, _t0: f64, m: usize) -> i64 {
        window_offset(m, self.hop, self.rate) as i64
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

    /// `(grid_count, grid_size)` of the grid from `t0` to `t1` (on the offsets of
    /// [`grid_origin`]).
    fn limit(&self, t0: f64, t1: f64) -> Result<(usize, usize)> {
        if t1 <= t0 {
            return Ok((0, 0));
        }
        let count = grid_count(t0, t1, self.rate)?;
        let (t_ref, frac) = grid_origin(t0);
        let span = t1 - t_ref;
        let mut size = count;
        while size > 0 && frac + (size - 1) as f64 / self.rate > span {
            size -= 1;
        }
        Ok((count, size))
    }

    /// Compute every window that is complete (or, `at_end`, that exists).
    /// `history` receives the smoothing history before the first window computed, to
    /// undo the call; samples are not dropped here ([`ChannelStream::trim`]).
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
        if self.rule {
            return self.advance_rule(t0, out, at_end, history);
        }
        let (t_ref, frac) = grid_origin(t0);
        let rate = self.rate;
        let n = self.n;
        let limit = if at_end {
            let t1 = self
                .buffers
                .iter()
                .filter_map(|b| b.t.last().copied())
                .fold(f64::INFINITY, f64::min);
            Some(self.limit(t0, t1)?)
        } else {
            None
        };
        loop {
            let k = window_offset(self.next, self.hop, rate);
            let k2 = self.start(t0, self.next);
            let last = frac + (k2 + n as i64 - 1) as f64 / rate;
            if let Some((count, size)) = limit {
                if k + n > count {
                    break;
                }
                if k2 < 0 || k2 as usize + n > size {
                    self.next += 1; // offline: dropped (outside the grid)
                    continue;
                }
            } else if self.buffers.iter().any(|b| b.after(t_ref, last) < 2) {
                break;
            }
            self.emit(t0, k2.max(0) as usize, limit, out, history)?;
        }
        Ok(())
    }

    /// Compute window `self.next` (first grid sample `k2`, unused by the rule), push its
    /// result and move past it; the smoothing history before the first window of a call
    /// goes to `history`, to undo the call.
    fn emit(
        &mut self,
        t0: f64,
        k2: usize,
        limit: Option<(usize, usize)>,
        out: &mut Vec<WindowResult>,
        history: &mut Option<Smoother>,
    ) -> Result<()> {
        if history.is_none() && self.smoothing.is_some() {
            *history = Some(self.smoother.clone());
        }
        let r = self.window(t0, k2, limit)?;
        self.next += r.n_windows;
        out.push(r);
        Ok(())
    }

    /// The first window from `m + 1` on that starts at or after `gap_end` (or, at the
    /// end, that does not exist): the windows before it all hold the gap.
    fn gap_stop(&self, t0: f64, m: usize, gap_end: f64, limit: Option<(usize, usize)>) -> usize {
        let holds = |s: usize| {
            self.start_time(t0, s) < gap_end
                && limit.is_none_or(|(count, _)| {
                    if self.rule {
                        s < count
                    } else {
                        window_offset(s, self.hop, self.rate) + self.n <= count
                    }
                })
        };
        // holds() is monotone in s: gallop, then bisect.
        let mut lo = m + 1;
        if !holds(lo) {
            return lo;
        }
        let mut step = 1usize;
        let mut hi = lo + step;
        while holds(hi) {
            lo = hi;
            step = step.saturating_mul(2);
            hi = lo.saturating_add(step);
        }
        // holds(lo), !holds(hi)
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if holds(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    fn skipped(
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

    /// The reason to skip window `m` for a gap, with the time of the sample after the
    /// gap (the latest such over the sensors).
    fn gap(&self, first: f64, last: f64) -> Option<(SkipReason, f64)> {
        let mut found: Option<(SkipReason, f64)> = None;
        for (b, s) in self.buffers.iter().zip(&self.sensors) {
            let lo = b.upto(0.0, first).saturating_sub(1);
            let hi = (b.upto(0.0, last) + 1).min(b.len());
            if hi < lo + 2 {
                continue;
            }
            let wide = (lo..hi - 1)
                .rev()
                .find(|&i| b.t[i + 1] - b.t[i] > self.max_gap);
            if let Some(i) = wide {
                let end = b.t[i + 1];
                if found.as_ref().is_none_or(|(_, e)| end > *e) {
                    found = Some((
                        SkipReason::SensorGap {
                            sensor: s.name.clone(),
                            from: b.t[i],
                            to: end,
                            max_gap: self.max_gap,
                        },
                        end,
                    ));
                }
            }
        }
        found
    }
}

mod push;
use rule::servo_layout;
mod rule;
#[cfg(test)]
mod tests;
mod window;
