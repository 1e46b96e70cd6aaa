//! Gaussian naive Bayes prediction as scikit-learn's `GaussianNB`.
//!
//! The joint log likelihood of class `k` for a row `x` (z-scored first when a scaler
//! is given) is
//!
//! ```text
//! jll_k = log prior_k - 1/2 sum_f log(2 pi var_kf) - 1/2 sum_f (x_f - theta_kf)^2 / var_kf
//! ```
//!
//! The predicted class is the first maximum of `jll`; the probabilities are
//! `exp(jll_k - logsumexp(jll))`, the log-sum-exp taken about the maximum so that
//! nothing overflows or underflows to 0/0.

use rayon::prelude::*;

use crate::error::{Error, Result};

use crate::model::classifier::{labels_at, Label, Scaler};
use crate::model::validate::{check_classes, check_rows, check_scaler, check_width, finite_field};

/// Rows per parallel task of batch prediction.
const CHUNK_ROWS: usize = 256;

/// Features between two looks at a class's bound in the novelty score's maximum
/// (a multiple of the four lanes).
const PRUNE_BLOCK: usize = 32;

/// A fitted Gaussian naive Bayes model, ready to predict.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianNaiveBayes {
    classes: Vec<Label>,
    n_features: usize,
    theta: Vec<f64>,
    var: Vec<f64>,
    class_prior: Vec<f64>,
    scaler: Option<Scaler>,
    /// `1 / scale` of the scaler.
    inv_scale: Option<Vec<f64>>,
    /// `log prior_k - 1/2 sum_f log(2 pi var_kf)` per class.
    offset: Vec<f64>,
    /// `1 / var`, row-major `(C, n_features)`: a product per term instead of a division
    /// (agrees with scikit-learn's division to ~1e-16 relative per term).
    inv_var: Vec<f64>,
}

impl GaussianNaiveBayes {
    /// A validated model: `theta` and `var` row-major `(C, n_features)` (`theta_`,
    /// `var_`), `class_prior` `(C,)` positive (`class_prior_`).
    pub fn new(
        classes: Vec<Label>,
        n_features: usize,
        theta: Vec<f64>,
        var: Vec<f64>,
        class_prior: Vec<f64>,
        scaler: Option<Scaler>,
    ) -> Result<Self> {
        check_classes(&classes)?;
        let c = classes.len();
        if n_features == 0 {
            return Err(Error::model("theta", "a model needs at least one feature"));
        }
        let want = c.checked_mul(n_features);
        for (field, v) in [("theta", &theta), ("var", &var)] {
            if Some(v.len()) != want {
                return Err(Error::model(
                    field,
                    format!(
                        "expected {c} x {n_features} values for {c} classes, got {}",
                        v.len()
                    ),
                ));
            }
            finite_field(field, v)?;
        }
        if let Some(i) = var.iter().position(|&v| v <= 0.0) {
            return Err(Error::model(
                "var",
                format!("variances must be positive, got {:e} at index {i}", var[i]),
            ));
        }
        if class_prior.len() != c {
            return Err(Error::model(
                "class_prior",
                format!("expected {c} values, got {}", class_prior.len()),
            ));
        }
        finite_field("class_prior", &class_prior)?;
        if let Some(i) = class_prior.iter().position(|&p| p <= 0.0) {
            return Err(Error::model(
                "class_prior",
                format!(
                    "priors must be positive, got {} for class {}",
                    class_prior[i], classes[i]
                ),
            ));
        }
        check_scaler(scaler.as_ref(), n_features)?;
        let two_pi = 2.0 * std::f64::consts::PI;
        let offset: Vec<f64> = class_prior
            .iter()
            .zip(var.chunks_exact(n_features))
            .map(|(p, v)| p.ln() - 0.5 * v.iter().map(|vi| (two_pi * vi).ln()).sum::<f64>())
            .collect();
        finite_field("var", &offset).map_err(|_| {
            Error::model(
                "var",
                "the log normalisation of the variances is not finite",
            )
        })?;
        let inv_var: Vec<f64> = var.iter().map(|v| 1.0 / v).collect();
        finite_field("var", &inv_var)
            .map_err(|_| Error::model("var", "a variance is too small: 1 / var is not finite"))?;
        Ok(GaussianNaiveBayes {
            inv_var,
            classes,
            n_features,
            theta,
            var,
            class_prior,
            inv_scale: scaler
                .as_ref()
                .map(|s| s.scale.iter().map(|v| 1.0 / v).collect()),
            scaler,
            offset,
        })
    }

