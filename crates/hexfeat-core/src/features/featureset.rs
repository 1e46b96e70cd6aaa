//! A multi-channel feature set with its channels resolved: the blocks of
//! `hexfeat.features.featureset.FeatureSet` over channel indices, and the feature
//! vector of one window (`FeatureSet.transform` of one segment), bit for bit.
//!
//! Python resolves the channel patterns against the recording's channels and hands the
//! indices here; the blocks are laid out one after another in the set's order:
//!
//! - [`Block::PeriodStats`]: Hoffmann's 19 period features per channel
//!   ([`crate::features::period`]), channel after channel;
//! - [`Block::PhaseBins`]: the gait phase of the window from the `reference` channel
//!   ([`crate::features::phase::gait_phase_into`] with `D = max(1, round(0.5 P fs))` and the
//!   nominal period `P fs`, as `FeatureConfig(fs, gait_period=P)` gives them), then the
//!   phase-bin statistics of the channels ([`crate::features::channel_blocks::phase_bin_block`]);
//! - [`Block::Spectrum`]: the frequency block of the channels
//!   ([`crate::features::channel_blocks::spectrum_block`]);
//! - [`Block::ServoError`]: Best et al.'s 660 servo-error features (docs/math.md §1)
//!   over `goal` and `actual` channels, one pair per servo: `e = actual - goal` on the
//!   window's grid, the gait phase from the reference servo's goal, then the servo
//!   path's stages ([`WindowExtractor::features_from_error`]); on windows cut by the
//!   window rule ([`crate::features::window_rule`]) bit for bit `window_features` /
//!   `recording_features`;
//! - [`Block::GravityAligned`]: the gravity-aligned IMU channels of the window
//!   ([`crate::features::gravity`]: `|a|`, `a·ĝ`, `|a − (a·ĝ)ĝ|` and, with a gyroscope,
//!   the same of `ω`, `ĝ` the window's mean acceleration direction), then the 19 period
//!   features of each, channel after channel (`hexfeat.features.invariant.GravityAligned`
//!   to a few ulps: NumPy's dot products are BLAS calls);
//! - [`Block::Demeaned`]: the period features of each channel minus its window mean,
//!   without `mean` and `integral` ([`crate::features::invariant`], 17 per channel);
//! - [`Block::SpeedNormalised`]: the scale features of each channel's period features
//!   over `v̄ + floor_mps`, `v̄` the window's mean absolute speed over the `speed`
//!   channels ([`crate::features::invariant`], 8 per channel);
//! - [`Block::VibrationPerSpeed`]: the vibration of the gravity-aligned `a_vert`,
//!   `a_horiz`, `w_horiz` per unit of speed, in logs ([`crate::features::vibration`],
//!   11 per derived channel, 33 in all);
//! - [`Block::External`]: a block computed outside the core ([`ExternalBlock`]: the
//!   bindings call a Python extractor the core does not have), given the whole window.

use crate::error::{Error, Result};
use crate::features::channel_blocks::{phase_bin_block, spectrum_block};
use crate::features::gravity::{check_channels, gravity_aligned_into};
use crate::features::invariant::{
    demeaned_into, mean_abs_speed, speed_normalised_into, DEMEANED_FEATURES, SPEED_SCALED_FEATURES,
};
use crate::features::period::{PeriodScratch, MIN_PERIOD_SAMPLES, N_PERIOD_FEATURES};
use crate::features::phase::{gait_phase_into, PhaseScratch};
use crate::features::phase_stats::N_PHASE_STATS;
use crate::features::spectrum::N_SHAPE_STATS;
use crate::features::vibration::{
    vibration_per_speed_into, VIBRATION_CHANNELS, VIBRATION_FEATURES,
};
use crate::features::window::{WindowExtractor, WindowScratch};
use std::sync::Arc;

/// Most bins of a block (the core's bound on phase and frequency bins).
pub const MAX_BINS: usize = 100_000;

