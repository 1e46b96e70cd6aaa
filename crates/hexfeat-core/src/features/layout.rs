//! Layout and names of the feature vector (docs/math.md §1, "Layout of the vector").
//!
//! Outermost first: the phase block (servo, bin, statistic), the amplitudes (servo,
//! bin), the spectral shape (servo, statistic), the energy (servo).

use crate::features::config::FeatureConfig;
use crate::features::phase_stats::{N_PHASE_STATS, PHASE_STAT_NAMES};
use crate::features::spectrum::{N_SHAPE_STATS, SHAPE_STAT_NAMES};

/// Offsets of the four blocks of a feature vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub n_servos: usize,
    pub n_phase_bins: usize,
    pub n_freq_bins: usize,
    /// Start of the amplitude block, `5 B S`.
    pub amp_offset: usize,
    /// Start of the spectral-shape block.
    pub shape_offset: usize,
    /// Start of the energy block.
    pub energy_offset: usize,
    /// Total length.
    pub len: usize,
}

impl Layout {
    pub fn new(config: &FeatureConfig) -> Self {
        let (s, b, k) = (config.n_servos, config.n_phase_bins, config.n_freq_bins);
        let amp_offset = N_PHASE_STATS * b * s;
        let shape_offset = amp_offset + k * s;
        let energy_offset = shape_offset + N_SHAPE_STATS * s;
        Layout {
            n_servos: s,
            n_phase_bins: b,
            n_freq_bins: k,
            amp_offset,
            shape_offset,
            energy_offset,
            len: energy_offset + s,
        }
    }

    /// Index of statistic `j` of phase bin `b` of servo `s`.
    #[inline]
    pub fn phase(&self, s: usize, b: usize, j: usize) -> usize {
        s * N_PHASE_STATS * self.n_phase_bins + b * N_PHASE_STATS + j
    }

    /// Index of amplitude bin `k` of servo `s`.
    #[inline]
    pub fn amp(&self, s: usize, k: usize) -> usize {
        self.amp_offset + s * self.n_freq_bins + k
    }

    /// Index of shape statistic `j` of servo `s`.
    #[inline]
    pub fn shape(&self, s: usize, j: usize) -> usize {
        self.shape_offset + s * N_SHAPE_STATS + j
    }

    /// Index of the energy of servo `s`.
    #[inline]
    pub fn energy(&self, s: usize) -> usize {
        self.energy_offset + s
    }

    /// The servo feature `j` belongs to (`j < len`).
    pub fn servo_of(&self, j: usize) -> usize {
        let s = if j < self.amp_offset {
            j / (N_PHASE_STATS * self.n_phase_bins)
        } else if j < self.shape_offset {
            (j - self.amp_offset) / self.n_freq_bins
        } else if j < self.energy_offset {
            (j - self.shape_offset) / N_SHAPE_STATS
        } else {
            j - self.energy_offset
        };
        s.min(self.n_servos - 1)
    }

    /// The name of feature `j` (as [`Layout::names`] gives it), without building them all.
    pub fn name(&self, j: usize) -> String {
        let wb = digits(self.n_phase_bins.saturating_sub(1)).max(2);
        let wk = digits(self.n_freq_bins.saturating_sub(1)).max(2);
        let s = self.servo_of(j);
        if j < self.amp_offset {
            let r = j - s * N_PHASE_STATS * self.n_phase_bins;
            let (b, stat) = (r / N_PHASE_STATS, PHASE_STAT_NAMES[r % N_PHASE_STATS]);
            format!("s{s}.phase{b:0wb$}.{stat}")
        } else if j < self.shape_offset {
            let k = j - self.amp(s, 0);
            format!("s{s}.amp{k:0wk$}")
        } else if j < self.energy_offset {
            format!(
                "s{s}.{}",
                SHAPE_STAT_NAMES[(j - self.shape(s, 0)) % N_SHAPE_STATS]
            )
        } else {
            format!("s{s}.energy")
        }
    }

    /// Feature names in layout order, e.g. `s0.phase03.median`, `s2.amp07`.
    pub fn names(&self) -> Vec<String> {
        let wb = digits(self.n_phase_bins.saturating_sub(1)).max(2);
        let wk = digits(self.n_freq_bins.saturating_sub(1)).max(2);
        let mut names = Vec::with_capacity(self.len);
        for s in 0..self.n_servos {
            for b in 0..self.n_phase_bins {
                for stat in PHASE_STAT_NAMES {
                    names.push(format!("s{s}.phase{b:0wb$}.{stat}"));
                }
            }
        }
        for s in 0..self.n_servos {
            for k in 0..self.n_freq_bins {
                names.push(format!("s{s}.amp{k:0wk$}"));
            }
        }
        for s in 0..self.n_servos {
            for stat in SHAPE_STAT_NAMES {
                names.push(format!("s{s}.{stat}"));
            }
        }
        for s in 0..self.n_servos {
            names.push(format!("s{s}.energy"));
        }
        names
    }
}

fn digits(mut v: usize) -> usize {
    let mut d = 1;
    while v >= 10 {
        v /= 10;
        d += 1;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_index_formulas() {
        let layout = Layout::new(&FeatureConfig::default());
        let names = layout.names();
        assert_eq!(names.len(), 660);
        assert_eq!(names[layout.phase(0, 3, 3)], "s0.phase03.median");
        assert_eq!(names[layout.amp(2, 7)], "s2.amp07");
        assert_eq!(names[layout.shape(5, 0)], "s5.centroid");
        assert_eq!(names[layout.energy(1)], "s1.energy");
        assert_eq!(layout.amp_offset, 480);
        assert_eq!(names[479], "s5.phase15.std");
        let unique: std::collections::HashSet<_> = names.iter().collect();
        assert_eq!(unique.len(), 660);
        for (j, name) in names.iter().enumerate() {
            assert_eq!(&layout.name(j), name);
            assert_eq!(layout.servo_of(j), name[1..2].parse::<usize>().unwrap());
        }
    }

    #[test]
    fn wide_indices_are_padded() {
        let c = FeatureConfig::new(1, 100.0, 0.9, 3, 120, 101, 0).unwrap();
        let names = Layout::new(&c).names();
        assert_eq!(names[0], "s0.phase000.min");
        assert!(names.contains(&"s0.amp100".to_string()));
    }
}
