//! Monotone piecewise cubic Hermite interpolation (Fritsch–Carlson, MATLAB `pchip`).
//!
//! The arithmetic follows `scipy.interpolate.PchipInterpolator` operation by operation
//! (secants, slopes by the weighted harmonic mean, the three-point end rule, the cubic
//! coefficients of `CubicHermiteSpline` and the power-sum evaluation of `PPoly`), so
//! results agree with SciPy to the last bits, not only to a tolerance: the gait-phase
//! rules compare interpolated values for equality, so that matters.
//!
//! A knot's slope depends only on its two neighbours, so the interpolant of a window
//! can be built from the knots around it and equals that of the whole recording.
//! Work is split so that it vectorizes and is shared: [`Hermite`] holds the cubics of a
//! range of intervals (built once per signal, or once per recording), [`Located`] maps
//! grid points to intervals (once per timestamp column, shared by every signal on it).

use crate::error::{check_finite, Error, Result};

/// `numpy.sign`: -1, 0 or 1 (unlike `f64::signum`, zero maps to zero).
#[inline]
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The one-sided three-point end slope with shape preservation (SciPy `_edge_case`).
#[inline]
fn end_slope(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if sign(d) != sign(m0) {
        0.0
    } else if sign(m0) != sign(m1) && d.abs() > 3.0 * m0.abs() {
        3.0 * m0
    } else {
        d
    }
}

/// Cubic Hermite pieces of intervals `lo..lo + len` of one signal.
///
/// Interval `i` evaluates `y[i] + d[i] s + c1[i] s^2 + c0[i] s^3` at `s = xq - x[i]`.
#[derive(Debug, Default, Clone)]
pub struct Hermite {
    /// First interval held.
    lo: usize,
    /// Secants `m[j] = (y[j+1] - y[j]) / h[j]` for intervals `lo - 1 ..= lo + len`
    /// (clamped to the data); `m_off` is the interval of `m[0]`.
    m: Vec<f64>,
    h: Vec<f64>,
    m_off: usize,
    /// Slopes of knots `lo ..= lo + len`.
    d: Vec<f64>,
    /// `[d[i], c1[i], c0[i]]` of every interval held, side by side: one evaluation
    /// reads one place.
    pieces: Vec<[f64; 3]>,
}

