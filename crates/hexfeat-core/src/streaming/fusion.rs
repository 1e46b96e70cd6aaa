//! A post-processing stage of a stream's results, after the engine (servo or
//! multi-channel) and beside its smoothing: the window's class probabilities (the
//! model's own or its calibration map's), its novelty score and the "unknown" rule,
//! and the discrete Bayes filter over the terrain (`docs/math.md` §6), bit for bit
//! `hexfeat.evaluation.fusion.bayes_filter` on the same windows.
//!
//! The filter, with `K` classes, switching probability `s` and temperature `T`:
//!
//! ```text
//! prior_t = (1 - s) post_{t-1} + s / K             post_0 prior: uniform 1 / K
//! w_t,k   = prior_t,k * pow(max(p_t,k, 1e-12), 1 / T)
//! post_t  = w_t / (w_t,0 + w_t,1 + ... )          (summed left to right; w_t = prior_t
//!                                                   when the sum underflows to 0)
//! ```
//!
//! Skipped windows do not update the filter (the offline path has no row for them);
//! [`PostStage::reset`] starts it again from the uniform prior.

use crate::error::{Error, Result};
use crate::model::classifier::Classifier;
use crate::model::extras::{proba_from_scores, ModelExtras};
use crate::model::naive_bayes::first_max;
use crate::streaming::{Outcome, SkipReason, WindowResult};

/// Probabilities below this are raised to it before the product (as offline).
pub const PROB_FLOOR: f64 = 1e-12;

/// The causal Bayes filter over `K` classes (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct BayesFilter {
    switch_prob: f64,
    inv_temperature: f64,
    post: Vec<f64>,
    prior: Vec<f64>,
}

impl BayesFilter {
    /// A filter of `n_classes`, `switch_prob` in `[0, 1]`, `temperature > 0`.
    pub fn new(n_classes: usize, switch_prob: f64, temperature: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&switch_prob) {
            return Err(Error::config(
                "switch_prob",
                format!("{switch_prob:?}"),
                "expected a number in [0, 1]",
            ));
        }
        if !(temperature > 0.0 && temperature.is_finite()) {
            return Err(Error::config(
                "temperature",
                format!("{temperature:?}"),
                "expected a finite number > 0",
            ));
        }
        if n_classes == 0 {
            return Err(Error::model(
                "classes",
                "the filter needs one or more classes",
            ));
        }
        Ok(BayesFilter {
            switch_prob,
            inv_temperature: 1.0 / temperature,
            post: vec![1.0 / n_classes as f64; n_classes],
            prior: vec![0.0; n_classes],
        })
    }

    /// Back to the uniform prior.
    pub fn reset(&mut self) {
        let k = self.post.len() as f64;
        self.post.fill(1.0 / k);
    }

    /// The posterior after one more window of probabilities `p` (`K` values).
    pub fn update(&mut self, p: &[f64]) -> &[f64] {
        let s = self.switch_prob;
        let k = self.post.len() as f64;
        let mut total = 0.0;
        for ((pr, q), pk) in self.prior.iter_mut().zip(&self.post).zip(p) {
            let prior = (1.0 - s) * q + s / k;
            *pr = prior * pk.max(PROB_FLOOR).powf(self.inv_temperature);
            total += *pr;
            // keep the prior itself for the underflow case below
        }
        if total > 0.0 {
            for (q, w) in self.post.iter_mut().zip(&self.prior) {
                *q = w / total;
            }
        } else {
            for q in self.post.iter_mut() {
                *q = (1.0 - s) * *q + s / k;
            }
        }
        &self.post
    }
}

/// What the stage adds to a classified window.
#[derive(Debug, Clone, PartialEq)]
pub struct Post {
    /// The window's class probabilities (after the filter when the stage fuses).
    pub proba: Vec<f64>,
    /// The window's novelty score, when the model carries one.
    pub novelty: Option<f64>,
    /// Whether the novelty score is above the model's threshold.
    pub unknown: bool,
    /// The class of the fused posterior (its first maximum), when the stage fuses.
    pub fused: Option<usize>,
}

/// The stage (see the module): built from a model's extras.
#[derive(Debug, Clone)]
pub struct PostStage {
    extras: ModelExtras,
    scores_are_proba: bool,
    n_classes: usize,
    filter: Option<BayesFilter>,
    unknown: bool,
    /// Whether the user asked for the features (the stage needs them for novelty).
    user_features: bool,
    scratch: Vec<f64>,
}