/// A block computed outside the core, e.g. by a Python extractor: `width` features of
/// one window. Errors: `NoGaitCycle` / `EmptyPhaseBin` skip the window for its phase,
/// `NonFiniteOutput` for an overflow; any other error is the caller's.
pub trait ExternalBlock: Send + Sync + std::fmt::Debug {
    /// The features of the window `x` (row-major, `n × n_channels`: every channel of
    /// the set) into `out`.
    fn features(&self, x: &[f64], n_channels: usize, out: &mut [f64]) -> Result<()>;
}

/// One extractor of a feature set, over resolved channel indices.
#[derive(Debug, Clone)]
pub enum Block {
    PeriodStats {
        channels: Vec<usize>,
    },
    PhaseBins {
        channels: Vec<usize>,
        reference: usize,
        n_bins: usize,
        gait_period_s: f64,
    },
    Spectrum {
        channels: Vec<usize>,
        n_bins: usize,
    },
    /// The servo-error block: `goal[s]` and `actual[s]` the channels of servo `s`
    /// (`config.n_servos` of each), the extractor's config giving the bins, the
    /// reference servo and the grid (`fs` the set's rate, `N = round(W fs)` samples).
    ServoError {
        goal: Vec<usize>,
        actual: Vec<usize>,
        extractor: Arc<WindowExtractor>,
    },
    /// The gravity-aligned block: `channels` the accelerometer's three (x, y, z) then,
    /// optionally, the gyroscope's three; `19 × channels.len()` features.
    GravityAligned {
        channels: Vec<usize>,
    },
    /// The period features of `channels` minus their window means, without `mean` and
    /// `integral`: `17 × channels.len()` features.
    Demeaned {
        channels: Vec<usize>,
    },
    /// The scale features of the period features of `channels` divided by `v̄ +
    /// floor_mps`, `v̄` the window's mean `|v|` over the `speed` channels:
    /// `8 × channels.len()` features.
    SpeedNormalised {
        channels: Vec<usize>,
        speed: Vec<usize>,
        floor_mps: f64,
    },
    /// The vibration of the gravity-aligned channels per unit of speed: `channels` the
    /// accelerometer's three then the gyroscope's three, `speed` and `floor_mps` as
    /// `SpeedNormalised`'s; `3 × 11` features.
    VibrationPerSpeed {
        channels: Vec<usize>,
        speed: Vec<usize>,
        floor_mps: f64,
    },
    External {
        width: usize,
        block: std::sync::Arc<dyn ExternalBlock>,
    },
}

impl Block {
    fn channels(&self) -> &[usize] {
        match self {
            Block::PeriodStats { channels }
            | Block::GravityAligned { channels }
            | Block::Demeaned { channels }
            | Block::SpeedNormalised { channels, .. }
            | Block::VibrationPerSpeed { channels, .. }
            | Block::PhaseBins { channels, .. }
            | Block::Spectrum { channels, .. } => channels,
            Block::ServoError { goal, .. } => goal,
            Block::External { .. } => &[],
        }
    }

    /// Features of this block.
    pub fn n_features(&self) -> usize {
        let c = self.channels().len();
        match self {
            Block::PeriodStats { .. } | Block::GravityAligned { .. } => c * N_PERIOD_FEATURES,
            Block::Demeaned { .. } => c * DEMEANED_FEATURES.len(),
            Block::SpeedNormalised { .. } => c * SPEED_SCALED_FEATURES.len(),
            Block::VibrationPerSpeed { .. } => VIBRATION_CHANNELS.len() * VIBRATION_FEATURES.len(),
            Block::PhaseBins { n_bins, .. } => c * n_bins * N_PHASE_STATS,
            Block::Spectrum { n_bins, .. } => c * (n_bins + N_SHAPE_STATS + 1),
            Block::ServoError { extractor, .. } => extractor.n_features(),
            Block::External { width, .. } => *width,
        }
    }
}

/// The blocks of a feature set over a recording of `n_channels` channels sampled at
/// `rate_hz` on the common grid.
#[derive(Debug, Clone)]
pub struct FeatureSetSpec {
    blocks: Vec<Block>,
    n_channels: usize,
    rate_hz: f64,
    n_features: usize,
}

