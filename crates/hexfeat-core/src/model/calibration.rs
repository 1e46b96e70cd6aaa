//! The **calibration** map a model file may carry: a map of the model's scores onto
//! class probabilities, fitted in Python on out-of-run scores by grouped
//! cross-validation (`hexfeat.calibrate`, docs/math.md §2) and applied here. Kinds:
//!
//! - `"logistic"`: a logistic regression on the scores (the one-vs-one decisions of
//!   an SVM, the probabilities of a probabilistic model): `p = softmax(A s + b)`
//!   (for two classes `p_1 = 1 / (1 + exp(-(a . s + b)))`), as [`LogisticRegression`];
//! - `"temperature"`: temperature scaling of a model's own probabilities `q`,
//!   `p = softmax(log q / T)` (`T > 0`; `q` floored at [`LOG_FLOOR`] before the
//!   logarithm, so a probability that underflowed to 0 stays finite). It keeps the
//!   argmax and the order of the classes; `T > 1` softens an over-confident model;
//! - `"top_label"`: a logistic regression of "the argmax is right" on the log-odds
//!   gap of the model's two best classes, `g = min(log q_(1) - log q_(2), GAP_CAP)`
//!   (`q` floored at [`LOG_FLOOR`]), and optionally the file's novelty score `s`:
//!   `c = 1 / (1 + exp(-(a_1 log1p(g) [+ a_2 sign(s) log1p(|s|)] + b)))`, clipped to
//!   `[1/C + 1e-9, 1]`; the argmax class gets `c`, every other `(1 - c) / (C - 1)`.
//!   It keeps the argmax (the first maximum of `q`).
//!
//! - `"votes"`: temperature scaling of an SVM's one-vs-one votes, `p = softmax(v / T)`,
//!   `v_k` the number of pairs that vote for class `k` (pair `(i, j)` votes `i` when
//!   its decision is `> 0`, else `j`; two classes: class 1 when `d >= 0`, LIBSVM's rule
//!   of [`crate::model::classifier::ovo_vote`]). Its argmax (the first maximum) is the
//!   SVM's prediction, which a linear map of the decisions does not keep.
//!
//! - `"svm_top_label"`: the SVM's vote keeps the label, its confidence a logistic
//!   function of the vote margin, the winner's decision against the runner-up and
//!   optionally the novelty score; the other classes share the rest by their votes
//!   ([`crate::model::svm_top_label`]).
//!
//! `"temperature"` and `"top_label"` take a model's own probabilities only (naive Bayes,
//! logistic regression, boosted trees), `"votes"` and `"svm_top_label"` an SVM's decisions only, checked by
//! [`crate::model::extras::ModelExtras::check`].

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::classifier::{ovo_pairs, Classifier, Label};
use crate::model::fields::{check_finite_map, check_temperature, joined, split, within, Fields};
use crate::model::logistic::LogisticRegression;
use crate::model::naive_bayes::first_max;
use crate::model::svm_top_label::{signed_log1p, SvmTopLabel};

/// The floor of a model's probability before its logarithm in a `"temperature"`
/// calibration (a naive Bayes' probabilities reach 0.0; `ln 1e-300` is about -690.8).
/// Python's fit uses the same floor (`hexfeat.models.extras.LOG_FLOOR`).
pub const LOG_FLOOR: f64 = 1e-300;

/// The largest log-odds gap a `"top_label"` calibration uses (`-ln LOG_FLOOR` is about
/// 690.8): the same in Python (`hexfeat.models.extras.GAP_CAP`).
pub const GAP_CAP: f64 = 700.0;

/// A calibration map of a model's scores (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    map: CalibrationMap,
}

#[derive(Debug, Clone, PartialEq)]
enum CalibrationMap {
    Logistic(LogisticRegression),
    Temperature {
        classes: Vec<Label>,
        temperature: f64,
    },
    TopLabel {
        classes: Vec<Label>,
        gap_coef: f64,
        novelty_coef: Option<f64>,
        intercept: f64,
    },
    Votes {
        classes: Vec<Label>,
        pairs: Vec<(usize, usize)>,
        temperature: f64,
    },
    SvmTopLabel(SvmTopLabel),
}

