"""The grouped figures of a servo dataset (``hexfeat evaluate``): leave-one-location-out
accuracy, macro-F1 and expected calibration error, leave-one-terrain-out novelty, and
one folder trained against another.

The servo classifier (a linear one-vs-one SVM) has no probabilities of its own; its
probabilities here are the decision-sum temperature map of :func:`hexfeat.calibrate`
(``method="temperature"``: ``softmax(M d / T)``, ``M d`` the per-class sums of the
one-vs-one decisions, docs/math.md §2 and §7; an SVM's default map is ``"votes"``),
**cross-fitted by location**: the temperature applied to a held-out location's
windows is the one minimising the log-loss of the *other* locations' out-of-location
decisions, so no held-out label enters its own calibration.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError
from hexfeat.evaluation.calibration import expected_calibration_error
from hexfeat.evaluation.confusion import ConfusionTable, confusion_table
from hexfeat.evaluation.folds import CVPredictions, cross_validate_predictions
from hexfeat.evaluation.novelty import leave_one_terrain_out
from hexfeat.models.extras import _class_sums, _temperature

__all__ = ["cross_fitted_proba", "grouped_summary", "train_test_summary"]

Array = npt.NDArray[np.float64]


def _softmax(u: Array) -> Array:
    e = np.exp(u - u.max(axis=1, keepdims=True))
    return np.asarray(e / e.sum(axis=1, keepdims=True), dtype=np.float64)


def cross_fitted_proba(cv: CVPredictions, groups: Any) -> tuple[Array, dict[str, float]]:
    """Probabilities ``(n, C)`` of a leave-one-group-out record with decision scores:
    each group's rows through the temperature fitted on the other groups' rows
    (module docstring); and the temperature of each group. Every fold's model must
    have seen every class (an :class:`~hexfeat.InputError` otherwise)."""
    c = len(cv.classes)
    width = 1 if c == 2 else c * (c - 1) // 2
    if not cv.scores or any(s.shape[1] != width for s in cv.scores):
        raise InputError(
            "groups: a fold's training locations miss a terrain (its only location is "
            "held out), so its decisions cannot be calibrated with the others'"
        )
    d = cv.decisions()
    g = np.asarray(groups)
    yi = np.searchsorted(cv.classes, cv.y)
    M = _class_sums(len(cv.classes), d.shape[1], False)
    out = np.empty((len(yi), len(cv.classes)))
    temps: dict[str, float] = {}
    for grp in np.unique(g).tolist():
        held = g == grp
        t = _temperature(d[~held], yi[~held], M)
        out[held] = _softmax(d[held] @ M.T / t)
        temps[str(grp)] = t
    return out, temps


def grouped_summary(
    cv: CVPredictions, groups: Any, X: Any = None, unknown: bool = False
) -> dict[str, Any]:
    """``{"accuracy", "macro_f1", "ece", "temperature"}`` of a leave-one-location-out
    record made with ``scores=True``; with ``unknown`` also ``"unknown_terrain"``, the
    leave-one-terrain-out AUROC of the novelty score on ``X`` and the known windows lost."""
    table = cv.confusion()
    out: dict[str, Any] = {"accuracy": table.accuracy, "macro_f1": table.macro_f1}
    try:
        proba, temps = cross_fitted_proba(cv, groups)
    except InputError as e:  # a terrain at one location only: no grouped calibration
        out["ece"] = None
        out["ece_missing"] = str(e)
    else:
        out["ece"] = expected_calibration_error(proba, cv.y, cv.classes)
        out["temperature_median"] = float(np.median(list(temps.values())))
    if unknown:
        if X is None:
            raise InputError("X: the unknown-terrain test needs the windows' features")
        r = leave_one_terrain_out(X, cv.y, groups)
        out["unknown_terrain"] = {
            "method": "loglik",
            "auroc": r.auroc,
            "known_lost": r.lost,
            "mean_auroc": r.mean_auroc,
            "mean_known_lost": r.mean_lost,
        }
    return out


def train_test_summary(
    estimator: Any,
    train_X: Any,
    train_y: Any,
    train_groups: Any,
    test_X: Any,
    test_y: Any,
) -> tuple[ConfusionTable, dict[str, Any]]:
    """``estimator`` (unfitted, cloned) fitted on every training window and tested on
    another folder's windows: the confusion table and ``{"accuracy", "macro_f1",
    "ece", "temperature"}``, the temperature fitted on the training folder's
    out-of-location decisions (leave one training location out; every terrain needs
    two or more training locations)."""
    from sklearn.base import clone

    ytr, yte = np.asarray(train_y).astype(np.str_), np.asarray(test_y).astype(np.str_)
    classes = np.unique(ytr)
    missing = sorted(set(np.unique(yte).tolist()) - set(classes.tolist()))
    if missing:
        raise InputError(f"test: terrains {missing} are not in the training folder")
    cv = cross_validate_predictions(
        estimator, train_X, ytr, scheme="logo", groups=train_groups, scores=True
    )
    cross_fitted_proba(cv, train_groups)  # checks that every fold saw every terrain
    M = _class_sums(len(classes), cv.decisions().shape[1], False)
    t = _temperature(cv.decisions(), np.searchsorted(classes, ytr), M)
    model = clone(estimator).fit(train_X, ytr)
    d = np.asarray(model.decision_function(test_X), dtype=np.float64).reshape(len(yte), -1)
    pred = np.asarray(model.predict(test_X)).astype(np.str_)
    table = confusion_table(yte, pred, title="trained on one folder, tested on another")
    ece = expected_calibration_error(_softmax(d @ M.T / t), yte, classes)
    return table, {
        "accuracy": table.accuracy,
        "macro_f1": table.macro_f1,
        "ece": ece,
        "temperature": t,
    }
