//! The feature configuration of docs/math.md §1: servo count, rates, gait period, bins.

use serde::{Deserialize, Serialize};

use crate::error::{short, Error, Result};

/// Largest servo or bin count: far beyond any robot, it keeps sizes from overflowing.
const MAX_COUNT: usize = 100_000;

/// Largest grid a window may have; far beyond any gait, it keeps allocation bounded.
pub const MAX_GRID: usize = 10_000_000;

/// Most features one window may have (`S (5B + K + 5)`): 80 MB per feature vector.
pub const MAX_FEATURES: usize = 10_000_000;

/// Most grid values of one window over all servos (`N S`): the per-thread buffers of
/// the error signal stay below 0.8 GB.
pub const MAX_GRID_VALUES: usize = 100_000_000;

/// Grid points of a window of `window_s` seconds at `rate_hz`: `N = round(W · fs)` with
/// halves away from zero (MATLAB's `round`, docs/spec-notes.md "Rounding"). The one
/// statement of the rule: the servo config's [`FeatureConfig::n_grid`], the window rule
/// (`features::window_rule`, `cut_windows`) and the stream take it from here. A float,
/// so callers check its range before they count with it (NaN for a NaN input).
#[inline]
pub fn grid_points(window_s: f64, rate_hz: f64) -> f64 {
    (window_s * rate_hz).round()
}

/// Parameters of the servo-error window features (docs/math.md §1, "Defaults").
///
/// Build it with [`FeatureConfig::new`] (validated) or take [`FeatureConfig::default`],
/// which gives the paper's 660 features.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureConfig {
    /// Number of servos `S` (columns of goal and actual).
    pub n_servos: usize,
    /// Resampling rate `fs` of the window grid, in Hz.
    pub fs: f64,
    /// Nominal gait period `P`, in seconds.
    pub gait_period: f64,
    /// Window length in gait periods (`W = cycles_per_window * P`).
    pub cycles_per_window: usize,
    /// Number of phase bins `B`.
    pub n_phase_bins: usize,
    /// Number of amplitude bins `K` kept from the spectrum.
    pub n_freq_bins: usize,
    /// Column of the gait-phase reference servo.
    pub phase_servo: usize,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        FeatureConfig {
            n_servos: 6,
            fs: 100.0,
            gait_period: 0.9,
            cycles_per_window: 3,
            n_phase_bins: 16,
            n_freq_bins: 25,
            phase_servo: 0,
        }
    }
}

impl FeatureConfig {
    /// A validated configuration.
    pub fn new(
        n_servos: usize,
        fs: f64,
        gait_period: f64,
        cycles_per_window: usize,
        n_phase_bins: usize,
        n_freq_bins: usize,
        phase_servo: usize,
    ) -> Result<Self> {
        let config = FeatureConfig {
            n_servos,
            fs,
            gait_period,
            cycles_per_window,
            n_phase_bins,
            n_freq_bins,
            phase_servo,
        };
        config.validate()?;
        Ok(config)
    }

    /// Check every field; [`FeatureConfig::new`] and model loading call this.
    pub fn validate(&self) -> Result<()> {
        if self.n_servos == 0 || self.n_servos > MAX_COUNT {
            return Err(Error::config(
                "n_servos",
                self.n_servos,
                format!("must be between 1 and {MAX_COUNT}"),
            ));
        }
        if !(self.fs.is_finite() && self.fs > 0.0) {
            return Err(Error::config(
                "fs",
                self.fs,
                "must be a positive finite rate in Hz",
            ));
        }
        if !(self.gait_period.is_finite() && self.gait_period > 0.0) {
            return Err(Error::config(
                "gait_period",
                self.gait_period,
                "must be a positive finite duration in seconds",
            ));
        }
        if self.cycles_per_window == 0 {
            return Err(Error::config(
                "cycles_per_window",
                self.cycles_per_window,
                "must be at least 1",
            ));
        }
        if self.n_phase_bins == 0 || self.n_phase_bins > MAX_COUNT {
            return Err(Error::config(
                "n_phase_bins",
                self.n_phase_bins,
                format!("must be between 1 and {MAX_COUNT}"),
            ));
        }
        if self.n_freq_bins == 0 {
            return Err(Error::config(
                "n_freq_bins",
                self.n_freq_bins,
                "must be at least 1",
            ));
        }
        if self.phase_servo >= self.n_servos {
            return Err(Error::config(
                "phase_servo",
                self.phase_servo,
                format!("must be a servo index below n_servos = {}", self.n_servos),
            ));
        }
        let grid = grid_points(self.window_s(), self.fs);
        if !(grid.is_finite() && grid >= 3.0 && grid <= MAX_GRID as f64) {
            // The grid size is fs x gait_period x cycles_per_window: name all three.
            return Err(Error::config(
                "fs, gait_period",
                short(grid),
                format!(
                    "a window of {} s ({} cycles of gait_period {} s) sampled at fs = {} Hz \
                     must have between 3 and {MAX_GRID} grid points",
                    short(self.window_s()),
                    self.cycles_per_window,
                    short(self.gait_period),
                    short(self.fs),
                ),
            ));
        }
        let n_features =
            self.n_servos as u128 * (5 * self.n_phase_bins as u128 + self.n_freq_bins as u128 + 5);
        if n_features > MAX_FEATURES as u128 {
            return Err(Error::config(
                "n_servos",
                self.n_servos,
                format!(
                    "n_servos * (5 * n_phase_bins + n_freq_bins + 5) = {n_features} features; at most {MAX_FEATURES} are supported"
                ),
            ));
        }
        let grid_values = self.n_servos as u128 * self.n_grid() as u128;
        if grid_values > MAX_GRID_VALUES as u128 {
            return Err(Error::config(
                "n_servos",
                self.n_servos,
                format!(
                    "{} servos on a grid of N = {} points are {grid_values} values per window; at most {MAX_GRID_VALUES} are supported",
                    self.n_servos,
                    self.n_grid()
                ),
            ));
        }
        let available = self.n_grid() / 2 + 1;
        if self.n_freq_bins > available {
            return Err(Error::config(
                "n_freq_bins",
                self.n_freq_bins,
                format!(
                    "too few frequency bins: a window of N = {} grid points has only N//2+1 = {available}",
                    self.n_grid()
                ),
            ));
        }
        Ok(())
    }

