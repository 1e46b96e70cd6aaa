//! Gait-phase detection from the reference servo's goal (docs/math.md §1, "Gait phase").
//!
//! Minima of the commanded position mark the start of each gait cycle; the phase runs
//! linearly from 0° to 360° between consecutive minima and is extrapolated with the
//! median cycle length before the first and after the last one.

use crate::error::{Error, Result};

/// Candidate minima: the middle `floor((a+b)/2)` of every maximal run `g[a..=b]` of
/// equal values that is strictly lower than both of its neighbours.
pub fn candidate_minima(g: &[f64], out: &mut Vec<usize>) {
    out.clear();
    let n = g.len();
    let mut a = 0;
    while a < n {
        let mut b = a;
        while b + 1 < n && g[b + 1] == g[a] {
            b += 1;
        }
        if a >= 1 && b + 2 <= n && g[a - 1] > g[a] && g[b + 1] > g[b] {
            out.push((a + b) / 2);
        }
        a = b + 1;
    }
}

/// Up to this many candidates (a window holds a handful) the kept list is scanned.
const FEW_CANDIDATES: usize = 32;

/// `g`'s order for the spacing rule: by value, `-0.0` equal to `0.0` (the spec's
/// "equal `g`: earlier index first" compares values, and the two zeros are equal;
/// `f64::total_cmp` alone would put `-0.0` first). `g` is finite.
#[inline]
fn value_order(a: f64, b: f64) -> std::cmp::Ordering {
    // adding +0.0 turns -0.0 into +0.0 and leaves every other value as it is
    (a + 0.0).total_cmp(&(b + 0.0))
}

/// Keep candidates from the lowest `g` up (ties: earlier first) that are at least
/// `min_spacing` samples from every kept one; returns the kept indices in time order.
pub fn spaced_minima(
    g: &[f64],
    candidates: &mut [usize],
    min_spacing: usize,
    kept: &mut Vec<usize>,
) {
    candidates.sort_unstable_by(|&i, &j| value_order(g[i], g[j]).then(i.cmp(&j)));
    kept.clear();
    if candidates.len() <= FEW_CANDIDATES {
        for &c in candidates.iter() {
            if kept.iter().all(|&k| k.abs_diff(c) >= min_spacing) {
                kept.push(c);
            }
        }
        kept.sort_unstable();
        return;
    }
    // Every kept index is at least D away exactly when the nearest kept index on
    // each side is: an ordered set answers that in O(log n) per candidate.
    let mut taken = std::collections::BTreeSet::new();
    for &c in candidates.iter() {
        let after_ok = taken
            .range(c..)
            .next()
            .is_none_or(|&k: &usize| k - c >= min_spacing);
        let before_ok = taken
            .range(..c)
            .next_back()
            .is_none_or(|&k: &usize| c - k >= min_spacing);
        if after_ok && before_ok {
            taken.insert(c);
        }
    }
    kept.extend(taken);
}

/// Median of the gaps between consecutive minima (mean of the middle two when even).
fn median_gap(minima: &[usize], gaps: &mut Vec<usize>) -> f64 {
    gaps.clear();
    gaps.extend(minima.windows(2).map(|w| w[1] - w[0]));
    gaps.sort_unstable();
    let m = gaps.len();
    if m % 2 == 1 {
        gaps[m / 2] as f64
    } else {
        (gaps[m / 2 - 1] + gaps[m / 2]) as f64 / 2.0
    }
}

/// Reusable buffers for [`gait_phase_into`].
#[derive(Debug, Default, Clone)]
pub struct PhaseScratch {
    candidates: Vec<usize>,
    minima: Vec<usize>,
    gaps: Vec<usize>,
}

impl PhaseScratch {
    /// The kept minima of the last call, in time order.
    pub fn minima(&self) -> &[usize] {
        &self.minima
    }
}

/// Phase in degrees of every sample of `g`; `NaN` where it falls outside `[0, 360)`.
///
/// `min_spacing` is `D` and `period_samples` is `P * fs`, used as the cycle length
/// when only one minimum is found. No minimum at all is an error.
pub fn gait_phase_into(
    g: &[f64],
    min_spacing: usize,
    period_samples: f64,
    scratch: &mut PhaseScratch,
    phase: &mut [f64],
) -> Result<()> {
    candidate_minima(g, &mut scratch.candidates);
    spaced_minima(g, &mut scratch.candidates, min_spacing, &mut scratch.minima);
    let minima = &scratch.minima;
    let (Some(&first), Some(&last)) = (minima.first(), minima.last()) else {
        return Err(Error::NoGaitCycle {
            arg: "g".into(),
            at: String::new(),
        });
    };
    let period = if minima.len() == 1 {
        period_samples
    } else {
        median_gap(minima, &mut scratch.gaps)
    };
    let keep = |phi: f64| {
        if (0.0..360.0).contains(&phi) {
            phi
        } else {
            f64::NAN
        }
    };
    for (k, p) in phase.iter_mut().enumerate().take(first) {
        *p = keep(360.0 * (k as f64 - (first as f64 - period)) / period);
    }
    for w in minima.windows(2) {
        let (a, b) = (w[0], w[1]);
        for (k, p) in phase.iter_mut().enumerate().take(b).skip(a) {
            *p = keep(360.0 * (k - a) as f64 / (b - a) as f64);
        }
    }
    for (k, p) in phase.iter_mut().enumerate().skip(last) {
        *p = keep(360.0 * (k - last) as f64 / period);
    }
    Ok(())
}

