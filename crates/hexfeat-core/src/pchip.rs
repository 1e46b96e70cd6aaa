//! Monotone piecewise cubic Hermite interpolation (Fritsch–Carlson, MATLAB `pchip`).
//!
//! The arithmetic follows `scipy.interpolate.PchipInterpolator` operation by operation
//! (slopes, the three-point end rule, the cubic coefficients and the power-sum
//! evaluation of `PPoly`), so results agree with SciPy to the last bits, not only to a
//! tolerance. Slopes depend only on a knot's two neighbours, so the slopes of a
//! window's knots can be computed on their own and equal those of the whole recording.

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

/// Secant slope of interval `k`.
#[inline]
fn secant(x: &[f64], y: &[f64], k: usize) -> f64 {
    (y[k + 1] - y[k]) / (x[k + 1] - x[k])
}

/// Slopes of the interpolant of `(x, y)` at knots `lo..=hi`, written to `out`.
///
/// `x` must be strictly increasing with `x.len() == y.len() >= 2` (not checked here;
/// [`pchip`] and the window extractor validate first). The slopes are those of the
/// interpolant through *all* points of `x`, whatever sub-range is asked for.
pub fn slopes_into(x: &[f64], y: &[f64], lo: usize, hi: usize, out: &mut Vec<f64>) {
    out.clear();
    let n = x.len();
    if n == 2 {
        let m = secant(x, y, 0);
        out.extend((lo..=hi).map(|_| m));
        return;
    }
    // Each interval's width and secant is computed once and shared by its two knots.
    let mut prev: Option<(f64, f64)> = None;
    for k in lo..=hi {
        if k == 0 {
            out.push(end_slope(
                x[1] - x[0],
                x[2] - x[1],
                secant(x, y, 0),
                secant(x, y, 1),
            ));
            continue;
        }
        if k == n - 1 {
            let (h0, h1) = (x[n - 1] - x[n - 2], x[n - 2] - x[n - 3]);
            out.push(end_slope(h0, h1, secant(x, y, n - 2), secant(x, y, n - 3)));
            continue;
        }
        let (h0, m0) = prev.unwrap_or_else(|| {
            let h = x[k] - x[k - 1];
            (h, (y[k] - y[k - 1]) / h)
        });
        let h1 = x[k + 1] - x[k];
        let m1 = (y[k + 1] - y[k]) / h1;
        out.push(harmonic_slope(h0, h1, m0, m1));
        prev = Some((h1, m1));
    }
}

/// Slope at an interior knot from its two intervals (weighted harmonic mean of the
/// secants, zero at a change of sign or a flat side).
#[inline]
fn harmonic_slope(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    if sign(m1) != sign(m0) || m1 == 0.0 || m0 == 0.0 {
        return 0.0;
    }
    let w1 = 2.0 * h1 + h0;
    let w2 = h1 + 2.0 * h0;
    let whmean = (w1 / m0 + w2 / m1) / (w1 + w2);
    1.0 / whmean
}

/// The cubic of one interval in SciPy's `PPoly` form around its left knot.
#[derive(Clone, Copy)]
struct Cubic {
    x0: f64,
    c0: f64,
    c1: f64,
    c2: f64,
    c3: f64,
}

impl Cubic {
    /// Coefficients of interval `i` from its end slopes (SciPy `CubicHermiteSpline`).
    #[inline]
    fn new(x: &[f64], y: &[f64], d0: f64, d1: f64, i: usize) -> Self {
        let dx = x[i + 1] - x[i];
        let slope = (y[i + 1] - y[i]) / dx;
        let t = (d0 + d1 - 2.0 * slope) / dx;
        Cubic {
            x0: x[i],
            c0: t / dx,
            c1: (slope - d0) / dx - t,
            c2: d0,
            c3: y[i],
        }
    }

    /// `PPoly` sums `c3 + c2 s + c1 s^2 + c0 s^3` with the powers built up in turn.
    #[inline]
    fn eval(&self, xq: f64) -> f64 {
        let s = xq - self.x0;
        let mut z = s;
        let mut res = self.c3 + self.c2 * z;
        z *= s;
        res += self.c1 * z;
        z *= s;
        res += self.c0 * z;
        res
    }
}

#[inline]
fn eval_interval(x: &[f64], y: &[f64], d0: f64, d1: f64, i: usize, xq: f64) -> f64 {
    Cubic::new(x, y, d0, d1, i).eval(xq)
}

/// Index `i` of the interval `[x[i], x[i+1])` holding `xq` (the last one holds `x[n-1]`).
#[inline]
fn interval_of(x: &[f64], xq: f64) -> usize {
    let n = x.len();
    let above = x[1..n - 1].partition_point(|&v| v <= xq);
    above.min(n - 2)
}

/// Knot range `lo..=hi` whose intervals cover `[a, b]` (`x[0] <= a <= b <= x[n-1]`).
pub fn knot_range(x: &[f64], a: f64, b: f64) -> (usize, usize) {
    let lo = interval_of(x, a);
    let hi = interval_of(x, b) + 1;
    (lo, hi)
}

/// Evaluate at sorted `xq` using slopes `d` of knots `lo..` (from [`slopes_into`]).
///
/// Every `xq` must lie in `[x[lo], x[hi]]` where `hi = lo + d.len() - 1`.
pub fn eval_sorted_into(x: &[f64], y: &[f64], d: &[f64], lo: usize, xq: &[f64], out: &mut [f64]) {
    let last = lo + d.len() - 2; // last interval with both slopes known
    let mut i = lo;
    let mut cubic = Cubic::new(x, y, d[0], d[1], lo);
    for (o, &q) in out.iter_mut().zip(xq) {
        if i < last && x[i + 1] <= q {
            while i < last && x[i + 1] <= q {
                i += 1;
            }
            cubic = Cubic::new(x, y, d[i - lo], d[i + 1 - lo], i);
        }
        *o = cubic.eval(q);
    }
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
    let mut d = Vec::with_capacity(3);
    Ok(xq
        .iter()
        .map(|&q| {
            let i = interval_of(x, q);
            slopes_into(x, y, i, i + 1, &mut d);
            eval_interval(x, y, d[0], d[1], i, q)
        })
        .collect())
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
