//! The window rule of a feature set over a recording's raw samples (docs/architecture.md
//! "The window rule"): Best's servo rule, generalised to sensors of named channels.
//!
//! - `t_first` is the latest first sample over the sensors, `t_last` the earliest last;
//! - window `m` starts at `t_m = t_first + m·hop` and exists while `t_m + W <= t_last`
//!   ([`crate::features::window::window_count`], on the offsets of
//!   [`crate::features::window::window_origin`]: `t_m` is never rounded to the
//!   resolution of a Unix time);
//! - its grid is `t_m + k / rate`, `k = 0 .. N`, `N = round(W · rate)`;
//! - every channel is PCHIP-interpolated on its own sensor's timestamps, the slopes
//!   computed once over the whole recording ([`PreparedSensors`]), and evaluated at that
//!   window's grid (located on the offsets `(t - t_ref) - (t_m - t_ref)`, as
//!   [`crate::features::window::WindowExtractor::window_into_at`]).
//!
//! For a servo log (sensors whose channels are the goal and actual positions) this is the
//! servo path's interpolation operation by operation, so the
//! [`Block::ServoError`](crate::features::featureset::Block::ServoError) block of a
//! window equals `recording_features`' row bit for bit.

use rayon::prelude::*;

use crate::error::{first_non_finite, short, try_zeroed, Error, Result};
use crate::features::config::grid_points;
use crate::features::featureset::{Block, FeatureSetSpec};
use crate::features::featureset_batch::with_feature_scratch;
use crate::features::pchip::{Hermite, Located};
use crate::features::recording::compact_kept;
use crate::features::recording::{PhaseErrors, MAX_OUTPUT_VALUES};
use crate::features::resample::{span, SensorSamples};
use crate::features::window::{
    check_in_span, window_count, window_grid, window_offset, window_origin,
};

/// Window length, hop and grid rate of the rule; `n` grid samples per window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowRule {
    pub window_s: f64,
    pub hop_s: f64,
    pub rate_hz: f64,
    pub n: usize,
}

impl WindowRule {
    /// A checked rule: positive finite durations and rate, `N = round(W · rate)`
    /// ([`grid_points`]: halves away from zero) of at least 2 samples.
    pub fn new(window_s: f64, hop_s: f64, rate_hz: f64) -> Result<Self> {
        for (arg, v) in [("window_s", window_s), ("hop_s", hop_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(
                    arg,
                    v,
                    "must be a positive finite duration in seconds",
                ));
            }
        }
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(Error::config(
                "rate_hz",
                rate_hz,
                "must be a positive finite rate in Hz",
            ));
        }
        let n = grid_points(window_s, rate_hz);
        if !(n >= 2.0 && n <= crate::features::config::MAX_GRID as f64) {
            return Err(Error::config(
                "window_s",
                window_s,
                format!(
                    "gives {n} grid samples at {rate_hz} Hz (from 2 to {})",
                    crate::features::config::MAX_GRID
                ),
            ));
        }
        Ok(WindowRule {
            window_s,
            hop_s,
            rate_hz,
            n: n as usize,
        })
    }

    /// Windows of a recording spanning `[t_first, t_last]` (at least one, else `NoWindow`).
    pub fn count(&self, t_first: f64, t_last: f64) -> Result<usize> {
        window_count(t_first, t_last, self.window_s, self.hop_s)
    }
}

/// The sensors of a recording ready for the rule: each channel's values as a column and
/// its PCHIP pieces over the whole recording (built once), sensors with equal timestamps
/// located once.
#[derive(Debug)]
pub struct PreparedSensors<'a> {
    sensors: Vec<SensorSamples<'a>>,
    /// `columns[j]`, `pieces[j]`: channel `j` of the recording (sensor after sensor).
    columns: Vec<Vec<f64>>,
    pieces: Vec<Hermite>,
    /// The first channel of each sensor, and the earlier sensor with the same times.
    first_channel: Vec<usize>,
    same_times_as: Vec<usize>,
    n_channels: usize,
    t_first: f64,
    t_last: f64,
}