impl Hermite {
    /// Build the pieces of intervals `lo..hi` (`hi` exclusive, `lo < hi <= n - 1`) of
    /// the interpolant through all of `(x, y)`.
    ///
    /// `x` must be strictly increasing with `x.len() == y.len() >= 2` (validated by the
    /// callers). On AVX2 CPUs (through `pulp`, chosen at run time) the same loops are
    /// compiled for 256-bit vectors: element-wise, each value with the plain code's
    /// operations in its order (Rust never fuses a multiply and an add), so bit for bit.
    pub fn build(&mut self, x: &[f64], y: &[f64], lo: usize, hi: usize) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            return simd.vectorize(
                #[inline(always)]
                || self.build_plain(x, y, lo, hi),
            );
        }
        self.build_plain(x, y, lo, hi);
    }

    /// [`Hermite::build`]'s loops, written element-wise over slices so they vectorize.
    #[inline(always)]
    fn build_plain(&mut self, x: &[f64], y: &[f64], lo: usize, hi: usize) {
        let n = x.len();
        self.lo = lo;
        // Secants of the intervals touching knots lo..=hi: lo-1 ..= hi (within 0..n-1).
        let a = lo.saturating_sub(1);
        let b = hi.min(n - 2);
        self.m_off = a;
        let count = b + 1 - a;
        self.h.resize(count, 0.0);
        self.m.resize(count, 0.0);
        for ((h, x0), x1) in self.h.iter_mut().zip(&x[a..=b]).zip(&x[a + 1..=b + 1]) {
            *h = x1 - x0;
        }
        for (((m, y0), y1), h) in self
            .m
            .iter_mut()
            .zip(&y[a..=b])
            .zip(&y[a + 1..=b + 1])
            .zip(&self.h)
        {
            *m = (y1 - y0) / h;
        }
        // Slopes of knots lo..=hi.
        self.d.clear();
        if n == 2 {
            self.d.extend([self.m[0], self.m[0]]);
        } else {
            let first_interior = lo.max(1);
            let last_interior = hi.min(n - 2);
            if lo == 0 {
                self.d.push(end_slope(
                    x[1] - x[0],
                    x[2] - x[1],
                    (y[1] - y[0]) / (x[1] - x[0]),
                    (y[2] - y[1]) / (x[2] - x[1]),
                ));
            }
            if first_interior <= last_interior {
                // knot k uses intervals k-1 and k: secant indices k-1-a and k-a.
                let j0 = first_interior - 1 - a;
                let j1 = last_interior - a;
                let at = self.d.len();
                self.d.resize(at + j1 - j0, 0.0);
                let (h, m) = (&self.h[j0..=j1], &self.m[j0..=j1]);
                for ((d, (h0, h1)), (m0, m1)) in self.d[at..]
                    .iter_mut()
                    .zip(h.iter().zip(&h[1..]))
                    .zip(m.iter().zip(&m[1..]))
                {
                    let (h0, h1, m0, m1) = (*h0, *h1, *m0, *m1);
                    let w1 = 2.0 * h1 + h0;
                    let w2 = h1 + 2.0 * h0;
                    let whmean = (w1 / m0 + w2 / m1) / (w1 + w2);
                    let same_sign = (m0 > 0.0 && m1 > 0.0) || (m0 < 0.0 && m1 < 0.0);
                    *d = if same_sign { 1.0 / whmean } else { 0.0 };
                }
            }
            if hi == n - 1 {
                let h0 = x[n - 1] - x[n - 2];
                let h1 = x[n - 2] - x[n - 3];
                let m0 = (y[n - 1] - y[n - 2]) / h0;
                let m1 = (y[n - 2] - y[n - 3]) / h1;
                self.d.push(end_slope(h0, h1, m0, m1));
            }
        }
        // Cubic coefficients of intervals lo..hi (SciPy `CubicHermiteSpline`).
        let j = lo - a;
        let len = hi - lo;
        let (h, m) = (&self.h[j..j + len], &self.m[j..j + len]);
        let (d0, d1) = (&self.d[..len], &self.d[1..=len]);
        self.pieces.resize(len, [0.0; 3]);
        for ((((p, h), m), d0), d1) in self.pieces.iter_mut().zip(h).zip(m).zip(d0).zip(d1) {
            let t = (d0 + d1 - 2.0 * m) / h;
            let c0 = t / h;
            let c1 = (m - d0) / h - t;
            *p = [*d0, c1, c0];
        }
    }

    /// Slopes of knots `lo ..= hi` of the last [`Hermite::build`].
    pub fn slopes(&self) -> &[f64] {
        &self.d
    }

    /// Evaluate at located points: `out[k]` is the interpolant at the `k`-th point.
    pub fn eval_into(&self, y: &[f64], at: &Located, out: &mut [f64]) {
        for ((o, &i), &s) in out.iter_mut().zip(&at.interval).zip(&at.offset) {
            *o = self.eval_at(y, i as usize, s);
        }
    }

    /// [`Hermite::eval_into`] into every `stride`-th value of `out` (`out[k * stride]`
    /// the `k`-th point): a column of a row-major window written in place, each value
    /// exactly as `eval_into` gives it.
    pub fn eval_strided_into(&self, y: &[f64], at: &Located, out: &mut [f64], stride: usize) {
        for ((o, &i), &s) in out
            .iter_mut()
            .step_by(stride.max(1))
            .zip(&at.interval)
            .zip(&at.offset)
        {
            *o = self.eval_at(y, i as usize, s);
        }
    }

    /// `y[i] + d s + c1 s^2 + c0 s^3` on interval `i`, in SciPy's order of operations.
    #[inline]
    fn eval_at(&self, y: &[f64], i: usize, s: f64) -> f64 {
        let [d, c1, c0] = self.pieces[i - self.lo];
        let mut z = s;
        let mut res = y[i] + d * z;
        z *= s;
        res += c1 * z;
        z *= s;
        res += c0 * z;
        res
    }

    /// Two signals on the same located points in one pass: `goal_out[k]` is the goal
    /// interpolant `goal` (pieces of `goal_y`) and `diff_out[k]` the `actual` one minus
    /// it, each value exactly as [`Hermite::eval_into`] gives it.
    ///
    /// (Four points of one interval to an AVX2 vector, the pieces broadcast, was tried:
    /// bit for bit, but the stage benchmark took 22.5 µs against 13.2 µs for this loop
    /// on the loaded VM. The intervals of a 20-Hz log hold ~5 grid points, in runs of
    /// varying length; their loop exits are the likely cost.)
    pub fn eval_diff_into(
        actual: (&Hermite, &[f64]),
        goal: (&Hermite, &[f64]),
        at: &Located,
        goal_out: &mut [f64],
        diff_out: &mut [f64],
    ) {
        let ((ha, ya), (hg, yg)) = (actual, goal);
        for (((e, g), &i), &s) in diff_out
            .iter_mut()
            .zip(goal_out.iter_mut())
            .zip(&at.interval)
            .zip(&at.offset)
        {
            let i = i as usize;
            *g = hg.eval_at(yg, i, s);
            *e = ha.eval_at(ya, i, s) - *g;
        }
    }
}

