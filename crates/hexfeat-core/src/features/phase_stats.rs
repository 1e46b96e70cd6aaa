//! Phase-domain statistics of the servo error: min, max, mean, median, std per bin.

/// Number of statistics per phase bin.
pub const N_PHASE_STATS: usize = 5;

/// Names of the per-bin statistics in layout order.
pub const PHASE_STAT_NAMES: [&str; N_PHASE_STATS] = ["min", "max", "mean", "median", "std"];

/// Above this many values a bin is sorted with the standard O(n log n) sort.
const RANK_MAX: usize = 32;

/// Stable rank of `values[i]`: `#{j < i: v[j] <= v[i]} + #{j > i: v[j] < v[i]}`, its
/// position in a stable ascending sort (ties in time order, `-0.0 == 0.0`).
#[inline]
fn stable_rank(values: &[f64], i: usize) -> usize {
    let v = values[i];
    let before: usize = values[..i].iter().map(|&u| usize::from(u <= v)).sum();
    let after: usize = values[i + 1..].iter().map(|&u| usize::from(u < v)).sum();
    before + after
}

/// Min, max and median of up to [`RANK_MAX`] finite values (a default bin holds ~17),
/// exactly as read off a stable sort, without sorting: the extremes in one pass (the
/// first minimum and the last maximum in time order, as a stable sort places ties),
/// the middle value(s) from rank counts ([`middle_by_counts`]). Where a middle value is
/// zero, whose sign the stable sort's tie order decides, the stable ranks decide it
/// ([`stable_middle`]).
fn small_order_stats(values: &[f64]) -> (f64, f64, f64) {
    let n = values.len();
    let (mut min, mut max) = (values[0], values[0]);
    for &v in &values[1..] {
        if v < min {
            min = v;
        }
        if v >= max {
            max = v;
        }
    }
    let (want_lo, want_hi) = ((n - 1) / 2, n / 2);
    let (mut lo, mut hi) = middle_by_counts(values, want_lo, want_hi);
    if lo == 0.0 || hi == 0.0 {
        (lo, hi) = stable_middle(values, want_lo, want_hi);
    }
    let median = if n % 2 == 1 { lo } else { (lo + hi) / 2.0 };
    (min, max, median)
}

/// The values at ranks `want_lo` and `want_hi` of a stable sort, by stable ranks
/// counted without branches (the comparisons vectorize), stopping once found.
fn stable_middle(values: &[f64], want_lo: usize, want_hi: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (None, None);
    for (i, &v) in values.iter().enumerate() {
        let r = stable_rank(values, i);
        if r == want_lo {
            lo = Some(v);
        }
        if r == want_hi {
            hi = Some(v);
        }
        if lo.is_some() && hi.is_some() {
            break;
        }
    }
    // Finite values have distinct ranks 0..n, so both are found.
    (lo.unwrap_or(f64::NAN), hi.unwrap_or(f64::NAN))
}

/// Values at ranks `want_lo` and `want_hi` of the sorted `values` (at most
/// [`RANK_MAX`], finite) from two counts per value, `lt[i] = #{j: v[j] < v[i]}` and
/// `le[i] = #{j: v[j] <= v[i]}`: value `i` fills ranks `lt[i]..le[i]`. Every value
/// filling a rank is equal to the sorted value there, so the result is the stable
/// sort's bit for bit unless it is a zero (`-0.0 == 0.0`; the caller settles those).
/// The counts run over all values at once, four candidates to a 256-bit vector
/// (AVX2 through `pulp`, chosen at run time, in safe code; integer counts, so every
/// CPU counts alike), with no branch on the data.
fn middle_by_counts(values: &[f64], want_lo: usize, want_hi: usize) -> (f64, f64) {
    let n = values.len();
    let mut cand = [f64::NAN; RANK_MAX];
    cand[..n].copy_from_slice(values);
    let (mut lt, mut le) = ([0u64; RANK_MAX], [0u64; RANK_MAX]);
    counts(values, &cand, n.div_ceil(4), &mut lt, &mut le);
    let (mut lo, mut hi) = (f64::NAN, f64::NAN);
    for i in (0..n).rev() {
        let (a, b) = (lt[i] as usize, le[i] as usize);
        if a <= want_lo && want_lo < b {
            lo = values[i];
        }
        if a <= want_hi && want_hi < b {
            hi = values[i];
        }
    }
    (lo, hi)
}