    pub fn classes(&self) -> &[Label] {
        &self.classes
    }
    pub fn n_features(&self) -> usize {
        self.n_features
    }
    /// Row-major `(C, n_features)`.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }
    /// Row-major `(C, n_features)`.
    pub fn var(&self) -> &[f64] {
        &self.var
    }
    pub fn class_prior(&self) -> &[f64] {
        &self.class_prior
    }
    pub fn scaler(&self) -> Option<&Scaler> {
        self.scaler.as_ref()
    }

    /// Check that rows of `got` features fit the model.
    pub fn check_width(&self, got: usize) -> Result<()> {
        check_width(self.n_features, got)
    }

    /// The row the model reads: `x` itself without a scaler, else `x` z-scored into `z`.
    ///
    /// `z = (x - mean) * (1 / scale)`: a product instead of a division (to 1 ulp of
    /// `StandardScaler`'s quotient).
    fn scaled<'a>(&self, x: &'a [f64], z: &'a mut [f64]) -> &'a [f64] {
        match (&self.scaler, &self.inv_scale) {
            (Some(s), Some(inv)) => {
                for (((o, xi), m), r) in z.iter_mut().zip(x).zip(&s.mean).zip(inv) {
                    *o = (xi - m) * r;
                }
                z
            }
            _ => x,
        }
    }

    fn jll_one(&self, x: &[f64], z: &mut [f64], out: &mut [f64]) {
        let z = self.scaled(x, z);
        self.jll_of_scaled(z, out);
    }

