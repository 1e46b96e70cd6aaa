//! Logistic regression prediction as scikit-learn's `LogisticRegression` (any solver,
//! scikit-learn >= 1.5: multinomial for three or more classes).
//!
//! With `z` the row (z-scored first when a scaler is given), the decision of row `k`
//! of the weights is `d_k = w_k . z + b_k`:
//!
//! ```text
//! two classes (one row of weights):  p_1 = 1 / (1 + exp(-d)),  p_0 = 1 - p_1;  class 1 iff d > 0
//! C >= 3 classes (C rows):            p_k = exp(d_k - max d) / sum_j exp(d_j - max d);  class argmax d
//! ```
//!
//! The same predictor is the calibration map of another model's scores
//! ([`crate::model::extras::Calibration`]).

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::classifier::{labels_at, z_score, Label, Scaler};
use crate::model::naive_bayes::first_max;
use crate::model::validate::{check_classes, check_rows, check_scaler, check_width, finite_field};

/// Rows per parallel task of batch prediction.
const CHUNK_ROWS: usize = 256;

/// A fitted logistic regression, ready to predict.
#[derive(Debug, Clone, PartialEq)]
pub struct LogisticRegression {
    classes: Vec<Label>,
    n_features: usize,
    /// Row-major `(R, n_features)`, `R = 1` for two classes, else `C`.
    coef: Vec<f64>,
    intercept: Vec<f64>,
    scaler: Option<Scaler>,
}

