//! What every exported classifier shares, written once: the class [`Label`], the
//! [`Scaler`], the one-vs-one pairs ([`ovo_pairs`]) and vote ([`ovo_vote`]), the label
//! rule ([`labels_at`]), and the one interface [`Classifier`] that the linear and kernel
//! one-vs-one SVMs and the Gaussian naive Bayes implement, so the streaming classifier,
//! the model file and the bindings take any of them the same way.

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// A class label as scikit-learn holds it: an integer or a string.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Label {
    Int(i64),
    Str(String),
}

impl std::fmt::Display for Label {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Label::Int(v) => write!(f, "{v}"),
            Label::Str(s) => write!(f, "{s}"),
        }
    }
}

/// Per-feature z-scoring, `z = (x - mean) / scale` (`StandardScaler`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scaler {
    pub mean: Vec<f64>,
    pub scale: Vec<f64>,
}

/// The pairs `(i, j)`, `i < j`, of `n` classes in lexicographic order.
pub fn ovo_pairs(n: usize) -> Vec<(usize, usize)> {
    (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect()
}

/// `x` z-scored into `out` (copied when there is no scaler).
#[inline]
pub(crate) fn z_score(scaler: Option<&Scaler>, x: &[f64], out: &mut [f64]) {
    match scaler {
        None => out.copy_from_slice(x),
        Some(s) => {
            for (((o, xi), m), sc) in out.iter_mut().zip(x).zip(&s.mean).zip(&s.scale) {
                *o = (xi - m) / sc;
            }
        }
    }
}

/// The class index with the most votes, ties to the lowest index (LIBSVM's rule): pair
/// `p = (i, j)` votes for `i` when `decisions[p] > 0`, else for `j`. With two classes
/// scikit-learn negates LIBSVM's decision, and LIBSVM votes for class 0 only when its
/// decision is > 0: so `d >= 0` is class 1 (`d = 0` too).
pub(crate) fn ovo_vote(n_classes: usize, pairs: &[(usize, usize)], decisions: &[f64]) -> usize {
    if n_classes == 2 {
        return usize::from(decisions[0] >= 0.0);
    }
    let mut few = [0u32; 64];
    let mut many = Vec::new();
    let votes: &mut [u32] = match few.get_mut(..n_classes) {
        Some(v) => v,
        None => {
            many.resize(n_classes, 0);
            &mut many
        }
    };
    for (&(i, j), &d) in pairs.iter().zip(decisions) {
        votes[if d > 0.0 { i } else { j }] += 1;
    }
    // max_by_key keeps the last maximum; scan so that ties go to the lowest index.
    let mut best = 0;
    for (k, &v) in votes.iter().enumerate() {
        if v > votes[best] {
            best = k;
        }
    }
    best
}

/// A trained classifier over feature vectors of a fixed width.
///
/// "Scores" are the model's per-row outputs: decision values for an SVM (one per
/// class pair, scikit-learn's `decision_function` layout), class probabilities for a
/// probabilistic model (`predict_proba`). The class of a row is a function of its
/// scores alone ([`Classifier::choose`]), so that smoothing over several results can
/// sum scores and choose once.
pub trait Classifier: Send + Sync {
    /// The class labels, in the order of scikit-learn's `classes_`.
    fn classes(&self) -> &[Label];
    /// The width of a feature vector.
    fn n_features(&self) -> usize;
    /// Scores per row.
    fn n_scores(&self) -> usize;
    /// Scores of row-major `x` (`n_rows * n_features`), row-major `(n_rows, n_scores)`.
    /// Errors name the argument `X`.
    fn scores(&self, x: &[f64]) -> Result<Vec<f64>>;
    /// The class index (into [`Classifier::classes`]) chosen by one row of scores.
    fn choose(&self, scores: &[f64]) -> usize;

    /// Whether the scores are class probabilities (`predict_proba`), one per class.
    fn scores_are_proba(&self) -> bool {
        false
    }

    /// The class of one row `x` whose scores are `scores`: [`Classifier::choose`]
    /// for a model whose prediction is a function of its scores (the SVMs); a model
    /// whose prediction is not (naive Bayes: the first maximum of the joint log
    /// likelihood, which the probabilities may tie) predicts `x` itself.
    fn class_of(&self, x: &[f64], scores: &[f64]) -> Result<usize> {
        let _ = x;
        Ok(self.choose(scores))
    }

    /// Predicted class indices of row-major `x`.
    fn predict_indices(&self, x: &[f64]) -> Result<Vec<usize>> {
        let s = self.scores(x)?;
        Ok(s.chunks_exact(self.n_scores().max(1))
            .map(|row| self.choose(row))
            .collect())
    }
}

/// The labels of class indices `indices` (into `classes`).
pub(crate) fn labels_at(classes: &[Label], indices: Vec<usize>) -> Vec<Label> {
    indices.into_iter().map(|i| classes[i].clone()).collect()
}

/// [`Classifier`] for a one-vs-one SVM: its scores are the pair decisions
/// (`decision_function`), its choice the vote.
macro_rules! ovo_classifier {
    ($($svm:ty),+) => {$(
        impl Classifier for $svm {
            fn classes(&self) -> &[Label] {
                <$svm>::classes(self)
            }
            fn n_features(&self) -> usize {
                <$svm>::n_features(self)
            }
            fn n_scores(&self) -> usize {
                self.n_pairs()
            }
            fn scores(&self, x: &[f64]) -> Result<Vec<f64>> {
                self.decision_function(x)
            }
            fn choose(&self, scores: &[f64]) -> usize {
                self.vote(scores)
            }
        }
    )+};
}

pub(crate) use ovo_classifier;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::svm::LinearOvoSvm;

    #[test]
    fn the_linear_svm_through_the_trait_equals_its_own_methods() {
        let classes: Vec<Label> = ["a", "b", "c"]
            .iter()
            .map(|s| Label::Str((*s).into()))
            .collect();
        let svm = LinearOvoSvm::new(
            classes,
            2,
            vec![1.0, 0.0, 0.0, 1.0, -1.0, 1.0],
            vec![0.0, -0.5, 0.25],
            None,
        )
        .unwrap();
        let x = [0.3, -0.2, -1.0, 2.0, 0.0, 0.0];
        let model: &dyn Classifier = &svm;
        assert_eq!(model.n_scores(), 3);
        assert_eq!(
            model.scores(&x).unwrap(),
            svm.decision_function(&x).unwrap()
        );
        assert_eq!(
            Classifier::predict_indices(model, &x).unwrap(),
            svm.predict_indices(&x).unwrap()
        );
    }
}