    /// The joint log likelihoods of a scaled row `z`.
    fn jll_of_scaled(&self, z: &[f64], out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self
                .class_jll::<false>(z, k, f64::NEG_INFINITY)
                .unwrap_or(f64::NEG_INFINITY);
        }
    }

    /// `jll_k` of a scaled row `z`. With `PRUNE`, `None` as soon as `jll_k` is
    /// certainly below `bound`: the sum of squares only grows term by term (each term
    /// is >= 0 and rounding is monotone), so `jll_k <= offset_k - 1/2 partial sum`,
    /// checked every [`PRUNE_BLOCK`] features. A class that is not dropped is the same
    /// number, bit for bit, either way (the same four lanes in the same order).
    #[inline(always)]
    fn class_jll<const PRUNE: bool>(&self, z: &[f64], k: usize, bound: f64) -> Option<f64> {
        let f = self.n_features;
        let th = &self.theta[k * f..(k + 1) * f];
        let va = &self.inv_var[k * f..(k + 1) * f];
        let off = self.offset[k];
        // four partial sums, so that the loop uses SIMD lanes
        let mut acc = [0.0f64; 4];
        let n4 = f - f % 4;
        let lanes = |acc: &mut [f64; 4], zc: &[f64], tc: &[f64], vc: &[f64]| {
            for ((zc, tc), vc) in zc
                .as_chunks::<4>()
                .0
                .iter()
                .zip(tc.as_chunks::<4>().0)
                .zip(vc.as_chunks::<4>().0)
            {
                for l in 0..4 {
                    let d = zc[l] - tc[l];
                    acc[l] += d * d * vc[l];
                }
            }
        };
        if PRUNE {
            let (zb, zr) = z[..n4].as_chunks::<PRUNE_BLOCK>();
            let (tb, tr) = th[..n4].as_chunks::<PRUNE_BLOCK>();
            let (vb, vr) = va[..n4].as_chunks::<PRUNE_BLOCK>();
            for ((zb, tb), vb) in zb.iter().zip(tb).zip(vb) {
                lanes(&mut acc, zb, tb, vb);
                if off - 0.5 * ((acc[0] + acc[1]) + (acc[2] + acc[3])) < bound {
                    return None;
                }
            }
            lanes(&mut acc, zr, tr, vr);
        } else {
            lanes(&mut acc, &z[..n4], &th[..n4], &va[..n4]);
        }
        let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for ((zi, t), iv) in z[n4..].iter().zip(&th[n4..]).zip(&va[n4..]) {
            let d = zi - t;
            s += d * d * iv;
        }
        Some(off - 0.5 * s)
    }

    /// `-max_k jll_k` of a scaled row `z` (NaN when a log likelihood is NaN or
    /// `+inf`), class `first` (the likeliest guess) computed first and every other
    /// one dropped once it is certainly below the maximum so far: the same maximum,
    /// bit for bit, as over all the classes.
    fn neg_max_jll(&self, z: &[f64], first: usize) -> f64 {
        let first = first.min(self.classes.len() - 1);
        let bad = |v: f64| v.is_nan() || v == f64::INFINITY;
        let mut best = self
            .class_jll::<false>(z, first, f64::NEG_INFINITY)
            .unwrap_or(f64::NEG_INFINITY);
        if bad(best) {
            return f64::NAN;
        }
        for k in (0..self.classes.len()).filter(|&k| k != first) {
            if let Some(v) = self.class_jll::<true>(z, k, best) {
                if bad(v) {
                    return f64::NAN;
                }
                best = best.max(v);
            }
        }
        -best
    }

    fn map_rows(&self, x: &[f64], per_row: impl Fn(&mut [f64]) + Sync) -> Result<Vec<f64>> {
        let rows = check_rows(x, self.n_features)?;
        let c = self.classes.len();
        let f = self.n_features;
        let mut out = vec![0.0; rows * c];
        let run = |o: &mut [f64], xb: &[f64]| {
            let mut z = vec![0.0; f];
            for (orow, xrow) in o.chunks_exact_mut(c).zip(xb.chunks_exact(f)) {
                self.jll_one(xrow, &mut z, orow);
                per_row(orow);
            }
        };
        if rows <= CHUNK_ROWS {
            run(&mut out, x);
        } else {
            out.par_chunks_mut(CHUNK_ROWS * c)
                .zip(x.par_chunks(CHUNK_ROWS * f))
                .for_each(|(o, xb)| run(o, xb));
        }
        check_jll(&out, c)?;
        Ok(out)
    }

    /// `-max_k jll_k` of one row `x` (a row's [`GaussianNaiveBayes::joint_log_likelihood`]
    /// and its maximum, bit for bit, and its errors), class `first` (a guess of the
    /// likeliest: the model's class) computed first and the others dropped once below.
    pub fn neg_max_jll_one(&self, x: &[f64], first: usize) -> Result<f64> {
        self.check_width(x.len())?;
        check_rows(x, self.n_features)?;
        let mut z = vec![0.0; self.n_features];
        let zs = self.scaled(x, &mut z);
        let s = self.neg_max_jll(zs, first);
        if s.is_nan() {
            return Err(not_finite(0));
        }
        Ok(s)
    }

    /// `(predict_proba(x), -max_k jll_k(x))` of `other`, a model of the same width,
    /// in one pass over the rows (one read of each row, one check of `x`, one
    /// parallel pass): what a model and its novelty score
    /// ([`crate::model::extras::Novelty`]) ask of each row. The same numbers, bit for
    /// bit, and the same errors as [`GaussianNaiveBayes::predict_proba`] then
    /// `other`'s [`GaussianNaiveBayes::joint_log_likelihood`] and its row maxima.
    pub fn proba_and_neg_max_jll(
        &self,
        other: &GaussianNaiveBayes,
        x: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let f = self.n_features;
        other.check_width(f)?;
        let rows = check_rows(x, f)?;
        let c = self.classes.len();
        let mut proba = vec![0.0; rows * c];
        let mut neg_max = vec![0.0; rows];
        // the same z-scoring (a pipeline's StandardScaler and the novelty score's, both
        // of the training rows) is done once
        let shared = match (&self.scaler, &other.scaler) {
            (None, None) => true,
            (Some(a), Some(b)) => a == b,
            _ => false,
        };
        let run = |pb: &mut [f64], sb: &mut [f64], xb: &[f64]| {
            let mut z = vec![0.0; f];
            let mut z2 = vec![0.0; f];
            for ((prow, s), xrow) in pb
                .chunks_exact_mut(c)
                .zip(sb.iter_mut())
                .zip(xb.chunks_exact(f))
            {
                let zm = self.scaled(xrow, &mut z);
                self.jll_of_scaled(zm, prow);
                // the model's class first: usually the novelty score's likeliest too
                let first = first_max(prow);
                to_proba(prow);
                let zn = if shared {
                    zm
                } else {
                    other.scaled(xrow, &mut z2)
                };
                // NaN marks a row whose log likelihood is not finite (a maximum never
                // is NaN otherwise): the check below names it
                *s = other.neg_max_jll(zn, first);
            }
        };
        if rows <= CHUNK_ROWS {
            run(&mut proba, &mut neg_max, x);
        } else {
            proba
                .par_chunks_mut(CHUNK_ROWS * c)
                .zip(neg_max.par_chunks_mut(CHUNK_ROWS))
                .zip(x.par_chunks(CHUNK_ROWS * f))
                .for_each(|((pb, sb), xb)| run(pb, sb, xb));
        }
        check_jll(&proba, c)?;
        // only the NaN marks: a score of +inf is a row of -inf log likelihoods
        match neg_max.iter().position(|v| v.is_nan()) {
            None => Ok((proba, neg_max)),
            Some(i) => Err(not_finite(i)),
        }
    }

    /// Joint log likelihoods, row-major `(n_rows, C)` (`_joint_log_likelihood`).
    pub fn joint_log_likelihood(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, |_| {})
    }

    /// Log probabilities, row-major `(n_rows, C)` (`predict_log_proba`).
    pub fn predict_log_proba(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, normalise_log)
    }

    /// Probabilities, row-major `(n_rows, C)` (`predict_proba`).
    pub fn predict_proba(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, to_proba)
    }

    /// Predicted class indices (into [`GaussianNaiveBayes::classes`]): the first
    /// maximum of the joint log likelihood.
    pub fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        let jll = self.joint_log_likelihood(x)?;
        Ok(jll
            .chunks_exact(self.classes.len())
            .map(first_max)
            .collect())
    }

    /// Predicted labels of row-major `x`.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<Label>> {
        Ok(labels_at(&self.classes, self.predict_indices(x)?))
    }
}

