//! Phase-domain statistics of the servo error: min, max, mean, median, std per bin.

/// Number of statistics per phase bin.
pub const N_PHASE_STATS: usize = 5;

/// Names of the per-bin statistics in layout order.
pub const PHASE_STAT_NAMES: [&str; N_PHASE_STATS] = ["min", "max", "mean", "median", "std"];

/// Above this many values a bin is sorted with the standard O(n log n) sort.
const RANK_SORT_MAX: usize = 32;

/// Sort a slice of finite values ascending.
///
/// Up to [`RANK_SORT_MAX`] values (a default bin holds ~17) each value goes straight
/// to its rank, `#{j < i: v[j] <= v[i]} + #{j > i: v[j] < v[i]}`: counting without
/// branches (the comparisons vectorize) beats an insertion sort, whose loop exits
/// the branch predictor cannot learn on noisy data. The ranks are the positions of
/// a stable sort, so the result is exactly the insertion sort's (ties, `-0.0` and
/// `0.0` included). Large bins use the standard sort (the rank count is quadratic).
#[inline]
fn sort_small(values: &mut [f64]) {
    let n = values.len();
    if n > RANK_SORT_MAX {
        values.sort_unstable_by(f64::total_cmp);
        return;
    }
    let mut sorted = [0.0f64; RANK_SORT_MAX];
    for (i, &v) in values.iter().enumerate() {
        let before: usize = values[..i].iter().map(|&u| usize::from(u <= v)).sum();
        let after: usize = values[i + 1..].iter().map(|&u| usize::from(u < v)).sum();
        // A rank is at most n - 1 (it counts the n - 1 other values).
        sorted[before + after] = v;
    }
    values.copy_from_slice(&sorted[..n]);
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
        // the rank path and the sort path order alike
        let mut a: Vec<f64> = (0..RANK_SORT_MAX)
            .map(|k| ((k * 7) % 11) as f64 - 5.0)
            .collect();
        let mut b = a.clone();
        sort_small(&mut a);
        b.sort_unstable_by(f64::total_cmp);
        assert_eq!(a, b);
    }

    #[test]
    fn rank_sort_is_the_stable_sort_bit_for_bit() {
        // Ties and both signed zeros: the ranks place every value where the standard
        // library's stable sort (by the partial order, -0.0 == 0.0) puts it.
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        for n in 1..=RANK_SORT_MAX {
            for _ in 0..20 {
                let v: Vec<f64> = (0..n)
                    .map(|_| {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        match state % 7 {
                            0 => 0.0,
                            1 => -0.0,
                            k => (k as f64 - 3.5) * 0.25,
                        }
                    })
                    .collect();
                let mut want = v.clone();
                want.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
                let mut got = v.clone();
                sort_small(&mut got);
                let bits = |x: &[f64]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "n = {n}, {v:?}");
            }
        }
    }
}
