//! Body leveling from a least-squares plane through the feet (Mrva 2015; docs/math.md §4).
//!
//! Body frame: x forward, y left, z up. The plane `z = a x + b y + c` through the feet
//! gives a rotation `R` whose columns are the unit vectors of
//! `bx = (1, 0, a)`, `by = (-ab, a^2 + 1, b)`, `bz = (-a, -b, 1)` and a translation `t`;
//! the leveled feet `R^T p - t` have zero mean x and y, and a foot on the plane sits at
//! `z = -h`: the body `h` above the ground, parallel to it.

use nalgebra::{Matrix3, Vector3};

use crate::error::{check_finite, Error, Result};

/// Smallest singular value of the centred xy of the feet, relative to the largest,
/// accepted as "not collinear". Scale-free: feet in metres, millimetres or 1e-200 m
/// are judged alike. Below it the plane's slope error would exceed ~1e-6.
const COLLINEAR_TOL: f64 = 1e-10;

/// The result of [`level_body`].
#[derive(Debug, Clone, PartialEq)]
pub struct BodyLevel {
    /// Plane coefficients `(a, b, c)` of `z = a x + b y + c`.
    pub plane: [f64; 3],
    /// Rotation `R` (columns: the unit plane axes), orthonormal with det +1.
    pub rotation: Matrix3<f64>,
    /// Translation `t`.
    pub translation: Vector3<f64>,
    /// Leveled feet `R^T p_i - t`, one row per foot.
    pub feet: Vec<[f64; 3]>,
}

/// The largest power of two not above `v` (`v` positive and finite): dividing by it
/// is exact, so scaling changes no digit of the data.
fn power_of_two_below(v: f64) -> f64 {
    let e = v.log2().floor();
    let p = 2f64.powi(e as i32);
    // log2 may round across a power of two.
    if p > v {
        p / 2.0
    } else {
        p
    }
}

/// The least-squares plane `z = a x + b y + c` through the feet `p` (row-major
/// `(n, 3)`), solved stably.
///
/// The xy are centred on their mean (the intercept then decouples: `c` follows from
/// the means) and scaled by a power of two to order one (no overflow or underflow at
/// 1e154 or 1e-200). The `n x 2` system is solved by a QR factorization (Gram–Schmidt
/// with one reorthogonalization, "twice is enough", applied to the right-hand side
/// too): backward stable like the SVD it replaces, with no normal equations (whose
/// squared condition number could not resolve the collinearity threshold), on the
/// stack, in a few passes over the feet. Collinearity is judged from the ratio of the
/// singular values of the 2 x 2 factor `R` (those of the centred xy), independent of
/// the feet's scale.
fn plane(p: &[f64]) -> Result<[f64; 3]> {
    let n = p.len() / 3;
    let nf = n as f64;
    let rows = || p.chunks_exact(3);
    // Means computed from values scaled to order one, so the sums cannot overflow.
    let peak = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let outer = if peak > 0.0 {
        power_of_two_below(peak)
    } else {
        1.0
    };
    let mean = |k: usize| rows().map(|r| r[k] / outer).sum::<f64>() / nf * outer;
    let (mx, my, mz) = (mean(0), mean(1), mean(2));
    let spread = rows()
        .flat_map(|r| [(r[0] - mx).abs(), (r[1] - my).abs()])
        .fold(0.0f64, f64::max);
    if !(spread > 0.0 && spread.is_finite()) {
        return Err(Error::CollinearFeet {
            arg: "feet".into(),
            detail: " (all feet share one xy position)".into(),
        });
    }
    let scale = power_of_two_below(spread);
    // Columns u (x), v (y) and the right-hand side z, centred and scaled; recomputed
    // from the feet in every pass rather than stored (n is any size).
    let uvz = |r: &[f64]| {
        [
            (r[0] - mx) / scale,
            (r[1] - my) / scale,
            (r[2] - mz) / scale,
        ]
    };
    let sum = |f: &dyn Fn([f64; 3]) -> f64| rows().map(|r| f(uvz(r))).sum::<f64>();
    let r11 = sum(&|[u, _, _]| u * u).sqrt();
    // q1 = u / r11 (zero when every centred x is zero: then R has a zero row).
    let inv11 = if r11 > 0.0 { 1.0 / r11 } else { 0.0 };
    let q1 = |u: f64| u * inv11;
    // w = v - r12 q1, orthogonalized twice.
    let r12a = sum(&|[u, v, _]| q1(u) * v);
    let r12b = sum(&|[u, v, _]| q1(u) * (v - r12a * q1(u)));
    let r12 = r12a + r12b;
    let w = |u: f64, v: f64| (v - r12a * q1(u)) - r12b * q1(u);
    let r22 = sum(&|[u, v, _]| w(u, v) * w(u, v)).sqrt();
    // Singular values of R = [[r11, r12], [0, r22]]: their product is |r11 r22| and the
    // sum of their squares is F; the larger from a difference without cancellation.
    let f = r11 * r11 + r12 * r12 + r22 * r22;
    let prod = (r11 * r22).abs();
    let gap = ((r11 - r22).abs().powi(2) + r12 * r12) * (f + 2.0 * prod);
    let s_max = ((f + gap.sqrt()) / 2.0).sqrt();
    let s_min = prod / s_max;
    if s_min.is_nan() || s_min <= COLLINEAR_TOL * s_max {
        return Err(Error::CollinearFeet {
            arg: "feet".into(),
            detail: format!(
                " (singular values of the centred xy {s_max:e} and {s_min:e}, ratio below {COLLINEAR_TOL:e})"
            ),
        });
    }
    // Q^T z, z reduced against q1 before it meets q2 (modified Gram–Schmidt).
    let qz1 = sum(&|[u, _, z]| q1(u) * z);
    let qz2 = sum(&|[u, v, z]| (w(u, v) / r22) * (z - qz1 * q1(u)));
    let b = qz2 / r22;
    let a = (qz1 - r12 * b) / r11;
    Ok([a, b, mz - a * mx - b * my])
}