/// Phase bin of a phase in degrees: `min(floor(phi * B / 360), B - 1)`; `None` for NaN.
#[inline]
pub fn phase_bin(phi: f64, n_bins: usize) -> Option<usize> {
    if phi.is_nan() {
        None
    } else {
        Some(((phi * n_bins as f64 / 360.0).floor() as usize).min(n_bins - 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase_of(g: &[f64], d: usize, p: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; g.len()];
        gait_phase_into(g, d, p, &mut PhaseScratch::default(), &mut out)?;
        Ok(out)
    }

    #[test]
    fn runs_and_plateaus() {
        let g = [3.0, 1.0, 1.0, 1.0, 1.0, 2.0, 0.0, 5.0, 5.0];
        let mut c = Vec::new();
        candidate_minima(&g, &mut c);
        // run 1..=4 -> floor(5/2) = 2; single 6; the trailing 5,5 run touches the end
        assert_eq!(c, vec![2, 6]);
        // a run touching the start is no candidate
        candidate_minima(&[0.0, 0.0, 1.0, 0.5, 1.0], &mut c);
        assert_eq!(c, vec![3]);
    }

    #[test]
    fn spacing_keeps_the_lowest() {
        let g = [5.0, 1.0, 5.0, 0.5, 5.0, 5.0, 5.0, 5.0, 2.0, 5.0];
        let mut c = Vec::new();
        candidate_minima(&g, &mut c);
        let mut kept = Vec::new();
        spaced_minima(&g, &mut c, 3, &mut kept);
        assert_eq!(kept, vec![3, 8]);
    }

    #[test]
    fn spacing_equals_the_all_pairs_rule() {
        // A zigzag with minima at every other sample and pseudo-random depths: the
        // nearest-neighbour check keeps what checking every kept index keeps.
        let n = 2_000;
        let g: Vec<f64> = (0..n)
            .map(|k| {
                if k % 2 == 1 {
                    -(((k * 7919) % 97) as f64)
                } else {
                    100.0
                }
            })
            .collect();
        for d in [1, 2, 3, 7, 40] {
            let mut c = Vec::new();
            candidate_minima(&g, &mut c);
            let mut brute = Vec::new();
            let mut order = c.clone();
            order.sort_unstable_by(|&i, &j| value_order(g[i], g[j]).then(i.cmp(&j)));
            for &i in &order {
                if brute.iter().all(|&k: &usize| k.abs_diff(i) >= d) {
                    brute.push(i);
                }
            }
            brute.sort_unstable();
            let mut kept = Vec::new();
            spaced_minima(&g, &mut c, d, &mut kept);
            assert_eq!(kept, brute, "D = {d}");
        }
    }

    #[test]
    fn hand_derived_phase() {
        // minima at 2 and 6 (gap 4): T = 4.
        let g = [3.0, 2.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0, 3.0];
        let phi = phase_of(&g, 2, 9.0).unwrap();
        let expected = [
            180.0, 270.0, 0.0, 90.0, 180.0, 270.0, 0.0, 90.0, 180.0, 270.0,
        ];
        assert_eq!(phi, expected);
        // a single minimum uses P * fs = 4 as well; beyond 360 is NaN
        let g = [3.0, 2.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let phi = phase_of(&g, 2, 4.0).unwrap();
        assert_eq!(&phi[..6], &[180.0, 270.0, 0.0, 90.0, 180.0, 270.0]);
        assert!(phi[6].is_nan() && phi[7].is_nan());
    }

    #[test]
    fn no_minimum_is_an_error() {
        let g = [1.0, 2.0, 3.0, 4.0];
        assert!(matches!(
            phase_of(&g, 2, 4.0),
            Err(Error::NoGaitCycle { .. })
        ));
        assert!(matches!(
            phase_of(&[1.0; 5], 2, 4.0),
            Err(Error::NoGaitCycle { .. })
        ));
    }

    #[test]
    fn bins() {
        assert_eq!(phase_bin(0.0, 16), Some(0));
        assert_eq!(phase_bin(22.5, 16), Some(1));
        assert_eq!(phase_bin(359.999, 16), Some(15));
        assert_eq!(phase_bin(f64::NAN, 16), None);
    }

    #[test]
    fn minus_zero_ties_with_zero_earlier_first() {
        // candidates 2 (g = 0.0) and 4 (g = -0.0) are equal values 2 samples apart; with
        // D = 3 the earlier one is kept (found by hypothesis against the NumPy reference)
        let g = [1.0, 1.0, 0.0, 1.0, -0.0, 1.0, 1.0];
        let mut cands = vec![4, 2];
        let mut kept = Vec::new();
        spaced_minima(&g, &mut cands, 3, &mut kept);
        assert_eq!(kept, vec![2]);
    }
}
