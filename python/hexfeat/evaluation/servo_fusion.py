"""Leave-one-location-out with the Bayes filter, nested (``hexfeat evaluate --fusion``).

A simulated (or real servo) recording is one terrain walked for a minute, and the robot
decides from the filtered posterior of consecutive windows, not from one window
(:func:`hexfeat.evaluation.fusion.bayes_filter`, docs/math.md §6). This module scores
that decision rule under leave-one-location-out with every setting chosen without the
held-out location:

for each held-out location ``L`` (the outer fold),

1. the classifier (a linear one-vs-one SVM, no probabilities of its own) is fitted on
   the other locations; its decisions ``d`` on ``L``'s windows are the outer ones;
2. an inner ``GroupKFold`` over the training locations only (``min(5, n_locations)``
   folds, no location split) gives out-of-location decisions of every training window;
3. a temperature map gets the ``T`` minimising the log-loss of those inner decisions:
   ``p = softmax(v / T)``, ``v`` the one-vs-one votes of each class (``evidence="votes"``,
   the default, the file's ``"votes"`` map: its argmax is the SVM's own prediction,
   ties to the first class as libsvm), or
   ``p = softmax(M d / T)``, ``M d`` the per-class sums of the decisions (``"sums"``,
   ``hexfeat.calibrate(..., method="temperature")``, docs/math.md §7; its argmax is
   not the vote's, and on the tuning seed 2013 it is right on 72 % of the windows
   where the vote is on 89 %, docs/simulator.md), or the ``"svm_top_label"`` map
   (``evidence="svm_top_label"``, ``hexfeat.calibrate(..., method="svm_top_label")``:
   the vote's label, a logistic confidence of its margin and duel, the rest by the votes; its
   coefficients, fitted on the same inner decisions, are kept in ``chosen``);
4. the filter's ``(switch_prob, temperature)`` is the candidate of
   :data:`hexfeat.evaluation.grouped.FUSION_GRID` (fixed beforehand, the BorealTC
   nested evaluation's grid) with the highest inner fused accuracy, each training
   recording filtered in time order from a uniform prior (``switch_prob = 1``, no
   fusion, is first and wins ties);
5. ``L``'s windows go through the map and the chosen filter, recording by recording.

No label of ``L`` enters steps 2-4, so the fused accuracy, macro-F1 and ECE are those of
a robot meeting a location it never saw.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import clone

from hexfeat._arrays import as_f64
from hexfeat._progress import progress
from hexfeat.errors import InputError, ShapeError
from hexfeat.evaluation.calibration import expected_calibration_error
from hexfeat.evaluation.confusion import ConfusionTable, confusion_table
from hexfeat.evaluation.folds import CVPredictions, cross_validate_predictions, cv_splits
from hexfeat.evaluation.fusion import bayes_filter
from hexfeat.evaluation.grouped import FUSION_GRID
from hexfeat.models.extras import (
    _class_sums,
    _svm_top_label,
    _temperature,
    ovo_votes,
    svm_top_label_proba,
)

__all__ = ["EVIDENCE", "FusedLOLO", "choose_fusion", "fused_summary", "nested_fused_lolo"]

Array = npt.NDArray[np.float64]

#: The per-class evidence of the calibration map (module docstring, step 3).
EVIDENCE: tuple[str, ...] = ("votes", "sums", "svm_top_label")


def _evidence(d: Array, n_classes: int, kind: str) -> Array:
    """The per-class evidence ``(n, K)`` of one-vs-one decisions ``d``: the votes
    (:func:`hexfeat.models.extras.ovo_votes`, the file's ``"votes"`` map) or the sums
    ``M d``."""
    if kind == "sums":
        return np.asarray(d @ _class_sums(n_classes, d.shape[1], False).T, dtype=np.float64)
    return ovo_votes(d, n_classes)


def _outer_proba(d: Array, n_classes: int, evidence: str, ch: dict[str, float]) -> Array:
    """The held-out windows' probabilities of decisions ``d`` by the map chosen inside."""
    if evidence == "svm_top_label":
        cal = {
            "method": "svm_top_label",
            "coef": [ch["margin_coef"], ch["duel_coef"]],
            "intercept": ch["intercept"],
            "temperature": ch["temperature"],
        }
        return svm_top_label_proba(d, n_classes, cal)
    return _softmax(_evidence(d, n_classes, evidence) / ch["temperature"])


def _softmax(u: Array) -> Array:
    e = np.exp(u - u.max(axis=1, keepdims=True))
    return np.asarray(e / e.sum(axis=1, keepdims=True), dtype=np.float64)


@dataclass
class FusedLOLO:
    """Nested leave-one-location-out with the Bayes filter, rows as the input windows:
    ``proba`` ``(n, K)`` the calibrated per-window probabilities (columns ``classes``),
    ``fused`` the filtered posteriors, ``pred_fused`` their argmax, ``chosen`` per
    held-out location the inner choices (``temperature``, ``switch_prob``,
    ``fusion_temperature``, ``inner_accuracy``, ``inner_fused_accuracy``)."""

    classes: npt.NDArray[np.str_]
    y: npt.NDArray[np.str_]
    proba: Array
    fused: Array
    pred_fused: npt.NDArray[np.str_]
    evidence: str = "votes"
    chosen: dict[str, dict[str, float]] = field(default_factory=dict)

    def confusion(self, title: str = "") -> ConfusionTable:
        """The confusion table of the fused predictions."""
        return confusion_table(self.y, self.pred_fused, title=title)


def _decisions(m: Any, X: Array, width: int, what: str) -> Array:
    d = np.asarray(m.decision_function(X), dtype=np.float64).reshape(len(X), -1)
    if d.shape[1] != width:
        raise InputError(
            f"groups: {what} misses a terrain (all its locations are held out together), "
            "so its decisions cannot be calibrated with the others'; give every terrain "
            "three or more locations"
        )
    return d


def choose_fusion(
    estimator: Any,
    X: Array,
    y: npt.NDArray[np.str_],
    groups: npt.NDArray[Any],
    recording: npt.NDArray[Any],
    order: Array,
    classes: npt.NDArray[np.str_],
    inner_splits: int = 5,
    grid: tuple[tuple[float, float], ...] = FUSION_GRID,
    evidence: str = "votes",
) -> dict[str, float]:
    """The calibration temperature and filter of steps 2-4 of the module docstring,
    chosen on the rows given (the training locations of one outer fold) only:
    ``{"temperature", "switch_prob", "fusion_temperature", "inner_accuracy",
    "inner_fused_accuracy"}``."""
    c = len(classes)
    width = 1 if c == 2 else c * (c - 1) // 2
    k = min(inner_splits, len(np.unique(groups)))
    splits = cv_splits(y, scheme="group", groups=groups, k=k)
    cv = cross_validate_predictions(estimator, X, y, splits=splits, scores=True, classes=classes)
    if not cv.scores or any(s.shape[1] != width for s in cv.scores):
        raise InputError(
            "groups: an inner fold's training locations miss a terrain, so its decisions "
            "cannot be calibrated with the others'; give every terrain three or more locations"
        )
    yi = np.searchsorted(classes, y)
    extra: dict[str, float] = {}
    if evidence == "svm_top_label":
        cal = _svm_top_label(cv.decisions(), yi, c, None, 1.0)
        t = float(cal["temperature"])
        extra = {"margin_coef": cal["coef"][0], "duel_coef": cal["coef"][1]}
        extra["intercept"] = float(cal["intercept"])
        p = svm_top_label_proba(cv.decisions(), c, cal)
    else:
        u = _evidence(cv.decisions(), c, evidence)
        t = _temperature(u, yi, np.eye(c))
        p = _softmax(u / t)
    acc = {
        (s, tf): float(np.mean(bayes_filter(p, recording, order, s, tf).argmax(axis=1) == yi))
        for s, tf in grid
    }
    s_best, tf_best = max(grid, key=lambda g: acc[g])  # the first of equals: grid order
    return {
        "temperature": t,
        "switch_prob": s_best,
        "fusion_temperature": tf_best,
        "inner_accuracy": float(np.mean(p.argmax(axis=1) == yi)),
        "inner_fused_accuracy": acc[(s_best, tf_best)],
        **extra,
    }


def nested_fused_lolo(
    estimator: Any,
    X: Any,
    y: Any,
    groups: Any,
    recording: Any,
    order: Any,
    *,
    outer: CVPredictions | None = None,
    inner_splits: int = 5,
    grid: tuple[tuple[float, float], ...] = FUSION_GRID,
    evidence: str = "votes",
    show_progress: bool | None = False,
) -> FusedLOLO:
    """Nested leave-one-location-out with the Bayes filter (module docstring).

    ``estimator``: an unfitted classifier with one-vs-one ``decision_function``
    (cloned per fold; :class:`hexfeat.TerrainClassifier`); ``X`` ``(n, f)``, labels
    ``y``, locations ``groups``, source ``recording`` (filtered separately) and time
    ``order`` within a recording (window start), one per row. ``outer``: a
    leave-one-location-out record of the same estimator on the same rows made with
    ``scores=True`` (``cross_validate_scored(..., "lolo", scores=True)``), whose
    decisions are then reused instead of refitting the outer models. ``grid``: the
    candidate ``(switch_prob, temperature)`` of the filter; ``evidence``: the calibration
    map's (:data:`EVIDENCE`)."""
    Xa = as_f64("X", X, 2)
    n = Xa.shape[0]
    ya = np.asarray(y).astype(np.str_)
    ga = np.asarray(groups)
    ra = np.asarray(recording)
    oa = as_f64("order", order, 1)
    if ya.shape != (n,) or ga.shape != (n,) or ra.shape != (n,) or oa.shape != (n,):
        raise ShapeError(f"y, groups, recording, order: expected shape ({n},) (one per window)")
    if not grid:
        raise InputError("grid: no candidate filter setting")
    if evidence not in EVIDENCE:
        raise InputError(f"evidence: expected one of {list(EVIDENCE)}, got {evidence!r}")
    locs = np.unique(ga)
    if len(locs) < 3:
        raise InputError(
            f"groups: nested leave-one-location-out needs three or more locations, have {len(locs)}"
        )
    classes = np.unique(ya)
    c = len(classes)
    width = 1 if c == 2 else c * (c - 1) // 2
    folds = cv_splits(ya, scheme="logo", groups=ga)
    if outer is not None:
        if len(outer.folds) != len(folds) or not outer.scores or outer.y.shape != (n,):
            raise InputError("outer: expected the leave-one-location-out record of these rows")
        if not np.array_equal(np.asarray(outer.classes).astype(np.str_), classes):
            raise InputError("outer: its classes differ from those of y")
    res = FusedLOLO(
        classes=classes,
        y=ya,
        proba=np.zeros((n, c)),
        fused=np.zeros((n, c)),
        pred_fused=np.empty(n, dtype=classes.dtype),
        evidence=evidence,
    )
    bar = progress(
        list(enumerate(folds)),
        desc="leave-one-location-out + Bayes filter (nested)",
        enabled=show_progress,
    )
    for f, (tr, te) in bar:
        if outer is not None and outer.scores is not None:
            if not np.array_equal(outer.folds[f][1], te):
                raise InputError("outer: its folds are not leave-one-location-out of these rows")
            d_te = outer.scores[f]
            if d_te.shape[1] != width:
                raise InputError(
                    f"groups: the model without location {ga[te][0]!s} misses a terrain; "
                    "give every terrain two or more locations"
                )
        else:
            m = clone(estimator).fit(Xa[tr], ya[tr])
            d_te = _decisions(m, Xa[te], width, f"the model without location {ga[te][0]!s}")
        ch = choose_fusion(
            estimator, Xa[tr], ya[tr], ga[tr], ra[tr], oa[tr], classes, inner_splits, grid, evidence
        )
        p = _outer_proba(d_te, c, evidence, ch)
        post = bayes_filter(p, ra[te], oa[te], ch["switch_prob"], ch["fusion_temperature"])
        res.proba[te] = p
        res.fused[te] = post
        res.pred_fused[te] = classes[post.argmax(axis=1)]
        res.chosen[str(ga[te][0])] = ch
    return res


def fused_summary(r: FusedLOLO) -> dict[str, Any]:
    """JSON-ready figures of :func:`nested_fused_lolo`: accuracy, macro-F1 and ECE of
    the fused posteriors, the ECE and accuracy of the nested-calibrated windows without
    the filter, the median choices and every location's."""
    t = r.confusion()
    ch = list(r.chosen.values())
    return {
        "protocol": "nested leave-one-location-out + Bayes filter (inner GroupKFold over "
        "the training locations)",
        "evidence": r.evidence,
        "accuracy": t.accuracy,
        "macro_f1": t.macro_f1,
        "ece": expected_calibration_error(r.fused, r.y, r.classes),
        "unfused_accuracy": float(np.mean(r.classes[r.proba.argmax(axis=1)] == r.y)),
        "unfused_ece": expected_calibration_error(r.proba, r.y, r.classes),
        "switch_prob_median": float(np.median([v["switch_prob"] for v in ch])),
        "fusion_temperature_median": float(np.median([v["fusion_temperature"] for v in ch])),
        "temperature_median": float(np.median([v["temperature"] for v in ch])),
        "chosen": r.chosen,
        "table": t.to_json(),
    }
