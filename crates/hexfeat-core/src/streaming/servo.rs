//! The servo face of the one stream engine: servo samples pushed as rows `(t, goal,
//! actual)`, classified by a [`ChannelStream`] over the feature set `[ServoError]`
//! with sensors `goal` and `actual` (one sensor per servo, channels `goal` and
//! `actual`, for per-servo timestamps), equal bit for bit to the offline path
//! ([`WindowExtractor::recording`] and the model's scores) on the same windows.
//!
//! ## The rule of exact equality
//!
//! Windows start where the offline path starts them: `t_m = t_first + m * hop`, with
//! `t_first` the latest first timestamp over the servos (the first pushed row), and
//! window `m` exists once `t_m + W <= t_last` (the earliest newest timestamp over the
//! servos). The engine computes on the offsets `x - t_first` and `m * hop` (never on a
//! rounded `t_m`), so Unix timestamps give the features of the same times shifted to
//! start at 0. A window depends on the knots `lo - 1 ..= hi + 2`, where `lo` holds its
//! first grid point and `hi` the last, and it is computed once every servo has **two
//! samples later than its last grid point** (and `t_m + W <= t_last`): later samples
//! cannot change it. [`StreamingClassifier::finish`] computes the windows still
//! waiting as the offline path does on the recording that ends with the last pushed
//! sample. Pushes followed by `finish` give the offline windows, features and scores,
//! bit for bit, in any chunking.
//!
//! ## Memory
//!
//! The engine keeps, per sensor, the samples from knot `lo - 1` of the next window on:
//! about one window span. The rows buffered plus a chunk's rows must not exceed the
//! stream's row cap ([`MAX_BUFFERED_ROWS`] unless [`StreamingClassifier::set_max_rows`]
//! lowers it): such a chunk is refused before anything of it is ingested.
//!
//! ## Outcomes
//!
//! Refused chunks (an error, nothing of the chunk ingested): wrong shapes, a
//! non-finite timestamp, a timestamp not later than the previous one unless the whole
//! row repeats the previous row exactly (a duplicate: dropped and counted), a chunk
//! that would take the buffer past the row cap. Skipped windows (a result with a
//! [`SkipReason`]): `gap`, `non_finite`, `stalled`, `phase`, `overflow`.

use std::fmt;
use std::sync::Arc;

use crate::error::{check_finite, Error, Result};
use crate::features::featureset::{Block, FeatureSetSpec};
use crate::features::servo_log::chunk_shape;
use crate::features::window::{check_stream_hop, WindowExtractor};
use crate::model::classifier::Classifier;
use crate::streaming::channels::{ChannelStream, ChannelStreamOptions, SensorSpec};
use crate::streaming::{Smoothing, WindowResult, MAX_BUFFERED_ROWS};

/// Settings of a servo stream besides the model and the features.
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

/// Servo samples pushed as they arrive, classified window by window by the one engine
/// (see the module docs).
pub struct StreamingClassifier {
    engine: ChannelStream,
    extractor: Arc<WindowExtractor>,
    n_servos: usize,
    /// The layout of the timestamps, `(n, S)` (true) or `(n,)`, fixed by the first chunk.
    per_servo: Option<bool>,
    /// The engine's layout now (per-servo sensors, or `goal` and `actual`).
    engine_per_servo: bool,
    /// The last ingested row `[t (1 or S), goal (S), actual (S)]`.
    last: Vec<f64>,
    /// Each sensor's times and row-major data of a chunk that cannot be passed as is.
    t_rows: Vec<Vec<f64>>,
    x_rows: Vec<Vec<f64>>,
}

