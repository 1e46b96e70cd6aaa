//! Body leveling of many stances at once (docs/math.md §4), in parallel.
//!
//! Each stance goes through [`crate::level_body`]'s arithmetic (written in place, no
//! allocation per stance); this file only lays the results out as flat
//! row-major arrays and spreads the stances over rayon's threads.

use rayon::prelude::*;

use crate::error::{check_finite, Error, Result};
use crate::robot::leveling::level_into;

/// Stances per rayon task: one leveling takes well under a microsecond.
const MIN_STANCES_PER_TASK: usize = 128;

/// The results of [`level_body_batch`], flat row-major arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyLevelBatch {
    /// Number of stances `n`.
    pub n_stances: usize,
    /// Feet per stance `k`.
    pub n_feet: usize,
    /// Rotations `(n, 3, 3)`, row-major: `rotation[s*9 + 3*i + j] = R_s[i][j]`.
    pub rotation: Vec<f64>,
    /// Translations `(n, 3)`.
    pub translation: Vec<f64>,
    /// Leveled feet `(n, k, 3)`.
    pub feet: Vec<f64>,
    /// Plane coefficients `(a, b, c)` per stance, `(n, 3)`.
    pub plane: Vec<f64>,
}

/// Level the body over each of `n_stances` stances of `n_feet` feet: `feet` is row-major
/// `(n_stances, n_feet, 3)`, metres, body frame; `height_m` is the body height of every
/// stance. Errors as [`crate::level_body`]; an error in a stance names it (`feet[s]`), the
/// lowest failing stance being reported.
pub fn level_body_batch(
    feet: &[f64],
    n_stances: usize,
    n_feet: usize,
    height_m: f64,
) -> Result<BodyLevelBatch> {
    if feet.len() != n_stances * n_feet * 3 {
        return Err(Error::shape(
            "feet",
            format!("{n_stances} x {n_feet} x 3 values"),
            format!("{} values", feet.len()),
        ));
    }
    check_finite("height_m", &[height_m])?;
    if n_feet < 3 {
        return Err(Error::shape(
            "feet",
            "at least 3 feet per stance",
            format!("{n_feet}"),
        ));
    }
    let per = n_feet * 3;
    let mut out = BodyLevelBatch {
        n_stances,
        n_feet,
        rotation: vec![0.0; n_stances * 9],
        translation: vec![0.0; n_stances * 3],
        feet: vec![0.0; feet.len()],
        plane: vec![0.0; n_stances * 3],
    };
    let first_error = out
        .rotation
        .par_chunks_mut(9)
        .zip(out.translation.par_chunks_mut(3))
        .zip(out.feet.par_chunks_mut(per))
        .zip(out.plane.par_chunks_mut(3))
        .zip(feet.par_chunks(per))
        .enumerate()
        .with_min_len(MIN_STANCES_PER_TASK)
        .filter_map(
            |(s, ((((rot, tr), lev), pl), p))| match level_into(p, height_m, lev) {
                Ok((plane, rotation, translation)) => {
                    for i in 0..3 {
                        for j in 0..3 {
                            rot[3 * i + j] = rotation[(i, j)];
                        }
                    }
                    tr.copy_from_slice(translation.as_slice());
                    pl.copy_from_slice(&plane);
                    None
                }
                Err(e) => Some((s, in_stance(e, s))),
            },
        )
        .min_by_key(|(s, _)| *s);
    match first_error {
        Some((_, e)) => Err(e),
        None => Ok(out),
    }
}

/// Rename the argument of a per-stance error to `feet[s]`.
fn in_stance(e: Error, s: usize) -> Error {
    let arg = format!("feet[{s}]");
    match e {
        Error::Shape { expected, got, .. } => Error::Shape { arg, expected, got },
        Error::NonFinite { index, value, .. } => Error::NonFinite { arg, index, value },
        Error::CollinearFeet { detail, .. } => Error::CollinearFeet { arg, detail },
        Error::NonFiniteOutput {
            what, value, cause, ..
        } => Error::NonFiniteOutput {
            arg,
            what,
            value,
            cause,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::leveling::level_body;

    const XY: [(f64, f64); 6] = [
        (0.2, 0.15),
        (0.0, 0.2),
        (-0.2, 0.15),
        (0.2, -0.15),
        (0.0, -0.2),
        (-0.2, -0.15),
    ];

    #[test]
    fn each_stance_matches_the_single_leveling() {
        let n = 300;
        let mut feet = Vec::new();
        for s in 0..n {
            let (a, b) = (0.001 * s as f64, -0.0005 * s as f64);
            for (x, y) in XY {
                feet.extend_from_slice(&[x, y, a * x + b * y - 0.1]);
            }
        }
        let r = level_body_batch(&feet, n, 6, 0.1).unwrap();
        for s in [0, 17, n - 1] {
            let rows: Vec<[f64; 3]> = feet[s * 18..(s + 1) * 18]
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect();
            let one = level_body(&rows, 0.1).unwrap();
            assert_eq!(&r.plane[3 * s..3 * s + 3], &one.plane);
            assert_eq!(r.rotation[9 * s + 2], one.rotation[(0, 2)]);
            assert_eq!(r.feet[18 * s + 5], one.feet[1][2]);
        }
    }

    #[test]
    fn a_bad_stance_is_named() {
        let mut feet: Vec<f64> = (0..4)
            .flat_map(|_| XY.iter().flat_map(|&(x, y)| [x, y, -0.1]))
            .collect();
        feet[2 * 18 + 4] = f64::NAN;
        let e = level_body_batch(&feet, 4, 6, 0.1).unwrap_err().to_string();
        assert!(e.starts_with("feet[2]: non-finite"), "{e}");
        assert!(matches!(
            level_body_batch(&feet, 3, 6, 0.1),
            Err(Error::Shape { .. })
        ));
    }
}
