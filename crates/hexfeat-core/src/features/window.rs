//! The 660-feature window: grid, interpolation, error, phase bins, statistics, spectrum.

use crate::error::{short, Error, Result};
use crate::features::config::FeatureConfig;
use crate::features::layout::Layout;
use crate::features::pchip::{Hermite, Located};
use crate::features::phase::{gait_phase_into, phase_bin, PhaseScratch};
use crate::features::phase_stats::{bin_statistics, N_PHASE_STATS};
use crate::features::servo_log::ServoLog;
use crate::features::spectrum::{Spectrum, SpectrumScratch, N_SHAPE_STATS};

/// Most windows one call may produce; beyond it the hop is surely a mistake.
pub const MAX_WINDOWS: usize = 50_000_000;

/// Computes feature vectors for one configuration; plan once, use for every window.
///
/// Cheap to share between threads (`Sync`); each thread brings its own
/// [`WindowScratch`].
#[derive(Debug, Clone)]
pub struct WindowExtractor {
    config: FeatureConfig,
    layout: Layout,
    spectrum: Spectrum,
    n_grid: usize,
}

/// Reusable buffers of one thread; any scratch fits any extractor (it grows as needed).
#[derive(Debug, Default, Clone)]
pub struct WindowScratch {
    grid: Vec<f64>,
    located: Located,
    hermite: Hermite,
    hermite_actual: Hermite,
    goal: Vec<f64>,
    error: Vec<f64>,
    gait_goal: Vec<f64>,
    phase: Vec<f64>,
    phase_scratch: PhaseScratch,
    bins: Vec<Option<usize>>,
    order: Vec<usize>,
    bin_start: Vec<usize>,
    next: Vec<usize>,
    values: Vec<f64>,
    spectrum: SpectrumScratch,
}

impl WindowScratch {
    /// The gait phase (degrees, NaN where unused) of the last window computed.
    pub fn phase(&self) -> &[f64] {
        &self.phase
    }

    /// The servo error `e[k, s]` of the last window, column `s` at `[s*N..(s+1)*N]`.
    pub fn error(&self) -> &[f64] {
        &self.error
    }
}

/// Grid points `t_start + k / fs`, `k = 0..n` (the core builds them with `t_start = 0`,
/// relative to the window start).
pub fn window_grid(t_start: f64, fs: f64, n: usize, out: &mut Vec<f64>) {
    out.clear();
    out.extend((0..n).map(|k| t_start + k as f64 / fs));
}

/// Where the windows of a recording starting at `t_first` are measured from:
/// `(t_ref, frac)`, `t_ref` the whole seconds of `t_first` (towards zero) and `frac =
/// t_first - t_ref` (exact: the fraction of a float is a float). Window `m` starts
/// `window_offset(frac, m, hop)` seconds after `t_ref`, and the grids and the window
/// rule use the timestamps as `x - t_ref`, which is exact for Unix times (within a
/// factor two of `t_ref`): `t_first + m * hop`, rounded to the ~2e-7 s resolution of
/// a time near 1.7e9 s, is never computed. Timestamps shifted by whole seconds give the
/// same features, bit for bit; for `|t_first| < 1` (`t_ref = 0`) the arithmetic is that
/// of a window start `t_first + m * hop`.
pub fn window_origin(t_first: f64) -> (f64, f64) {
    let t_ref = t_first.trunc();
    (t_ref, t_first - t_ref)
}

/// Start of window `m` relative to `t_ref` (see [`window_origin`]).
#[inline]
pub fn window_offset(frac: f64, m: usize, hop: f64) -> f64 {
    frac + m as f64 * hop
}

