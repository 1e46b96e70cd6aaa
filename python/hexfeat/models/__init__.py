"""Classifiers trained with scikit-learn and run in Rust.

- :mod:`~hexfeat.models.linear`: ``LinearOvoSvm`` (Best et al.'s linear one-vs-one SVM);
- :mod:`~hexfeat.models.exported`: ``KernelOvoSvm``, ``GaussianNaiveBayes``,
  ``load_model`` (any model file) and the papers' unfitted estimators ``paper_svm``,
  ``paper_naive_bayes``;
- :mod:`~hexfeat.models.estimators`: ``TerrainClassifier`` and ``train`` (servo windows
  to an exported model).
"""

from hexfeat.models.estimators import TerrainClassifier, train
from hexfeat.models.exported import (
    GaussianNaiveBayes,
    KernelOvoSvm,
    export_sklearn,
    linear_svm,
    load_model,
    model_from_json,
    paper_naive_bayes,
    paper_svm,
)
from hexfeat.models.linear import LinearOvoSvm

__all__ = [
    "GaussianNaiveBayes",
    "KernelOvoSvm",
    "LinearOvoSvm",
    "TerrainClassifier",
    "export_sklearn",
    "linear_svm",
    "load_model",
    "model_from_json",
    "paper_naive_bayes",
    "paper_svm",
    "train",
]
