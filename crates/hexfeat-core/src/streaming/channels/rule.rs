//! The multi-channel stream by the window rule (`features::window_rule`), for every
//! feature set: window `m` at `t0 + m·hop`, each on its own grid; the one gap rule (the
//! module docs of `channels.rs`); and the servo rules of a set with a servo-error
//! block (`stalled`; for rows pushed whole by the servo face, `non_finite`, as
//! `docs/streaming.md` defines them).

use super::{grid_origin, rule_offset, Buffer, ChannelStream, SensorSpec, ServoChannels};
use crate::error::{Error, Result};
use crate::features::featureset::{Block, FeatureSetSpec};
use crate::features::pchip::interval_at;
use crate::features::window::window_count;
use crate::streaming::{SkipReason, Smoother, WindowResult};

/// `(lo, hi, a, b)` of the window `off` seconds after `t_ref` on times `x` (at least
/// two): the intervals holding its first and last grid points (`span` after its start)
/// and the knots `a ..= b` its interpolant depends on.
fn knots(x: &[f64], t_ref: f64, off: f64, span: f64) -> (usize, usize, usize, usize) {
    let lo = interval_at(x, t_ref, off, 0.0);
    let hi = interval_at(x, t_ref, off, span);
    (lo, hi, lo.saturating_sub(1), (hi + 2).min(x.len() - 1))
}

/// The servos of `spec`'s (first) servo-error block as `(sensor, column)` pairs of
/// `sensors` (none without such a block).
pub(super) fn servo_layout(spec: &FeatureSetSpec, sensors: &[SensorSpec]) -> Vec<ServoChannels> {
    let at = |c: usize| {
        let mut c0 = 0;
        for (i, s) in sensors.iter().enumerate() {
            if c < c0 + s.channels.len() {
                return (i, c - c0);
            }
            c0 += s.channels.len();
        }
        (sensors.len(), 0)
    };
    let block = spec.blocks().iter().find_map(|b| match b {
        Block::ServoError { goal, actual, .. } => Some((goal, actual)),
        _ => None,
    });
    match block {
        Some((goal, actual)) => goal
            .iter()
            .zip(actual)
            .map(|(&g, &a)| ServoChannels {
                goal: at(g),
                actual: at(a),
            })
            .collect(),
        None => Vec::new(),
    }
}

impl ChannelStream {
    /// [`ChannelStream::advance`] by the window rule: window `m` exists once `t_m + W
    /// <= t_last` (on the offsets of [`grid_origin`], as `window_count`) and is
    /// complete once every sensor has two samples after its last grid point; at the
    /// end, the windows `window_count` gives over the samples pushed.
    pub(super) fn advance_rule(
        &mut self,
        t0: f64,
        out: &mut Vec<WindowResult>,
        at_end: bool,
        history: &mut Option<Smoother>,
    ) -> Result<()> {
        let (t_ref, frac) = grid_origin(t0);
        let t1 = self
            .buffers
            .iter()
            .filter_map(|b| b.t.last().copied())
            .fold(f64::INFINITY, f64::min);
        let limit = if at_end {
            let count = match window_count(t0, t1, self.window_s, self.hop) {
                Ok(c) => c,
                Err(Error::NoWindow { .. }) => 0,
                Err(e) => return Err(e),
            };
            // at the end every sample pushed has come
            for (seen, b) in self.seen.iter_mut().zip(&self.buffers) {
                *seen = b.base + b.len();
            }
            Some(count)
        } else {
            None
        };
        let span = self.span();
        loop {
            let m = self.next;
            let off = rule_offset(frac, m, self.hop);
            if let Some(count) = limit {
                if m >= count {
                    break;
                }
            } else {
                if off + self.window_s > t1 - t_ref {
                    break;
                }
                // two samples after the last grid point, by the locator's own test
                let waiting = self
                    .buffers
                    .iter()
                    .any(|b| b.len() - upto_last(b, t_ref, off, span) < 2);
                if waiting {
                    break;
                }
                self.wait_for(t_ref, off, span);
            }
            self.emit(t0, out, history)?;
        }
        Ok(())
    }

    /// The last grid point after the window's start, seconds.
    fn span(&self) -> f64 {
        (self.n - 1) as f64 / self.rate
    }

    /// `seen`: the samples the window `off` after `t_ref` had to wait for, per sensor
    /// (counted from the stream's start): its two samples after the last grid point and
    /// its first at or after `t_m + W`. For servo rows the rows holding every sensor's
    /// (a row carries them all). The most so far: a sample that had come stays come.
    fn wait_for(&mut self, t_ref: f64, off: f64, span: f64) {
        let w = self.window_s;
        let mut rows = 0;
        for (seen, b) in self.seen.iter_mut().zip(&self.buffers) {
            let ends = b.t.partition_point(|&v| off + w > v - t_ref);
            let need = b.base + (upto_last(b, t_ref, off, span) + 2).max(ends + 1);
            *seen = (*seen).max(need);
            rows = rows.max(*seen);
        }
        if self.servo_rows {
            self.seen.iter_mut().for_each(|s| *s = rows);
        }
    }