/// Log likelihoods or probabilities (`per_row` values a row) checked: an error naming
/// `X` and the row of the first NaN or `+inf`.
fn check_jll(values: &[f64], per_row: usize) -> Result<()> {
    match values
        .iter()
        .position(|v| v.is_nan() || *v == f64::INFINITY)
    {
        None => Ok(()),
        Some(i) => Err(not_finite(i / per_row)),
    }
}

fn not_finite(row: usize) -> Error {
    Error::model(
        "X",
        format!(
            "the log likelihood is not finite for row {row}: the features are too large for this model"
        ),
    )
}

/// A row of joint log likelihoods into its probabilities in place:
/// `exp(jll_k - m) / sum_j exp(jll_j - m)` about the maximum `m` (one `exp` a class;
/// scikit-learn's `exp(jll_k - logsumexp(jll))` to a few ulp).
fn to_proba(row: &mut [f64]) {
    let m = row.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    if !m.is_finite() {
        for v in row.iter_mut() {
            *v = v.exp();
        }
        return;
    }
    let mut s = 0.0;
    for v in row.iter_mut() {
        *v = (*v - m).exp();
        s += *v;
    }
    for v in row.iter_mut() {
        *v /= s;
    }
}

/// The index of the first maximum (as `numpy.argmax`).
pub(crate) fn first_max(row: &[f64]) -> usize {
    let mut best = 0;
    for (k, &v) in row.iter().enumerate() {
        if v > row[best] {
            best = k;
        }
    }
    best
}