/// `calibration` in a model file, by its `method` (read field by field, so that an
/// error names it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "serde_json::Value",
    tag = "method",
    rename_all = "snake_case"
)]
pub enum CalibrationPayload {
    /// `{"method": "logistic", "coef": [[...]], "intercept": [...]}`.
    Logistic {
        coef: Vec<Vec<f64>>,
        intercept: Vec<f64>,
    },
    /// `{"method": "temperature", "temperature": T}`.
    Temperature { temperature: f64 },
    /// `{"method": "top_label", "coef": [a_gap] or [a_gap, a_novelty], "intercept": b}`.
    TopLabel { coef: Vec<f64>, intercept: f64 },
    /// `{"method": "votes", "temperature": T}`.
    Votes { temperature: f64 },
    /// `{"method": "svm_top_label", "coef": [a_margin, a_duel] or [a_margin, a_duel,
    /// a_novelty], "intercept": b, "temperature": T}`.
    SvmTopLabel {
        coef: Vec<f64>,
        intercept: f64,
        temperature: f64,
    },
}

impl TryFrom<serde_json::Value> for CalibrationPayload {
    type Error = Error;
    fn try_from(v: serde_json::Value) -> Result<Self> {
        let mut f = Fields::of("calibration", v)?;
        let method: String = f.take("method")?;
        let p = match method.as_str() {
            "logistic" => CalibrationPayload::Logistic {
                coef: f.take("coef")?,
                intercept: f.take("intercept")?,
            },
            "temperature" => CalibrationPayload::Temperature {
                temperature: f.take("temperature")?,
            },
            "top_label" => CalibrationPayload::TopLabel {
                coef: f.take("coef")?,
                intercept: f.take("intercept")?,
            },
            "votes" => CalibrationPayload::Votes {
                temperature: f.take("temperature")?,
            },
            "svm_top_label" => CalibrationPayload::SvmTopLabel {
                coef: f.take("coef")?,
                intercept: f.take("intercept")?,
                temperature: f.take("temperature")?,
            },
            other => {
                return Err(Error::model(
                    "calibration.method",
                    format!(
                        "{other:?} is not a calibration this hexfeat knows (\"logistic\", \"temperature\", \"top_label\", \"votes\", \"svm_top_label\")"
                    ),
                ))
            }
        };
        f.done()?;
        Ok(p)
    }
}

/// A row of a model's probabilities: every value finite and >= 0, else an error naming `X`.
fn check_proba(scores: &[f64]) -> Result<()> {
    match scores.iter().position(|q| !(q.is_finite() && *q >= 0.0)) {
        None => Ok(()),
        Some(i) => Err(Error::model(
            "X",
            format!(
                "the model's probability {i} is {}, not a number in [0, 1]",
                scores[i]
            ),
        )),
    }
}

impl Calibration {
    /// A `"logistic"` map of `n_scores` scores onto the probabilities of `classes`:
    /// `coef` row-major `(R, n_scores)`, `intercept` `(R,)`, `R = 1` for two classes,
    /// else `C`.
    pub fn new(
        classes: Vec<Label>,
        n_scores: usize,
        coef: Vec<f64>,
        intercept: Vec<f64>,
    ) -> Result<Self> {
        let map = LogisticRegression::new(classes, n_scores, coef, intercept, None)
            .map_err(within("calibration"))?;
        Ok(Calibration {
            map: CalibrationMap::Logistic(map),
        })
    }

    /// A `"temperature"` map of a model's probabilities of `classes`:
    /// `p = softmax(log max(q, LOG_FLOOR) / temperature)`, `temperature` finite and > 0.
    pub fn temperature(classes: Vec<Label>, temperature: f64) -> Result<Self> {
        check_temperature(&classes, temperature)?;
        Ok(Calibration {
            map: CalibrationMap::Temperature {
                classes,
                temperature,
            },
        })
    }

