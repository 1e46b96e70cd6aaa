//! The multi-channel stream by the window rule (`features::window_rule`), for a feature
//! set with a servo-error block: window `m` at `t0 + m·hop`, each on its own grid.

use super::{grid_origin, rule_offset, ChannelStream};
use crate::error::{Error, Result};
use crate::features::window::{window_count, window_grid};
use crate::streaming::{Smoother, WindowResult};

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
            Some((count, count))
        } else {
            None
        };
        let span = (self.n - 1) as f64 / self.rate;
        loop {
            let m = self.next;
            let off = rule_offset(frac, m, self.hop);
            if let Some((count, _)) = limit {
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
                    .any(|b| b.len() - b.t.partition_point(|&v| (v - t_ref) - off <= span) < 2);
                if waiting {
                    break;
                }
            }
            if history.is_none() && self.smoothing.is_some() {
                *history = Some(self.smoother.clone());
            }
            let r = self.window(t0, usize::MAX, limit)?;
            self.next += r.n_windows;
            out.push(r);
        }
        Ok(())
    }

    /// [`ChannelStream::resample_window`] by the window rule: window `self.next` on its
    /// grid `k / rate` from its offset, each channel's pieces on the raw times (the
    /// arithmetic of `features::window_rule::PreparedSensors::window_into`).
    pub(super) fn rule_window(&mut self, t0: f64) -> Option<usize> {
        let (t_ref, _) = grid_origin(t0);
        let off = self.first_q(t0, self.next);
        let n = self.n;
        let n_channels = self.spec.n_channels();
        let sc = &mut self.scratch;
        window_grid(0.0, self.rate, n, &mut sc.rel);
        sc.window.clear();
        sc.window.resize(n * n_channels, 0.0);
        let mut col0 = 0;
        for b in &self.buffers {
            sc.located.locate_sorted_at(&b.t, t_ref, off, &sc.rel);
            let (lo, hi) = (sc.located.lo, sc.located.hi);
            for j in 0..b.c {
                sc.column.clear();
                sc.column.extend(b.x.iter().skip(j).step_by(b.c).copied());
                sc.hermite.build(&b.t, &sc.column, lo, hi);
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
}
