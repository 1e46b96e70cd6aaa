"""Probabilities and "unknown terrain" for any exported model, fitted on training data.

:func:`calibrate` fits a scikit-learn estimator and a **calibration map** of its
scores (the one-vs-one decisions of an SVM, the probabilities of a probabilistic
model): a multinomial logistic regression fitted on *out-of-run* scores, each window
scored by a model fitted without its run (``GroupKFold``), so that the map learns how
confident the model is on a run it has not seen. :func:`with_novelty` adds the
``"loglik"`` novelty score (:class:`~hexfeat.models.novelty.NoveltyScore`) and its
grouped threshold. Both travel in the model file (``docs/model-format.md``) and run in
Rust: ``model.predict_proba``, ``model.novelty_score``, the streams' ``unknown``
results::

    model = hexfeat.calibrate(paper_svm(), X, y, groups, feature_set=fs)
    model = hexfeat.with_novelty(model, X, y, groups)
    model.save("terrain.json")
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ShapeError
from hexfeat.features.featureset import FeatureSet
from hexfeat.features.servo import FeatureConfig
from hexfeat.models.base import ExportedModel
from hexfeat.models.exported import (
    AnyExported,
    GaussianNaiveBayes,
    LogisticClassifier,
    export_sklearn,
)
from hexfeat.models.novelty import NoveltyScore, grouped_threshold, novelty_payload

__all__ = ["calibrate", "fit_calibration", "model_scores", "with_novelty"]

Array = npt.NDArray[np.float64]


def model_scores(model: ExportedModel, X: Any) -> Array:
    """The scores ``(n, n_scores)`` the Rust core gives a model's rows: the one-vs-one
    decisions of an SVM (one column for two classes), the model's own probabilities
    for naive Bayes and logistic regression (before any calibration map)."""
    x = as_f64("X", X, 2)
    if isinstance(model, (GaussianNaiveBayes, LogisticClassifier)):
        p: Array = model._native.predict_proba(x)
        return p
    d = np.asarray(model.decision_function(x), dtype=np.float64)  # type: ignore[attr-defined]
    return d.reshape(len(x), -1)


def _checked(X: Any, y: Any, groups: Any) -> tuple[Array, npt.NDArray[Any], npt.NDArray[Any]]:
    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if ya.shape != (len(Xa),) or ga.shape != (len(Xa),):
        raise ShapeError(
            f"y, groups: expected shape ({len(Xa)},) (one per row of X), got {ya.shape} and "
            f"{ga.shape}"
        )
    return Xa, ya, ga


def _names(X: Array) -> list[str]:
    # explicit names: the linear SVM's export otherwise assumes the servo features
    return [f"x{i}" for i in range(X.shape[1])]


def fit_calibration(
    estimator: Any, X: Any, y: Any, groups: Any, *, n_splits: int = 5, C: float = 1.0
) -> dict[str, Any]:
    """The ``calibration`` object of a model file for ``estimator`` (unfitted; cloned
    per fold): a ``LogisticRegression(C=C)`` fitted on the out-of-run scores of
    ``X`` (``GroupKFold`` over ``groups`` with ``min(n_splits, n_groups)`` folds).
    Every fold's training runs must hold every class."""
    from sklearn.base import clone
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold

    Xa, ya, ga = _checked(X, y, groups)
    classes = np.unique(ya)
    k = min(n_splits, len(np.unique(ga)))
    if k < 2:
        raise InputError("groups: a grouped calibration needs two or more runs")
    scores: Array | None = None
    for tr, te in GroupKFold(n_splits=k).split(Xa, ya, ga):
        if len(np.unique(ya[tr])) != len(classes):
            raise InputError(
                "groups: a fold's training runs miss a class; every class needs runs in "
                "at least two groups to calibrate by grouped CV"
            )
        fold = export_sklearn(clone(estimator).fit(Xa[tr], ya[tr]), _names(Xa))
        s = model_scores(fold, Xa[te])
        if scores is None:
            scores = np.empty((len(Xa), s.shape[1]))
        scores[te] = s
    assert scores is not None
    lr = LogisticRegression(C=C, max_iter=5000).fit(scores, ya)
    return {
        "method": "logistic",
        "coef": lr.coef_.tolist(),
        "intercept": np.asarray(lr.intercept_, dtype=np.float64).tolist(),
    }


def calibrate(
    estimator: Any,
    X: Any,
    y: Any,
    groups: Any,
    *,
    n_splits: int = 5,
    C: float = 1.0,
    feature_names: Sequence[str] | None = None,
    feature_set: FeatureSet | FeatureConfig | None = None,
    metadata: Mapping[str, str] | None = None,
) -> AnyExported:
    """``estimator`` (unfitted, cloned) fitted on all of ``X, y`` and exported
    (:func:`~hexfeat.models.exported.export_sklearn`), carrying the calibration map of
    :func:`fit_calibration`: its ``predict_proba`` is then defined for any model."""
    from sklearn.base import clone

    Xa, ya, ga = _checked(X, y, groups)
    cal = fit_calibration(estimator, Xa, ya, ga, n_splits=n_splits, C=C)
    if feature_names is None and feature_set is None:
        feature_names = _names(Xa)
    model = export_sklearn(
        clone(estimator).fit(Xa, ya), feature_names, feature_set, metadata=metadata
    )
    return model.with_extras(calibration=cal)


def with_novelty(
    model: AnyExported,
    X: Any,
    y: Any,
    groups: Any,
    *,
    quantile: float = 0.95,
    n_splits: int = 5,
) -> AnyExported:
    """``model`` carrying the ``"loglik"`` novelty score fitted on its training
    windows ``X, y`` and the threshold of :func:`grouped_threshold` (the ``quantile``
    of out-of-run scores: about ``1 - quantile`` of a new run's known windows lost)."""
    Xa, ya, ga = _checked(X, y, groups)
    if Xa.shape[1] != model.n_features_in_:
        raise ShapeError(f"X: the model has {model.n_features_in_} features, X has {Xa.shape[1]}")
    score = NoveltyScore("loglik").fit(Xa, ya)
    threshold = grouped_threshold(Xa, ya, ga, quantile, n_splits, "loglik")
    return model.with_extras(novelty=novelty_payload(score, threshold))
