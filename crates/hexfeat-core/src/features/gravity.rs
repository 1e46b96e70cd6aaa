//! The gravity-aligned IMU channels of one window (docs/math.md §5,
//! `hexfeat.features.invariant.gravity_aligned`): from the accelerometer `a` (3
//! channels) and optionally the gyroscope `ω` (3 channels), the window's gravity
//! direction `ĝ = ā / |ā|` (`ā` the mean of `a` over the window) and the channels
//! `|a|`, `a·ĝ`, `|a − (a·ĝ)ĝ|`, `|ω|`, `ω·ĝ`, `|ω − (ω·ĝ)ĝ|`
//! ([`GRAVITY_CHANNEL_NAMES`]); the feature set's `GravityAligned` block is the 19
//! period features of each.
//!
//! The sums run in the order NumPy's `gravity_aligned` runs them where NumPy's order is
//! known (the mean: row after row; a row's squares: first to last); the dot products
//! `m·m` and `v·ĝ` are BLAS calls in NumPy, whose order (and fused multiply-adds) depend
//! on the BLAS, so the two agree to a few ulps, not bit for bit.

use crate::error::{Error, Refusal, Result};

/// The derived channels, in their order (the gyroscope's three only with one).
pub const GRAVITY_CHANNEL_NAMES: [&str; 6] =
    ["a_norm", "a_vert", "a_horiz", "w_norm", "w_vert", "w_horiz"];

/// `|v|`, `v·ĝ`, `|v − (v·ĝ)ĝ|` of one 3-vector.
fn aligned(v: [f64; 3], g: [f64; 3]) -> [f64; 3] {
    let vert = v[0] * g[0] + v[1] * g[1] + v[2] * g[2];
    let r = [v[0] - vert * g[0], v[1] - vert * g[1], v[2] - vert * g[2]];
    let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let horiz = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    [norm, vert, horiz]
}

/// The gravity direction `ĝ = ā / |ā|` of the accelerometer columns `acc` of the
/// row-major window `x` (`n_channels` wide). Errors: a non-finite sample, a zero mean
/// acceleration (no gravity direction).
pub fn gravity_direction(x: &[f64], n_channels: usize, acc: [usize; 3]) -> Result<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut n = 0usize;
    for (k, row) in x.chunks_exact(n_channels).enumerate() {
        for (s, &j) in sum.iter_mut().zip(&acc) {
            let v = row[j];
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    arg: format!("x[:, {j}] (accelerometer)"),
                    index: k,
                    value: v,
                });
            }
            *s += v;
        }
        n += 1;
    }
    let m = sum.map(|s| s / n as f64);
    let norm = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return Err(Error::refused(
            Refusal::Input,
            "accel",
            format!(
                "the window's mean acceleration is {m:?} (norm {norm}): no gravity direction (GravityAligned needs a non-zero mean)"
            ),
        ));
    }
    Ok(m.map(|c| c / norm))
}

/// The gravity-aligned channels of the row-major window `x` (`n_channels` wide) into
/// `out`, row-major `(n, channels.len())`: `channels` the accelerometer's three columns
/// then, optionally, the gyroscope's three. Errors: not 3 or 6 channels, a column
/// outside `x`, a non-finite sample, a zero mean acceleration.
pub fn gravity_aligned_into(
    x: &[f64],
    n_channels: usize,
    channels: &[usize],
    out: &mut Vec<f64>,
) -> Result<()> {
    check_channels("channels", channels, n_channels)?;
    if x.is_empty() || !x.len().is_multiple_of(n_channels) {
        return Err(Error::shape(
            "x",
            format!("a non-empty row-major (n, {n_channels}) window"),
            format!("{} values", x.len()),
        ));
    }
    let acc = [channels[0], channels[1], channels[2]];
    let g = gravity_direction(x, n_channels, acc)?;
    let gyro = (channels.len() == 6).then(|| [channels[3], channels[4], channels[5]]);
    out.clear();
    out.reserve(x.len() / n_channels * channels.len());
    for (k, row) in x.chunks_exact(n_channels).enumerate() {
        out.extend(aligned(acc.map(|j| row[j]), g));
        if let Some(w) = gyro {
            let v = w.map(|j| row[j]);
            if let Some(i) = v.iter().position(|c| !c.is_finite()) {
                return Err(Error::NonFinite {
                    arg: format!("x[:, {}] (gyroscope)", w[i]),
                    index: k,
                    value: v[i],
                });
            }
            out.extend(aligned(v, g));
        }
    }
    Ok(())
}