/// Reusable buffers of [`PreparedSensors::window_into`].
#[derive(Debug, Default)]
pub struct RuleScratch {
    grid: Vec<f64>,
    located: Vec<Located>,
}

impl<'a> PreparedSensors<'a> {
    /// Check the sensors (two or more strictly increasing finite times, finite data of
    /// the right shape, a common span) and build every channel's pieces, in parallel.
    pub fn new(sensors: &[SensorSamples<'a>]) -> Result<Self> {
        let (t_first, t_last) = span(sensors)?;
        let mut first_channel = Vec::with_capacity(sensors.len());
        let mut jobs = Vec::new();
        for (i, s) in sensors.iter().enumerate() {
            first_channel.push(jobs.len());
            jobs.extend((0..s.n_channels).map(|c| (i, c)));
        }
        let same_times_as = (0..sensors.len())
            .map(|i| (0..i).find(|&j| sensors[j].t == sensors[i].t).unwrap_or(i))
            .collect();
        let built: Vec<(Vec<f64>, Hermite)> = jobs
            .par_iter()
            .map(|&(i, c)| {
                let s = &sensors[i];
                let y: Vec<f64> = s
                    .data
                    .iter()
                    .skip(c)
                    .step_by(s.n_channels)
                    .copied()
                    .collect();
                let mut h = Hermite::default();
                h.build(s.t, &y, 0, s.t.len() - 1);
                (y, h)
            })
            .collect();
        let (columns, pieces) = built.into_iter().unzip();
        Ok(PreparedSensors {
            sensors: sensors.to_vec(),
            columns,
            pieces,
            first_channel,
            same_times_as,
            n_channels: jobs.len(),
            t_first,
            t_last,
        })
    }

    /// Channels over all sensors.
    pub fn n_channels(&self) -> usize {
        self.n_channels
    }

    /// `(t_first, t_last)`: the span every sensor covers.
    pub fn span(&self) -> (f64, f64) {
        (self.t_first, self.t_last)
    }

    /// The window of `rule.n` samples starting `offset` seconds after `t_ref` (window `m`:
    /// `(t_ref, frac) = window_origin(t_first)`, `offset = frac + m·hop`), every channel
    /// at `offset + k / rate` on the offsets `t - t_ref`, into `out` (row-major, `n ×
    /// n_channels`). Errors: a grid point outside a sensor's samples (`OutOfSpan`), a
    /// value that overflows (`NonFiniteOutput`).
    pub fn window_into(
        &self,
        rule: &WindowRule,
        (t_ref, offset): (f64, f64),
        scratch: &mut RuleScratch,
        out: &mut [f64],
    ) -> Result<()> {
        let (n, c) = (rule.n, self.n_channels);
        if out.len() != n * c {
            return Err(Error::shape(
                "out",
                format!("{n} x {c} values"),
                out.len().to_string(),
            ));
        }
        window_grid(0.0, rule.rate_hz, n, &mut scratch.grid);
        let (g0, g1) = (scratch.grid[0], scratch.grid[n - 1]);
        scratch
            .located
            .resize_with(self.sensors.len(), Located::default);
        for (i, s) in self.sensors.iter().enumerate() {
            let t = s.t;
            check_in_span(t, (t_ref, offset), (g0, g1), &format!("sensor {i}"))?;
            let from = self.same_times_as[i];
            if from == i {
                scratch.located[i].locate_sorted_at(t, t_ref, offset, &scratch.grid);
            } else {
                let (head, tail) = scratch.located.split_at_mut(i);
                tail[0].clone_from(&head[from]);
            }
            let at = &scratch.located[i];
            for ch in 0..s.n_channels {
                let j = self.first_channel[i] + ch;
                self.pieces[j].eval_strided_into(&self.columns[j], at, &mut out[j..], c);
            }
        }
        if let Some(p) = first_non_finite(out) {
            let (k, j) = (p / c, p % c);
            return Err(Error::NonFiniteOutput {
                arg: "sensors".into(),
                what: format!(
                    "channel {j} at t = {}",
                    short(t_ref + offset + k as f64 / rule.rate_hz)
                ),
                value: out[p],
                cause: "the slopes of the data over time overflow double precision".into(),
            });
        }
        Ok(())
    }
}

/// Every window of a recording by the rule: `windows` row-major `(count · n, C)` and the
/// start times `t_first + m·hop`.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleWindows {
    pub x: Vec<f64>,
    pub starts: Vec<f64>,
    /// The grid times of every stacked row, `starts[m] + k / rate` (what a `Segments`
    /// holds as `t`; the interpolation itself is on the offsets).
    pub times: Vec<f64>,
    pub n: usize,
    pub n_channels: usize,
}