impl fmt::Debug for StreamingClassifier {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("StreamingClassifier")
            .field("config", self.extractor.config())
            .field("engine", &self.engine)
            .finish_non_exhaustive()
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// The feature set `[ServoError]` and its sensors: `goal` and `actual` with a channel
/// per servo (shared timestamps), or a sensor per servo with channels `goal` and
/// `actual` (per-servo timestamps).
fn layout(
    extractor: &Arc<WindowExtractor>,
    per_servo: bool,
) -> Result<(FeatureSetSpec, Vec<SensorSpec>)> {
    let config = extractor.config();
    let s = config.n_servos;
    let (goal, actual, sensors): (Vec<usize>, Vec<usize>, Vec<SensorSpec>) = if per_servo {
        let sensors = (0..s)
            .map(|i| SensorSpec {
                name: format!("servo{i}"),
                channels: vec!["goal".into(), "actual".into()],
            })
            .collect();
        (
            (0..s).map(|i| 2 * i).collect(),
            (0..s).map(|i| 2 * i + 1).collect(),
            sensors,
        )
    } else {
        let names: Vec<String> = (0..s).map(|i| format!("s{i}")).collect();
        let sensors = ["goal", "actual"]
            .map(|n| SensorSpec {
                name: n.into(),
                channels: names.clone(),
            })
            .to_vec();
        ((0..s).collect(), (s..2 * s).collect(), sensors)
    };
    let block = Block::ServoError {
        goal,
        actual,
        extractor: Arc::clone(extractor),
    };
    Ok((FeatureSetSpec::new(vec![block], 2 * s, config.fs)?, sensors))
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
        let n_servos = extractor.config().n_servos;
        let extractor = Arc::new(extractor);
        let (spec, sensors) = layout(&extractor, false)?;
        let mut engine = ChannelStream::new(
            model,
            spec.clone(),
            sensors.clone(),
            ChannelStreamOptions {
                window_s,
                hop,
                max_gap,
                smoothing,
                keep_features,
                max_rows: MAX_BUFFERED_ROWS,
            },
        )?;
        engine.relayout(spec, sensors, true)?;
        Ok(StreamingClassifier {
            engine,
            extractor,
            n_servos,
            per_servo: None,
            engine_per_servo: false,
            last: Vec::new(),
            t_rows: Vec::new(),
            x_rows: Vec::new(),
        })
    }

    /// The engine: the multi-channel stream over `[ServoError]`.
    pub fn engine(&self) -> &ChannelStream {
        &self.engine
    }

    /// The row cap: most rows buffered while waiting for windows.
    pub fn max_rows(&self) -> usize {
        self.engine.max_rows()
    }

    /// Set the row cap (`MIN_ROW_CAP ..= MAX_BUFFERED_ROWS`; `Config` error on
    /// `max_rows` otherwise, or below the rows buffered now). A chunk that would take
    /// the buffer past it is refused whole.
    pub fn set_max_rows(&mut self, rows: usize) -> Result<()> {
        self.engine.set_max_rows(rows)
    }

    pub fn model(&self) -> &dyn Classifier {
        self.engine.model()
    }

    pub fn extractor(&self) -> &WindowExtractor {
        &self.extractor
    }

    pub fn hop(&self) -> f64 {
        self.engine.hop()
    }

    pub fn max_gap(&self) -> f64 {
        self.engine.max_gap()
    }

    pub fn smoothing(&self) -> Option<Smoothing> {
        self.engine.smoothing()
    }

    /// Rows buffered now.
    pub fn buffered_rows(&self) -> usize {
        self.engine.held_rows()
    }

    /// Rows the buffers hold without growing.
    pub fn capacity_rows(&self) -> usize {
        self.engine.capacity_rows().into_iter().max().unwrap_or(0)
    }

    /// Duplicate rows dropped since the last reset.
    pub fn duplicates(&self) -> u64 {
        self.engine.duplicates()
    }

    /// Start of the next window to come (None before the first sample).
    pub fn next_window_start(&self) -> Option<f64> {
        self.engine.next_window_start()
    }