/// A `GravityAligned` block's channels: 3 (accelerometer) or 6 (and gyroscope)
/// indices below `n_channels`.
pub fn check_channels(arg: &str, channels: &[usize], n_channels: usize) -> Result<()> {
    if channels.len() != 3 && channels.len() != 6 {
        return Err(Error::shape(
            arg,
            "the accelerometer's 3 channels, optionally followed by the gyroscope's 3",
            format!("{} channels", channels.len()),
        ));
    }
    if let Some(&c) = channels.iter().find(|&&c| c >= n_channels) {
        return Err(Error::shape(
            arg,
            format!("channel indices below {n_channels}"),
            format!("index {c}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows `[ax, ay, az, wx, wy, wz, other]`: gravity 9.81 along `u` (a unit vector)
    /// plus a wobble in the plane orthogonal to `u` that averages to zero over the
    /// window, and a rotation rate `ω = 0.3 u + 0.2 h1` with `h1 ⟂ u`.
    fn window(n: usize, u: [f64; 3]) -> (Vec<f64>, [f64; 3], [f64; 3]) {
        // two unit vectors orthogonal to u
        let h1 = {
            let t = if u[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let d = t[0] * u[0] + t[1] * u[1] + t[2] * u[2];
            let v = [t[0] - d * u[0], t[1] - d * u[1], t[2] - d * u[2]];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            v.map(|c| c / l)
        };
        let mut x = Vec::new();
        for k in 0..n {
            // cos over whole periods sums to zero: the mean is exactly along u
            let s = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let wob = 0.5 * s.cos();
            x.extend(u.iter().zip(&h1).map(|(a, b)| 9.81 * a + wob * b));
            x.extend(u.iter().zip(&h1).map(|(a, b)| 0.3 * a + 0.2 * b));
            x.push(k as f64);
        }
        (x, u, h1)
    }

    #[test]
    fn a_known_gravity_direction_gives_its_channels() {
        let l = (1.0f64 + 4.0 + 0.25).sqrt();
        let (x, u, _) = window(40, [1.0 / l, -2.0 / l, 0.5 / l]);
        let g = gravity_direction(&x, 7, [0, 1, 2]).unwrap();
        assert!(
            g.iter().zip(&u).all(|(a, b)| (a - b).abs() < 1e-13),
            "{g:?} vs {u:?}"
        );
        let mut out = Vec::new();
        gravity_aligned_into(&x, 7, &[0, 1, 2, 3, 4, 5], &mut out).unwrap();
        assert_eq!(out.len(), 40 * 6);
        for (k, row) in out.chunks_exact(6).enumerate() {
            let wob = 0.5 * (2.0 * std::f64::consts::PI * k as f64 / 40.0).cos();
            // by hand: |a| = sqrt(9.81² + wob²), a·ĝ = 9.81, |a − (a·ĝ)ĝ| = |wob|
            let want = [
                (9.81f64 * 9.81 + wob * wob).sqrt(),
                9.81,
                wob.abs(),
                (0.09f64 + 0.04).sqrt(),
                0.3,
                0.2,
            ];
            for (a, b) in row.iter().zip(want) {
                assert!((a - b).abs() < 1e-12, "row {k}: {row:?} vs {want:?}");
            }
        }
        // accelerometer only: the first three
        let mut three = Vec::new();
        gravity_aligned_into(&x, 7, &[0, 1, 2], &mut three).unwrap();
        let firsts: Vec<f64> = out.chunks_exact(6).flat_map(|r| r[..3].to_vec()).collect();
        assert_eq!(three, firsts);
    }

    #[test]
    fn a_rotated_frame_gives_the_same_channels() {
        let (x, _, _) = window(30, [0.0, 0.0, 1.0]);
        // rotate the sensor frame 30° about x
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let rot = |v: [f64; 3]| [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]];
        let mut y = Vec::new();
        for row in x.chunks_exact(7) {
            y.extend(rot([row[0], row[1], row[2]]));
            y.extend(rot([row[3], row[4], row[5]]));
            y.push(row[6]);
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        gravity_aligned_into(&x, 7, &[0, 1, 2, 3, 4, 5], &mut a).unwrap();
        gravity_aligned_into(&y, 7, &[0, 1, 2, 3, 4, 5], &mut b).unwrap();
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() < 1e-12 * (1.0 + p.abs()), "{p} vs {q}");
        }
    }

    #[test]
    fn bad_windows_are_errors() {
        let mut out = Vec::new();
        // zero mean acceleration: no gravity direction
        let zero: Vec<f64> = (0..20)
            .flat_map(|k| {
                let s = if k % 2 == 0 { 1.0 } else { -1.0 };
                [s, -s, 0.0]
            })
            .collect();
        let e = gravity_aligned_into(&zero, 3, &[0, 1, 2], &mut out).unwrap_err();
        assert!(
            matches!(
                &e,
                Error::Refused {
                    kind: Refusal::Input,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("no gravity direction"), "{e}");
        let (x, _, _) = window(10, [0.0, 0.0, 1.0]);
        for bad in [&[0, 1][..], &[0, 1, 2, 3][..], &[0, 1, 2, 3, 4, 5, 6][..]] {
            let e = gravity_aligned_into(&x, 7, bad, &mut out).unwrap_err();
            assert!(matches!(e, Error::Shape { .. }), "{e:?}");
        }
        assert!(matches!(
            gravity_aligned_into(&x, 7, &[0, 1, 7], &mut out),
            Err(Error::Shape { .. })
        ));
        let mut nan = x.clone();
        nan[7 * 3 + 4] = f64::NAN;
        assert!(matches!(
            gravity_aligned_into(&nan, 7, &[0, 1, 2, 3, 4, 5], &mut out),
            Err(Error::NonFinite { index: 3, .. })
        ));
        assert!(gravity_aligned_into(&[], 7, &[0, 1, 2], &mut out).is_err());
    }
}