/// Level the body over feet `p` (row-major `(n, 3)`, metres) at height `height_m`.
///
/// Errors: fewer than three feet (`Shape`), feet whose xy are collinear relative to
/// their spread (`CollinearFeet`), non-finite values or height (`NonFinite`), a plane
/// or leveled feet that overflow double precision (`NonFiniteOutput`).
pub fn level_body(feet: &[[f64; 3]], height_m: f64) -> Result<BodyLevel> {
    let mut leveled = vec![[0.0; 3]; feet.len()];
    let (plane, rotation, translation) =
        level_into(feet.as_flattened(), height_m, leveled.as_flattened_mut())?;
    Ok(BodyLevel {
        plane,
        rotation,
        translation,
        feet: leveled,
    })
}

/// Plane, rotation and translation of one leveling.
pub(crate) type Leveling = ([f64; 3], Matrix3<f64>, Vector3<f64>);

/// [`level_body`] of the row-major `(n, 3)` feet `p`, the leveled feet written to
/// `leveled` (`3n` values), with no allocation.
pub(crate) fn level_into(p: &[f64], height_m: f64, leveled: &mut [f64]) -> Result<Leveling> {
    let n = p.len() / 3;
    if n < 3 {
        return Err(Error::shape("feet", "at least 3 feet", format!("{n}")));
    }
    check_finite("feet", p)?;
    check_finite("height_m", &[height_m])?;
    let [a, b, c] = plane(p)?;
    let bx = Vector3::new(1.0, 0.0, a);
    let by = Vector3::new(-a * b, a * a + 1.0, b);
    let bz = Vector3::new(-a, -b, 1.0);
    // Norms scaled first: for a steep plane |by| ~ a^2 would square past 1.8e308.
    let norm = |v: &Vector3<f64>| {
        let m = v.amax();
        m * (v / m).norm()
    };
    let (nx, ny, nz) = (norm(&bx), norm(&by), norm(&bz));
    let rotation = Matrix3::from_columns(&[bx / nx, by / ny, bz / nz]);
    let (sx, sy, sz) = p.chunks_exact(3).fold((0.0, 0.0, 0.0), |(x, y, zz), r| {
        (x + r[0], y + r[1], zz + r[2])
    });
    let nf = n as f64;
    let translation = Vector3::new(
        (sx + a * sz) / (nf * nx),
        (-a * b * sx + (a * a + 1.0) * sy + b * sz) / (nf * ny),
        c / nz + height_m,
    );
    let rt = rotation.transpose();
    for (r, out) in p.chunks_exact(3).zip(leveled.chunks_exact_mut(3)) {
        let q = rt * Vector3::new(r[0], r[1], r[2]) - translation;
        out.copy_from_slice(q.as_slice());
    }
    let outputs: [(&str, &[f64]); 4] = [
        ("the plane", &[a, b, c]),
        ("the rotation", rotation.as_slice()),
        ("the translation", translation.as_slice()),
        ("the leveled feet", leveled),
    ];
    for (what, values) in outputs {
        if let Some(&v) = values.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFiniteOutput {
                arg: "feet".into(),
                what: what.into(),
                value: v,
                cause: format!(
                    "the feet are too large or the plane too steep for double precision (plane a = {a:e}, b = {b:e}, c = {c:e})"
                ),
            });
        }
    }
    Ok(([a, b, c], rotation, translation))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hexapod_feet(a: f64, b: f64, c: f64) -> Vec<[f64; 3]> {
        let xy = [
            (0.2, 0.15),
            (0.0, 0.2),
            (-0.2, 0.15),
            (0.2, -0.15),
            (0.0, -0.2),
            (-0.2, -0.15),
        ];
        xy.iter().map(|&(x, y)| [x, y, a * x + b * y + c]).collect()
    }

    #[test]
    fn level_ground_leaves_the_body_still() {
        let r = level_body(&hexapod_feet(0.0, 0.0, -0.1), 0.1).unwrap();
        assert!((r.rotation - Matrix3::identity()).norm() < 1e-12);
        assert!(r.translation.norm() < 1e-12);
        for (p, q) in hexapod_feet(0.0, 0.0, -0.1).iter().zip(&r.feet) {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn slope_is_levelled() {
        let (a, b, c) = (0.2, -0.1, -0.12);
        let r = level_body(&hexapod_feet(a, b, c), 0.1).unwrap();
        assert!((r.plane[0] - a).abs() < 1e-12 && (r.plane[1] - b).abs() < 1e-12);
        assert!((r.rotation.transpose() * r.rotation - Matrix3::identity()).norm() < 1e-12);
        assert!((r.rotation.determinant() - 1.0).abs() < 1e-12);
        let n = r.feet.len() as f64;
        let mx: f64 = r.feet.iter().map(|p| p[0]).sum::<f64>() / n;
        let my: f64 = r.feet.iter().map(|p| p[1]).sum::<f64>() / n;
        assert!(mx.abs() < 1e-12 && my.abs() < 1e-12);
        assert!(r.feet.iter().all(|p| (p[2] + 0.1).abs() < 1e-12));
    }

    #[test]
    fn small_close_feet_give_the_exact_plane() {
        // z = x - y - 0.014 through three points: hand-derived plane.
        let feet = [
            [0.008, -0.005, -0.001],
            [0.008, -0.006, 0.0],
            [0.007, -0.007, 0.0],
        ];
        let r = level_body(&feet, 0.1).unwrap();
        let want = [1.0, -1.0, -0.014];
        for (got, want) in r.plane.iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{:?}", r.plane);
        }
        assert!(
            r.feet.iter().all(|p| (p[2] + 0.1).abs() < 1e-12),
            "{:?}",
            r.feet
        );
    }

    #[test]
    fn scale_does_not_decide_collinearity() {
        for scale in [1e-200, 1e-3, 1.0, 1e154] {
            let feet: Vec<[f64; 3]> = hexapod_feet(0.2, -0.1, -0.12)
                .iter()
                .map(|p| [p[0] * scale, p[1] * scale, p[2] * scale])
                .collect();
            let r = level_body(&feet, 0.1 * scale).unwrap();
            assert!((r.plane[0] - 0.2).abs() < 1e-12, "{scale}: {:?}", r.plane);
            assert!((r.plane[1] + 0.1).abs() < 1e-12, "{scale}: {:?}", r.plane);
            assert!(
                (r.plane[2] / scale + 0.12).abs() < 1e-12,
                "{scale}: {:?}",
                r.plane
            );
        }
    }

    #[test]
    fn overflowing_feet_are_errors() {
        // finite feet whose sum of x overflows
        let huge = [
            [1.7e308, 0.0, 0.0],
            [1.7e308, 1.7e308, 0.0],
            [1e308, 1.7e308, 0.0],
        ];
        let err = level_body(&huge, 0.1).unwrap_err();
        assert!(matches!(err, Error::NonFiniteOutput { .. }), "{err}");
        // a plane so steep that a^2 overflows
        let steep = [[0.0, 0.0, 0.0], [1.0, 0.0, 1e300], [0.0, 1.0, 0.0]];
        let err = level_body(&steep, 0.1).unwrap_err();
        assert!(matches!(err, Error::NonFiniteOutput { .. }), "{err}");
    }

    #[test]
    fn collinear_and_short_inputs_are_errors() {
        let line = [
            [0.0, 0.0, -0.1],
            [0.1, 0.1, -0.1],
            [0.2, 0.2, -0.1],
            [0.3, 0.3, -0.1],
        ];
        assert!(matches!(
            level_body(&line, 0.1),
            Err(Error::CollinearFeet { .. })
        ));
        assert!(matches!(
            level_body(&line[..2], 0.1),
            Err(Error::Shape { .. })
        ));
        let mut bad = hexapod_feet(0.0, 0.0, -0.1);
        bad[2][1] = f64::NAN;
        assert!(matches!(
            level_body(&bad, 0.1),
            Err(Error::NonFinite { .. })
        ));
    }
}
