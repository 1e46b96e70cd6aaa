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

use crate::model::classifier::{labels_at, z_score, Label, Scaler};
use crate::model::validate::{check_classes, check_rows, check_scaler, check_width, finite_field};

/// Rows per parallel task of batch prediction.
const CHUNK_ROWS: usize = 256;

/// A fitted Gaussian naive Bayes model, ready to predict.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianNaiveBayes {
    classes: Vec<Label>,
    n_features: usize,
    theta: Vec<f64>,
    var: Vec<f64>,
    class_prior: Vec<f64>,
    scaler: Option<Scaler>,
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

    fn jll_one(&self, x: &[f64], z: &mut [f64], out: &mut [f64]) {
        z_score(self.scaler.as_ref(), x, z);
        let f = self.n_features;
        for (((o, off), th), va) in out
            .iter_mut()
            .zip(&self.offset)
            .zip(self.theta.chunks_exact(f))
            .zip(self.inv_var.chunks_exact(f))
        {
            // four partial sums, so that the loop uses SIMD lanes
            let mut acc = [0.0f64; 4];
            let n4 = f - f % 4;
            for ((zc, tc), vc) in z[..n4]
                .chunks_exact(4)
                .zip(th[..n4].chunks_exact(4))
                .zip(va[..n4].chunks_exact(4))
            {
                for l in 0..4 {
                    let d = zc[l] - tc[l];
                    acc[l] += d * d * vc[l];
                }
            }
            let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
            for ((zi, t), iv) in z[n4..].iter().zip(&th[n4..]).zip(&va[n4..]) {
                let d = zi - t;
                s += d * d * iv;
            }
            *o = off - 0.5 * s;
        }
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
        if let Some(i) = out.iter().position(|v| v.is_nan() || *v == f64::INFINITY) {
            return Err(Error::model(
                "X",
                format!(
                    "the log likelihood is not finite for row {}: the features are too large for this model",
                    i / c
                ),
            ));
        }
        Ok(out)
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
        self.map_rows(x, |row| {
            normalise_log(row);
            for v in row.iter_mut() {
                *v = v.exp();
            }
        })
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