/// Reusable buffers of [`FeatureSetSpec::window_into`].
#[derive(Debug, Default)]
pub struct FeatureScratch {
    period: Option<PeriodScratch>,
    phase: PhaseScratch,
    phi: Vec<f64>,
    column: Vec<f64>,
    picked: Vec<f64>,
    servo: WindowScratch,
    error: Vec<f64>,
    aligned: Vec<f64>,
    full: Vec<f64>,
}

impl FeatureSetSpec {
    /// A checked set: at least one block, every block over one or more channels below
    /// `n_channels` (the reference too), bins from 1 to [`MAX_BINS`], a positive finite
    /// gait period and rate.
    pub fn new(blocks: Vec<Block>, n_channels: usize, rate_hz: f64) -> Result<Self> {
        if blocks.is_empty() {
            return Err(Error::shape("blocks", "one or more blocks", "none"));
        }
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(Error::config(
                "rate_hz",
                rate_hz,
                "must be a positive finite rate in Hz",
            ));
        }
        for (i, b) in blocks.iter().enumerate() {
            let arg = format!("blocks[{i}].channels");
            if let Block::External { width, .. } = b {
                if *width == 0 || *width > crate::features::config::MAX_FEATURES {
                    return Err(Error::config(
                        &format!("blocks[{i}].width"),
                        width,
                        format!(
                            "must be between 1 and {}",
                            crate::features::config::MAX_FEATURES
                        ),
                    ));
                }
                continue;
            }
            if b.channels().is_empty() {
                return Err(Error::shape(&arg, "one or more channels", "none"));
            }
            if let Some(&c) = b.channels().iter().find(|&&c| c >= n_channels) {
                return Err(Error::shape(
                    &arg,
                    format!("channel indices below {n_channels}"),
                    format!("index {c}"),
                ));
            }
            match b {
                Block::PeriodStats { .. } | Block::Demeaned { .. } | Block::External { .. } => {}
                Block::SpeedNormalised {
                    speed, floor_mps, ..
                } => check_speed(i, speed, *floor_mps, n_channels)?,
                Block::GravityAligned { channels } => check_channels(&arg, channels, n_channels)?,
                Block::VibrationPerSpeed {
                    channels,
                    speed,
                    floor_mps,
                } => {
                    if channels.len() != 6 {
                        return Err(Error::shape(
                            &arg,
                            "the accelerometer's 3 channels then the gyroscope's 3",
                            format!("{} channels", channels.len()),
                        ));
                    }
                    check_channels(&arg, channels, n_channels)?;
                    check_speed(i, speed, *floor_mps, n_channels)?;
                }
                Block::ServoError {
                    goal,
                    actual,
                    extractor,
                } => check_servo_block(i, (goal, actual), extractor, n_channels, rate_hz)?,
                Block::PhaseBins {
                    reference,
                    n_bins,
                    gait_period_s,
                    ..
                } => {
                    if *reference >= n_channels {
                        return Err(Error::shape(
                            &format!("blocks[{i}].reference"),
                            format!("a channel index below {n_channels}"),
                            format!("index {reference}"),
                        ));
                    }
                    check_bins(i, *n_bins)?;
                    if !(gait_period_s.is_finite() && *gait_period_s > 0.0) {
                        return Err(Error::config(
                            &format!("blocks[{i}].gait_period_s"),
                            gait_period_s,
                            "must be a positive finite duration in seconds",
                        ));
                    }
                }
                Block::Spectrum { n_bins, .. } => check_bins(i, *n_bins)?,
            }
        }
        let n_features = blocks.iter().map(Block::n_features).sum();
        Ok(FeatureSetSpec {
            blocks,
            n_channels,
            rate_hz,
            n_features,
        })
    }

    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    pub fn n_channels(&self) -> usize {
        self.n_channels
    }

    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Length of the feature vector.
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// Whether windows of `n` grid samples can be computed: the period features need 6
    /// samples, a spectrum of `K` bins `2 (K - 1)`.
    pub fn check_window(&self, n: usize) -> Result<()> {
        for b in &self.blocks {
            match b {
                Block::PeriodStats { .. }
                | Block::GravityAligned { .. }
                | Block::Demeaned { .. }
                | Block::SpeedNormalised { .. }
                | Block::VibrationPerSpeed { .. }
                    if n < MIN_PERIOD_SAMPLES =>
                {
                    return Err(Error::config(
                        "window_s",
                        n,
                        format!(
                            "the period features need windows of at least {MIN_PERIOD_SAMPLES} grid samples"
                        ),
                    ));
                }
                Block::ServoError { extractor, .. } if extractor.config().n_grid() != n => {
                    return Err(Error::config(
                        "window_s",
                        n,
                        format!(
                            "the servo-error block needs windows of N = round(W fs) = {} grid samples (W = {} s, the config's cycles_per_window * gait_period)",
                            extractor.config().n_grid(),
                            extractor.config().window_s()
                        ),
                    ));
                }
                Block::Spectrum { n_bins, .. } if *n_bins > n / 2 + 1 => {
                    return Err(Error::config(
                        "n_bins",
                        n_bins,
                        format!(
                            "{n_bins} frequency bins need at least {} samples, got {n}",
                            2 * (n_bins - 1)
                        ),
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The feature vector of one window `x` (row-major, `n × n_channels`) into `out`
    /// (`n_features` values). Errors: a wrong shape, non-finite samples, a reference
    /// without a gait cycle (`NoGaitCycle`), an empty phase bin (`EmptyPhaseBin`), or
    /// features that overflow (`NonFinite` naming the feature).
    pub fn window_into(
        &self,
        x: &[f64],
        scratch: &mut FeatureScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.window_into_at(x, f64::NAN, scratch, out)
    }

    /// [`FeatureSetSpec::window_into`] of the window starting at `t_start` seconds (it
    /// only names the window in a phase error of the servo-error block).
    pub fn window_into_at(
        &self,
        x: &[f64],
        t_start: f64,
        scratch: &mut FeatureScratch,
        out: &mut [f64],
    ) -> Result<()> {
        let c = self.n_channels;
        if x.is_empty() || !x.len().is_multiple_of(c) {
            return Err(Error::shape(
                "x",
                format!("a row-major (n, {c}) window"),
                format!("{} values", x.len()),
            ));
        }
        if out.len() != self.n_features {
            return Err(Error::shape(
                "out",
                format!("{} values", self.n_features),
                out.len().to_string(),
            ));
        }
        let n = x.len() / c;
        let fs = self.rate_hz;
        let mut at = 0;
        for b in &self.blocks {
            let width = b.n_features();
            let dst = &mut out[at..at + width];
            at += width;
            if let Block::External { block, .. } = b {
                block.features(x, c, dst)?;
                continue;
            }
            if let Block::ServoError {
                goal,
                actual,
                extractor,
            } = b
            {
                if extractor.config().n_grid() != n {
                    self.check_window(n)?;
                }
                servo_error(x, c, (goal, actual), extractor, t_start, scratch, dst)?;
                continue;
            }
            if let Block::GravityAligned { channels } = b {
                gravity_aligned_into(x, c, channels, &mut scratch.aligned)?;
                let period = scratch.period.get_or_insert_with(PeriodScratch::new);
                period.period(&scratch.aligned, channels.len(), fs, dst)?;
                continue;
            }
            if let Block::VibrationPerSpeed {
                channels,
                speed,
                floor_mps,
            } = b
            {
                if n < MIN_PERIOD_SAMPLES {
                    self.check_window(n)?;
                }
                let v = mean_abs_speed(x, c, speed)?;
                gravity_aligned_into(x, c, channels, &mut scratch.aligned)?;
                vibration_per_speed_into(&scratch.aligned, fs, (v + floor_mps).ln(), dst)?;
                continue;
            }
            pick(x, c, b.channels(), &mut scratch.picked);
            let k = b.channels().len();
            match b {
                Block::PeriodStats { .. } => {
                    let period = scratch.period.get_or_insert_with(PeriodScratch::new);
                    period.period(&scratch.picked, k, fs, dst)?;
                }
                Block::Demeaned { .. } => {
                    let period = scratch.period.get_or_insert_with(PeriodScratch::new);
                    demeaned_into(&mut scratch.picked, k, fs, period, &mut scratch.full, dst)?;
                }
                Block::SpeedNormalised {
                    speed, floor_mps, ..
                } => {
                    let v = mean_abs_speed(x, c, speed)?;
                    let period = scratch.period.get_or_insert_with(PeriodScratch::new);
                    speed_normalised_into(
                        &scratch.picked,
                        k,
                        fs,
                        v + floor_mps,
                        period,
                        &mut scratch.full,
                        dst,
                    )?;
                }
                Block::PhaseBins {
                    reference,
                    n_bins,
                    gait_period_s,
                    ..
                } => {
                    scratch.column.clear();
                    scratch
                        .column
                        .extend(x.iter().skip(*reference).step_by(c).copied());
                    crate::error::check_finite("g", &scratch.column)?;
                    let min_spacing = ((0.5 * gait_period_s * fs).round() as usize).max(1);
                    scratch.phi.clear();
                    scratch.phi.resize(n, 0.0);
                    gait_phase_into(
                        &scratch.column,
                        min_spacing,
                        gait_period_s * fs,
                        &mut scratch.phase,
                        &mut scratch.phi,
                    )?;
                    let v = phase_bin_block(&scratch.picked, k, &scratch.phi, *n_bins)?;
                    dst.copy_from_slice(&v);
                }
                Block::External { .. }
                | Block::ServoError { .. }
                | Block::GravityAligned { .. }
                | Block::VibrationPerSpeed { .. } => {}
                Block::Spectrum { n_bins, .. } => {
                    if *n_bins > n / 2 + 1 {
                        self.check_window(n)?;
                    }
                    let v = spectrum_block(&scratch.picked, k, fs, *n_bins)?;
                    dst.copy_from_slice(&v);
                }
            }
        }
        Ok(())
    }

    /// [`FeatureSetSpec::window_into`] into a new vector.
    pub fn window(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.n_features];
        self.window_into(x, &mut FeatureScratch::default(), &mut out)?;
        Ok(out)
    }
}

/// The servo-error block of window `x` (`c` channels) into `dst`: the error `actual -
/// goal` column by column and the reference servo's goal, then the servo path's stages.
fn servo_error(
    x: &[f64],
    c: usize,
    (goal, actual): (&[usize], &[usize]),
    extractor: &WindowExtractor,
    t_start: f64,
    scratch: &mut FeatureScratch,
    dst: &mut [f64],
) -> Result<()> {
    let n = x.len() / c;
    scratch.error.clear();
    for (&g, &a) in goal.iter().zip(actual) {
        scratch
            .error
            .extend(x.chunks_exact(c).map(|row| row[a] - row[g]));
    }
    let reference = goal[extractor.config().phase_servo];
    scratch.column.clear();
    scratch
        .column
        .extend(x.iter().skip(reference).step_by(c).copied());
    debug_assert_eq!(scratch.column.len(), n);
    extractor.features_from_error(
        &scratch.error,
        &scratch.column,
        t_start,
        &mut scratch.servo,
        dst,
    )
}

/// A servo-error block fits: as many `actual` as `goal` channels (checked with the
/// others), `config.n_servos` of each, below `n_channels`, at the set's rate.
fn check_servo_block(
    i: usize,
    (goal, actual): (&[usize], &[usize]),
    extractor: &WindowExtractor,
    n_channels: usize,
    rate_hz: f64,
) -> Result<()> {
    let config = extractor.config();
    for (what, chans) in [("goal", goal), ("actual", actual)] {
        if chans.len() != config.n_servos {
            return Err(Error::shape(
                &format!("blocks[{i}].{what}"),
                format!("{} channels (the config's n_servos)", config.n_servos),
                format!("{}", chans.len()),
            ));
        }
    }
    if let Some(&c) = actual.iter().find(|&&c| c >= n_channels) {
        return Err(Error::shape(
            &format!("blocks[{i}].actual"),
            format!("channel indices below {n_channels}"),
            format!("index {c}"),
        ));
    }
    if config.fs != rate_hz {
        return Err(Error::config(
            &format!("blocks[{i}].config.fs"),
            config.fs,
            format!("must be the feature set's rate, {rate_hz} Hz"),
        ));
    }
    Ok(())
}

/// A `SpeedNormalised` block's speed channels (one or more, below `n_channels`) and
/// its positive finite floor.
fn check_speed(i: usize, speed: &[usize], floor_mps: f64, n_channels: usize) -> Result<()> {
    let arg = format!("blocks[{i}].speed");
    if speed.is_empty() {
        return Err(Error::shape(&arg, "one or more speed channels", "none"));
    }
    if let Some(&c) = speed.iter().find(|&&c| c >= n_channels) {
        return Err(Error::shape(
            &arg,
            format!("channel indices below {n_channels}"),
            format!("index {c}"),
        ));
    }
    if !(floor_mps.is_finite() && floor_mps > 0.0) {
        return Err(Error::config(
            &format!("blocks[{i}].floor_mps"),
            floor_mps,
            "must be a positive finite speed in m/s",
        ));
    }
    Ok(())
}

fn check_bins(i: usize, n_bins: usize) -> Result<()> {
    if n_bins == 0 || n_bins > MAX_BINS {
        return Err(Error::config(
            &format!("blocks[{i}].n_bins"),
            n_bins,
            format!("must be between 1 and {MAX_BINS}"),
        ));
    }
    Ok(())
}

/// The columns `channels` of row-major `x` (`n_channels` wide) into `out`, row-major.
fn pick(x: &[f64], n_channels: usize, channels: &[usize], out: &mut Vec<f64>) {
    out.clear();
    for row in x.chunks_exact(n_channels) {
        out.extend(channels.iter().map(|&j| row[j]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::period::period_features;

    fn signal(n: usize, c: usize) -> Vec<f64> {
        (0..n * c)
            .map(|i| {
                let (r, j) = ((i / c) as f64, (i % c) as f64);
                (0.31 * r + j).sin() * (1.0 + j) + 0.01 * r
            })
            .collect()
    }

    #[test]
    fn blocks_are_their_kernels_one_after_another() {
        let (n, c) = (100, 4);
        let x = signal(n, c);
        let spec = FeatureSetSpec::new(
            vec![
                Block::PeriodStats {
                    channels: vec![2, 0],
                },
                Block::PhaseBins {
                    channels: vec![1],
                    reference: 3,
                    n_bins: 4,
                    gait_period_s: 0.2,
                },
                Block::Spectrum {
                    channels: vec![0, 3],
                    n_bins: 5,
                },
            ],
            c,
            50.0,
        )
        .unwrap();
        assert_eq!(spec.n_features(), 2 * 19 + 4 * 5 + 2 * 10);
        let got = spec.window(&x).unwrap();
        let mut sub = Vec::new();
        pick(&x, c, &[2, 0], &mut sub);
        assert_eq!(got[..38], period_features(&sub, 2, 50.0).unwrap()[..]);
        pick(&x, c, &[0, 3], &mut sub);
        assert_eq!(
            got[58..],
            spectrum_block(&sub, 2, 50.0, 5).unwrap()[..],
            "spectrum"
        );
    }

    #[test]
    fn gravity_aligned_is_the_period_features_of_its_channels() {
        // gravity along z tilted 20° about x (u), a vertical part 9.81 + b_k, a wobble
        // along x (h ⟂ u) averaging to zero over the window, so ĝ = u; a rotation rate
        // p_k u + q_k h. By hand: |a| = sqrt((9.81 + b)² + wob²), a·ĝ = 9.81 + b,
        // |a − (a·ĝ)ĝ| = |wob|, |ω| = sqrt(p² + q²), ω·ĝ = p, |ω − (ω·ĝ)ĝ| = q (q > 0)
        let (n, c) = (50, 7);
        let (ct, st) = (20f64.to_radians().cos(), 20f64.to_radians().sin());
        let u = [0.0, -st, ct];
        let tau = 2.0 * std::f64::consts::PI;
        let wob = |k: f64| 0.7 * (tau * 3.0 * k / n as f64).cos();
        let b = |k: f64| 0.3 * (0.37 * k).sin() + 0.002 * k;
        let p = |k: f64| 0.4 + 0.1 * (0.23 * k).sin();
        let q = |k: f64| 0.2 + 0.05 * (0.61 * k).cos();
        let mut x = Vec::new();
        for k in 0..n {
            let kf = k as f64;
            x.push(kf); // another channel first
            let v = 9.81 + b(kf);
            x.extend([wob(kf), v * u[1], v * u[2]]);
            x.extend([q(kf), p(kf) * u[1], p(kf) * u[2]]);
        }
        let spec = FeatureSetSpec::new(
            vec![
                Block::PeriodStats { channels: vec![0] },
                Block::GravityAligned {
                    channels: vec![1, 2, 3, 4, 5, 6],
                },
            ],
            c,
            50.0,
        )
        .unwrap();
        assert_eq!(spec.n_features(), 19 + 6 * 19);
        let got = spec.window(&x).unwrap();
        let mut want = Vec::new();
        for k in 0..n {
            let (kf, w) = (k as f64, wob(k as f64));
            let v = 9.81 + b(kf);
            let (pk, qk) = (p(kf), q(kf));
            want.extend([
                (v * v + w * w).sqrt(),
                v,
                w.abs(),
                (pk * pk + qk * qk).sqrt(),
                pk,
                qk,
            ]);
        }
        let want = period_features(&want, 6, 50.0).unwrap();
        for (i, (a, b)) in got[19..].iter().zip(&want).enumerate() {
            let scale = 1.0 + b.abs();
            assert!((a - b).abs() < 1e-9 * scale, "feature {i}: {a} vs {b}");
        }
        // a zero mean acceleration, 4 channels: errors, never a panic
        let zero: Vec<f64> = x
            .chunks_exact(c)
            .enumerate()
            .flat_map(|(k, r)| {
                let s = if k % 2 == 0 { 1.0 } else { -1.0 };
                let mut r = r.to_vec();
                r[1..4].copy_from_slice(&[s, 0.0, 0.0]);
                r
            })
            .collect();
        let e = spec.window(&zero).unwrap_err();
        assert!(e.to_string().contains("no gravity direction"), "{e}");
        let four = Block::GravityAligned {
            channels: vec![1, 2, 3, 4],
        };
        assert!(matches!(
            FeatureSetSpec::new(vec![four], c, 50.0),
            Err(Error::Shape { .. })
        ));
        assert!(spec.check_window(5).is_err());
    }

    #[test]
    fn bad_sets_and_windows_are_errors() {
        let pb = |reference| Block::PhaseBins {
            channels: vec![0],
            reference,
            n_bins: 2,
            gait_period_s: 0.5,
        };
        assert!(FeatureSetSpec::new(vec![], 2, 10.0).is_err());
        assert!(FeatureSetSpec::new(vec![pb(2)], 2, 10.0).is_err());
        assert!(FeatureSetSpec::new(vec![pb(1)], 2, 0.0).is_err());
        let spec = FeatureSetSpec::new(vec![pb(1)], 2, 10.0).unwrap();
        // a flat reference has no minimum
        let flat = vec![1.0; 40];
        assert!(matches!(spec.window(&flat), Err(Error::NoGaitCycle { .. })));
        assert!(spec.window(&flat[..3]).is_err());
        let s = FeatureSetSpec::new(
            vec![Block::Spectrum {
                channels: vec![0],
                n_bins: 9,
            }],
            1,
            10.0,
        )
        .unwrap();
        assert!(s.check_window(10).is_err());
        assert!(matches!(s.window(&[0.0; 10]), Err(Error::Config { .. })));
    }
}
