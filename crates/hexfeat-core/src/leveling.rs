//! Body leveling from a least-squares plane through the feet (Mrva 2015; docs/math.md §4).
//!
//! Body frame: x forward, y left, z up. The plane `z = a x + b y + c` through the feet
//! gives a rotation `R` whose columns are the unit vectors of
//! `bx = (1, 0, a)`, `by = (-ab, a^2 + 1, b)`, `bz = (-a, -b, 1)` and a translation `t`;
//! the leveled feet `R^T p - t` have zero mean x and y, and a foot on the plane sits at
//! `z = -h`: the body `h` above the ground, parallel to it.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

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

/// The least-squares plane `z = a x + b y + c` through the feet, solved stably.
///
/// The xy are centred on their mean (the intercept then decouples: `c` follows from
/// the means), scaled by a power of two to order one (no overflow or underflow in the
/// SVD at 1e154 or 1e-200), and the `n x 2` system is solved by SVD. Collinearity is
/// judged from the ratio of its singular values, independent of the feet's scale.
fn plane(feet: &[[f64; 3]]) -> Result<[f64; 3]> {
    let n = feet.len();
    let nf = n as f64;
    // Means computed from values scaled to order one, so the sums cannot overflow.
    let peak = feet
        .iter()
        .flat_map(|p| p.iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max);
    let outer = if peak > 0.0 {
        power_of_two_below(peak)
    } else {
        1.0
    };
    let mean = |k: usize| feet.iter().map(|p| p[k] / outer).sum::<f64>() / nf * outer;
    let (mx, my, mz) = (mean(0), mean(1), mean(2));
    let spread = feet
        .iter()
        .flat_map(|p| [(p[0] - mx).abs(), (p[1] - my).abs()])
        .fold(0.0f64, f64::max);
    if !(spread > 0.0 && spread.is_finite()) {
        return Err(Error::CollinearFeet {
            arg: "feet".into(),
            detail: " (all feet share one xy position)".into(),
        });
    }
    let scale = power_of_two_below(spread);
    let design = DMatrix::from_fn(n, 2, |i, j| (feet[i][j] - [mx, my][j]) / scale);
    let z = DVector::from_fn(n, |i, _| (feet[i][2] - mz) / scale);
    let svd = design.svd(true, true);
    let (s_max, s_min) = (svd.singular_values.max(), svd.singular_values.min());
    if s_min.is_nan() || s_min <= COLLINEAR_TOL * s_max {
        return Err(Error::CollinearFeet {
            arg: "feet".into(),
            detail: format!(
                " (singular values of the centred xy {s_max:e} and {s_min:e}, ratio below {COLLINEAR_TOL:e})"
            ),
        });
    }
    let coef = svd.solve(&z, 0.0).map_err(|e| Error::CollinearFeet {
        arg: "feet".into(),
        detail: format!(" ({e})"),
    })?;
    let (a, b) = (coef[0], coef[1]);
    Ok([a, b, mz - a * mx - b * my])
}

/// Level the body over feet `p` (row-major `(n, 3)`, metres) at height `height_m`.
///
/// Errors: fewer than three feet (`Shape`), feet whose xy are collinear relative to
/// their spread (`CollinearFeet`), non-finite values or height (`NonFinite`), a plane
/// or leveled feet that overflow double precision (`NonFiniteOutput`).
pub fn level_body(feet: &[[f64; 3]], height_m: f64) -> Result<BodyLevel> {
    let n = feet.len();
    if n < 3 {
        return Err(Error::shape("feet", "at least 3 feet", format!("{n}")));
    }
    let flat: Vec<f64> = feet.iter().flatten().copied().collect();
    check_finite("feet", &flat)?;
    check_finite("height_m", &[height_m])?;
    let [a, b, c] = plane(feet)?;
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
    let (sx, sy, sz) = feet.iter().fold((0.0, 0.0, 0.0), |(x, y, zz), p| {
        (x + p[0], y + p[1], zz + p[2])
    });
    let nf = n as f64;
    let translation = Vector3::new(
        (sx + a * sz) / (nf * nx),
        (-a * b * sx + (a * a + 1.0) * sy + b * sz) / (nf * ny),
        c / nz + height_m,
    );
    let rt = rotation.transpose();
    let leveled: Vec<[f64; 3]> = feet
        .iter()
        .map(|p| {
            let q = rt * Vector3::new(p[0], p[1], p[2]) - translation;
            [q[0], q[1], q[2]]
        })
        .collect();
    let outputs = [
        ("the plane", [a, b, c].to_vec()),
        ("the rotation", rotation.iter().copied().collect()),
        ("the translation", translation.iter().copied().collect()),
        (
            "the leveled feet",
            leveled.iter().flatten().copied().collect(),
        ),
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
    Ok(BodyLevel {
        plane: [a, b, c],
        rotation,
        translation,
        feet: leveled,
    })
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