    /// A `"top_label"` map of a model's probabilities of `classes` (see the module):
    /// `coef` `[a_gap]` or `[a_gap, a_novelty]` (the second uses the file's novelty
    /// score), `intercept` `b`, all finite.
    pub fn top_label(classes: Vec<Label>, coef: &[f64], intercept: f64) -> Result<Self> {
        let (gap_coef, novelty_coef) = match *coef {
            [a] => (a, None),
            [a, n] => (a, Some(n)),
            _ => {
                return Err(Error::model(
                    "calibration.coef",
                    format!(
                        "expected 1 (gap) or 2 (gap, novelty) numbers, got {}",
                        coef.len()
                    ),
                ))
            }
        };
        check_finite_map(coef, intercept)?;
        crate::model::validate::check_classes(&classes).map_err(within("calibration"))?;
        Ok(Calibration {
            map: CalibrationMap::TopLabel {
                classes,
                gap_coef,
                novelty_coef,
                intercept,
            },
        })
    }

    /// A `"votes"` map of an SVM's one-vs-one decisions over `classes`:
    /// `p = softmax(v / temperature)`, `v` the votes (see the module), `temperature`
    /// finite and > 0.
    pub fn votes(classes: Vec<Label>, temperature: f64) -> Result<Self> {
        check_temperature(&classes, temperature)?;
        let pairs = ovo_pairs(classes.len());
        Ok(Calibration {
            map: CalibrationMap::Votes {
                classes,
                pairs,
                temperature,
            },
        })
    }

    /// An `"svm_top_label"` map of an SVM's one-vs-one decisions over `classes`
    /// ([`crate::model::svm_top_label`]): `coef` `[a_margin, a_duel]` or `[a_margin,
    /// a_duel, a_novelty]` (the third uses the file's novelty score), `intercept` `b`,
    /// all finite, `temperature` of the others' share finite and > 0.
    pub fn svm_top_label(
        classes: Vec<Label>,
        coef: &[f64],
        intercept: f64,
        temperature: f64,
    ) -> Result<Self> {
        Ok(Calibration {
            map: CalibrationMap::SvmTopLabel(SvmTopLabel::new(
                classes,
                coef,
                intercept,
                temperature,
            )?),
        })
    }

    /// Whether the map takes the row's novelty score (a `"top_label"` or
    /// `"svm_top_label"` map with a novelty coefficient): the file must carry a
    /// novelty score.
    pub fn needs_novelty(&self) -> bool {
        match &self.map {
            CalibrationMap::TopLabel { novelty_coef, .. } => novelty_coef.is_some(),
            CalibrationMap::SvmTopLabel(m) => m.novelty_coef.is_some(),
            _ => false,
        }
    }

