"""Model selection by nested grouped cross-validation, with temporal fusion and calibration.

The outer loop leaves one run out (``LeaveOneGroupOut`` over the groups); inside it,
everything is chosen on the training runs only, by ``GroupKFold`` over them (the inner
folds never split a run):

1. the hyper-parameters of the model family (:data:`FAMILIES`), by inner window accuracy;
2. for a family with probabilities, the temperature ``T`` that minimises the inner
   log-loss of ``p ** (1/T)`` (temperature scaling), and the switching probability and
   temperature of the Bayes filter (:func:`hexfeat.evaluation.fusion.bayes_filter`) by
   inner fused accuracy (``switch_prob = 1`` is no fusion and wins ties).

The figures of :func:`nested_by_run` are therefore nested: no choice saw the run it is
tested on.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, clone
from sklearn.calibration import CalibratedClassifierCV
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ShapeError
from hexfeat.evaluation.folds import cross_validate_predictions, cv_splits
from hexfeat.evaluation.fusion import PROB_FLOOR, bayes_filter

__all__ = [
    "FAMILIES",
    "FUSION_GRID",
    "RUST_PREDICTOR",
    "TEMPERATURES",
    "Family",
    "NestedResult",
    "nested_by_run",
    "temper",
]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Family:
    """A model family: ``make(params, n_features)`` a fresh estimator, ``grid`` the
    candidate parameters, ``proba`` whether it gives probabilities."""

    make: Callable[[dict[str, float], int], BaseEstimator]
    grid: list[dict[str, float]]
    proba: bool


def _grid(**axes: list[float]) -> list[dict[str, float]]:
    keys = list(axes)
    return [dict(zip(keys, v, strict=True)) for v in itertools.product(*axes.values())]


def _gnb(p: dict[str, float], f: int) -> BaseEstimator:
    return make_pipeline(StandardScaler(), GaussianNB(var_smoothing=p["var_smoothing"]))


def _rbf(p: dict[str, float], f: int) -> BaseEstimator:
    return make_pipeline(StandardScaler(), SVC(C=p["C"], gamma=p["gamma_x_f"] / f))


def _linear(p: dict[str, float], f: int) -> BaseEstimator:
    return make_pipeline(StandardScaler(), SVC(kernel="linear", C=p["C"]))


def _logreg(p: dict[str, float], f: int) -> BaseEstimator:
    return make_pipeline(StandardScaler(), LogisticRegression(C=p["C"], max_iter=2000))


def _hgb(p: dict[str, float], f: int) -> BaseEstimator:
    from sklearn.ensemble import HistGradientBoostingClassifier

    return HistGradientBoostingClassifier(
        max_iter=int(p["max_iter"]),
        learning_rate=p["learning_rate"],
        max_leaf_nodes=int(p["max_leaf_nodes"]),
        l2_regularization=1.0,
        early_stopping=False,
        random_state=0,
    )


#: The families and their grids. ``gamma_x_f`` is ``gamma`` times the number of features.
FAMILIES: dict[str, Family] = {
    "gnb": Family(_gnb, _grid(var_smoothing=[1e-9, 1e-3, 1e-1]), proba=True),
    "svm_rbf": Family(_rbf, _grid(C=[0.3, 1.0, 3.0], gamma_x_f=[0.3, 1.0]), proba=False),
    "svm_linear": Family(_linear, _grid(C=[0.01, 0.1, 1.0]), proba=False),
    "logreg": Family(_logreg, _grid(C=[0.01, 0.1, 1.0]), proba=True),
    "hgb": Family(
        _hgb,
        _grid(max_iter=[50.0], learning_rate=[0.1], max_leaf_nodes=[4.0, 8.0]),
        proba=True,
    ),
}

#: Whether a family's fitted model exports to a Rust predictor (every one does:
#: logistic regression as :class:`hexfeat.LogisticClassifier`, gradient-boosted trees
#: as :class:`hexfeat.GradientBoostedTrees`).
RUST_PREDICTOR: dict[str, bool] = {
    "gnb": True,
    "svm_rbf": True,
    "svm_linear": True,
    "logreg": True,
    "hgb": True,
}

#: Candidate temperatures (temperature scaling and the filter's likelihood).
TEMPERATURES: tuple[float, ...] = (1.0, 2.0, 5.0, 10.0, 30.0, 100.0)
#: Candidate (switch_prob, temperature) of the Bayes filter; ``switch_prob = 1`` is no
#: fusion.
FUSION_GRID: tuple[tuple[float, float], ...] = tuple(
    (s, t) for s in (1.0, 0.3, 0.1, 0.03, 0.01) for t in (1.0, 3.0, 10.0)
)


def temper(proba: Any, temperature: float) -> Array:
    """``p ** (1/T)`` normalised per row (temperature scaling of probabilities)."""
    p = np.maximum(as_f64("proba", proba, 2), PROB_FLOOR) ** (1.0 / temperature)
    return np.asarray(p / p.sum(axis=1, keepdims=True), dtype=np.float64)


def _log_loss(proba: Array, yi: npt.NDArray[np.int64]) -> float:
    return float(-np.mean(np.log(np.maximum(proba[np.arange(yi.size), yi], PROB_FLOOR))))


@dataclass
class NestedResult:
    """Nested leave-one-run-out predictions of one family, rows as the input windows.

    ``pred``: labels; ``proba`` ``(n, K)`` (columns ``classes``) and ``proba_tempered``
    (temperature scaling chosen inside), ``pred_fused`` / ``proba_fused`` (Bayes filter
    chosen inside) for a family with probabilities, else ``None``; ``chosen``: per
    outer fold (test run) the parameters, temperature and filter chosen.
    """

    family: str
    classes: npt.NDArray[np.str_]
    pred: npt.NDArray[np.str_]
    proba: Array | None = None
    proba_tempered: Array | None = None
    proba_calibrated: Array | None = None
    pred_fused: npt.NDArray[np.str_] | None = None
    proba_fused: Array | None = None
    chosen: dict[str, dict[str, Any]] = field(default_factory=dict)


def _inner(
    fam: Family,
    params: dict[str, float],
    X: Array,
    y: npt.NDArray[np.str_],
    splits: list[tuple[Any, Any]],
    classes: npt.NDArray[np.str_],
) -> tuple[npt.NDArray[np.str_], Array | None]:
    cv = cross_validate_predictions(
        fam.make(params, X.shape[1]), X, y, splits=splits, proba=fam.proba, classes=classes
    )
    pred = cv.predictions().astype(classes.dtype)
    return pred, cv.probabilities() if fam.proba else None


def window_labels(
    n: int, y: Any, groups: Any, order: Any
) -> tuple[npt.NDArray[np.str_], npt.NDArray[np.str_], Array]:
    """``(y, groups, order)`` of ``n`` windows as terrain strings, run strings and a
    float time order, each of shape ``(n,)`` (a ``ShapeError`` naming them else)."""
    ya = np.asarray(y).astype(np.str_)
    ga = np.asarray(groups).astype(np.str_)
    oa = as_f64("order", order, 1)
    if ya.shape != (n,) or ga.shape != (n,) or oa.shape != (n,):
        raise ShapeError(f"y, groups, order: expected shape ({n},) (one per window)")
    return ya, ga, oa


def nested_by_run(
    X: Any,
    y: Any,
    groups: Any,
    order: Any,
    family: str,
    inner_splits: int = 5,
    calibrate: bool = False,
) -> NestedResult:
    """Nested leave-one-run-out of ``family`` (a key of :data:`FAMILIES`) on features
    ``X`` ``(n, f)``, labels ``y``, runs ``groups`` and time ``order`` within a run.
    ``X`` may also be a dict of candidate feature matrices ``{name: (n, f_name)}`` of
    the same windows: the inner folds then choose the feature set with the parameters
    (``chosen[run]["features"]``). ``calibrate``: also the probabilities of
    ``CalibratedClassifierCV`` (sigmoid) with the inner grouped folds
    (``proba_calibrated``)."""
    if family not in FAMILIES:
        raise InputError(f"family: unknown model family {family!r} (known: {', '.join(FAMILIES)})")
    fam = FAMILIES[family]
    if isinstance(X, dict):
        if not X:
            raise InputError("X: no candidate feature set")
        cands = {str(k): as_f64(f"X[{k!r}]", v, 2) for k, v in X.items()}
    else:
        cands = {"X": as_f64("X", X, 2)}
    sizes = {v.shape[0] for v in cands.values()}
    if len(sizes) != 1:
        raise ShapeError(f"X: the candidate feature sets have different row counts {sorted(sizes)}")
    Xa = next(iter(cands.values()))
    n = Xa.shape[0]
    ya, ga, oa = window_labels(n, y, groups, order)
    runs = np.unique(ga)
    if len(runs) < 3:
        raise InputError("groups: nested leave-one-run-out needs three or more runs")
    classes = np.unique(ya)
    res = NestedResult(family=family, classes=classes, pred=np.empty(n, dtype=classes.dtype))
    if fam.proba:
        res.proba = np.zeros((n, len(classes)))
        res.proba_tempered = np.zeros((n, len(classes)))
        res.proba_fused = np.zeros((n, len(classes)))
        res.pred_fused = np.empty(n, dtype=classes.dtype)
        if calibrate:
            res.proba_calibrated = np.zeros((n, len(classes)))
    for tr, te in cv_splits(ya, scheme="logo", groups=ga):
        yt, gt, ot = ya[tr], ga[tr], oa[tr]
        k = min(inner_splits, len(np.unique(gt)))
        splits = cv_splits(yt, scheme="group", groups=gt, k=k)
        best: tuple[float, str, int] = (-1.0, "", 0)
        inner_proba: dict[tuple[str, int], Array | None] = {}
        for name, Xc in cands.items():
            for j, params in enumerate(fam.grid):
                p_in, pr_in = _inner(fam, params, Xc[tr], yt, splits, classes)
                inner_proba[(name, j)] = pr_in
                acc = float(np.mean(p_in == yt))
                if acc > best[0]:
                    best = (acc, name, j)
        Xs = cands[best[1]]
        Xt = Xs[tr]
        params = fam.grid[best[2]]
        est = fam.make(params, Xs.shape[1]).fit(Xt, yt)
        run = str(ga[te][0])
        res.pred[te] = est.predict(Xs[te])
        chosen: dict[str, Any] = {"params": params, "inner_accuracy": best[0]}
        if len(cands) > 1:
            chosen["features"] = best[1]
        pin = inner_proba[(best[1], best[2])]
        if fam.proba and pin is not None:
            assert res.proba is not None and res.proba_tempered is not None
            assert res.proba_fused is not None and res.pred_fused is not None
            cols = np.searchsorted(classes, est.classes_)
            pt = np.zeros((te.size, len(classes)))
            pt[:, cols] = est.predict_proba(Xs[te])
            res.proba[te] = pt
            yi = np.searchsorted(classes, yt)
            temp = min(TEMPERATURES, key=lambda T: _log_loss(temper(pin, T), yi))
            res.proba_tempered[te] = temper(pt, temp)
            fuse_acc = {
                (s, T): float(
                    np.mean(classes[bayes_filter(pin, gt, ot, s, T).argmax(axis=1)] == yt)
                )
                for s, T in FUSION_GRID
            }
            s_best, t_best = max(FUSION_GRID, key=lambda c: fuse_acc[c])
            fused = bayes_filter(pt, ga[te], oa[te], s_best, t_best)
            res.proba_fused[te] = fused
            res.pred_fused[te] = classes[fused.argmax(axis=1)]
            chosen.update(
                temperature=temp,
                switch_prob=s_best,
                fusion_temperature=t_best,
                inner_fused_accuracy=fuse_acc[(s_best, t_best)],
            )
            if calibrate and res.proba_calibrated is not None:
                cal = CalibratedClassifierCV(
                    fam.make(params, Xs.shape[1]), method="sigmoid", cv=splits
                ).fit(Xt, yt)
                pc = np.zeros((te.size, len(classes)))
                pc[:, np.searchsorted(classes, cal.classes_)] = cal.predict_proba(Xs[te])
                res.proba_calibrated[te] = pc
        res.chosen[run] = chosen
    return res


def fit_chosen(family: str, params: dict[str, float], X: Any, y: Any) -> BaseEstimator:
    """A fresh estimator of ``family`` with ``params`` fitted on ``X``, ``y``."""
    fam = FAMILIES[family]
    Xa = as_f64("X", X, 2)
    return clone(fam.make(params, Xa.shape[1])).fit(Xa, np.asarray(y))