    /// Forget every sample and result (the buffers' capacity is kept).
    pub fn reset(&mut self) {
        self.per_servo = None;
        self.last.clear();
        self.engine.reset();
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
        if self.engine.is_finished() {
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
        let dup = self.check_order(t, goal, actual, tw)?;
        // The cap is checked on the whole chunk before any of it is ingested: a chunk
        // refused half-way would leave some rows and windows behind.
        let n_dup = dup.as_ref().map_or(0, |d| d.iter().filter(|&&x| x).count());
        let n_new = n - n_dup;
        let held = self.engine.held_rows();
        if held + n_new > self.engine.max_rows() {
            return Err(Error::shape(
                "t",
                format!(
                    "at most {} samples buffered while waiting for windows (the buffered samples plus the chunk's; split the chunk, or check that no servo's clock lags the others)",
                    self.engine.max_rows()
                ),
                format!("{held} buffered and {n_new} new samples; nothing of this chunk was ingested"),
            ));
        }
        if per != self.engine_per_servo {
            // only before the first chunk: a later chunk of the other layout is refused
            let (spec, sensors) = layout(&self.extractor, per)?;
            self.engine.relayout(spec, sensors, true)?;
            self.engine_per_servo = per;
        }
        let out = if !per && n_dup == 0 {
            // shared timestamps, no duplicate: the chunk's arrays are the sensors' rows
            self.engine.commit(&[(0, t, goal), (1, t, actual)], 0)?
        } else {
            self.split_rows(t, goal, actual, tw, dup.as_deref());
            let parts: Vec<(usize, &[f64], &[f64])> = self
                .t_rows
                .iter()
                .zip(&self.x_rows)
                .enumerate()
                .map(|(i, (t, x))| (i, t.as_slice(), x.as_slice()))
                .collect();
            self.engine.commit(&parts, n_dup as u64)?
        };
        self.per_servo = Some(per);
        let i = n - 1;
        self.last.clear();
        self.last.extend_from_slice(&t[i * tw..(i + 1) * tw]);
        self.last.extend_from_slice(&goal[i * s..(i + 1) * s]);
        self.last.extend_from_slice(&actual[i * s..(i + 1) * s]);
        Ok(out)
    }

    /// The rows not marked in `dup` into each sensor's times and row-major data.
    fn split_rows(
        &mut self,
        t: &[f64],
        goal: &[f64],
        actual: &[f64],
        tw: usize,
        dup: Option<&[bool]>,
    ) {
        let s = self.n_servos;
        let n_sensors = if tw > 1 { s } else { 2 };
        self.t_rows.resize_with(n_sensors, Vec::new);
        self.x_rows.resize_with(n_sensors, Vec::new);
        for v in self.t_rows.iter_mut().chain(self.x_rows.iter_mut()) {
            v.clear();
        }
        let n = t.len() / tw;
        for i in (0..n).filter(|&i| dup.is_none_or(|d| !d[i])) {
            let (g, a) = (&goal[i * s..(i + 1) * s], &actual[i * s..(i + 1) * s]);
            if tw > 1 {
                for j in 0..s {
                    self.t_rows[j].push(t[i * tw + j]);
                    self.x_rows[j].extend_from_slice(&[g[j], a[j]]);
                }
            } else {
                for (k, x) in [g, a].into_iter().enumerate() {
                    self.t_rows[k].push(t[i]);
                    self.x_rows[k].extend_from_slice(x);
                }
            }
        }
    }

    /// End of the recording: the windows still waiting, computed as the offline path
    /// computes them on the recording that ends with the last pushed sample. Pushing
    /// again needs a [`StreamingClassifier::reset`].
    pub fn finish(&mut self) -> Result<Vec<WindowResult>> {
        self.engine.finish()
    }

    /// Every row later than the one before it (or an exact repeat of it); which rows
    /// are exact repeats (the rows ingestion drops), None when there is none.
    fn check_order(
        &self,
        t: &[f64],
        goal: &[f64],
        actual: &[f64],
        tw: usize,
    ) -> Result<Option<Vec<bool>>> {
        let s = self.n_servos;
        let n = t.len() / tw;
        let mut dup: Option<Vec<bool>> = None;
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
                dup.get_or_insert_with(|| vec![false; n])[i] = true;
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
        Ok(dup)
    }
}
