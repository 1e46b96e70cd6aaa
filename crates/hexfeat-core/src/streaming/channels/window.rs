//! One window of the multi-channel stream: every channel interpolated onto the
//! window's grid, the skip rules, the feature set's blocks and the model.

use super::{grid_origin, ChannelStream};
use crate::error::{Error, Result};
use crate::streaming::{Outcome, SkipReason, WindowResult};

impl ChannelStream {
    /// Every channel on the window's grid into `scratch.window` (row-major, `n × C`);
    /// the sensor with a value that is not finite (an overflow of the interpolant), if
    /// any.
    pub(super) fn resample_window(&mut self, t0: f64, k2: usize) -> Option<usize> {
        if self.rule {
            return self.rule_window(t0);
        }
        let (t_ref, frac) = grid_origin(t0);
        let (n, rate) = (self.n, self.rate);
        let sc = &mut self.scratch;
        sc.rel.clear();
        sc.rel.extend((k2..k2 + n).map(|k| frac + k as f64 / rate));
        self.interpolate(t_ref, None)
    }

    /// Every channel at the grid points `scratch.rel` into `scratch.window`: on the
    /// offsets `t - t_ref` (the common grid), or, with `rule_off`, on the raw times
    /// with the grid taken from that offset (the window rule's arithmetic,
    /// `features::window_rule`). The sensor of the first value that is not finite.
    pub(super) fn interpolate(&mut self, t_ref: f64, rule_off: Option<f64>) -> Option<usize> {
        let n = self.n;
        let n_channels = self.spec.n_channels();
        let sc = &mut self.scratch;
        sc.window.clear();
        sc.window.resize(n * n_channels, 0.0);
        let mut col0 = 0;
        for b in &self.buffers {
            let x: &[f64] = match rule_off {
                Some(off) => {
                    sc.located.locate_sorted_at(&b.t, t_ref, off, &sc.rel);
                    &b.t
                }
                None => {
                    sc.offsets.clear();
                    sc.offsets.extend(b.t.iter().map(|&v| v - t_ref));
                    sc.located.locate_sorted(&sc.offsets, &sc.rel);
                    &sc.offsets
                }
            };
            let (lo, hi) = (sc.located.lo, sc.located.hi);
            for j in 0..b.c {
                sc.column.clear();
                sc.column.extend(b.x.iter().skip(j).step_by(b.c).copied());
                sc.hermite.build(x, &sc.column, lo, hi);
                sc.values.clear();
                sc.values.resize(n, 0.0);
                sc.hermite
                    .eval_into(&sc.column, &sc.located, &mut sc.values);
                for (row, &v) in sc.values.iter().enumerate() {
                    sc.window[row * n_channels + col0 + j] = v;
                }
            }
            col0 += b.c;
        }
        let bad = sc.window.iter().position(|v| !v.is_finite())? % n_channels;
        let mut col = 0;
        self.buffers.iter().position(|b| {
            col += b.c;
            bad < col
        })
    }

    /// Window `self.next`, first grid sample `k2` (unused by the rule): its result (for
    /// a gap, one result for all the windows over it).
    pub(super) fn window(
        &mut self,
        t0: f64,
        k2: usize,
        limit: Option<(usize, usize)>,
    ) -> Result<WindowResult> {
        let m = self.next;
        let rate = self.rate;
        let (first, last) = if self.rule {
            let first = self.start_time(t0, m);
            (first, first + (self.n - 1) as f64 / rate)
        } else {
            (t0 + k2 as f64 / rate, t0 + (k2 + self.n - 1) as f64 / rate)
        };
        if self.servo_rows {
            if let Some(r) = self.servo_skip(t0, m, first) {
                return Ok(r);
            }
        } else if let Some((reason, gap_end)) = self.gap(first, last) {
            let stop = self.gap_stop(t0, m, gap_end, limit);
            return Ok(self.skipped(t0, m, stop - m, first, reason));
        } else if let Some(reason) = self.stalled(t0, m) {
            return Ok(self.skipped(t0, m, 1, first, reason));
        }
        if let Some(s) = self.resample_window(t0, k2) {
            let reason = SkipReason::Overflow(format!(
                "sensor '{}': the window starting at t = {first} s: the interpolated samples are not finite (the slopes of the data overflow double precision)",
                self.sensors[s].name
            ));
            return Ok(self.skipped(t0, m, 1, first, reason));
        }
        let sc = &mut self.scratch;
        let computed = self
            .spec
            .window_into_at(&sc.window, first, &mut sc.feature, &mut sc.features)
            .and_then(|()| self.model.scores(&sc.features))
            .and_then(|scores| match scores.iter().find(|v| !v.is_finite()) {
                None => Ok(scores),
                Some(&v) => Err(Error::NonFiniteOutput {
                    arg: "model".into(),
                    what: "a score of the window".into(),
                    value: v,
                    cause: "the features overflow the model's arithmetic".into(),
                }),
            });
        let scores = match computed {
            Ok(scores) => scores,
            Err(e @ (Error::NoGaitCycle { .. } | Error::EmptyPhaseBin { .. })) => {
                let reason = SkipReason::Phase(e.in_window(first).to_string());
                return Ok(self.skipped(t0, m, 1, first, reason));
            }
            Err(
                e @ (Error::NonFinite { .. } | Error::NonFiniteOutput { .. } | Error::Model { .. }),
            ) => {
                let reason =
                    SkipReason::Overflow(format!("the window starting at t = {first} s: {e}"));
                return Ok(self.skipped(t0, m, 1, first, reason));
            }
            Err(e) => return Err(e),
        };
        let class = self.model.class_of(&sc.features, &scores)?;
        let model = self.model.as_ref();
        let smoothed = self
            .smoother
            .smooth(self.smoothing, class, &scores, |s| model.choose(s));
        let features = self.keep_features.then(|| self.scratch.features.clone());
        Ok(WindowResult {
            index: m,
            n_windows: 1,
            t_start: first,
            t_end: first + self.window_s,
            outcome: Outcome::Classified {
                class,
                scores,
                smoothed,
            },
            features,
        })
    }
}