/// Number of windows `t_first + m * hop` with `t_m + W <= t_last` (at least one, at
/// most [`MAX_WINDOWS`]; on the offsets of [`window_origin`]), computed without
/// allocating.
pub fn window_count(t_first: f64, t_last: f64, window_s: f64, hop: f64) -> Result<usize> {
    if !(hop.is_finite() && hop > 0.0) {
        return Err(Error::config(
            "hop",
            hop,
            "must be a positive finite duration in seconds",
        ));
    }
    // On offsets to the whole second of the first sample, as the windows' grids
    // (`window_origin`; for `|t_first| < 1` this is `t_m + W <= t_last`).
    let (t_ref, frac) = window_origin(t_first);
    let span = t_last - t_ref;
    let fits = |m: usize| window_offset(frac, m, hop) + window_s <= span;
    if !fits(0) {
        return Err(Error::NoWindow {
            arg: "t".into(),
            span: t_last - t_first,
            window: window_s,
        });
    }
    // Estimate the count, then settle it on the exact condition.
    let estimate = ((t_last - window_s - t_first) / hop).floor();
    if estimate >= MAX_WINDOWS as f64 {
        return Err(Error::config(
            "hop",
            hop,
            format!(
                "gives more than {MAX_WINDOWS} windows over {} s",
                t_last - t_first
            ),
        ));
    }
    let mut count = estimate as usize + 1;
    while count > 1 && !fits(count - 1) {
        count -= 1;
    }
    while fits(count) {
        count += 1;
    }
    Ok(count)
}

/// The hop rule of a stream, whose recording has no end yet: the rule of
/// [`window_count`] over one window length. A hop that is not a positive finite
/// duration, or that starts [`MAX_WINDOWS`] or more windows within one window length
/// `window_s` (each window's worth of samples would complete that many windows; a hop
/// of 1e-300 s never gets past the first sample), is a `Config` error on `hop`.
pub fn check_stream_hop(hop: f64, window_s: f64) -> Result<()> {
    if !(hop.is_finite() && hop > 0.0) {
        return Err(Error::config(
            "hop",
            hop,
            "must be a positive finite duration in seconds",
        ));
    }
    if (window_s / hop).floor() >= MAX_WINDOWS as f64 {
        return Err(Error::config(
            "hop",
            hop,
            format!(
                "gives more than {MAX_WINDOWS} windows per window of {window_s} s (at least {} s)",
                short(window_s / MAX_WINDOWS as f64)
            ),
        ));
    }
    Ok(())
}

/// Start times `t_first + m * hop` of all windows with `t_m + W <= t_last`.
pub fn window_starts(t_first: f64, t_last: f64, window_s: f64, hop: f64) -> Result<Vec<f64>> {
    let count = window_count(t_first, t_last, window_s, hop)?;
    Ok((0..count).map(|m| t_first + m as f64 * hop).collect())
}

impl WindowExtractor {
    /// Validate `config` and plan the spectrum.
    pub fn new(config: FeatureConfig) -> Result<Self> {
        config.validate()?;
        let n_grid = config.n_grid();
        let spectrum = Spectrum::new(n_grid, config.n_freq_bins, config.fs)?;
        Ok(WindowExtractor {
            layout: Layout::new(&config),
            config,
            spectrum,
            n_grid,
        })
    }