/// `row - logsumexp(row)` in place, about the maximum (as `scipy.special.logsumexp`).
fn normalise_log(row: &mut [f64]) {
    let m = row.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    if !m.is_finite() {
        return;
    }
    let s: f64 = row.iter().map(|v| (v - m).exp()).sum();
    let lse = m + s.ln();
    for v in row.iter_mut() {
        *v -= lse;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> GaussianNaiveBayes {
        GaussianNaiveBayes::new(
            vec![Label::Str("a".into()), Label::Str("b".into())],
            2,
            vec![0.0, 0.0, 1.0, 2.0],
            vec![1.0, 4.0, 0.5, 1.0],
            vec![0.25, 0.75],
            None,
        )
        .unwrap()
    }

    #[test]
    fn jll_by_hand() {
        let m = two();
        let x = [0.5, 1.0];
        let pi2 = 2.0 * std::f64::consts::PI;
        let j0 = 0.25f64.ln()
            - 0.5 * ((pi2 * 1.0).ln() + (pi2 * 4.0).ln())
            - 0.5 * (0.25 / 1.0 + 1.0 / 4.0);
        let j1 = 0.75f64.ln()
            - 0.5 * ((pi2 * 0.5).ln() + (pi2 * 1.0).ln())
            - 0.5 * (0.25 / 0.5 + 1.0 / 1.0);
        let got = m.joint_log_likelihood(&x).unwrap();
        assert!((got[0] - j0).abs() < 1e-14 && (got[1] - j1).abs() < 1e-14);
        let p = m.predict_proba(&x).unwrap();
        let e0 = 1.0 / (1.0 + (j1 - j0).exp());
        assert!((p[0] - e0).abs() < 1e-15 && (p[0] + p[1] - 1.0).abs() < 1e-15);
        assert_eq!(m.predict_indices(&x).unwrap(), vec![usize::from(j1 > j0)]);
    }

    #[test]
    fn far_rows_keep_finite_probabilities() {
        let m = two();
        let p = m.predict_proba(&[1e6, -1e6]).unwrap();
        assert!(p.iter().all(|v| v.is_finite()));
        assert!((p[0] + p[1] - 1.0).abs() < 1e-12);
        let batch: Vec<f64> = (0..2000).map(|i| (i as f64).cos() * 3.0).collect();
        let b = m.predict_proba(&batch).unwrap();
        for (r, row) in batch.chunks_exact(2).enumerate() {
            assert_eq!(m.predict_proba(row).unwrap(), b[2 * r..2 * r + 2]);
        }
    }

    #[test]
    fn one_pass_is_the_two_passes_bit_for_bit() {
        let scaled = |mean: f64, scale: f64| {
            GaussianNaiveBayes::new(
                vec![Label::Int(0), Label::Int(1), Label::Int(2)],
                2,
                vec![0.0, 0.0, 1.0, 2.0, -1.0, 0.5],
                vec![1.0, 4.0, 0.5, 1.0, 2.0, 0.25],
                vec![0.2, 0.5, 0.3],
                Some(Scaler {
                    mean: vec![mean, -mean],
                    scale: vec![scale, 2.0 * scale],
                }),
            )
            .unwrap()
        };
        // rows across the parallel chunk, a far one (its score +inf) among them
        let mut x: Vec<f64> = (0..1200).map(|i| (i as f64 * 0.37).sin() * 4.0).collect();
        x[2 * 300] = 1e300;
        // no scaler and another; two scalers; the same scaler (the z-scoring shared)
        for (m, other) in [
            (two(), scaled(1.0, 3.0)),
            (scaled(0.5, 2.0), scaled(1.0, 3.0)),
            (scaled(1.0, 3.0), scaled(1.0, 3.0)),
        ] {
            let (p, s) = m.proba_and_neg_max_jll(&other, &x).unwrap();
            assert_eq!(p, m.predict_proba(&x).unwrap());
            let jll = other.joint_log_likelihood(&x).unwrap();
            let want: Vec<f64> = jll
                .chunks_exact(3)
                .map(|r| -r.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)))
                .collect();
            assert_eq!(s, want);
            assert_eq!(s[300], f64::INFINITY);
        }
        let e = two()
            .proba_and_neg_max_jll(&scaled(0.0, 1.0), &x[..3])
            .unwrap_err();
        assert!(e.to_string().starts_with("X: "), "{e}");
    }

    #[test]
    fn the_pruned_maximum_is_the_maximum_bit_for_bit() {
        // 37 features (blocks of 16 and a tail of 1), 4 classes, well apart
        let (f, k) = (37, 4);
        let wave = |n: usize, a: f64| (0..n).map(move |i| (i as f64 * a).sin());
        let theta: Vec<f64> = wave(k * f, 0.71).map(|v| 3.0 * v).collect();
        let var: Vec<f64> = wave(k * f, 1.3).map(|v| 0.5 + v * v).collect();
        let m = GaussianNaiveBayes::new(
            (0..k as i64).map(Label::Int).collect(),
            f,
            theta,
            var,
            vec![0.1, 0.2, 0.3, 0.4],
            None,
        )
        .unwrap();
        let x: Vec<f64> = wave(50 * f, 0.29).map(|v| 3.5 * v).collect();
        let jll = m.joint_log_likelihood(&x).unwrap();
        let mut dropped = 0;
        for (row, j) in x.chunks_exact(f).zip(jll.chunks_exact(k)) {
            let want = -j.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
            for first in 0..k {
                assert_eq!(m.neg_max_jll(row, first).to_bits(), want.to_bits());
                let best = -want;
                dropped += (0..k)
                    .filter(|&c| m.class_jll::<true>(row, c, best).is_none())
                    .count();
            }
        }
        assert!(dropped > 0, "the bound never dropped a class");
    }

    #[test]
    fn bad_models_name_the_field() {
        // (theta, var, class_prior) of a two-class, one-feature model
        let new = |(theta, var, prior): (Vec<f64>, Vec<f64>, Vec<f64>)| {
            GaussianNaiveBayes::new(
                vec![Label::Int(0), Label::Int(1)],
                1,
                theta,
                var,
                prior,
                None,
            )
        };
        let cases = [
            (new((vec![0.0], vec![1.0, 1.0], vec![0.5, 0.5])), "theta"),
            (new((vec![0.0, 1.0], vec![1.0, 0.0], vec![0.5, 0.5])), "var"),
            (
                new((vec![0.0, 1.0], vec![1.0, 1.0], vec![0.0, 1.0])),
                "class_prior",
            ),
            (
                new((vec![0.0, f64::NAN], vec![1.0, 1.0], vec![0.5, 0.5])),
                "theta",
            ),
        ];
        for (r, field) in cases {
            let e = r.unwrap_err();
            assert!(e.to_string().starts_with(&format!("{field}: ")), "{e}");
        }
    }
}
