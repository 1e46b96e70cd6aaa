//! The `"svm_top_label"` calibration of an SVM's one-vs-one decisions: the label stays
//! the SVM's vote (LIBSVM's rule with its tie-break), and its confidence is a logistic
//! function of what the vote itself shows (docs/math.md §2):
//!
//! - `v_k` the votes of class `k` (pair `(i, j)` votes `i` when its decision is `> 0`,
//!   else `j`; two classes: class 1 when `d >= 0`), `w` the winner (the first maximum),
//!   `r` the runner-up (the other class with the most votes, the first of them);
//! - the vote margin `m = v_w - v_r` (two classes: 1);
//! - the duel `delta`, the decision of the pair of `w` and `r` oriented towards `w`
//!   (`d_p` when `w < r`, `-d_p` when `w > r`; two classes: `d` when `w = 1`, else `-d`);
//! - optionally the file's novelty score `s`;
//!
//! `c = clip(sigma(a_m m + a_d t(delta) [+ a_n t(s)] + b), 1/K + 1e-9, 1)`, `t(x) =
//! sign(x) log1p(|x|)`. The other classes share `1 - c` by the votes' softmax among
//! them, `omega_k = exp(v_k / T) / sum_{j != w} exp(v_j / T)`, flattened towards the
//! equal share `u = 1 / (K - 1)` just enough that none reaches `c`:
//! `p_k = (1 - c) (lambda omega_k + (1 - lambda) u)`, `lambda = 1` when `(1 - c)
//! max omega <= c_hat`, else the `lambda` that puts the largest at `c_hat = (c + (1 -
//! c) u) / 2` (strictly below `c`). So the argmax is the SVM's prediction, and the other
//! classes keep the order of their votes.

use crate::error::{Error, Result};
use crate::model::classifier::{ovo_pairs, Label};
use crate::model::fields::{check_finite_map, check_temperature};

/// The `"svm_top_label"` map (see the module).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SvmTopLabel {
    pub(crate) classes: Vec<Label>,
    pairs: Vec<(usize, usize)>,
    pub(crate) margin_coef: f64,
    pub(crate) duel_coef: f64,
    pub(crate) novelty_coef: Option<f64>,
    pub(crate) intercept: f64,
    pub(crate) temperature: f64,
}

/// `sign(x) log1p(|x|)`: a signed, tamed score (the novelty score of `"top_label"` too).
#[inline]
pub(crate) fn signed_log1p(x: f64) -> f64 {
    x.signum() * x.abs().ln_1p()
}

impl SvmTopLabel {
    /// The map over `classes` (`K >= 2`): `coef` `[a_m, a_d]` or `[a_m, a_d, a_n]`, all
    /// finite, `intercept` finite, `temperature` finite and > 0; errors name the field.
    pub(crate) fn new(
        classes: Vec<Label>,
        coef: &[f64],
        intercept: f64,
        temperature: f64,
    ) -> Result<Self> {
        let (margin_coef, duel_coef, novelty_coef) = match *coef {
            [m, d] => (m, d, None),
            [m, d, n] => (m, d, Some(n)),
            _ => {
                return Err(Error::model(
                    "calibration.coef",
                    format!(
                        "expected 2 (margin, duel) or 3 (margin, duel, novelty) numbers, got {}",
                        coef.len()
                    ),
                ))
            }
        };
        check_finite_map(coef, intercept)?;
        check_temperature(&classes, temperature)?;
        let pairs = ovo_pairs(classes.len());
        Ok(SvmTopLabel {
            classes,
            pairs,
            margin_coef,
            duel_coef,
            novelty_coef,
            intercept,
            temperature,
        })
    }

    /// Decisions per row (one per class pair; one for two classes).
    pub(crate) fn n_scores(&self) -> usize {
        self.pairs.len()
    }

    /// The file's `coef`: `[a_m, a_d]` or `[a_m, a_d, a_n]`.
    pub(crate) fn coef(&self) -> Vec<f64> {
        [self.margin_coef, self.duel_coef]
            .into_iter()
            .chain(self.novelty_coef)
            .collect()
    }