    pub fn config(&self) -> &FeatureConfig {
        &self.config
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Features per window.
    pub fn n_features(&self) -> usize {
        self.layout.len
    }

    pub(crate) fn check_log(&self, log: &ServoLog) -> Result<()> {
        if log.n_servos() != self.config.n_servos {
            return Err(Error::config(
                "goal, actual",
                format!("{} servo columns", log.n_servos()),
                format!(
                    "the config expects n_servos = {} columns",
                    self.config.n_servos
                ),
            ));
        }
        Ok(())
    }

    /// Interpolate every servo on the grid of the window starting `offset` seconds
    /// after `t0`; fills `scratch.error` and `scratch.gait_goal`. With `prepared` (the
    /// goal and actual pieces of every servo over the whole recording, `2 s` and
    /// `2 s + 1`) nothing is rebuilt per window.
    fn interpolate(
        &self,
        log: &ServoLog,
        (t0, offset): (f64, f64),
        scratch: &mut WindowScratch,
        prepared: Option<&[Hermite]>,
    ) -> Result<()> {
        let n = self.n_grid;
        // The grid `k / fs` relative to the window start, the timestamps as the exact
        // offsets `x - t0` to the first sample, then shifted by the window's `offset`:
        // features do not depend on the epoch of the timestamps (Unix time carries only
        // ~2e-7 s of resolution near 1.7e9 s, and `t0 + m * hop` would round to it;
        // see `Located::locate_sorted_at`), and a window is computed alike whichever
        // slice of the recording holds it.
        window_grid(0.0, self.config.fs, n, &mut scratch.grid);
        let (g0, g1) = (scratch.grid[0], scratch.grid[n - 1]);
        scratch.error.resize(n * log.n_servos(), 0.0);
        scratch.goal.resize(n, 0.0);
        for s in 0..log.n_servos() {
            let t = log.times(s);
            check_in_span(t, (t0, offset), (g0, g1), &format!("servo {s}"))?;
            // Shared timestamps: locate the grid once for all servos.
            if s == 0 || log.per_servo_times() {
                scratch
                    .located
                    .locate_sorted_at(t, t0, offset, &scratch.grid);
            }
            let at = &scratch.located;
            let e = &mut scratch.error[s * n..(s + 1) * n];
            let (hg, ha) = match prepared {
                Some(pieces) => (&pieces[2 * s], &pieces[2 * s + 1]),
                None => {
                    scratch.hermite.build(t, log.goal(s), at.lo, at.hi);
                    scratch.hermite_actual.build(t, log.actual(s), at.lo, at.hi);
                    (&scratch.hermite, &scratch.hermite_actual)
                }
            };
            // e = actual - goal, both interpolated in one pass.
            Hermite::eval_diff_into(
                (ha, log.actual(s)),
                (hg, log.goal(s)),
                at,
                &mut scratch.goal,
                e,
            );
            if s == self.config.phase_servo {
                scratch.gait_goal.clear();
                scratch.gait_goal.extend_from_slice(&scratch.goal);
            }
        }
        Ok(())
    }

    /// Goal and actual pieces of every servo over the whole recording (for
    /// [`WindowExtractor::recording`]: built once, shared by all windows).
    pub(crate) fn prepare(&self, log: &ServoLog) -> Vec<Hermite> {
        use rayon::prelude::*;
        (0..2 * log.n_servos())
            .into_par_iter()
            .map(|k| {
                let s = k / 2;
                let t = log.times(s);
                let y = if k % 2 == 0 {
                    log.goal(s)
                } else {
                    log.actual(s)
                };
                let mut h = Hermite::default();
                h.build(t, y, 0, t.len() - 1);
                h
            })
            .collect()
    }

    /// Gait phase of every grid sample from the reference servo's goal.
    fn phase(&self, scratch: &mut WindowScratch) -> Result<()> {
        scratch.phase.resize(self.n_grid, 0.0);
        gait_phase_into(
            &scratch.gait_goal,
            self.config.min_spacing(),
            self.config.period_samples(),
            &mut scratch.phase_scratch,
            &mut scratch.phase,
        )
    }

    /// Phase of every grid sample, then the samples grouped by bin in `order`.
    fn bin_samples(&self, scratch: &mut WindowScratch) -> Result<()> {
        let n_bins = self.config.n_phase_bins;
        self.phase(scratch)?;
        // Counting sort of the sample indices by bin, time order kept inside a bin.
        scratch.bin_start.clear();
        scratch.bin_start.resize(n_bins + 1, 0);
        scratch.bins.clear();
        scratch
            .bins
            .extend(scratch.phase.iter().map(|&phi| phase_bin(phi, n_bins)));
        for b in scratch.bins.iter().flatten() {
            scratch.bin_start[b + 1] += 1;
        }
        if let Some(b) = (0..n_bins).find(|&b| scratch.bin_start[b + 1] == 0) {
            return Err(Error::EmptyPhaseBin {
                arg: "goal".into(),
                bin: b,
                n_bins,
                at: String::new(),
            });
        }
        for b in 0..n_bins {
            scratch.bin_start[b + 1] += scratch.bin_start[b];
        }
        let used = scratch.bin_start[n_bins];
        scratch.order.resize(used, 0);
        scratch.next.clear();
        scratch.next.extend_from_slice(&scratch.bin_start);
        for (k, bin) in scratch.bins.iter().enumerate() {
            if let Some(b) = *bin {
                scratch.order[scratch.next[b]] = k;
                scratch.next[b] += 1;
            }
        }
        Ok(())
    }

    /// The feature vector of the window starting at `t_start`, written to `out`.
    pub fn window_into(
        &self,
        log: &ServoLog,
        t_start: f64,
        scratch: &mut WindowScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.window_with(log, (t_start, 0.0), scratch, out, None)
    }

    /// The feature vector of the window starting `offset` seconds after `t0`, written
    /// to `out`: the grid and the interpolation use the timestamps as `(x - t0) -
    /// offset`, so the window's start `t0 + offset` is never rounded to the resolution
    /// of a large `t0`. Equal, bit for bit, to [`WindowExtractor::window_into`] at
    /// `t_start = offset` for `t0 = 0`. [`WindowExtractor::recording`] and the stream
    /// compute window `m` with `(t0, offset)` from [`window_origin`] and
    /// [`window_offset`].
    pub fn window_into_at(
        &self,
        log: &ServoLog,
        t0: f64,
        offset: f64,
        scratch: &mut WindowScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.window_with(log, (t0, offset), scratch, out, None)
    }

    /// [`WindowExtractor::window_into_at`] with optionally prepared pieces.
    pub(crate) fn window_with(
        &self,
        log: &ServoLog,
        (t0, offset): (f64, f64),
        scratch: &mut WindowScratch,
        out: &mut [f64],
        prepared: Option<&[Hermite]>,
    ) -> Result<()> {
        crate::error::check_finite("t_start", &[t0, offset])?;
        let t_start = t0 + offset;
        if out.len() != self.layout.len {
            return Err(Error::shape(
                "out",
                format!("{} features", self.layout.len),
                format!("{}", out.len()),
            ));
        }
        self.check_log(log)?;
        self.interpolate(log, (t0, offset), scratch, prepared)?;
        self.features_after_interpolation(t_start, scratch, out)
    }

    /// The features of a window whose servo error is already on its grid: `error`
    /// column-major (`N` values per servo, `e = actual - goal`) and `gait_goal` the
    /// reference servo's goal on the grid, as [`WindowExtractor::window_into_at`]
    /// interpolates them; the stages after the interpolation (phase, bins, statistics,
    /// spectrum, the overflow check), bit for bit. `t_start` only names the window in
    /// an error. The entry of the feature-set block `ServoError`
    /// ([`crate::features::featureset::Block::ServoError`]).
    pub fn features_from_error(
        &self,
        error: &[f64],
        gait_goal: &[f64],
        t_start: f64,
        scratch: &mut WindowScratch,
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.n_grid;
        if error.len() != n * self.config.n_servos || gait_goal.len() != n {
            return Err(Error::shape(
                "error",
                format!(
                    "{} grid values per servo for {} servos",
                    n, self.config.n_servos
                ),
                format!("{} values, {} of the goal", error.len(), gait_goal.len()),
            ));
        }
        if out.len() != self.layout.len {
            return Err(Error::shape(
                "out",
                format!("{} features", self.layout.len),
                format!("{}", out.len()),
            ));
        }
        scratch.error.clear();
        scratch.error.extend_from_slice(error);
        scratch.gait_goal.clear();
        scratch.gait_goal.extend_from_slice(gait_goal);
        self.features_after_interpolation(t_start, scratch, out)
    }

    /// The stages of a window after the interpolation filled `scratch.error` and
    /// `scratch.gait_goal`.
    fn features_after_interpolation(
        &self,
        t_start: f64,
        scratch: &mut WindowScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.bin_samples(scratch)
            .map_err(|e| e.in_window(t_start))?;
        let n = self.n_grid;
        let layout = &self.layout;
        let n_bins = self.config.n_phase_bins;
        for s in 0..self.config.n_servos {
            let e = &scratch.error[s * n..(s + 1) * n];
            for b in 0..n_bins {
                let idx = &scratch.order[scratch.bin_start[b]..scratch.bin_start[b + 1]];
                scratch.values.clear();
                scratch.values.extend(idx.iter().map(|&k| e[k]));
                let at = layout.phase(s, b, 0);
                bin_statistics(&mut scratch.values, &mut out[at..at + N_PHASE_STATS]);
            }
            let (a0, sh0) = (layout.amp(s, 0), layout.shape(s, 0));
            let (head, tail) = out.split_at_mut(sh0);
            let energy = self.spectrum.features_into(
                e,
                &mut scratch.spectrum,
                &mut head[a0..a0 + self.config.n_freq_bins],
                &mut tail[..N_SHAPE_STATS],
            )?;
            out[layout.energy(s)] = energy;
        }
        self.check_features(out, &scratch.error)
    }

    /// Finite input must give finite features: an overflow (errors near 1e155 square
    /// to infinity in the energy, sums of values near 1e308 overflow) is an error that
    /// names the feature and the size of the error signal.
    fn check_features(&self, out: &[f64], error: &[f64]) -> Result<()> {
        let Some(j) = out.iter().position(|v| !v.is_finite()) else {
            return Ok(());
        };
        let n = self.n_grid;
        let s = self.layout.servo_of(j);
        let e = &error[s * n..(s + 1) * n];
        let peak = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        Err(Error::NonFiniteOutput {
            arg: "goal/actual".into(),
            what: format!("feature {}", self.layout.name(j)),
            value: out[j],
            cause: format!(
                "the servo error of servo {s} is too large for double precision (|e| up to {peak:e})"
            ),
        })
    }

    /// The feature vector of the window starting at `t_start`.
    pub fn window(&self, log: &ServoLog, t_start: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.layout.len];
        self.window_into(log, t_start, &mut WindowScratch::default(), &mut out)?;
        Ok(out)
    }