/// Sorted query points mapped to their intervals: `x[i] <= xq < x[i+1]` (the last
/// interval also holds `x[n-1]`), with the offset `xq - x[i]`.
#[derive(Debug, Default, Clone)]
pub struct Located {
    interval: Vec<u32>,
    offset: Vec<f64>,
    /// Intervals spanned: `lo..hi`.
    pub lo: usize,
    pub hi: usize,
}

impl Located {
    /// Number of located points.
    pub fn len(&self) -> usize {
        self.interval.len()
    }

    /// Whether no point is located.
    pub fn is_empty(&self) -> bool {
        self.interval.is_empty()
    }

    /// Locate sorted `xq`, all inside `[x[0], x[n-1]]`, in strictly increasing `x`.
    pub fn locate_sorted(&mut self, x: &[f64], xq: &[f64]) {
        self.locate_sorted_from(x, 0.0, xq);
    }

    /// [`Located::locate_sorted`] with `xq` given relative to `origin`: `xq[k]` stands
    /// for `origin + xq[k]`, and the offsets are `xq[k] - (x[i] - origin)`.
    ///
    /// Timestamps near the Unix epoch (~1.7e9 s) carry only ~2e-7 s of resolution; a
    /// grid built relative to the window start keeps full precision, and
    /// `x[i] - origin` is exact for `x[i]` within a factor two of `origin`. With
    /// `origin = 0` this is exactly `locate_sorted`.
    pub fn locate_sorted_from(&mut self, x: &[f64], origin: f64, xq: &[f64]) {
        // (v - origin) - 0.0 is v - origin, bit for bit
        self.locate_sorted_at(x, origin, 0.0, xq);
    }

    /// [`Located::locate_sorted`] with `xq` given relative to `t0 + offset`: the
    /// timestamps are taken as `(x[i] - t0) - offset`, the offsets are
    /// `xq[k] - ((x[i] - t0) - offset)`.
    ///
    /// With `t0` the recording's first timestamp, `x[i] - t0` is exact (Sterbenz: within
    /// a factor two of `t0`, as Unix times are), and `offset` (a window start relative
    /// to `t0`, e.g. `m * hop`) is never added to a large `t0`: timestamps near 1.7e9 s
    /// give the features of the same times shifted to start at 0, bit for bit. With
    /// `t0 = 0` this is `locate_sorted_from(x, offset, xq)`.
    pub fn locate_sorted_at(&mut self, x: &[f64], t0: f64, offset: f64, xq: &[f64]) {
        self.interval.clear();
        self.offset.clear();
        let (Some(&first), Some(&last)) = (xq.first(), xq.last()) else {
            self.lo = 0;
            self.hi = 0;
            return;
        };
        let lo = interval_at(x, t0, offset, first);
        let last_interval = interval_at(x, t0, offset, last);
        let mut i = lo;
        for &q in xq {
            while i < last_interval && (x[i + 1] - t0) - offset <= q {
                i += 1;
            }
            self.interval.push(i as u32);
            self.offset.push(q - ((x[i] - t0) - offset));
        }
        self.lo = lo;
        self.hi = last_interval + 1;
    }
}

/// Index `i` of the interval `[x[i], x[i+1])` holding `t0 + offset + xq`, the
/// timestamps taken as `(x[i] - t0) - offset` (the last interval holds `x[n-1]`).
#[inline]
pub fn interval_at(x: &[f64], t0: f64, offset: f64, xq: f64) -> usize {
    let n = x.len();
    x[1..n - 1]
        .partition_point(|&v| (v - t0) - offset <= xq)
        .min(n - 2)
}