    /// `stalled`: the actual channel of a servo of the servo-error block holds the same
    /// number at every knot of window `m` (from the interval of its first grid point to
    /// the knot after its last): a frozen sensor, or a servo that no longer answers.
    pub(super) fn stalled(&self, t0: f64, m: usize) -> Option<SkipReason> {
        let (t_ref, frac) = grid_origin(t0);
        let off = rule_offset(frac, m, self.hop);
        let span = self.span();
        self.servos.iter().enumerate().find_map(|(s, sc)| {
            let (bi, col) = sc.actual;
            let b = &self.buffers[bi];
            if b.len() < 2 {
                return None;
            }
            let (lo, hi, _, _) = knots(&b.t, t_ref, off, span);
            let v0 = b.x[lo * b.c + col].to_bits();
            let still =
                (lo..=(hi + 1).min(b.len() - 1)).all(|k| b.x[k * b.c + col].to_bits() == v0);
            still.then_some(SkipReason::Stalled { servo: s })
        })
    }

    /// The stream's own skip rules, in this order: a `gap` (the one gap rule, the module
    /// docs of `channels.rs`: two samples of a sensor the window depends on more than
    /// `max_gap` apart; one result for the windows starting before the second sample
    /// after the gap when the window had to wait for it), for servo rows `non_finite`
    /// (a goal or actual reading the window depends on), `stalled`.
    pub(super) fn skip(&self, t0: f64, m: usize, first: f64) -> Option<WindowResult> {
        let (t_ref, frac) = grid_origin(t0);
        let off = rule_offset(frac, m, self.hop);
        let span = self.span();
        for (i, b) in self.buffers.iter().enumerate() {
            if b.len() < 2 {
                continue;
            }
            let (x, (_, _, a, z)) = (&b.t, knots(&b.t, t_ref, off, span));
            let Some(k) = (a..z).find(|&k| x[k + 1] - x[k] > self.max_gap) else {
                continue;
            };
            let after = x.get(k + 2).filter(|_| b.base + k + 2 < self.seen[i]);
            let end = match after {
                Some(&after) => self.gap_end(frac, m, after - t_ref),
                None => m + 1,
            };
            let reason = match self.servos.iter().position(|sc| sc.goal.0 == i) {
                // the servo face names the servo (its sensors share the rows' times)
                Some(servo) if self.servo_rows => SkipReason::Gap {
                    servo,
                    from: x[k],
                    to: x[k + 1],
                },
                _ => SkipReason::SensorGap {
                    sensor: self.sensors[i].name.clone(),
                    from: x[k],
                    to: x[k + 1],
                    max_gap: self.max_gap,
                },
            };
            return Some(self.skipped(t0, m, end - m, first, reason));
        }
        if self.servo_rows {
            for (s, sc) in self.servos.iter().enumerate() {
                let (g, ab) = (&self.buffers[sc.goal.0], &self.buffers[sc.actual.0]);
                if g.len() < 2 {
                    continue;
                }
                let (_, _, a, z) = knots(&g.t, t_ref, off, span);
                let finite = |k: usize| {
                    g.x[k * g.c + sc.goal.1].is_finite() && ab.x[k * ab.c + sc.actual.1].is_finite()
                };
                if let Some(k) = (a..=z).find(|&k| !finite(k)) {
                    let reason = SkipReason::NonFinite {
                        servo: s,
                        t: g.t[k],
                    };
                    return Some(self.skipped(t0, m, 1, first, reason));
                }
            }
        }
        let reason = self.stalled(t0, m)?;
        Some(self.skipped(t0, m, 1, first, reason))
    }

    /// The first window from `m + 1` on that starts at or after `after` (an offset):
    /// the windows before it span the gap whatever samples come later.
    fn gap_end(&self, frac: f64, m: usize, after: f64) -> usize {
        let skip = |k: usize| rule_offset(frac, k, self.hop) < after;
        let (mut end, mut step) = (m + 1, 1);
        while skip(end + step - 1) {
            end += step;
            step *= 2;
        }
        // skip(end - 1) holds; the first k in end..end+step-1 where it fails.
        let (mut lo, mut hi) = (end, end + step - 1);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if skip(mid) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// Samples of `b` up to the window's last grid point (`span` after `off`), by the
/// locator's own test.
fn upto_last(b: &Buffer, t_ref: f64, off: f64, span: f64) -> usize {
    b.t.partition_point(|&v| (v - t_ref) - off <= span)
}