    /// The servo error on the window grid (column-major, `N` per servo) and its phase.
    pub fn window_error_and_phase(
        &self,
        log: &ServoLog,
        t_start: f64,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        crate::error::check_finite("t_start", &[t_start])?;
        self.check_log(log)?;
        let mut scratch = WindowScratch::default();
        self.interpolate(log, (t_start, 0.0), &mut scratch, None)?;
        if let Some(k) = scratch.error.iter().position(|v| !v.is_finite()) {
            let n = self.n_grid;
            return Err(Error::NonFiniteOutput {
                arg: "goal/actual".into(),
                what: format!("the error of servo {} at grid point {}", k / n, k % n),
                value: scratch.error[k],
                cause: "actual - goal overflows double precision".into(),
            });
        }
        self.phase(&mut scratch).map_err(|e| e.in_window(t_start))?;
        Ok((scratch.error, scratch.phase))
    }
}

/// A window's grid `[g0, g1]` (seconds after its start `t0 + offset`) lies inside the
/// samples `t` (on the offsets `(t - t0) - offset`), else `OutOfSpan` naming the first or
/// last grid point and `who` (`servo 3`, `sensor 1`): the one out-of-span rule of the
/// servo path and the window rule.
pub(crate) fn check_in_span(
    t: &[f64],
    (t0, offset): (f64, f64),
    (g0, g1): (f64, f64),
    who: &str,
) -> Result<()> {
    let rel = |v: f64| (v - t0) - offset;
    let (lo, hi) = (t[0], t[t.len() - 1]);
    if g0 >= rel(lo) && g1 <= rel(hi) {
        return Ok(());
    }
    let t_start = t0 + offset;
    let (what, value) = if g0 < rel(lo) {
        ("first grid point", g0 + t_start)
    } else {
        ("last grid point", g1 + t_start)
    };
    Err(Error::OutOfSpan {
        arg: "t_start".into(),
        what: format!("window at t_start = {}: {what}", short(t_start)),
        value,
        lo,
        hi,
        column: format!(" of {who}'s timestamps"),
    })
}