/// Slopes of the interpolant of `(x, y)` at knots `lo..=hi` (`x` strictly increasing,
/// `len >= 2`), the slopes of the interpolant through *all* points.
pub fn slopes_into(x: &[f64], y: &[f64], lo: usize, hi: usize, out: &mut Vec<f64>) {
    let mut h = Hermite::default();
    // Build intervals covering the knots; a single knot at the end needs the interval
    // before it.
    let (a, b) = if hi == lo {
        if lo + 1 < x.len() {
            (lo, lo + 1)
        } else {
            (lo - 1, lo)
        }
    } else {
        (lo, hi)
    };
    h.build(x, y, a, b);
    out.clear();
    out.extend_from_slice(&h.slopes()[lo - a..=hi - a]);
}

/// Check that `x` is strictly increasing and finite.
pub(crate) fn check_increasing(arg: &str, x: &[f64], column: Option<usize>) -> Result<()> {
    check_finite(arg, x)?;
    if let Some(k) = x.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::NotIncreasing {
            arg: arg.to_owned(),
            index: k + 1,
            prev: x[k],
            next: x[k + 1],
            column: column.map(|c| format!(" (column {c})")).unwrap_or_default(),
        });
    }
    Ok(())
}

/// The PCHIP interpolant of `(x, y)` evaluated at `xq` (any order).
///
/// Errors: fewer than two points, lengths that differ, non-finite values, `x` not
/// strictly increasing, or a query outside `[x[0], x[n-1]]` (no extrapolation).
pub fn pchip(x: &[f64], y: &[f64], xq: &[f64]) -> Result<Vec<f64>> {
    if x.len() < 2 {
        return Err(Error::TooFewSamples {
            arg: "x".into(),
            needed: 2,
            got: x.len(),
        });
    }
    if y.len() != x.len() {
        return Err(Error::shape(
            "y",
            format!("length {} (the length of x)", x.len()),
            format!("length {}", y.len()),
        ));
    }
    check_increasing("x", x, None)?;
    check_finite("y", y)?;
    check_finite("xq", xq)?;
    let (lo, hi) = (x[0], x[x.len() - 1]);
    if let Some(&bad) = xq.iter().find(|&&q| q < lo || q > hi) {
        return Err(Error::OutOfSpan {
            arg: "xq".into(),
            what: "query point".into(),
            value: bad,
            lo,
            hi,
            column: String::new(),
        });
    }
    if xq.is_empty() {
        return Ok(Vec::new());
    }
    // Evaluate in sorted order, write back in the caller's order.
    let mut order: Vec<usize> = (0..xq.len()).collect();
    order.sort_unstable_by(|&a, &b| xq[a].total_cmp(&xq[b]));
    let sorted: Vec<f64> = order.iter().map(|&k| xq[k]).collect();
    let mut at = Located::default();
    at.locate_sorted(x, &sorted);
    let mut h = Hermite::default();
    h.build(x, y, at.lo, at.hi);
    let mut vals = vec![0.0; xq.len()];
    h.eval_into(y, &at, &mut vals);
    let mut out = vec![0.0; xq.len()];
    for (&k, v) in order.iter().zip(vals) {
        out[k] = v;
    }
    // Finite data can still overflow: a secant (y[i+1] - y[i]) / h beyond 1.8e308.
    if let Some(k) = out.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteOutput {
            arg: "y".into(),
            what: format!("the interpolant at xq[{k}] = {}", xq[k]),
            value: out[k],
            cause: "the slopes of y over x overflow double precision".into(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_knots_and_lines() {
        let x = [0.0, 1.0, 2.5, 4.0];
        let y = [1.0, 3.0, 5.0, 7.0];
        let v = pchip(&x, &y, &x).unwrap();
        for (a, b) in v.iter().zip(&y) {
            assert!((a - b).abs() < 1e-14);
        }
        // two points: the straight line
        let v = pchip(&[0.0, 2.0], &[1.0, 5.0], &[0.5, 1.0, 2.0]).unwrap();
        assert_eq!(v, vec![2.0, 3.0, 5.0]);
    }

    #[test]
    fn hand_derived_interior_slope() {
        // x = 0, 1, 3 with y = 0, 1, 2: secants 1 and 0.5, h0 = 1, h1 = 2,
        // w1 = 2*2+1 = 5, w2 = 2+2 = 4, 1/d = (5/1 + 4/0.5)/9 = 13/9.
        let mut d = Vec::new();
        slopes_into(&[0.0, 1.0, 3.0], &[0.0, 1.0, 2.0], 1, 1, &mut d);
        assert!((d[0] - 9.0 / 13.0).abs() < 1e-15);
        // End slope at 0: ((2*1+2)*1 - 1*0.5)/3 = 3.5/3, same sign as m0, kept.
        slopes_into(&[0.0, 1.0, 3.0], &[0.0, 1.0, 2.0], 0, 0, &mut d);
        assert!((d[0] - 3.5 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn flat_at_extrema_and_monotone() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 2.0, 0.0, 0.0, 1.0];
        let mut d = Vec::new();
        slopes_into(&x, &y, 0, 4, &mut d);
        assert_eq!(d[1], 0.0); // sign change
        assert_eq!(d[2], 0.0); // zero secant
        assert_eq!(d[3], 0.0);
        let xq: Vec<f64> = (0..=40).map(|k| k as f64 * 0.1).collect();
        let v = pchip(&x, &y, &xq).unwrap();
        // between the 2 -> 0 knots the interpolant does not undershoot 0
        assert!(v.iter().all(|q| (-1e-15..=2.0 + 1e-15).contains(q)));
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(
            pchip(&[0.0], &[0.0], &[0.0]),
            Err(Error::TooFewSamples { .. })
        ));
        assert!(matches!(
            pchip(&[0.0, 0.0], &[0.0, 1.0], &[0.0]),
            Err(Error::NotIncreasing { .. })
        ));
        assert!(matches!(
            pchip(&[0.0, 1.0], &[0.0, f64::NAN], &[0.0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            pchip(&[0.0, 1.0], &[0.0, 1.0], &[1.5]),
            Err(Error::OutOfSpan { .. })
        ));
    }

    #[test]
    fn paired_evaluation_is_the_plain_evaluation_bit_for_bit() {
        // Knots at uneven times, grids of 1 to 9 points per interval (runs longer and
        // shorter than a vector): goal and difference are eval_into's, bit for bit.
        let x: Vec<f64> = (0..40)
            .map(|k| k as f64 * 0.05 + 0.013 * ((k * 7) % 5) as f64)
            .collect();
        let ya: Vec<f64> = x.iter().map(|t| (5.0 * t).sin() * 100.0 + 512.0).collect();
        let yg: Vec<f64> = x
            .iter()
            .map(|t| (5.0 * t - 0.2).cos() * 90.0 + 510.0)
            .collect();
        for step in [0.049, 0.0101, 0.0057, 0.03, 0.2] {
            let q: Vec<f64> = (0..)
                .map(|k| x[1] + k as f64 * step)
                .take_while(|&v| v <= x[38])
                .collect();
            let mut at = Located::default();
            at.locate_sorted(&x, &q);
            let (mut ha, mut hg) = (Hermite::default(), Hermite::default());
            ha.build(&x, &ya, at.lo, at.hi);
            hg.build(&x, &yg, at.lo, at.hi);
            let (mut a, mut g) = (vec![0.0; q.len()], vec![0.0; q.len()]);
            ha.eval_into(&ya, &at, &mut a);
            hg.eval_into(&yg, &at, &mut g);
            let (mut g2, mut e2) = (vec![0.0; q.len()], vec![0.0; q.len()]);
            Hermite::eval_diff_into((&ha, &ya), (&hg, &yg), &at, &mut g2, &mut e2);
            for k in 0..q.len() {
                assert_eq!(g2[k].to_bits(), g[k].to_bits(), "step {step} point {k}");
                assert_eq!(
                    e2[k].to_bits(),
                    (a[k] - g[k]).to_bits(),
                    "step {step} point {k}"
                );
            }
        }
    }

    #[test]
    fn window_slopes_equal_whole_slopes() {
        let x: Vec<f64> = (0..50)
            .map(|k| k as f64 * 0.05 + (k % 3) as f64 * 0.01)
            .collect();
        let y: Vec<f64> = x.iter().map(|v| (v * 7.0).sin() * 100.0).collect();
        let mut all = Vec::new();
        slopes_into(&x, &y, 0, 49, &mut all);
        let mut part = Vec::new();
        slopes_into(&x, &y, 10, 20, &mut part);
        assert_eq!(&all[10..=20], &part[..]);
    }
}