    /// Probabilities of one row of decisions `d` into `p` (one per class, its votes on
    /// entry are overwritten); `novelty` the row's novelty score, needed when the map
    /// has a novelty coefficient (else an error naming `novelty`).
    pub(crate) fn proba_row(&self, d: &[f64], novelty: Option<f64>, p: &mut [f64]) -> Result<()> {
        if let Some(i) = d.iter().position(|v| v.is_nan()) {
            return Err(Error::model("X", format!("the decision {i} is NaN")));
        }
        let k = p.len();
        let (w, r, duel) = if k == 2 {
            let w = usize::from(d[0] >= 0.0);
            p[w] = 1.0;
            p[1 - w] = 0.0;
            (w, 1 - w, if w == 1 { d[0] } else { -d[0] })
        } else {
            p.fill(0.0);
            for (&(i, j), &dp) in self.pairs.iter().zip(d) {
                p[if dp > 0.0 { i } else { j }] += 1.0;
            }
            let w = first_max_except(p, usize::MAX);
            let r = first_max_except(p, w);
            let (lo, hi) = (w.min(r), w.max(r));
            // pair (lo, hi) sits at lo * (2K - lo - 1) / 2 + (hi - lo - 1)
            let at = lo * (2 * k - lo - 1) / 2 + (hi - lo - 1);
            (w, r, if w < r { d[at] } else { -d[at] })
        };
        let margin = p[w] - p[r];
        let mut z =
            self.margin_coef * margin + self.duel_coef * signed_log1p(duel) + self.intercept;
        if let Some(a) = self.novelty_coef {
            let s = novelty.ok_or_else(|| {
                Error::model("novelty", "this calibration takes the novelty score")
            })?;
            if !s.is_finite() {
                return Err(Error::model("X", "the novelty score is not finite"));
            }
            z += a * signed_log1p(s);
        }
        let kf = k as f64;
        let c = (1.0 / (1.0 + (-z).exp())).clamp(1.0 / kf + 1e-9, 1.0);
        // the others' softmax of v / T, shifted by the runner-up's votes (the largest)
        let top = p[r];
        let inv = 1.0 / self.temperature;
        let mut sum = 0.0;
        for (j, pj) in p.iter_mut().enumerate() {
            if j == w {
                *pj = 0.0;
            } else {
                *pj = ((*pj - top) * inv).exp();
                sum += *pj;
            }
        }
        let u = 1.0 / (kf - 1.0);
        let rest = 1.0 - c;
        let omega_max = p[r] / sum;
        let c_hat = 0.5 * (c + rest * u);
        let lambda = if rest * omega_max <= c_hat {
            1.0
        } else {
            (c_hat - rest * u) / (rest * (omega_max - u))
        };
        for (j, pj) in p.iter_mut().enumerate() {
            *pj = if j == w {
                c
            } else {
                rest * (lambda * (*pj / sum) + (1.0 - lambda) * u)
            };
        }
        Ok(())
    }
}