impl PostStage {
    /// A stage for `model` with `extras`: probabilities when the model has them (its
    /// own or calibrated); the unknown rule when `unknown` (it needs a novelty score);
    /// the filter when `filter` is `Some((switch_prob, temperature))` (it needs
    /// probabilities). `user_features`: whether the stream's user keeps the features.
    /// `None` when there is nothing to add.
    pub fn new(
        model: &dyn Classifier,
        extras: ModelExtras,
        unknown: bool,
        filter: Option<(f64, f64)>,
        user_features: bool,
    ) -> Result<Option<Self>> {
        let has_proba = extras.calibration.is_some() || model.scores_are_proba();
        if unknown && extras.novelty.is_none() {
            return Err(Error::model(
                "unknown",
                "the model carries no novelty score: fit one with hexfeat.with_novelty(...)",
            ));
        }
        if filter.is_some() && !has_proba {
            return Err(Error::model(
                "fusion",
                "the Bayes filter needs probabilities: the model has none of its own and carries no calibration map (hexfeat.calibrate(...))",
            ));
        }
        if !has_proba && !unknown {
            return Ok(None);
        }
        let n_classes = model.classes().len();
        let filter = filter
            .map(|(s, t)| BayesFilter::new(n_classes, s, t))
            .transpose()?;
        Ok(Some(PostStage {
            extras,
            scores_are_proba: model.scores_are_proba(),
            n_classes,
            filter,
            unknown,
            user_features,
            scratch: Vec::new(),
        }))
    }

    /// Whether the engine must keep each window's features for the stage (the
    /// novelty score of the unknown rule or of a calibration that takes it).
    pub fn needs_features(&self) -> bool {
        self.unknown || self.calibration_needs_novelty()
    }

    fn calibration_needs_novelty(&self) -> bool {
        self.extras
            .calibration
            .as_ref()
            .is_some_and(|c| c.needs_novelty())
    }

    pub fn fuses(&self) -> bool {
        self.filter.is_some()
    }

    /// Back to the uniform prior.
    pub fn reset(&mut self) {
        if let Some(f) = &mut self.filter {
            f.reset();
        }
    }

    /// The stage's additions to `results`, one per result (`None` for a skipped one),
    /// in window order. A window whose calibrated probabilities or novelty score
    /// overflow becomes a skip (`overflow`). The features are dropped afterwards when
    /// only the stage wanted them.
    pub fn apply(
        &mut self,
        model: &dyn Classifier,
        results: &mut [WindowResult],
    ) -> Vec<Option<Post>> {
        let mut out = Vec::with_capacity(results.len());
        for r in results.iter_mut() {
            let post = match &r.outcome {
                Outcome::Classified { scores, class, .. } => {
                    match self.one(model, scores, *class, r.features.as_deref()) {
                        Ok(p) => Some(p),
                        Err(e) => {
                            r.outcome = Outcome::Skipped(SkipReason::Overflow(e.to_string()));
                            r.features = None;
                            None
                        }
                    }
                }
                Outcome::Skipped(_) => None,
            };
            if !self.user_features {
                r.features = None;
            }
            out.push(post);
        }
        out
    }

    fn one(
        &mut self,
        model: &dyn Classifier,
        scores: &[f64],
        class: usize,
        x: Option<&[f64]>,
    ) -> Result<Post> {
        let mut proba = vec![0.0; self.n_classes];
        let wants_novelty = self.unknown || self.calibration_needs_novelty();
        let novelty = match (&self.extras.novelty, wants_novelty, x) {
            (Some(n), true, Some(x)) => {
                let s = n.score_one(x, class)?;
                if !s.is_finite() {
                    return Err(Error::model("X", "the novelty score is not finite"));
                }
                Some(s)
            }
            _ => None,
        };
        let has_proba = self.extras.calibration.is_some() || self.scores_are_proba;
        if has_proba {
            proba_from_scores(
                model,
                &self.extras,
                scores,
                novelty,
                &mut self.scratch,
                &mut proba,
            )?;
        } else {
            proba.clear();
        }
        // the novelty score is reported with the unknown rule only (as before)
        let novelty = if self.unknown { novelty } else { None };
        let unknown = match (&self.extras.novelty, novelty) {
            (Some(n), Some(s)) => n.is_unknown(s),
            _ => false,
        };
        let fused = match &mut self.filter {
            Some(f) => {
                let post = f.update(&proba);
                proba.copy_from_slice(post);
                Some(first_max(&proba))
            }
            None => None,
        };
        Ok(Post {
            proba,
            novelty,
            unknown,
            fused,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_by_hand() {
        let mut f = BayesFilter::new(2, 0.1, 1.0).unwrap();
        // prior uniform, then (0.5 * 0.9 + 0.05) = 0.5 each; post = p
        let p = f.update(&[0.8, 0.2]).to_vec();
        assert!((p[0] - 0.8).abs() < 1e-15);
        let prior0 = 0.9 * 0.8 + 0.05;
        let prior1 = 0.9 * 0.2 + 0.05;
        let w0 = prior0 * 0.3;
        let w1 = prior1 * 0.7;
        let p = f.update(&[0.3, 0.7]).to_vec();
        assert!((p[0] - w0 / (w0 + w1)).abs() < 1e-15);
        assert!(BayesFilter::new(2, 1.5, 1.0).is_err());
        assert!(BayesFilter::new(2, 0.5, 0.0).is_err());
    }
}