    /// Window length `W = cycles_per_window * P`, in seconds.
    pub fn window_s(&self) -> f64 {
        self.cycles_per_window as f64 * self.gait_period
    }

    /// Grid points per window, `N = round(W * fs)`.
    pub fn n_grid(&self) -> usize {
        grid_points(self.window_s(), self.fs) as usize
    }

    /// Minimum spacing of gait minima, `D = max(1, round(0.5 * P * fs))` samples.
    pub fn min_spacing(&self) -> usize {
        ((0.5 * self.gait_period * self.fs).round() as usize).max(1)
    }

    /// Nominal gait period in grid samples, `P * fs` (the period when one minimum is found).
    pub fn period_samples(&self) -> f64 {
        self.gait_period * self.fs
    }

    /// Features per servo, `5B + K + 5`.
    pub fn features_per_servo(&self) -> usize {
        5 * self.n_phase_bins + self.n_freq_bins + 5
    }

    /// Length of the feature vector, `S * (5B + K + 5)`.
    pub fn n_features(&self) -> usize {
        self.n_servos * self.features_per_servo()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_give_the_papers_660_features() {
        let c = FeatureConfig::default();
        assert!(c.validate().is_ok());
        assert_eq!(c.n_features(), 660);
        assert_eq!(c.n_grid(), 270);
        assert_eq!(c.min_spacing(), 45);
    }

    #[test]
    fn sizes_at_the_limits_are_accepted() {
        // 100 000 servos, one bin: 1.1e6 features, 2.7e7 grid values
        assert!(FeatureConfig::new(100_000, 100.0, 0.9, 3, 1, 1, 0).is_ok());
        // exactly MAX_FEATURES: S = 50, 5B + K + 5 = 5 * 39 998 + 5 + 5 = 200 000
        let c = FeatureConfig::new(50, 100.0, 0.9, 3, 39_998, 5, 0).unwrap();
        assert_eq!(c.n_features(), MAX_FEATURES);
        assert!(FeatureConfig::new(50, 100.0, 0.9, 3, 39_998, 6, 0).is_err());
    }

    #[test]
    fn too_many_frequency_bins_is_an_error() {
        // N = 270 gives 136 bins.
        assert!(FeatureConfig::new(6, 100.0, 0.9, 3, 16, 136, 0).is_ok());
        let err = FeatureConfig::new(6, 100.0, 0.9, 3, 16, 137, 0).unwrap_err();
        assert!(err.to_string().contains("n_freq_bins"));
    }

    #[test]
    fn bad_fields_are_named() {
        let cases = [
            (FeatureConfig::new(0, 100.0, 0.9, 3, 16, 25, 0), "n_servos"),
            (FeatureConfig::new(6, f64::NAN, 0.9, 3, 16, 25, 0), "fs"),
            (
                FeatureConfig::new(6, 100.0, -1.0, 3, 16, 25, 0),
                "gait_period",
            ),
            (
                FeatureConfig::new(6, 100.0, 0.9, 0, 16, 25, 0),
                "cycles_per_window",
            ),
            (
                FeatureConfig::new(6, 100.0, 0.9, 3, 0, 25, 0),
                "n_phase_bins",
            ),
            (
                FeatureConfig::new(6, 100.0, 0.9, 3, 16, 0, 0),
                "n_freq_bins",
            ),
            (
                FeatureConfig::new(6, 100.0, 0.9, 3, 16, 25, 6),
                "phase_servo",
            ),
            (FeatureConfig::new(6, 0.5, 0.9, 3, 16, 1, 0), "fs"),
            // 5e10 features, and 2.7e10 grid values
            (
                FeatureConfig::new(100_000, 100.0, 0.9, 3, 100_000, 25, 0),
                "n_servos",
            ),
            (
                FeatureConfig::new(100_000, 1e5, 0.9, 3, 1, 1, 0),
                "n_servos",
            ),
        ];
        for (result, field) in cases {
            let err = result.expect_err(field);
            assert!(err.to_string().starts_with(field), "{err}");
        }
    }
}