/// `lt` and `le` of [`middle_by_counts`] for the first `4 * groups` candidates (the
/// padding is NaN, which compares false and counts nothing).
fn counts(
    values: &[f64],
    cand: &[f64; RANK_MAX],
    groups: usize,
    lt: &mut [u64; RANK_MAX],
    le: &mut [u64; RANK_MAX],
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(
            #[inline(always)]
            || match groups {
                0 | 1 => avx2::counts::<1>(simd, values, cand, lt, le),
                2 => avx2::counts::<2>(simd, values, cand, lt, le),
                3 => avx2::counts::<3>(simd, values, cand, lt, le),
                4 => avx2::counts::<4>(simd, values, cand, lt, le),
                5 => avx2::counts::<5>(simd, values, cand, lt, le),
                6 => avx2::counts::<6>(simd, values, cand, lt, le),
                7 => avx2::counts::<7>(simd, values, cand, lt, le),
                _ => avx2::counts::<8>(simd, values, cand, lt, le),
            },
        );
    }
    let m = 4 * groups;
    for &x in values {
        for i in 0..m {
            lt[i] += u64::from(x < cand[i]);
            le[i] += u64::from(x <= cand[i]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::RANK_MAX;
    use pulp::x86::V3;
    use pulp::Simd;

    /// The counts of `G` groups of four candidates, all in registers: per value one
    /// broadcast, then per group two compares and two subtractions of the masks (a
    /// true compare is all ones, -1).
    #[inline(always)]
    pub(super) fn counts<const G: usize>(
        simd: V3,
        values: &[f64],
        cand: &[f64; RANK_MAX],
        lt: &mut [u64; RANK_MAX],
        le: &mut [u64; RANK_MAX],
    ) {
        let (c, _) = V3::as_simd_f64s(&cand[..]);
        let zero = simd.splat_u64s(0);
        let (mut vlt, mut vle) = ([zero; G], [zero; G]);
        for &x in values {
            let b = simd.splat_f64s(x);
            for g in 0..G {
                vlt[g] = simd.sub_u64s(vlt[g], pulp::cast(simd.less_than_f64s(b, c[g])));
                vle[g] = simd.sub_u64s(vle[g], pulp::cast(simd.less_than_or_equal_f64s(b, c[g])));
            }
        }
        for g in 0..G {
            let (a, b): ([u64; 4], [u64; 4]) = (pulp::cast(vlt[g]), pulp::cast(vle[g]));
            lt[4 * g..4 * g + 4].copy_from_slice(&a);
            le[4 * g..4 * g + 4].copy_from_slice(&b);
        }
    }
}

/// Min, max, mean, median and sample standard deviation (`n - 1`; 0 for one value).
///
/// `values` must be finite and not empty; it may be reordered in place (bins of more
/// than [`RANK_MAX`] values are sorted).
pub fn bin_statistics(values: &mut [f64], out: &mut [f64]) {
    let n = values.len();
    let mean = sum(values.iter().copied()) / n as f64;
    let std = if n > 1 {
        let ss = sum(values.iter().map(|&v| (v - mean) * (v - mean)));
        (ss / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let (min, max, median) = if n <= RANK_MAX {
        small_order_stats(values)
    } else {
        // Sorted, the extremes are the ends.
        values.sort_unstable_by(f64::total_cmp);
        let median = if n % 2 == 1 {
            values[n / 2]
        } else {
            (values[n / 2 - 1] + values[n / 2]) / 2.0
        };
        (values[0], values[n - 1], median)
    };
    out[0] = min;
    out[1] = max;
    out[2] = mean;
    out[3] = median;
    out[4] = std;
}

/// Bins whose order statistics one sorting network orders side by side, one to a lane
/// of a 256-bit vector ([`bin_statistics_lanes`]).
pub const LANES: usize = 4;

/// Batcher's odd-even merge sort of [`RANK_MAX`] inputs (Knuth, TAOCP 3, 5.2.2, algorithm
/// M): its comparators `(i, j)`, `i < j`, in order, and how many there are.
const fn batcher() -> ([(u8, u8); 256], usize) {
    let n = RANK_MAX;
    let mut out = [(0u8, 0u8); 256];
    let mut c = 0;
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < n {
                let mut i = 0;
                while i < k && i + j + k < n {
                    if (i + j) / (2 * p) == (i + j + k) / (2 * p) {
                        out[c] = ((i + j) as u8, (i + j + k) as u8);
                        c += 1;
                    }
                    i += 1;
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    (out, c)
}

const NETWORK: ([(u8, u8); 256], usize) = batcher();

/// Sort the first `m` rows of `rows` lane by lane (every lane's values padded with +inf
/// to `m` rows). A comparator `(i, j)` with `j >= m` would compare with the padding
/// beyond row `m`, which never moves (the larger value goes to `j`): it is skipped.
/// Equal values may come out with each other's bits, so the order is the sorted order
/// up to the sign of zero (`-0.0 == 0.0`), which the caller settles.
fn sort_lanes(rows: &mut [[f64; LANES]; RANK_MAX], m: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        use pulp::Simd;
        let pairs = &NETWORK.0[..NETWORK.1];
        return simd.vectorize(
            #[inline(always)]
            || {
                for &(i, j) in pairs {
                    let (i, j) = (usize::from(i), usize::from(j));
                    if j >= m {
                        continue;
                    }
                    let a: pulp::f64x4 = pulp::cast(rows[i]);
                    let b: pulp::f64x4 = pulp::cast(rows[j]);
                    rows[i] = pulp::cast(simd.min_f64s(a, b));
                    rows[j] = pulp::cast(simd.max_f64s(a, b));
                }
            },
        );
    }
    sort_lanes_plain(rows, m);
}

/// [`sort_lanes`] without vectors (CPUs without AVX2).
fn sort_lanes_plain(rows: &mut [[f64; LANES]; RANK_MAX], m: usize) {
    for &(i, j) in &NETWORK.0[..NETWORK.1] {
        let (i, j) = (usize::from(i), usize::from(j));
        if j >= m {
            continue;
        }
        let (mut lo, mut hi) = (rows[i], rows[j]);
        for (a, b) in lo.iter_mut().zip(hi.iter_mut()) {
            if *b < *a {
                std::mem::swap(a, b);
            }
        }
        (rows[i], rows[j]) = (lo, hi);
    }
}

/// [`bin_statistics`] of up to [`LANES`] bins at once, bit for bit: bin `q` holds
/// `values[starts[q]..starts[q + 1]]` (finite, not empty) and its five statistics go to
/// `out[5 q..5 q + 5]`. The bins are ordered side by side by one sorting network
/// ([`sort_lanes`]); a min, max or middle value read off it that is zero, whose sign
/// the stable sort's tie order decides, is taken from the time order as
/// [`small_order_stats`] takes it. Bins of more than [`RANK_MAX`] values go to
/// [`bin_statistics`].
pub fn bin_statistics_lanes(values: &mut [f64], starts: &[usize], out: &mut [f64]) {
    let m = starts.len() - 1;
    let longest = starts.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
    if longest > RANK_MAX || m > LANES {
        for (q, w) in starts.windows(2).enumerate() {
            bin_statistics(
                &mut values[w[0]..w[1]],
                &mut out[q * N_PHASE_STATS..][..N_PHASE_STATS],
            );
        }
        return;
    }
    let mut rows = [[f64::INFINITY; LANES]; RANK_MAX];
    for (q, w) in starts.windows(2).enumerate() {
        for (r, &v) in values[w[0]..w[1]].iter().enumerate() {
            rows[r][q] = v;
        }
    }
    sort_lanes(&mut rows, longest);
    for (q, w) in starts.windows(2).enumerate() {
        let v = &values[w[0]..w[1]];
        let n = v.len();
        let o = &mut out[q * N_PHASE_STATS..][..N_PHASE_STATS];
        let mean = sum(v.iter().copied()) / n as f64;
        let std = if n > 1 {
            let ss = sum(v.iter().map(|&x| (x - mean) * (x - mean)));
            (ss / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let (mut min, mut max) = (rows[0][q], rows[n - 1][q]);
        if min == 0.0 || max == 0.0 {
            (min, max) = extremes(v);
        }
        let (want_lo, want_hi) = ((n - 1) / 2, n / 2);
        let (mut lo, mut hi) = (rows[want_lo][q], rows[want_hi][q]);
        if lo == 0.0 || hi == 0.0 {
            (lo, hi) = stable_middle(v, want_lo, want_hi);
        }
        o[0] = min;
        o[1] = max;
        o[2] = mean;
        o[3] = if n % 2 == 1 { lo } else { (lo + hi) / 2.0 };
        o[4] = std;
    }
}

/// The first minimum and the last maximum in time order, as a stable sort places ties.
fn extremes(values: &[f64]) -> (f64, f64) {
    let (mut min, mut max) = (values[0], values[0]);
    for &v in &values[1..] {
        if v < min {
            min = v;
        }
        if v >= max {
            max = v;
        }
    }
    (min, max)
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

    /// Marsaglia's xorshift64 (13, 7, 17) from `seed`: the tests' reproducible draws.
    fn xorshift(seed: u64) -> impl FnMut() -> u64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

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
        // the rank path and the sort path agree where they meet
        let a: Vec<f64> = (0..RANK_MAX).map(|k| ((k * 7) % 11) as f64 - 5.0).collect();
        let mut b = a.clone();
        b.sort_unstable_by(f64::total_cmp);
        let (lo, hi, med) = small_order_stats(&a);
        assert_eq!((lo, hi), (b[0], b[RANK_MAX - 1]));
        assert_eq!(med, (b[RANK_MAX / 2 - 1] + b[RANK_MAX / 2]) / 2.0);
    }

    #[test]
    fn counted_middles_are_the_stable_ranks_on_every_size() {
        // Values with many ties (no zeros) and without: the counted ranks give the
        // values of the stable ranks, bit for bit, for every bin size of the rank path.
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        for n in 1..=RANK_MAX {
            for round in 0..50 {
                let v: Vec<f64> = (0..n)
                    .map(|_| {
                        let r = next();
                        if round % 2 == 0 {
                            ((r % 9) as f64 - 4.5) * 0.5
                        } else {
                            (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                        }
                    })
                    .collect();
                let (lo, hi) = ((n - 1) / 2, n / 2);
                let bits = |p: (f64, f64)| (p.0.to_bits(), p.1.to_bits());
                assert_eq!(
                    bits(middle_by_counts(&v, lo, hi)),
                    bits(stable_middle(&v, lo, hi)),
                    "n = {n}, {v:?}"
                );
            }
        }
    }

    #[test]
    fn order_statistics_are_the_stable_sort_s_bit_for_bit() {
        // Ties and both signed zeros: min, max and median are those of the standard
        // library's stable sort (by the partial order, -0.0 == 0.0), bit for bit.
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        for n in 1..=RANK_MAX {
            for _ in 0..20 {
                let v: Vec<f64> = (0..n)
                    .map(|_| match next() % 7 {
                        0 => 0.0,
                        1 => -0.0,
                        k => (k as f64 - 3.5) * 0.25,
                    })
                    .collect();
                let mut want = v.clone();
                want.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
                let median = if n % 2 == 1 {
                    want[n / 2]
                } else {
                    (want[n / 2 - 1] + want[n / 2]) / 2.0
                };
                let (lo, hi, med) = small_order_stats(&v);
                let bits = |x: [f64; 3]| x.map(f64::to_bits);
                assert_eq!(
                    bits([lo, hi, med]),
                    bits([want[0], want[n - 1], median]),
                    "n = {n}, {v:?}"
                );
            }
        }
    }

    #[test]
    fn the_network_sorts_every_size() {
        // 191 comparators for 32 inputs (Batcher); on 0/1 inputs of every size m (the
        // zero-one principle, sampled) and on random values it sorts the first m rows.
        assert_eq!(NETWORK.1, 191);
        let mut next = xorshift(0x51_7cc1_b727_220a);
        for m in 1..=RANK_MAX {
            for round in 0..200 {
                let mut rows = [[f64::INFINITY; LANES]; RANK_MAX];
                let mut want: Vec<Vec<f64>> = vec![Vec::new(); LANES];
                for q in 0..LANES {
                    let n = m - (next() as usize % m.min(3)).min(m - 1);
                    for row in rows.iter_mut().take(n) {
                        let x = next();
                        let v = if round % 2 == 0 {
                            (x % 2) as f64
                        } else {
                            (x >> 11) as f64
                        };
                        row[q] = v;
                        want[q].push(v);
                    }
                    want[q].sort_by(f64::total_cmp);
                }
                let longest = want.iter().map(Vec::len).max().unwrap_or(0);
                let mut plain = rows;
                sort_lanes(&mut rows, longest);
                sort_lanes_plain(&mut plain, longest);
                assert_eq!(plain, rows, "m = {m}");
                for q in 0..LANES {
                    let got: Vec<f64> = (0..want[q].len()).map(|r| rows[r][q]).collect();
                    assert_eq!(got, want[q], "m = {m}");
                }
            }
        }
    }

    #[test]
    fn lanes_are_bin_statistics_bit_for_bit() {
        // Ties, both signed zeros, bins of 1..=RANK_MAX values and one of more, one to
        // four bins at once: every statistic's bits are bin_statistics'.
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        for round in 0..3000 {
            let m = 1 + round % LANES;
            let mut values = Vec::new();
            let mut starts = vec![0];
            for _ in 0..m {
                let n = if round % 97 == 0 {
                    40
                } else {
                    1 + next() as usize % RANK_MAX
                };
                for _ in 0..n {
                    let r = next();
                    values.push(match (round / 4) % 3 {
                        0 => match r % 7 {
                            0 => 0.0,
                            1 => -0.0,
                            k => (k as f64 - 3.5) * 0.25,
                        },
                        1 => ((r % 9) as f64 - 4.5) * 0.5,
                        _ => (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5,
                    });
                }
                starts.push(values.len());
            }
            let mut want = vec![0.0; 5 * m];
            let mut copy = values.clone();
            for (q, w) in starts.windows(2).enumerate() {
                bin_statistics(&mut copy[w[0]..w[1]], &mut want[5 * q..5 * q + 5]);
            }
            let mut got = vec![0.0; 5 * m];
            bin_statistics_lanes(&mut values, &starts, &mut got);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&got),
                bits(&want),
                "round {round}: {values:?} {starts:?}"
            );
        }
    }
}
