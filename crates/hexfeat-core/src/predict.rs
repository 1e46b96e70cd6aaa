//! The one interface every exported classifier offers: the linear and kernel one-vs-one
//! SVMs (here) and the Gaussian naive Bayes (`any_model.rs`) implement [`Classifier`],
//! so the streaming classifier, the model file and the bindings take any of them the
//! same way.

use crate::error::Result;
use crate::kernel_svm::KernelOvoSvm;
use crate::svm::{Label, LinearOvoSvm};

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

ovo_classifier!(LinearOvoSvm, KernelOvoSvm);

#[cfg(test)]
mod tests {
    use super::*;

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
