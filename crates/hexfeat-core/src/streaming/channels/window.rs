//! One window of the multi-channel stream: every channel interpolated onto the
//! window's grid, the skip rules, the feature set's blocks and the model.

use std::sync::Arc;

use super::{grid_origin, ChannelStream};
use crate::error::{Error, Result};
use crate::features::featureset::Block;
use crate::features::pchip::Hermite;
use crate::features::window::{window_grid, WindowExtractor};
use crate::streaming::{Outcome, SkipReason, WindowResult};

impl ChannelStream {
    /// Window `self.next` on its grid `k / rate` from its offset into `scratch.window`
    /// (row-major, `n × C`): each channel's pieces on the buffered raw times, the
    /// arithmetic of `features::window_rule::PreparedSensors::window_into`. The sensor
    /// of the first value that is not finite (an overflow of the interpolant), if any.
    pub(super) fn resample_window(&mut self, t0: f64) -> Option<usize> {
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

    /// Window `self.next`: its result (for a gap, one result for all the windows it
    /// stands for).
    pub(super) fn window(&mut self, t0: f64) -> Result<WindowResult> {
        let m = self.next;
        let first = self.start_time(t0, m);
        if let Some(r) = self.skip(t0, m, first) {
            return Ok(r);
        }
        // Servo rows and a set that is one servo-error block: the servo path's own
        // interpolation (goal and actual on one time vector, in one pass).
        let servo_only = match self.spec.blocks() {
            [Block::ServoError { extractor, .. }] if self.servo_rows => Some(Arc::clone(extractor)),
            _ => None,
        };
        let bad = match &servo_only {
            Some(ex) => self.servo_interpolate(t0, ex),
            None => self.resample_window(t0),
        };
        if let Some(s) = bad {
            let reason = SkipReason::Overflow(format!(
                "sensor '{}': the window starting at t = {first} s: the interpolated samples are not finite (the slopes of the data overflow double precision)",
                self.sensors[s].name
            ));
            return Ok(self.skipped(t0, m, 1, first, reason));
        }
        let sc = &mut self.scratch;
        let computed = match &servo_only {
            Some(ex) => ex.features_from_error(
                &sc.error,
                &sc.gait_goal,
                first,
                &mut sc.servo,
                &mut sc.features,
            ),
            None => self
                .spec
                .window_into_at(&sc.window, first, &mut sc.feature, &mut sc.features),
        }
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

    /// For servo rows and a set that is one servo-error block: every servo's error
    /// `actual - goal` on window `self.next`'s grid into `scratch.error` (column-major)
    /// and the reference servo's goal into `scratch.gait_goal`, with the arithmetic of
    /// `WindowExtractor::window_into_at` (the grid located once per time vector, goal
    /// and actual pieces on the window's intervals, evaluated in one pass): the same
    /// values as interpolating each channel and subtracting. The sensor of the first
    /// servo whose values are not finite, if any.
    fn servo_interpolate(&mut self, t0: f64, ex: &WindowExtractor) -> Option<usize> {
        let (t_ref, _) = grid_origin(t0);
        let off = self.first_q(t0, self.next);
        let n = self.n;
        let phase = ex.config().phase_servo;
        let sc = &mut self.scratch;
        window_grid(0.0, self.rate, n, &mut sc.rel);
        sc.error.clear();
        sc.error.resize(n * self.servos.len(), 0.0);
        sc.values.clear();
        sc.values.resize(n, 0.0);
        let mut located = usize::MAX;
        for (s, servo) in self.servos.iter().enumerate() {
            let ((gb, gc), (ab, ac)) = (servo.goal, servo.actual);
            // the servo face's goal and actual share their times (one buffer, or
            // `goal` and `actual` filled from the same rows)
            let (bg, ba) = (&self.buffers[gb], &self.buffers[ab]);
            if located != gb {
                sc.located.locate_sorted_at(&bg.t, t_ref, off, &sc.rel);
                located = gb;
            }
            let (lo, hi) = (sc.located.lo, sc.located.hi);
            sc.column.clear();
            sc.column
                .extend(bg.x.iter().skip(gc).step_by(bg.c).copied());
            sc.column_actual.clear();
            sc.column_actual
                .extend(ba.x.iter().skip(ac).step_by(ba.c).copied());
            sc.hermite.build(&bg.t, &sc.column, lo, hi);
            sc.hermite_actual.build(&bg.t, &sc.column_actual, lo, hi);
            Hermite::eval_diff_into(
                (&sc.hermite_actual, &sc.column_actual),
                (&sc.hermite, &sc.column),
                &sc.located,
                &mut sc.values,
                &mut sc.error[s * n..(s + 1) * n],
            );
            if s == phase {
                sc.gait_goal.clear();
                sc.gait_goal.extend_from_slice(&sc.values);
            }
        }
        // a goal or actual value that is not finite makes the error not finite
        let bad = sc.error.iter().position(|v| !v.is_finite())? / n;
        Some(self.servos[bad].goal.0)
    }
}