/// The first index of the largest value of `v`, index `skip` left out.
fn first_max_except(v: &[f64], skip: usize) -> usize {
    let mut best = usize::MAX;
    for (k, &x) in v.iter().enumerate() {
        if k != skip && (best == usize::MAX || x > v[best]) {
            best = k;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(n: i64) -> Vec<Label> {
        (0..n).map(Label::Int).collect()
    }

    fn sigmoid(z: f64) -> f64 {
        1.0 / (1.0 + (-z).exp())
    }

    fn row(m: &SvmTopLabel, d: &[f64], s: Option<f64>) -> Vec<f64> {
        let mut p = vec![0.0; m.classes.len()];
        m.proba_row(d, s, &mut p).unwrap();
        p
    }

    #[test]
    fn three_classes_by_hand() {
        // pairs (0,1), (0,2), (1,2); decisions (-0.5, 2.0, -1.5): 1 beats 0, 0 beats 2,
        // 2 beats 1 -> votes (1, 1, 1); winner 0 (the first), runner-up 1 (the first of
        // the others), margin 0, duel d_(0,1) = -0.5 (oriented towards 0)
        let m = SvmTopLabel::new(labels(3), &[1.0, 2.0], -0.5, 1.0).unwrap();
        let p = row(&m, &[-0.5, 2.0, -1.5], None);
        let c = sigmoid(0.0 + 2.0 * -(1.5f64.ln()) - 0.5).max(1.0 / 3.0 + 1e-9);
        // c is below 1/3 here: clipped; the two others tied share (1 - c) equally
        assert!((p[0] - c).abs() < 1e-15, "{p:?}");
        assert!(
            (p[1] - (1.0 - c) / 2.0).abs() < 1e-15 && p[1] == p[2],
            "{p:?}"
        );
        // decisions (0.3, 0.2, 1.0): votes (2, 1, 0), winner 0, runner-up 1, margin 1,
        // duel d_(0,1) = 0.3
        let p = row(&m, &[0.3, 0.2, 1.0], None);
        let c = sigmoid(1.0 + 2.0 * 1.3f64.ln() - 0.5);
        let e = (-1.0f64).exp(); // class 2 against class 1 at T = 1
        let (o1, o2) = (1.0 / (1.0 + e), e / (1.0 + e));
        assert!((1.0 - c) * o1 <= 0.5 * (c + (1.0 - c) / 2.0));
        let want = [c, (1.0 - c) * o1, (1.0 - c) * o2];
        for (a, b) in p.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{p:?}");
        }
        // the winner above the runner-up: decisions (-1, -1, 0.5): votes (0, 2, 1),
        // winner 1, runner-up 2, duel d_(1,2) = 0.5
        let p = row(&m, &[-1.0, -1.0, 0.5], None);
        let c = sigmoid(1.0 + 2.0 * 1.5f64.ln() - 0.5);
        assert!((p[1] - c).abs() < 1e-15, "{p:?}");
        // the winner's index above the runner-up's: decisions (-1, 0.5, 0.25) -> votes
        // (1, 2, 0): winner 1, runner-up 0, the pair (0, 1)'s -1 oriented towards 1: +1
        let p = row(&m, &[-1.0, 0.5, 0.25], None);
        let c = sigmoid(1.0 + 2.0 * 2f64.ln() - 0.5);
        assert!((p[1] - c).abs() < 1e-15, "{p:?}");
        assert!(p[0] > p[2], "{p:?}");
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn the_rest_is_flattened_below_the_winner() {
        // five classes, a low confidence and one clear runner-up: without the flattening
        // the runner-up would get more than the winner
        let m = SvmTopLabel::new(labels(5), &[0.0, 0.0], -10.0, 0.1).unwrap();
        // pairs (0,1) (0,2) (0,3) (0,4) (1,2) (1,3) (1,4) (2,3) (2,4) (3,4)
        let d = [1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 1.0, 1.0];
        // votes: 0: (0,1),(0,3),(0,4) = 3; 1: (1,2),(1,3),(1,4) = 3; 2: (0,2),(2,4) = 2;
        // 3: (2,3),(3,4) = 2; 4: 0
        let p = row(&m, &d, None);
        let c = 0.2 + 1e-9;
        assert_eq!(p[0], c);
        let u = 0.25;
        let c_hat = 0.5 * (c + (1.0 - c) * u);
        assert!((p[1] - c_hat).abs() < 1e-15, "{p:?}");
        assert!(p[1] < p[0] && p[2] == p[3] && p[3] > p[4], "{p:?}");
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn two_classes_and_novelty() {
        let m = SvmTopLabel::new(labels(2), &[0.5, 1.0, -0.25], 0.0, 2.0).unwrap();
        // d = 0: class 1 (LIBSVM's rule), duel 0, margin 1, s = 3
        let p = row(&m, &[0.0], Some(3.0));
        let c = sigmoid(0.5 - 0.25 * 4f64.ln());
        assert_eq!(p, vec![1.0 - c, c]);
        let p = row(&m, &[-2.0], Some(-1.0));
        let c = sigmoid(0.5 + 3f64.ln() + 0.25 * 2f64.ln());
        assert!((p[0] - c).abs() < 1e-15 && (p[1] - (1.0 - c)).abs() < 1e-15);
        let mut q = vec![0.0; 2];
        let e = m.proba_row(&[1.0], None, &mut q).unwrap_err();
        assert!(e.to_string().starts_with("novelty: "), "{e}");
        let e = m.proba_row(&[1.0], Some(f64::NAN), &mut q).unwrap_err();
        assert!(e.to_string().starts_with("X: "), "{e}");
        let e = m.proba_row(&[f64::NAN], Some(0.0), &mut q).unwrap_err();
        assert!(e.to_string().starts_with("X: "), "{e}");
    }

    #[test]
    fn errors_name_the_field() {
        for coef in [vec![1.0], vec![1.0; 4], vec![1.0, f64::INFINITY]] {
            let e = SvmTopLabel::new(labels(3), &coef, 0.0, 1.0).unwrap_err();
            assert!(e.to_string().starts_with("calibration.coef: "), "{e}");
        }
        let e = SvmTopLabel::new(labels(3), &[1.0, 1.0], f64::NAN, 1.0).unwrap_err();
        assert!(e.to_string().starts_with("calibration.intercept: "), "{e}");
        for t in [0.0, -1.0, f64::INFINITY] {
            let e = SvmTopLabel::new(labels(3), &[1.0, 1.0], 0.0, t).unwrap_err();
            assert!(
                e.to_string().starts_with("calibration.temperature: "),
                "{e}"
            );
        }
        let e = SvmTopLabel::new(vec![], &[1.0, 1.0], 0.0, 1.0).unwrap_err();
        assert!(e.to_string().starts_with("calibration."), "{e}");
    }

    #[test]
    fn the_files_text() {
        use crate::model::calibration::{Calibration, CalibrationPayload};
        let c = Calibration::svm_top_label(labels(3), &[1.0, 2.0, -0.5], 0.25, 0.75).unwrap();
        assert!(c.needs_novelty() && c.n_scores() == 3 && c.method() == "svm_top_label");
        let v = serde_json::to_value(c.payload()).unwrap();
        assert_eq!(
            v,
            serde_json::json!({"method": "svm_top_label", "coef": [1.0, 2.0, -0.5],
                               "intercept": 0.25, "temperature": 0.75})
        );
        assert_eq!(CalibrationPayload::try_from(v).unwrap(), c.payload());
        let e = CalibrationPayload::try_from(serde_json::json!({
            "method": "svm_top_label", "coef": [1.0, 2.0], "intercept": 0.0
        }))
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("calibration.temperature: missing"),
            "{e}"
        );
        let two = Calibration::svm_top_label(labels(2), &[1.0, 2.0], 0.0, 1.0).unwrap();
        assert!(!two.needs_novelty() && two.n_scores() == 1);
        let p = two.proba(&[0.5, -0.5], None).unwrap();
        assert!(p[1] > 0.5 && p[2] > 0.5, "{p:?}");
    }
}
