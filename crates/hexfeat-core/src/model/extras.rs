//! What a model file may carry besides its predictor: a **calibration** map of the
//! model's scores to class probabilities ([`Calibration`], `crate::model::calibration`)
//! and a **novelty** score with its threshold ("unknown terrain"), both fitted in
//! Python on training data only (`hexfeat.calibrate`, `hexfeat.evaluation.novelty`)
//! and applied here.
//!
//! - [`Novelty`]: the `"loglik"` score of `hexfeat.evaluation.novelty.NoveltyScore`:
//!   the row z-scored with the training mean and standard deviation, a Gaussian naive
//!   Bayes over the known classes (`var_smoothing=1e-3`), the score `-max_c jll_c(z)`;
//!   a row whose score is above `threshold` is "unknown".
//!
//! [`predict_proba`] is the one rule for the probabilities of any model with its
//! extras: the calibration map when there is one, else the model's own probabilities
//! where it has them (naive Bayes, logistic regression, boosted trees), else an error naming
//! `calibration`.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::classifier::{Classifier, Label, Scaler};
use crate::model::fields::{joined, split, within, Fields};
use crate::model::naive_bayes::GaussianNaiveBayes;

pub use crate::model::calibration::{Calibration, CalibrationPayload, GAP_CAP, LOG_FLOOR};

/// The novelty score of a model's rows (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct Novelty {
    nb: GaussianNaiveBayes,
    threshold: f64,
}

/// The extras of a model file: none, either or both.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelExtras {
    pub calibration: Option<Calibration>,
    pub novelty: Option<Novelty>,
}

/// `novelty` in a model file (read field by field, so that an error names it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "serde_json::Value")]
pub struct NoveltyPayload {
    pub method: String,
    pub mean: Vec<f64>,
    pub scale: Vec<f64>,
    pub theta: Vec<Vec<f64>>,
    pub var: Vec<Vec<f64>>,
    pub class_prior: Vec<f64>,
    pub threshold: f64,
}

impl TryFrom<serde_json::Value> for NoveltyPayload {
    type Error = Error;
    fn try_from(v: serde_json::Value) -> Result<Self> {
        let mut f = Fields::of("novelty", v)?;
        let p = NoveltyPayload {
            method: f.take("method")?,
            mean: f.take("mean")?,
            scale: f.take("scale")?,
            theta: f.take("theta")?,
            var: f.take("var")?,
            class_prior: f.take("class_prior")?,
            threshold: f.take("threshold")?,
        };
        f.done()?;
        Ok(p)
    }
}

impl Novelty {
    /// The score of rows of `n_features`: the training `mean`/`scale` (`(F,)`), the
    /// per-class `theta`/`var` row-major `(K, F)` and `class_prior` `(K,)` of the naive
    /// Bayes on the z-scored rows, and the `threshold` above which a row is unknown.
    pub fn new(
        n_features: usize,
        mean: Vec<f64>,
        scale: Vec<f64>,
        theta: Vec<f64>,
        var: Vec<f64>,
        class_prior: Vec<f64>,
        threshold: f64,
    ) -> Result<Self> {
        if !threshold.is_finite() {
            return Err(Error::model(
                "novelty.threshold",
                format!("must be a finite number, got {threshold}"),
            ));
        }
        let k = class_prior.len();
        let classes = (0..k as i64).map(Label::Int).collect();
        let nb = GaussianNaiveBayes::new(
            classes,
            n_features,
            theta,
            var,
            class_prior,
            Some(Scaler { mean, scale }),
        )
        .map_err(within("novelty"))?;
        Ok(Novelty { nb, threshold })
    }

    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    pub fn n_features(&self) -> usize {
        self.nb.n_features()
    }