    /// Probabilities of one row of `scores` into `p` (one per class); `d` scratch of
    /// [`Calibration::n_decisions`] values; `novelty` the row's novelty score (used by
    /// a map that [needs it](Calibration::needs_novelty); an error naming `novelty`
    /// without it).
    pub fn proba_row(
        &self,
        scores: &[f64],
        novelty: Option<f64>,
        d: &mut [f64],
        p: &mut [f64],
    ) -> Result<()> {
        match &self.map {
            CalibrationMap::Logistic(map) => {
                let f = map.n_features();
                for ((dk, w), b) in d
                    .iter_mut()
                    .zip(map.coef().chunks_exact(f))
                    .zip(map.intercept())
                {
                    *dk = w.iter().zip(scores).map(|(a, s)| a * s).sum::<f64>() + b;
                }
                if let Some(i) = d.iter().position(|v| !v.is_finite()) {
                    return Err(Error::model(
                        "X",
                        format!(
                            "the calibrated decision {i} is not finite: the scores are too large"
                        ),
                    ));
                }
                map.proba_of(d, p);
            }
            CalibrationMap::Temperature { temperature, .. } => {
                check_proba(scores)?;
                for (pk, q) in p.iter_mut().zip(scores) {
                    *pk = q.max(LOG_FLOOR).ln();
                }
                softmax_in_place(p, 1.0 / temperature);
            }
            CalibrationMap::TopLabel {
                gap_coef,
                novelty_coef,
                intercept,
                ..
            } => {
                check_proba(scores)?;
                let top = first_max(scores);
                let second = scores
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| k != top)
                    .fold(f64::NEG_INFINITY, |a, (_, &b)| a.max(b));
                let gap =
                    (scores[top].max(LOG_FLOOR).ln() - second.max(LOG_FLOOR).ln()).min(GAP_CAP);
                let mut z = gap_coef * gap.ln_1p() + intercept;
                if let Some(a) = novelty_coef {
                    let s = novelty.ok_or_else(|| {
                        Error::model("novelty", "this calibration takes the novelty score")
                    })?;
                    if !s.is_finite() {
                        return Err(Error::model("X", "the novelty score is not finite"));
                    }
                    z += a * signed_log1p(s);
                }
                let k = p.len() as f64;
                let c = (1.0 / (1.0 + (-z).exp())).clamp(1.0 / k + 1e-9, 1.0);
                p.fill((1.0 - c) / (k - 1.0));
                p[top] = c;
            }
            CalibrationMap::Votes {
                pairs, temperature, ..
            } => {
                if let Some(i) = scores.iter().position(|v| v.is_nan()) {
                    return Err(Error::model("X", format!("the decision {i} is NaN")));
                }
                p.fill(0.0);
                if p.len() == 2 {
                    p[usize::from(scores[0] >= 0.0)] = 1.0;
                } else {
                    for (&(i, j), &d) in pairs.iter().zip(scores) {
                        p[if d > 0.0 { i } else { j }] += 1.0;
                    }
                }
                let inv = 1.0 / temperature;
                softmax_in_place(p, inv);
            }
            CalibrationMap::SvmTopLabel(m) => m.proba_row(scores, novelty, p)?,
        }
        Ok(())
    }

    /// Probabilities `(n_rows, C)` of row-major `scores` `(n_rows, n_scores)`;
    /// `novelty` the rows' novelty scores `(n_rows,)` for a map that needs them.
    pub fn proba(&self, scores: &[f64], novelty: Option<&[f64]>) -> Result<Vec<f64>> {
        let s = self.n_scores();
        let c = self.classes().len();
        let mut d = vec![0.0; self.n_decisions()];
        let mut out = vec![0.0; scores.len() / s * c];
        for (i, (row, p)) in scores
            .chunks_exact(s)
            .zip(out.chunks_exact_mut(c))
            .enumerate()
        {
            let nov = novelty.and_then(|n| n.get(i).copied());
            self.proba_row(row, nov, &mut d, p)?;
        }
        Ok(out)
    }

    /// Decisions per row of the map (scratch size of [`Calibration::proba_row`]).
    pub fn n_decisions(&self) -> usize {
        match &self.map {
            CalibrationMap::Logistic(map) => map.n_decisions(),
            CalibrationMap::Temperature { .. }
            | CalibrationMap::TopLabel { .. }
            | CalibrationMap::Votes { .. }
            | CalibrationMap::SvmTopLabel(_) => 0,
        }
    }

    /// Scores per row the map takes (a temperature: one probability per class; votes:
    /// one decision per class pair).
    pub fn n_scores(&self) -> usize {
        match &self.map {
            CalibrationMap::Logistic(map) => map.n_features(),
            CalibrationMap::Votes { pairs, .. } => pairs.len(),
            CalibrationMap::SvmTopLabel(m) => m.n_scores(),
            CalibrationMap::Temperature { classes, .. }
            | CalibrationMap::TopLabel { classes, .. } => classes.len(),
        }
    }

    pub fn classes(&self) -> &[Label] {
        match &self.map {
            CalibrationMap::Logistic(map) => map.classes(),
            CalibrationMap::Temperature { classes, .. }
            | CalibrationMap::TopLabel { classes, .. }
            | CalibrationMap::Votes { classes, .. } => classes,
            CalibrationMap::SvmTopLabel(m) => &m.classes,
        }
    }

    /// The file's name of the map's kind: `"logistic"`, `"temperature"`, `"top_label"`,
    /// `"votes"` or `"svm_top_label"`.
    pub fn method(&self) -> &'static str {
        match &self.map {
            CalibrationMap::Logistic(_) => "logistic",
            CalibrationMap::Temperature { .. } => "temperature",
            CalibrationMap::TopLabel { .. } => "top_label",
            CalibrationMap::Votes { .. } => "votes",
            CalibrationMap::SvmTopLabel(_) => "svm_top_label",
        }
    }

    pub(crate) fn payload(&self) -> CalibrationPayload {
        match &self.map {
            CalibrationMap::Logistic(map) => CalibrationPayload::Logistic {
                coef: split(map.coef(), map.n_features()),
                intercept: map.intercept().to_vec(),
            },
            CalibrationMap::Temperature { temperature, .. } => CalibrationPayload::Temperature {
                temperature: *temperature,
            },
            CalibrationMap::TopLabel {
                gap_coef,
                novelty_coef,
                intercept,
                ..
            } => CalibrationPayload::TopLabel {
                coef: std::iter::once(*gap_coef).chain(*novelty_coef).collect(),
                intercept: *intercept,
            },
            CalibrationMap::Votes { temperature, .. } => CalibrationPayload::Votes {
                temperature: *temperature,
            },
            CalibrationMap::SvmTopLabel(m) => CalibrationPayload::SvmTopLabel {
                coef: m.coef(),
                intercept: m.intercept,
                temperature: m.temperature,
            },
        }
    }

    pub(crate) fn from_payload(p: CalibrationPayload, model: &dyn Classifier) -> Result<Self> {
        match p {
            CalibrationPayload::Logistic { coef, intercept } => {
                let s = model.n_scores();
                let coef = joined("calibration.coef", &coef, s)?;
                Calibration::new(model.classes().to_vec(), s, coef, intercept)
            }
            CalibrationPayload::Temperature { temperature } => {
                Calibration::temperature(model.classes().to_vec(), temperature)
            }
            CalibrationPayload::TopLabel { coef, intercept } => {
                Calibration::top_label(model.classes().to_vec(), &coef, intercept)
            }
            CalibrationPayload::Votes { temperature } => {
                Calibration::votes(model.classes().to_vec(), temperature)
            }
            CalibrationPayload::SvmTopLabel {
                coef,
                intercept,
                temperature,
            } => {
                Calibration::svm_top_label(model.classes().to_vec(), &coef, intercept, temperature)
            }
        }
    }
}