/// The windows of `sensors` by `rule`, stacked (for `FeatureSet.transform` over them;
/// windows overlap when `hop < W`, so this holds `W / hop` times the grid). Bounded by
/// [`MAX_OUTPUT_VALUES`].
pub fn rule_windows(sensors: &[SensorSamples<'_>], rule: &WindowRule) -> Result<RuleWindows> {
    let prepared = PreparedSensors::new(sensors)?;
    let (first, last) = prepared.span();
    let count = rule.count(first, last)?;
    let (n, c) = (rule.n, prepared.n_channels());
    let values = count as u128 * n as u128 * c as u128;
    if values > MAX_OUTPUT_VALUES as u128 {
        return Err(Error::config(
            "hop_s",
            rule.hop_s,
            format!("{count} windows of {n} x {c} samples are {values} values (at most {MAX_OUTPUT_VALUES})"),
        ));
    }
    let mut x = try_zeroed("hop_s", "the windows", count * n * c)?;
    let (t_ref, frac) = window_origin(first);
    x.par_chunks_mut(n * c).enumerate().try_for_each_init(
        RuleScratch::default,
        |scratch, (m, out)| {
            prepared.window_into(
                rule,
                (t_ref, window_offset(frac, m, rule.hop_s)),
                scratch,
                out,
            )
        },
    )?;
    let starts: Vec<f64> = (0..count).map(|m| first + m as f64 * rule.hop_s).collect();
    let mut times = Vec::with_capacity(count * n);
    for &s in &starts {
        times.extend((0..n).map(|k| s + k as f64 / rule.rate_hz));
    }
    Ok(RuleWindows {
        x,
        starts,
        times,
        n,
        n_channels: c,
    })
}

/// Feature rows of a recording by the rule: `features` row-major `(starts.len(),
/// n_features)`.
#[derive(Debug, Clone, PartialEq)]
pub struct SetFeatures {
    pub features: Vec<f64>,
    pub starts: Vec<f64>,
    pub n_features: usize,
}

fn is_phase_error(e: &Error) -> bool {
    matches!(e, Error::NoGaitCycle { .. } | Error::EmptyPhaseBin { .. })
}

/// The features of `spec` over every window of `sensors` by the rule of `window_s`,
/// `hop_s` and the set's rate: windows in parallel (rayon) unless the set has an
/// external block (then in order on the caller's thread, which the block calls back
/// on). With [`PhaseErrors::Skip`], windows whose gait phase cannot be found are left
/// out; any other error is the earliest failing window's.
pub fn feature_set_windows(
    spec: &FeatureSetSpec,
    sensors: &[SensorSamples<'_>],
    window_s: f64,
    hop_s: f64,
    phase_errors: PhaseErrors,
) -> Result<SetFeatures> {
    let rule = WindowRule::new(window_s, hop_s, spec.rate_hz())?;
    let prepared = PreparedSensors::new(sensors)?;
    if prepared.n_channels() != spec.n_channels() {
        return Err(Error::shape(
            "sensors",
            format!("{} channels (the feature set's)", spec.n_channels()),
            prepared.n_channels().to_string(),
        ));
    }
    spec.check_window(rule.n)?;
    let (first, last) = prepared.span();
    let count = rule.count(first, last)?;
    let f = spec.n_features();
    let values = count as u128 * f as u128;
    if values > MAX_OUTPUT_VALUES as u128 {
        return Err(Error::config(
            "hop_s",
            hop_s,
            format!(
                "{count} windows of {f} features are {values} values (at most {MAX_OUTPUT_VALUES})"
            ),
        ));
    }
    let mut features = try_zeroed("hop_s", "the feature matrix", count * f)?;
    let mut keep = vec![true; count];
    let (t_ref, frac) = window_origin(first);
    let skip = phase_errors == PhaseErrors::Skip;
    // The feature buffers (FFT plans among them) are the thread's, kept from call to
    // call as `feature_set_segments`' (a new plan per rayon job cost more than the
    // features of a short recording).
    let one = |m: usize,
               (rs, x): &mut (RuleScratch, Vec<f64>),
               row: &mut [f64],
               kept: &mut bool|
     -> Option<(usize, Error)> {
        let offset = window_offset(frac, m, hop_s);
        x.resize(rule.n * prepared.n_channels(), 0.0);
        let done = prepared
            .window_into(&rule, (t_ref, offset), rs, x)
            .and_then(|()| {
                with_feature_scratch(|fs| spec.window_into_at(x, t_ref + offset, fs, row))
            });
        match done {
            Ok(()) => None,
            Err(e) if skip && is_phase_error(&e) => {
                *kept = false;
                None
            }
            Err(e) => Some((m, e)),
        }
    };
    let scratch = || (RuleScratch::default(), Vec::new());
    let external = spec
        .blocks()
        .iter()
        .any(|b| matches!(b, Block::External { .. }));
    let first_error = if external {
        let mut s = scratch();
        features
            .chunks_mut(f)
            .zip(keep.iter_mut())
            .enumerate()
            .find_map(|(m, (row, kept))| one(m, &mut s, row, kept))
    } else {
        features
            .par_chunks_mut(f)
            .zip(keep.par_iter_mut())
            .enumerate()
            .map_init(scratch, |s, (m, (row, kept))| one(m, s, row, kept))
            .filter_map(|failed| failed)
            .min_by_key(|(m, _)| *m)
    };
    if let Some((_, e)) = first_error {
        return Err(e);
    }
    let mut starts: Vec<f64> = (0..count).map(|m| first + m as f64 * hop_s).collect();
    compact_kept(&mut features, &mut starts, &keep, f);
    Ok(SetFeatures {
        features,
        starts,
        n_features: f,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::config::FeatureConfig;
    use crate::features::servo_log::ServoLog;
    use crate::features::window::WindowExtractor;
    use std::sync::Arc;

    /// A walking servo log of `s` servos at 50 Hz, row-major.
    fn log(n: usize, s: usize, t0: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n)
            .map(|i| t0 + i as f64 * 0.02 + 1e-4 * (i % 3) as f64)
            .collect();
        let goal: Vec<f64> = t
            .iter()
            .flat_map(|&ti| (0..s).map(move |j| 512.0 + 100.0 * (7.0 * ti + j as f64).cos()))
            .collect();
        let actual: Vec<f64> = goal
            .iter()
            .enumerate()
            .map(|(i, g)| g + 3.0 * ((i as f64) * 0.37).sin())
            .collect();
        (t, goal, actual)
    }

    #[test]
    fn servo_error_block_is_recording_features_bit_for_bit() {
        let (n, s) = (1500, 6);
        for t0 in [0.0, 0.3, 1.7e9 + 0.25] {
            let (t, goal, actual) = log(n, s, t0);
            let config = FeatureConfig::default();
            let ex = WindowExtractor::new(config.clone()).unwrap();
            let servo =
                ServoLog::from_row_major(&t, &[n], &goal, &[n, s], &actual, &[n, s]).unwrap();
            let hop = 0.45;
            let want = ex.recording(&servo, hop, PhaseErrors::Raise).unwrap();
            let spec = FeatureSetSpec::new(
                vec![Block::ServoError {
                    goal: (0..s).collect(),
                    actual: (s..2 * s).collect(),
                    extractor: Arc::new(ex),
                }],
                2 * s,
                config.fs,
            )
            .unwrap();
            let sensors = [
                SensorSamples {
                    t: &t,
                    data: &goal,
                    n_channels: s,
                },
                SensorSamples {
                    t: &t,
                    data: &actual,
                    n_channels: s,
                },
            ];
            let got =
                feature_set_windows(&spec, &sensors, config.window_s(), hop, PhaseErrors::Raise)
                    .unwrap();
            assert_eq!(got.starts, want.starts);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got.features), bits(&want.features), "t0 = {t0}");
        }
    }

    #[test]
    fn a_window_from_the_samples_around_it_is_the_window_of_the_recording() {
        // What a stream relies on: a window depends on its samples only through the
        // knots lo - 1 ..= hi + 2 of each sensor (PCHIP's slopes are local), so the
        // samples a buffer holds around the window give the recording's window.
        let ta: Vec<f64> = (0..400)
            .map(|k| 0.31 + k as f64 * 0.01 + 1e-4 * (k % 7) as f64)
            .collect();
        let da: Vec<f64> = (0..800)
            .map(|k| ((k / 2) as f64 * 0.05).sin() * (1 + k % 2) as f64)
            .collect();
        let tb: Vec<f64> = (0..30).map(|k| k as f64 * 0.15).collect();
        let db: Vec<f64> = (0..30).map(|k| (k as f64 * 0.4).cos()).collect();
        let full = [
            SensorSamples {
                t: &ta,
                data: &da,
                n_channels: 2,
            },
            SensorSamples {
                t: &tb,
                data: &db,
                n_channels: 1,
            },
        ];
        let rule = WindowRule::new(0.5, 0.37, 40.0).unwrap();
        let prepared = PreparedSensors::new(&full).unwrap();
        let (first, last) = prepared.span();
        let (t_ref, frac) = window_origin(first);
        let count = rule.count(first, last).unwrap();
        assert!(count > 5);
        let mut scratch = RuleScratch::default();
        let (n, c) = (rule.n, 3);
        for m in 1..count - 1 {
            let offset = window_offset(frac, m, rule.hop_s);
            let mut want = vec![0.0; n * c];
            prepared
                .window_into(&rule, (t_ref, offset), &mut scratch, &mut want)
                .unwrap();
            let (g0, g1) = (
                t_ref + offset,
                t_ref + offset + (n - 1) as f64 / rule.rate_hz,
            );
            let around = |t: &[f64]| {
                let lo = t.partition_point(|&v| v <= g0).saturating_sub(2);
                let hi = (t.partition_point(|&v| v <= g1) + 2).min(t.len());
                (lo, hi)
            };
            let (a0, a1) = around(&ta);
            let (b0, b1) = around(&tb);
            let part = [
                SensorSamples {
                    t: &ta[a0..a1],
                    data: &da[2 * a0..2 * a1],
                    n_channels: 2,
                },
                SensorSamples {
                    t: &tb[b0..b1],
                    data: &db[b0..b1],
                    n_channels: 1,
                },
            ];
            let mut got = vec![0.0; n * c];
            PreparedSensors::new(&part)
                .unwrap()
                .window_into(&rule, (t_ref, offset), &mut scratch, &mut got)
                .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "window {m}");
        }
    }

    #[test]
    fn bad_rules_are_errors() {
        assert!(WindowRule::new(0.0, 1.0, 10.0).is_err());
        assert!(WindowRule::new(1.0, f64::NAN, 10.0).is_err());
        assert!(WindowRule::new(1.0, 1.0, 0.0).is_err());
        assert!(WindowRule::new(0.1, 1.0, 10.0).is_err());
        assert_eq!(WindowRule::new(1.7, 1.7, 100.0).unwrap().n, 170);
    }
}