/// The sum of `a[i] * b[i]` with four partial sums (SIMD lanes).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n4 = a.len() - a.len() % 4;
    let mut acc = [0.0f64; 4];
    for (ac, bc) in a[..n4].chunks_exact(4).zip(b[..n4].chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += ac[l] * bc[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in a[n4..].iter().zip(&b[n4..]) {
        s += x * y;
    }
    s
}

impl LogisticRegression {
    /// A validated model: `coef` row-major `(R, n_features)` (`coef_`), `intercept`
    /// `(R,)` (`intercept_`), `R = 1` for two classes and `C` otherwise.
    pub fn new(
        classes: Vec<Label>,
        n_features: usize,
        coef: Vec<f64>,
        intercept: Vec<f64>,
        scaler: Option<Scaler>,
    ) -> Result<Self> {
        check_classes(&classes)?;
        if n_features == 0 {
            return Err(Error::model("coef", "a model needs at least one feature"));
        }
        let c = classes.len();
        let r = if c == 2 { 1 } else { c };
        if Some(coef.len()) != r.checked_mul(n_features) {
            return Err(Error::model(
                "coef",
                format!(
                    "expected {r} x {n_features} weights for {c} classes, got {}",
                    coef.len()
                ),
            ));
        }
        if intercept.len() != r {
            return Err(Error::model(
                "intercept",
                format!(
                    "expected {r} values for {c} classes, got {}",
                    intercept.len()
                ),
            ));
        }
        finite_field("coef", &coef)?;
        finite_field("intercept", &intercept)?;
        check_scaler(scaler.as_ref(), n_features)?;
        Ok(LogisticRegression {
            classes,
            n_features,
            coef,
            intercept,
            scaler,
        })
    }

    pub fn classes(&self) -> &[Label] {
        &self.classes
    }
    pub fn n_features(&self) -> usize {
        self.n_features
    }
    /// Row-major `(R, n_features)`.
    pub fn coef(&self) -> &[f64] {
        &self.coef
    }
    pub fn intercept(&self) -> &[f64] {
        &self.intercept
    }
    pub fn scaler(&self) -> Option<&Scaler> {
        self.scaler.as_ref()
    }
    /// Decision values per row: 1 for two classes, else one per class.
    pub fn n_decisions(&self) -> usize {
        self.intercept.len()
    }

    /// Check that rows of `got` features fit the model.
    pub fn check_width(&self, got: usize) -> Result<()> {
        check_width(self.n_features, got)
    }

    fn decide_one(&self, x: &[f64], z: &mut [f64], out: &mut [f64]) {
        z_score(self.scaler.as_ref(), x, z);
        let f = self.n_features;
        for ((o, w), b) in out
            .iter_mut()
            .zip(self.coef.chunks_exact(f))
            .zip(&self.intercept)
        {
            *o = dot(z, w) + b;
        }
    }

    /// The probabilities of one row of decisions `d` into `p` (`C` values).
    pub(crate) fn proba_of(&self, d: &[f64], p: &mut [f64]) {
        if self.classes.len() == 2 {
            let p1 = 1.0 / (1.0 + (-d[0]).exp());
            p[0] = 1.0 - p1;
            p[1] = p1;
            return;
        }
        let m = d.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let mut s = 0.0;
        for (pk, dk) in p.iter_mut().zip(d) {
            *pk = (dk - m).exp();
            s += *pk;
        }
        for pk in p.iter_mut() {
            *pk /= s;
        }
    }

    /// The class of one row of decisions (scikit-learn's `predict`).
    pub(crate) fn class_of_decisions(&self, d: &[f64]) -> usize {
        if self.classes.len() == 2 {
            usize::from(d[0] > 0.0)
        } else {
            first_max(d)
        }
    }

    fn map_rows(
        &self,
        x: &[f64],
        width: usize,
        per_row: impl Fn(&[f64], &mut [f64]) + Sync,
    ) -> Result<Vec<f64>> {
        let rows = check_rows(x, self.n_features)?;
        let f = self.n_features;
        let r = self.n_decisions();
        let mut out = vec![0.0; rows * width];
        let run = |o: &mut [f64], xb: &[f64]| {
            let mut z = vec![0.0; f];
            let mut d = vec![0.0; r];
            for (orow, xrow) in o.chunks_exact_mut(width).zip(xb.chunks_exact(f)) {
                self.decide_one(xrow, &mut z, &mut d);
                per_row(&d, orow);
            }
        };
        if rows <= CHUNK_ROWS {
            run(&mut out, x);
        } else {
            out.par_chunks_mut(CHUNK_ROWS * width)
                .zip(x.par_chunks(CHUNK_ROWS * f))
                .for_each(|(o, xb)| run(o, xb));
        }
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(Error::model(
                "X",
                format!(
                    "the decision is not finite for row {}: the features are too large for this model",
                    i / width
                ),
            ));
        }
        Ok(out)
    }

    /// Decision values, row-major `(n_rows, R)` (`decision_function`; one column for
    /// two classes).
    pub fn decision_function(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, self.n_decisions(), |d, o| o.copy_from_slice(d))
    }

    /// Probabilities, row-major `(n_rows, C)` (`predict_proba`).
    pub fn predict_proba(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.map_rows(x, self.classes.len(), |d, o| self.proba_of(d, o))
    }

    /// Predicted class indices (into [`LogisticRegression::classes`]).
    pub fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        let d = self.decision_function(x)?;
        Ok(d.chunks_exact(self.n_decisions())
            .map(|row| self.class_of_decisions(row))
            .collect())
    }

    /// Predicted labels of row-major `x`.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<Label>> {
        Ok(labels_at(&self.classes, self.predict_indices(x)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_multinomial_by_hand() {
        let two = LogisticRegression::new(
            vec![Label::Int(0), Label::Int(1)],
            2,
            vec![1.0, -2.0],
            vec![0.5],
            None,
        )
        .unwrap();
        let d: f64 = 1.0 * 0.3 - 2.0 * 0.4 + 0.5;
        let p = two.predict_proba(&[0.3, 0.4]).unwrap();
        assert!((p[1] - 1.0 / (1.0 + (-d).exp())).abs() < 1e-16);
        assert!((p[0] + p[1] - 1.0).abs() < 1e-16);
        assert_eq!(two.predict_indices(&[0.3, 0.4]).unwrap(), vec![0]);
        let three = LogisticRegression::new(
            vec![Label::Int(0), Label::Int(1), Label::Int(2)],
            1,
            vec![1.0, 0.0, -1.0],
            vec![0.0, 0.5, 0.0],
            None,
        )
        .unwrap();
        let p = three.predict_proba(&[2.0]).unwrap();
        let e = [2.0f64.exp(), 0.5f64.exp(), (-2.0f64).exp()];
        let s: f64 = e.iter().sum();
        for k in 0..3 {
            assert!((p[k] - e[k] / s).abs() < 1e-15);
        }
        assert_eq!(three.predict_indices(&[2.0]).unwrap(), vec![0]);
    }

    #[test]
    fn bad_models_name_the_field() {
        let c2 = || vec![Label::Int(0), Label::Int(1)];
        let e = LogisticRegression::new(c2(), 2, vec![1.0], vec![0.0], None).unwrap_err();
        assert!(e.to_string().starts_with("coef: "), "{e}");
        let e = LogisticRegression::new(c2(), 1, vec![1.0], vec![0.0, 1.0], None).unwrap_err();
        assert!(e.to_string().starts_with("intercept: "), "{e}");
        let e = LogisticRegression::new(c2(), 1, vec![f64::NAN], vec![0.0], None).unwrap_err();
        assert!(e.to_string().starts_with("coef: "), "{e}");
    }
}