/// `p <- softmax(p * scale)` in place, shifted by the largest so that `exp` cannot
/// overflow.
fn softmax_in_place(p: &mut [f64], scale: f64) {
    for pk in p.iter_mut() {
        *pk *= scale;
    }
    let top = p.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let mut sum = 0.0;
    for pk in p.iter_mut() {
        *pk = (*pk - top).exp();
        sum += *pk;
    }
    for pk in p.iter_mut() {
        *pk /= sum;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(n: i64) -> Vec<Label> {
        (0..n).map(Label::Int).collect()
    }

    #[test]
    fn temperature_by_hand() {
        // T = 2: softmax(log q / 2) is sqrt(q) / sum sqrt(q)
        let c = Calibration::temperature(labels(3), 2.0).unwrap();
        let q = [0.5, 0.3, 0.2, 1.0, 0.0, 0.0];
        let p = c.proba(&q, None).unwrap();
        let r: [f64; 3] = [0.5f64.sqrt(), 0.3f64.sqrt(), 0.2f64.sqrt()];
        let s: f64 = r.iter().sum();
        for (a, b) in p[..3].iter().zip(r) {
            assert!((a - b / s).abs() < 1e-15, "{p:?}");
        }
        // a probability of 0 is floored at 1e-300: (1e-300)^(1/2) = 1e-150 of the top
        assert!((p[4] / 1e-150 - 1.0).abs() < 1e-12 && p[4] == p[5], "{p:?}");
        assert_eq!(p[3], 1.0 / (1.0 + 2e-150));
        assert_eq!(c.n_decisions(), 0);
        assert_eq!(c.n_scores(), 3);
        // T = 1 is the identity (up to rounding)
        let one = Calibration::temperature(labels(3), 1.0).unwrap();
        let p = one.proba(&q[..3], None).unwrap();
        assert!(
            p.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-15),
            "{p:?}"
        );
        // a large temperature: towards uniform, argmax kept
        let hot = Calibration::temperature(labels(3), 1e6).unwrap();
        let p = hot.proba(&q[..3], None).unwrap();
        assert!(p[0] > p[1] && p[1] > p[2] && (p[0] - 1.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn votes_by_hand() {
        // three classes, pairs (0,1), (0,2), (1,2); decisions (+, -, +): 0 beats 1, 2 beats
        // 0, 1 beats 2 -> votes (1, 1, 1): uniform at any temperature
        let c = Calibration::votes(labels(3), 0.5).unwrap();
        let p = c.proba(&[1.0, -2.0, 0.3], None).unwrap();
        for v in &p {
            assert!((v - 1.0 / 3.0).abs() < 1e-15, "{p:?}");
        }
        // (+, +, -): votes (2, 0, 1); T = 0.5 -> softmax(4, 0, 2)
        let p = c.proba(&[0.1, 5.0, -0.2], None).unwrap();
        let z = 4f64.exp() + 1.0 + 2f64.exp();
        let want = [4f64.exp() / z, 1.0 / z, 2f64.exp() / z];
        for (a, b) in p.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{p:?}");
        }
        // a decision of exactly 0 votes for j
        let p = c.proba(&[0.0, 0.0, 0.0], None).unwrap();
        assert!(p[2] > p[1] && p[1] > p[0], "{p:?}");
        // two classes: class 1 when d >= 0 (LIBSVM's rule), softmax((0, 1) / T)
        let c2 = Calibration::votes(labels(2), 2.0).unwrap();
        assert_eq!(c2.n_scores(), 1);
        let p = c2.proba(&[0.0, -0.1], None).unwrap();
        let hi = 1.0 / (1.0 + (-0.5f64).exp());
        for (a, b) in p.iter().zip([1.0 - hi, hi, hi, 1.0 - hi]) {
            assert!((a - b).abs() < 1e-15, "{p:?}");
        }
        // NaN decisions are refused by name; the temperature is checked
        assert!(c
            .proba(&[f64::NAN, 0.0, 0.0], None)
            .unwrap_err()
            .to_string()
            .starts_with("X: "));
        let e = Calibration::votes(labels(3), 0.0).unwrap_err();
        assert!(
            e.to_string().starts_with("calibration.temperature: "),
            "{e}"
        );
        // the file's text
        let p = c.payload();
        assert_eq!(
            serde_json::to_value(&p).unwrap(),
            serde_json::json!({"method": "votes", "temperature": 0.5})
        );
        assert_eq!(
            CalibrationPayload::try_from(serde_json::to_value(&p).unwrap()).unwrap(),
            p
        );
    }

    #[test]
    fn temperature_errors_name_the_field() {
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Calibration::temperature(labels(2), t).unwrap_err();
            assert!(
                e.to_string().starts_with("calibration.temperature: "),
                "{e}"
            );
        }
        let e = Calibration::temperature(vec![], 1.0).unwrap_err();
        assert!(e.to_string().starts_with("calibration."), "{e}");
        let c = Calibration::temperature(labels(2), 2.0).unwrap();
        for bad in [f64::NAN, -0.5, f64::INFINITY] {
            let e = c.proba(&[bad, 0.5], None).unwrap_err();
            assert!(e.to_string().starts_with("X: "), "{e}");
        }
        let e =
            CalibrationPayload::try_from(serde_json::json!({"method": "temperature"})).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("calibration.temperature: missing"),
            "{e}"
        );
        let e = CalibrationPayload::try_from(serde_json::json!({
            "method": "temperature", "temperature": "hot"
        }))
        .unwrap_err();
        assert!(
            e.to_string().starts_with("calibration.temperature: "),
            "{e}"
        );
        let e = CalibrationPayload::try_from(serde_json::json!({
            "method": "temperature", "temperature": 2.0, "coef": [[1.0]]
        }))
        .unwrap_err();
        assert!(
            e.to_string().starts_with("calibration.coef: unknown"),
            "{e}"
        );
        let e =
            CalibrationPayload::try_from(serde_json::json!({"method": "isotonic"})).unwrap_err();
        assert!(e.to_string().starts_with("calibration.method: "), "{e}");
        // the file's text of a temperature
        let p = Calibration::temperature(labels(2), 2.0).unwrap().payload();
        assert_eq!(
            serde_json::to_value(&p).unwrap(),
            serde_json::json!({"method": "temperature", "temperature": 2.0})
        );
        let back = CalibrationPayload::try_from(serde_json::to_value(&p).unwrap()).unwrap();
        assert_eq!(back, p);
    }

    fn sigmoid(z: f64) -> f64 {
        1.0 / (1.0 + (-z).exp())
    }

    #[test]
    fn top_label_by_hand() {
        let c = Calibration::top_label(labels(3), &[2.0], -1.0).unwrap();
        let q = [0.7, 0.2, 0.1, 0.0, 1.0, 0.0];
        let p = c.proba(&q, None).unwrap();
        let conf = sigmoid(2.0 * (1.0 + (0.7f64 / 0.2).ln()).ln() - 1.0);
        let want = [conf, (1.0 - conf) / 2.0, (1.0 - conf) / 2.0];
        for (a, b) in p[..3].iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{p:?}");
        }
        // the best class second, the others floored: the gap is -ln 1e-300
        let conf = sigmoid(2.0 * (1.0 + 300.0 * 10f64.ln()).ln() - 1.0);
        assert!((p[4] - conf).abs() < 1e-15 && (p[3] - (1.0 - conf) / 2.0).abs() < 1e-15);
        // with the novelty score s = -3: + a_2 sign(s) log1p(|s|)
        let n = Calibration::top_label(labels(3), &[2.0, 0.5], -1.0).unwrap();
        assert!(n.needs_novelty() && !c.needs_novelty());
        let p = n.proba(&q[..3], Some(&[-3.0])).unwrap();
        let conf = sigmoid(2.0 * (1.0 + (0.7f64 / 0.2).ln()).ln() - 1.0 - 0.5 * 4f64.ln());
        assert!((p[0] - conf).abs() < 1e-15, "{p:?}");
        let e = n.proba(&q[..3], None).unwrap_err();
        assert!(e.to_string().starts_with("novelty: "), "{e}");
        // a confidence below 1/C is clipped so that the argmax stays; ties: the first
        let low = Calibration::top_label(labels(2), &[0.0], -50.0).unwrap();
        let p = low.proba(&[0.5, 0.5], None).unwrap();
        assert_eq!(p, vec![0.5 + 1e-9, 1.0 - (0.5 + 1e-9)]);
        // the file's text
        assert_eq!(
            serde_json::to_value(n.payload()).unwrap(),
            serde_json::json!({"method": "top_label", "coef": [2.0, 0.5], "intercept": -1.0})
        );
    }

    #[test]
    fn top_label_errors_name_the_field() {
        for coef in [vec![], vec![1.0, 2.0, 3.0], vec![f64::NAN]] {
            let e = Calibration::top_label(labels(3), &coef, 0.0).unwrap_err();
            assert!(e.to_string().starts_with("calibration.coef: "), "{e}");
        }
        let e = Calibration::top_label(labels(3), &[1.0], f64::INFINITY).unwrap_err();
        assert!(e.to_string().starts_with("calibration.intercept: "), "{e}");
        let e = CalibrationPayload::try_from(serde_json::json!({
            "method": "top_label", "coef": [1.0], "intercept": [0.0]
        }))
        .unwrap_err();
        assert!(e.to_string().starts_with("calibration.intercept: "), "{e}");
        let c = Calibration::top_label(labels(2), &[1.0], 0.0).unwrap();
        let e = c.proba(&[f64::NAN, 0.5], None).unwrap_err();
        assert!(e.to_string().starts_with("X: "), "{e}");
    }
}