    /// Scores `(n_rows,)` of row-major `x` (larger is stranger). Errors name `X`.
    pub fn score(&self, x: &[f64]) -> Result<Vec<f64>> {
        let jll = self.nb.joint_log_likelihood(x)?;
        Ok(jll
            .chunks_exact(self.nb.classes().len())
            .map(|row| -row.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)))
            .collect())
    }

    /// The score of one row `x` (as [`Novelty::score`], bit for bit), the classes of
    /// the score's naive Bayes looked at from class `first` (the model's class of the
    /// row: usually the likeliest, so that most others are dropped early).
    pub fn score_one(&self, x: &[f64], first: usize) -> Result<f64> {
        self.nb.neg_max_jll_one(x, first)
    }

    /// Whether a row of score `score` is unknown.
    pub fn is_unknown(&self, score: f64) -> bool {
        score > self.threshold
    }

    fn payload(&self) -> NoveltyPayload {
        let f = self.nb.n_features();
        let s = self.nb.scaler();
        NoveltyPayload {
            method: "loglik".into(),
            mean: s.map(|s| s.mean.clone()).unwrap_or_default(),
            scale: s.map(|s| s.scale.clone()).unwrap_or_default(),
            theta: split(self.nb.theta(), f),
            var: split(self.nb.var(), f),
            class_prior: self.nb.class_prior().to_vec(),
            threshold: self.threshold,
        }
    }

    fn from_payload(p: NoveltyPayload, model: &dyn Classifier) -> Result<Self> {
        if p.method != "loglik" {
            return Err(Error::model(
                "novelty.method",
                format!(
                    "{:?} is not a novelty score this hexfeat knows (\"loglik\")",
                    p.method
                ),
            ));
        }
        let f = model.n_features();
        let theta = joined("novelty.theta", &p.theta, f)?;
        let var = joined("novelty.var", &p.var, f)?;
        Novelty::new(f, p.mean, p.scale, theta, var, p.class_prior, p.threshold)
    }
}

impl ModelExtras {
    /// The payloads of a file.
    pub fn payloads(&self) -> (Option<CalibrationPayload>, Option<NoveltyPayload>) {
        (
            self.calibration.as_ref().map(Calibration::payload),
            self.novelty.as_ref().map(Novelty::payload),
        )
    }

    /// The extras of a file's payloads, checked against `model`.
    pub fn from_payloads(
        calibration: Option<CalibrationPayload>,
        novelty: Option<NoveltyPayload>,
        model: &dyn Classifier,
    ) -> Result<Self> {
        let extras = ModelExtras {
            calibration: calibration
                .map(|p| Calibration::from_payload(p, model))
                .transpose()?,
            novelty: novelty
                .map(|p| Novelty::from_payload(p, model))
                .transpose()?,
        };
        Ok(extras)
    }

    /// The extras of the JSON texts of a file's `calibration` and `novelty` objects,
    /// checked against `model`; errors name the field.
    pub fn from_json(
        calibration: Option<&str>,
        novelty: Option<&str>,
        model: &dyn Classifier,
    ) -> Result<Self> {
        fn parse<T: TryFrom<serde_json::Value, Error = Error>>(
            field: &str,
            t: Option<&str>,
        ) -> Result<Option<T>> {
            t.map(|t| {
                let v: serde_json::Value = serde_json::from_str(t)
                    .map_err(|e| Error::model(field, format!("not valid JSON: {e}")))?;
                T::try_from(v)
            })
            .transpose()
        }
        let extras = Self::from_payloads(
            parse("calibration", calibration)?,
            parse("novelty", novelty)?,
            model,
        )?;
        extras.check(model)?;
        Ok(extras)
    }

