//! Phase-domain statistics of the servo error: min, max, mean, median, std per bin.

/// Number of statistics per phase bin.
pub const N_PHASE_STATS: usize = 5;

/// Names of the per-bin statistics in layout order.
pub const PHASE_STAT_NAMES: [&str; N_PHASE_STATS] = ["min", "max", "mean", "median", "std"];

/// Above this many values a bin is sorted with the standard O(n log n) sort.
const INSERTION_SORT_MAX: usize = 32;

/// Sort a slice of finite values: insertion sort for the ~17 values of a default
/// bin (fastest there), the standard sort for large bins (insertion sort is
/// quadratic). Both give the same ascending order of the values.
#[inline]
fn sort_small(values: &mut [f64]) {
    if values.len() > INSERTION_SORT_MAX {
        values.sort_unstable_by(f64::total_cmp);
        return;
    }
    for i in 1..values.len() {
        let v = values[i];
        let mut j = i;
        while j > 0 && values[j - 1] > v {
            values[j] = values[j - 1];
            j -= 1;
        }
        values[j] = v;
    }
}

/// Min, max, mean, median and sample standard deviation (`n - 1`; 0 for one value).
///
/// `values` must be finite and not empty; it is reordered (sorted) in place.
pub fn bin_statistics(values: &mut [f64], out: &mut [f64]) {
    let n = values.len();
    let mean = sum(values.iter().copied()) / n as f64;
    let std = if n > 1 {
        let ss = sum(values.iter().map(|&v| (v - mean) * (v - mean)));
        (ss / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    // Sorted, the extremes are the ends: no separate min/max pass.
    sort_small(values);
    let median = if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    };
    out[0] = values[0];
    out[1] = values[n - 1];
    out[2] = mean;
    out[3] = median;
    out[4] = std;
}

/// Sum with four interleaved partial sums (as NumPy's pairwise sum does with eight):
/// no long dependency chain, and no less accurate than a left-to-right sum.
#[inline]
fn sum(values: impl Iterator<Item = f64>) -> f64 {
    let mut acc = [0.0f64; 4];
    for (k, v) in values.enumerate() {
        acc[k & 3] += v;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_derived() {
        let mut v = [4.0, 1.0, 3.0, 2.0];
        let mut out = [0.0; 5];
        bin_statistics(&mut v, &mut out);
        // mean 2.5, deviations 1.5, 1.5, .5, .5 -> ss = 5, var = 5/3
        assert_eq!(&out[..4], &[1.0, 4.0, 2.5, 2.5]);
        assert!((out[4] - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let mut one = [7.0];
        bin_statistics(&mut one, &mut out);
        assert_eq!(out, [7.0, 7.0, 7.0, 7.0, 0.0]);
        let mut odd = [5.0, -1.0, 2.0];
        bin_statistics(&mut odd, &mut out);
        assert_eq!(out[3], 2.0);
    }

    #[test]
    fn large_bins_match_a_hand_derived_permutation() {
        // 0..1001 shuffled by a fixed stride: min 0, max 1000, mean = median = 500,
        // sample variance of 0..=1000 = 1001 * 1002 / 12 = 83 583.5.
        let n = 1001;
        let mut v: Vec<f64> = (0..n).map(|k| ((k * 389) % n) as f64).collect();
        let mut out = [0.0; 5];
        bin_statistics(&mut v, &mut out);
        assert_eq!(&out[..4], &[0.0, 1000.0, 500.0, 500.0]);
        assert!((out[4] - 83_583.5f64.sqrt()).abs() < 1e-9);
        // the insertion path and the sort path order alike
        let mut a: Vec<f64> = (0..INSERTION_SORT_MAX)
            .map(|k| ((k * 7) % 11) as f64 - 5.0)
            .collect();
        let mut b = a.clone();
        sort_small(&mut a);
        b.sort_unstable_by(f64::total_cmp);
        assert_eq!(a, b);
    }
}
