"""Classifiers trained with scikit-learn and run in Rust.

- :mod:`~hexfeat.models.linear`: ``LinearOvoSvm`` (Best et al.'s linear one-vs-one SVM);
- :mod:`~hexfeat.models.exported`: ``KernelOvoSvm``, ``GaussianNaiveBayes``,
  ``load_model`` (any model file) and the papers' unfitted estimators ``paper_svm``,
  ``paper_naive_bayes``;
- :mod:`~hexfeat.models.exported` also: ``LogisticClassifier`` and
  ``GradientBoostedTrees`` (``HistGradientBoostingClassifier``);
- :mod:`~hexfeat.models.per_gait`: ``PerGaitModel`` (one exported model per gait,
  rows routed by their gait code; ``GaitConditionedClassifier.to_rust``);
- :mod:`~hexfeat.models.extras`: ``calibrate`` and ``with_novelty`` (probabilities
  and "unknown terrain" for any model, carried in its file);
- :mod:`~hexfeat.models.estimators`: ``TerrainClassifier`` and ``train`` (servo windows
  to an exported model).
"""

from hexfeat.models.estimators import TerrainClassifier, train
from hexfeat.models.exported import (
    GaussianNaiveBayes,
    GradientBoostedTrees,
    KernelOvoSvm,
    LogisticClassifier,
    export_sklearn,
    linear_svm,
    load_model,
    model_from_json,
    paper_naive_bayes,
    paper_svm,
)
from hexfeat.models.extras import calibrate, with_novelty
from hexfeat.models.linear import LinearOvoSvm
from hexfeat.models.per_gait import PerGaitModel

__all__ = [
    "GaussianNaiveBayes",
    "GradientBoostedTrees",
    "KernelOvoSvm",
    "LinearOvoSvm",
    "LogisticClassifier",
    "PerGaitModel",
    "TerrainClassifier",
    "calibrate",
    "export_sklearn",
    "linear_svm",
    "load_model",
    "model_from_json",
    "paper_naive_bayes",
    "paper_svm",
    "train",
    "with_novelty",
]