    /// Check that the extras fit `model` (its classes and scores, its width).
    pub fn check(&self, model: &dyn Classifier) -> Result<()> {
        if let Some(c) = &self.calibration {
            let proba = model.scores_are_proba();
            if matches!(c.method(), "temperature" | "top_label") && !proba {
                return Err(Error::model(
                    "calibration.method",
                    format!("{:?} maps a model's own probabilities; this model's scores are decision values (an SVM): use \"votes\", \"svm_top_label\" or \"logistic\"", c.method()),
                ));
            }
            if matches!(c.method(), "votes" | "svm_top_label") && proba {
                return Err(Error::model(
                    "calibration.method",
                    format!("{:?} maps an SVM's one-vs-one decisions; this model has probabilities of its own: use \"temperature\", \"top_label\" or \"logistic\"", c.method()),
                ));
            }
            if c.needs_novelty() && self.novelty.is_none() {
                return Err(Error::model(
                    "calibration.coef",
                    format!("a {:?} map with a novelty coefficient needs the file's novelty score (hexfeat.with_novelty)", c.method()),
                ));
            }
            if c.n_scores() != model.n_scores() || c.classes() != model.classes() {
                return Err(Error::model(
                    "calibration",
                    format!(
                        "maps {} scores onto {} classes; the model has {} scores and {} classes",
                        c.n_scores(),
                        c.classes().len(),
                        model.n_scores(),
                        model.classes().len()
                    ),
                ));
            }
        }
        if let Some(n) = &self.novelty {
            if n.n_features() != model.n_features() {
                return Err(Error::model(
                    "novelty",
                    format!(
                        "scores rows of {} features; the model has {}",
                        n.n_features(),
                        model.n_features()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Probabilities `(n_rows, C)` of one row of scores of `model` into `p`; `novelty` the
/// row's novelty score (for a calibration that [needs it](Calibration::needs_novelty));
/// `d` scratch of [`Calibration::n_decisions`] values.
pub fn proba_from_scores(
    model: &dyn Classifier,
    extras: &ModelExtras,
    scores: &[f64],
    novelty: Option<f64>,
    d: &mut Vec<f64>,
    p: &mut [f64],
) -> Result<()> {
    match &extras.calibration {
        Some(c) => {
            d.resize(c.n_decisions(), 0.0);
            c.proba_row(scores, novelty, d, p)
        }
        None if model.scores_are_proba() => {
            p.copy_from_slice(scores);
            Ok(())
        }
        None => Err(no_calibration()),
    }
}

fn no_calibration() -> Error {
    Error::model(
        "calibration",
        "this model has no probabilities of its own (an SVM's scores are decision values) and carries no calibration map: fit one with hexfeat.calibrate(...)",
    )
}

/// Probabilities `(n_rows, C)` of row-major `x` (see the module).
pub fn predict_proba(model: &dyn Classifier, extras: &ModelExtras, x: &[f64]) -> Result<Vec<f64>> {
    if extras.calibration.is_none() && !model.scores_are_proba() {
        return Err(no_calibration());
    }
    let scores = model.scores(x)?;
    match &extras.calibration {
        Some(c) if c.needs_novelty() => c.proba(&scores, Some(&novelty_score(extras, x)?)),
        Some(c) => c.proba(&scores, None),
        None => Ok(scores),
    }
}

/// `(predict_proba, novelty_score)` of row-major `x` (the score `None` when the model
/// carries none): the same numbers and errors as [`predict_proba`] then
/// [`Novelty::score`], the novelty score computed once when the calibration takes it.
/// A naive Bayes with a novelty score computes its own probabilities and the score in
/// one pass over the rows ([`GaussianNaiveBayes::proba_and_neg_max_jll`]: its joint log
/// likelihood and the novelty score's per row, one check of `x`), then its calibration
/// map if it carries one; any other model takes the two passes.
pub fn proba_and_novelty<M: Classifier + std::any::Any>(
    model: &M,
    extras: &ModelExtras,
    x: &[f64],
) -> Result<(Vec<f64>, Option<Vec<f64>>)> {
    let nb = (model as &dyn std::any::Any).downcast_ref::<GaussianNaiveBayes>();
    if let (Some(nb), Some(n)) = (nb, &extras.novelty) {
        let (q, s) = nb.proba_and_neg_max_jll(&n.nb, x)?;
        let p = match &extras.calibration {
            Some(c) => c.proba(&q, Some(&s))?,
            None => q,
        };
        return Ok((p, Some(s)));
    }
    if extras.calibration.is_none() && !model.scores_are_proba() {
        return Err(no_calibration());
    }
    let scores = model.scores(x)?;
    let novelty = extras.novelty.as_ref().map(|n| n.score(x)).transpose()?;
    let p = match &extras.calibration {
        Some(c) if c.needs_novelty() => c.proba(&scores, novelty.as_deref())?,
        Some(c) => c.proba(&scores, None)?,
        None => scores,
    };
    Ok((p, novelty))
}

/// Novelty scores `(n_rows,)` of row-major `x`; an error naming `novelty` without one.
pub fn novelty_score(extras: &ModelExtras, x: &[f64]) -> Result<Vec<f64>> {
    match &extras.novelty {
        Some(n) => n.score(x),
        None => Err(Error::model(
            "novelty",
            "this model carries no novelty score: fit one with hexfeat.with_novelty(...)",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_errors_name_the_field() {
        let e = CalibrationPayload::try_from(serde_json::json!({
            "method": "logistic", "coef": "x", "intercept": [0.0]
        }))
        .unwrap_err();
        assert!(e.to_string().starts_with("calibration.coef: "), "{e}");
        let e = NoveltyPayload::try_from(serde_json::json!({"method": "loglik"})).unwrap_err();
        assert!(e.to_string().starts_with("novelty.mean: missing"), "{e}");
        let e = CalibrationPayload::try_from(serde_json::json!({
            "method": "logistic", "coef": [], "intercept": [], "extra": 1
        }))
        .unwrap_err();
        assert!(e.to_string().starts_with("calibration.extra: "), "{e}");
        // inside a whole file the message names the field too
        let doc = r#"{"calibration": {"method": "logistic", "coef": [[1]], "intercept": [true]}}"#;
        #[derive(Deserialize, Debug)]
        struct Doc {
            #[allow(dead_code)]
            calibration: CalibrationPayload,
        }
        let e = serde_json::from_str::<Doc>(doc).unwrap_err();
        assert!(e.to_string().contains("calibration.intercept: "), "{e}");
    }

    #[test]
    fn novelty_by_hand() {
        let n = Novelty::new(
            1,
            vec![1.0],
            vec![2.0],
            vec![-1.0, 1.0],
            vec![1.0, 0.25],
            vec![0.5, 0.5],
            3.0,
        )
        .unwrap();
        let x = 3.0; // z = 1
        let pi2 = 2.0 * std::f64::consts::PI;
        let j0 = 0.5f64.ln() - 0.5 * pi2.ln() - 0.5 * 4.0;
        let j1 = 0.5f64.ln() - 0.5 * (pi2 * 0.25).ln();
        let s = n.score(&[x]).unwrap()[0];
        assert!((s + j0.max(j1)).abs() < 1e-14, "{s}");
        for first in 0..3 {
            assert_eq!(n.score_one(&[x], first).unwrap().to_bits(), s.to_bits());
        }
        assert!(n
            .score_one(&[x, x], 0)
            .unwrap_err()
            .to_string()
            .starts_with("X: "));
        assert!(!n.is_unknown(s));
        let e = Novelty::new(
            1,
            vec![0.0],
            vec![1.0],
            vec![0.0, 1.0],
            vec![1.0, -1.0],
            vec![0.5, 0.5],
            0.0,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("novelty.var: "), "{e}");
        let e = Novelty::new(
            1,
            vec![0.0],
            vec![1.0],
            vec![0.0, 1.0],
            vec![1.0, 1.0],
            vec![0.5, 0.5],
            f64::NAN,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("novelty.threshold: "), "{e}");
    }
}
