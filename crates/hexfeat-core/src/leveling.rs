//! Body leveling from a least-squares plane through the feet (Mrva 2015; spec §4).
//!
//! Body frame: x forward, y left, z up. The plane `z = a x + b y + c` through the feet
//! gives a rotation `R` whose columns are the unit vectors of
//! `bx = (1, 0, a)`, `by = (-ab, a^2 + 1, b)`, `bz = (-a, -b, 1)` and a translation `t`;
//! the leveled feet `R^T p - t` have zero mean x and y, and a foot on the plane sits at
//! `z = -h`: the body `h` above the ground, parallel to it.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::error::{check_finite, Error, Result};

/// Smallest singular value, relative to the largest, of `[x y 1]` accepted as full rank.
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

/// Level the body over feet `p` (row-major `(n, 3)`, metres) at height `height_m`.
///
/// Errors: fewer than three feet or feet whose xy are collinear (`Shape`), non-finite
/// values or height (`NonFinite`).
pub fn level_body(feet: &[[f64; 3]], height_m: f64) -> Result<BodyLevel> {
    let n = feet.len();
    if n < 3 {
        return Err(Error::shape("feet", "at least 3 feet", format!("{n}")));
    }
    let flat: Vec<f64> = feet.iter().flatten().copied().collect();
    check_finite("feet", &flat)?;
    check_finite("height_m", &[height_m])?;
    let design = DMatrix::from_fn(n, 3, |i, j| if j < 2 { feet[i][j] } else { 1.0 });
    let z = DVector::from_fn(n, |i, _| feet[i][2]);
    let svd = design.clone().svd(true, true);
    let (s_max, s_min) = (svd.singular_values.max(), svd.singular_values.min());
    if s_min <= COLLINEAR_TOL * s_max {
        return Err(Error::shape(
            "feet",
            "at least three feet whose xy positions are not collinear",
            "collinear feet (the plane through them is not determined)",
        ));
    }
    let coef = svd
        .solve(&z, 0.0)
        .map_err(|e| Error::shape("feet", "a solvable least-squares plane", e.to_string()))?;
    let (a, b, c) = (coef[0], coef[1], coef[2]);
    let bx = Vector3::new(1.0, 0.0, a);
    let by = Vector3::new(-a * b, a * a + 1.0, b);
    let bz = Vector3::new(-a, -b, 1.0);
    let rotation = Matrix3::from_columns(&[bx.normalize(), by.normalize(), bz.normalize()]);
    let (sx, sy, sz) = feet.iter().fold((0.0, 0.0, 0.0), |(x, y, zz), p| {
        (x + p[0], y + p[1], zz + p[2])
    });
    let nf = n as f64;
    let translation = Vector3::new(
        (sx + a * sz) / (nf * bx.norm()),
        (-a * b * sx + (a * a + 1.0) * sy + b * sz) / (nf * by.norm()),
        c / bz.norm() + height_m,
    );
    let rt = rotation.transpose();
    let leveled = feet
        .iter()
        .map(|p| {
            let q = rt * Vector3::new(p[0], p[1], p[2]) - translation;
            [q[0], q[1], q[2]]
        })
        .collect();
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
    fn collinear_and_short_inputs_are_errors() {
        let line = [
            [0.0, 0.0, -0.1],
            [0.1, 0.1, -0.1],
            [0.2, 0.2, -0.1],
            [0.3, 0.3, -0.1],
        ];
        assert!(matches!(level_body(&line, 0.1), Err(Error::Shape { .. })));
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
