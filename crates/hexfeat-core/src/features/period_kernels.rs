//! The arithmetic of the period features ([`crate::features::period`], docs/math.md §3)
//! in one pass each, written so that the compiler vectorises it: sums in four fixed
//! lanes (the same bits whatever the vector width), the median selected on integer keys,
//! the three spectral peaks from one scan.

/// Amplitudes closer than this times the period's largest amplitude are a tie.
pub const PEAK_TIE_RTOL: f64 = 1e-10;

/// The sum of `f(v)` over `u` in four lanes (value `i` into lane `i % 4`), folded
/// `(l0 + l1) + (l2 + l3)`, then the last `len % 4` values in order: one fixed order,
/// so the bits do not depend on the vector width the compiler or the CPU uses.
#[inline(always)]
pub(crate) fn sum4(u: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut chunks = u.chunks_exact(4);
    for ch in &mut chunks {
        for l in 0..4 {
            acc[l] += f(ch[l]);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for &v in chunks.remainder() {
        s += f(v);
    }
    s
}

/// `(min, max)` of a non-empty slice of finite values.
#[inline(always)]
pub(crate) fn min_max(u: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    let mut chunks = u.chunks_exact(4);
    for ch in &mut chunks {
        for l in 0..4 {
            lo[l] = lo[l].min(ch[l]);
            hi[l] = hi[l].max(ch[l]);
        }
    }
    let mut a = lo[0].min(lo[1]).min(lo[2].min(lo[3]));
    let mut b = hi[0].max(hi[1]).max(hi[2].max(hi[3]));
    for &v in chunks.remainder() {
        a = a.min(v);
        b = b.max(v);
    }
    (a, b)
}

/// The centred samples `d = (u - m0) - c` into `work` and `(Σd², Σd³, Σd⁴)`, each sum
/// in the lanes of [`sum4`].
#[inline(always)]
pub(crate) fn centred_moments(u: &[f64], m0: f64, c: f64, work: &mut [f64]) -> (f64, f64, f64) {
    let (mut a2, mut a3, mut a4) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let mut uc = u.chunks_exact(4);
    let mut wc = work.chunks_exact_mut(4);
    for (uu, ww) in (&mut uc).zip(&mut wc) {
        for l in 0..4 {
            let d = (uu[l] - m0) - c;
            ww[l] = d;
            let d2 = d * d;
            a2[l] += d2;
            a3[l] += d2 * d;
            a4[l] += d2 * d2;
        }
    }
    let fold = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
    let (mut s2, mut s3, mut s4) = (fold(a2), fold(a3), fold(a4));
    for (&v, w) in uc.remainder().iter().zip(wc.into_remainder()) {
        let d = (v - m0) - c;
        *w = d;
        let d2 = d * d;
        s2 += d2;
        s3 += d2 * d;
        s4 += d2 * d2;
    }
    (s2, s3, s4)
}

/// `max|Δx|`, `Σ|Δx|`, `max|Δ²x|`, `Σ|Δ²x|` and the trapezoid's `Σ (x[i] + x[i+1])`.
pub(crate) struct Differences {
    pub d1_max: f64,
    pub d1_sum: f64,
    pub d2_max: f64,
    pub d2_sum: f64,
    pub trapezoid: f64,
}

/// [`Differences`] of `u` (`n >= 3`), `Δ²x[i] = (x[i+2] - x[i+1]) - (x[i+1] - x[i])` as
/// `numpy.diff(x, 2)`, each sum in the lanes of [`sum4`] over its own index.
#[inline(always)]
pub(crate) fn differences(u: &[f64]) -> Differences {
    let n = u.len();
    let (mut m1, mut s1, mut tr) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let (a, b) = (&u[..n - 1], &u[1..]);
    let mut ac = a.chunks_exact(4);
    let mut bc = b.chunks_exact(4);
    for (x, y) in (&mut ac).zip(&mut bc) {
        for l in 0..4 {
            let d = (y[l] - x[l]).abs();
            m1[l] = m1[l].max(d);
            s1[l] += d;
            tr[l] += x[l] + y[l];
        }
    }
    let fold = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
    let (mut d1_max, mut d1_sum, mut trapezoid) =
        (m1[0].max(m1[1]).max(m1[2].max(m1[3])), fold(s1), fold(tr));
    for (&x, &y) in ac.remainder().iter().zip(bc.remainder()) {
        let d = (y - x).abs();
        d1_max = d1_max.max(d);
        d1_sum += d;
        trapezoid += x + y;
    }
    let (mut m2, mut s2) = ([0.0f64; 4], [0.0f64; 4]);
    let (a, b, c) = (&u[..n - 2], &u[1..n - 1], &u[2..]);
    let mut ac = a.chunks_exact(4);
    let mut bc = b.chunks_exact(4);
    let mut cc = c.chunks_exact(4);
    for ((x, y), z) in (&mut ac).zip(&mut bc).zip(&mut cc) {
        for l in 0..4 {
            let d = ((z[l] - y[l]) - (y[l] - x[l])).abs();
            m2[l] = m2[l].max(d);
            s2[l] += d;
        }
    }
    let (mut d2_max, mut d2_sum) = (m2[0].max(m2[1]).max(m2[2].max(m2[3])), fold(s2));
    for ((&x, &y), &z) in ac
        .remainder()
        .iter()
        .zip(bc.remainder())
        .zip(cc.remainder())
    {
        let d = ((z - y) - (y - x)).abs();
        d2_max = d2_max.max(d);
        d2_sum += d;
    }
    Differences {
        d1_max,
        d1_sum,
        d2_max,
        d2_sum,
        trapezoid,
    }
}

/// An integer with the order of the finite `f64` `v` (`-0.0` just below `0.0`).
#[inline(always)]
pub(crate) fn order_key(v: f64) -> i64 {
    let b = v.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

/// The `f64` of an [`order_key`].
#[inline(always)]
pub(crate) fn from_key(k: i64) -> f64 {
    f64::from_bits((k ^ (((k >> 63) as u64) >> 1) as i64) as u64)
}

/// The median of `u` (`half = len / 2`): the middle value, or the mean of the two
/// middle ones for an even length; selected on integer keys of the same order.
#[inline(always)]
pub(crate) fn median(u: &[f64], half: usize, keys: &mut Vec<i64>) -> f64 {
    keys.clear();
    keys.extend(u.iter().map(|&v| order_key(v)));
    let (below, &mut upper, _) = keys.select_nth_unstable(half);
    let upper = from_key(upper);
    if u.len() % 2 == 1 {
        upper
    } else {
        let lower = from_key(below.iter().copied().max().unwrap_or(i64::MIN));
        (lower + upper) / 2.0
    }
}

/// The bins of the three largest amplitudes, largest first: for each, the remaining
/// maximum, then the lowest remaining bin within [`PEAK_TIE_RTOL`] times the largest
/// amplitude of it. `amp` has at least three finite values.
#[inline(always)]
pub(crate) fn top_three(amp: &[f64]) -> [usize; 3] {
    // the three largest values, with multiplicity: the remaining maximum after taking
    // any two bins is one of them
    let mut top = [f64::NEG_INFINITY; 3];
    for &a in amp {
        if a > top[2] {
            if a > top[0] {
                top = [a, top[0], top[1]];
            } else if a > top[1] {
                top = [top[0], a, top[1]];
            } else {
                top[2] = a;
            }
        }
    }
    let tol = PEAK_TIE_RTOL * top[0];
    let mut taken = [usize::MAX; 3];
    for j in 0..3 {
        // the largest value not at a taken bin: `top[j']` for the first j' whose value
        // is not held by a taken bin (taken bins hold the values they were chosen for
        // or values within the tolerance below them; count by value, not by bin)
        let remaining = remaining_max(amp, &taken[..j], &top);
        let i = amp
            .iter()
            .enumerate()
            .position(|(k, &a)| a >= remaining - tol && !taken[..j].contains(&k))
            .unwrap_or(0);
        taken[j] = i;
    }
    taken
}

/// The largest of `amp` outside the bins `taken` (at most two), given the three largest
/// values `top` of `amp` with multiplicity: `top` less one entry of each taken bin's
/// value (a taken value below `top[2]` removes none), then its largest left.
#[inline(always)]
pub(crate) fn remaining_max(amp: &[f64], taken: &[usize], top: &[f64; 3]) -> f64 {
    let mut used = [false; 3];
    for &k in taken {
        if let Some(s) = (0..3).find(|&s| !used[s] && top[s] == amp[k]) {
            used[s] = true;
        }
    }
    (0..3)
        .find(|&s| !used[s])
        .map_or(f64::NEG_INFINITY, |s| top[s])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The peak rule as the spec states it: remaining maximum, lowest bin within the
    /// tolerance, taken bins out (NaN).
    fn plain_peaks(amp: &[f64]) -> [usize; 3] {
        let mut a = amp.to_vec();
        let tol = PEAK_TIE_RTOL * amp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut out = [0; 3];
        for o in out.iter_mut() {
            let top = a
                .iter()
                .copied()
                .filter(|v| !v.is_nan())
                .fold(f64::NEG_INFINITY, f64::max);
            *o = a.iter().position(|&v| v >= top - tol).unwrap_or(0);
            a[*o] = f64::NAN;
        }
        out
    }

    #[test]
    fn median_and_peaks_by_hand() {
        let mut keys = Vec::new();
        assert_eq!(median(&[3.0, -1.0, 2.0, -7.5, 0.0], 2, &mut keys), 0.0);
        assert_eq!(median(&[3.0, -1.0, 2.0, -7.5], 2, &mut keys), 0.5);
        assert_eq!(median(&[-3.0, -1.0, -2.0, -7.5], 2, &mut keys), -2.5);
        for v in [-1e300, -2.5, -0.0, 0.0, 5e-324, 1.0, 1e300] {
            assert_eq!(from_key(order_key(v)).to_bits(), v.to_bits());
        }
        assert_eq!(top_three(&[1.0, 3.0, 2.0, 3.0]), [1, 3, 2]);
        // 1 + 1e-12 ties with 1 (lower bin wins), and stays for the next pick
        assert_eq!(top_three(&[0.0, 1.0, 1.0 + 1e-12, 0.5]), [1, 2, 3]);
        assert_eq!(top_three(&[0.0; 5]), [0, 1, 2]);
    }

    proptest! {
        #[test]
        fn peaks_follow_the_plain_rule(
            picks in prop::collection::vec(0usize..6, 3..40),
        ) {
            // few distinct values, some within the tie tolerance of each other
            let values = [0.0, 0.25, 1.0, 1.0 + 1e-11, 1.0 - 1e-11, 2.0];
            let amp: Vec<f64> = picks.iter().map(|&i| values[i]).collect();
            prop_assert_eq!(top_three(&amp), plain_peaks(&amp));
        }

        #[test]
        fn median_is_the_sorted_middle(v in prop::collection::vec(-1e3f64..1e3, 1..60)) {
            let mut s = v.clone();
            s.sort_by(f64::total_cmp);
            let h = v.len() / 2;
            let want = if v.len() % 2 == 1 { s[h] } else { (s[h - 1] + s[h]) / 2.0 };
            let mut keys = Vec::new();
            prop_assert_eq!(median(&v, h, &mut keys), want);
        }

    }
}
