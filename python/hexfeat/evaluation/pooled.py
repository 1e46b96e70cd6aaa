"""Nested leave-one-run-out of the naive Bayes + logistic regression pool
(:class:`hexfeat.models.pooled.PooledNaiveBayes`), with candidate training pools.

The windows judged are ``X`` (one row per window, runs ``groups``); the model of a fold
may be trained on another set of windows of the same training runs, a **training pool**
(e.g. windows cut with a smaller hop: more, overlapping training windows; the test
windows stay as they are). In each outer fold (one run left out), by ``GroupKFold``
over the training runs only, on the judged windows of the inner held-out runs:

1. per pool, the naive Bayes' ``var_smoothing`` by its own inner accuracy, the logistic
   regression's ``C`` by its own, then the pool weight ``w`` by the inner accuracy of
   ``w · log p_NB + (1 − w) · log p_LR``;
2. the training pool by that inner accuracy (the first given wins ties);
3. the Bayes filter (:func:`hexfeat.evaluation.fusion.bayes_filter`, the grid of
   :data:`hexfeat.evaluation.grouped.FUSION_GRID`) by inner fused accuracy.

The outer model is a :class:`~hexfeat.models.pooled.PooledNaiveBayes` with the chosen
settings fitted on the chosen pool's windows of the training runs: the model that
exports to Rust. No choice sees the run it is tested on (docs/any-sensor.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.preprocessing import StandardScaler

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ShapeError
from hexfeat.evaluation.folds import cv_splits
from hexfeat.evaluation.fusion import bayes_filter
from hexfeat.evaluation.grouped import FUSION_GRID, window_labels
from hexfeat.models.pooled import PooledNaiveBayes, check_weight

__all__ = [
    "POOL_C",
    "POOL_VAR_SMOOTHING",
    "POOL_WEIGHTS",
    "PoolResult",
    "fit_pool",
    "nested_pool_by_run",
]

Array = npt.NDArray[np.float64]
Pool = tuple[Array, npt.NDArray[np.str_], npt.NDArray[np.str_]]

#: The candidate settings (fixed before any outer result was seen).
POOL_VAR_SMOOTHING: tuple[float, ...] = (1e-9, 1e-3, 1e-1)
POOL_C: tuple[float, ...] = (0.01, 0.1, 1.0)
POOL_WEIGHTS: tuple[float, ...] = (0.01, 0.03, 0.1, 0.3, 1.0)


@dataclass
class PoolResult:
    """Nested leave-one-run-out predictions, rows as the judged windows: ``pred`` and
    ``proba`` (columns ``classes``) of the pool, ``pred_fused`` / ``proba_fused`` after
    the Bayes filter; ``chosen``: per test run the pool, ``var_smoothing``, ``C``,
    ``weight``, inner accuracy and filter chosen."""

    classes: npt.NDArray[np.str_]
    pred: npt.NDArray[np.str_]
    proba: Array
    pred_fused: npt.NDArray[np.str_]
    proba_fused: Array
    chosen: dict[str, dict[str, Any]] = field(default_factory=dict)


def _log_proba(est: Any, Z: Array, classes: npt.NDArray[np.str_]) -> Array:
    out = np.full((Z.shape[0], classes.size), -np.inf)
    out[:, np.searchsorted(classes, est.classes_)] = est.predict_log_proba(Z)
    return out


def _member_log_probas(
    pool: Pool,
    runs: npt.NDArray[np.str_],
    Xv: Array,
    classes: npt.NDArray[np.str_],
    C_grid: Any,
    vs_grid: Any,
) -> tuple[list[Array], list[Array]]:
    """Log-probabilities of ``Xv`` by each naive Bayes and each logistic regression
    fitted on the pool's windows of ``runs`` (one scaler for both, as the pool)."""
    Xp, yp, gp = pool
    rows = np.isin(gp, runs)
    sc = StandardScaler().fit(Xp[rows])
    Zt, Zv = sc.transform(Xp[rows]), sc.transform(Xv)
    nb = [_log_proba(GaussianNB(var_smoothing=v).fit(Zt, yp[rows]), Zv, classes) for v in vs_grid]
    lr = [
        _log_proba(LogisticRegression(C=c, max_iter=2000).fit(Zt, yp[rows]), Zv, classes)
        for c in C_grid
    ]
    return nb, lr


def _mix(w: float, nb: Array, lr: Array) -> Array:
    """``w · nb + (1 − w) · lr`` of log-probabilities (``nb`` alone at ``w = 1``, so
    that a class absent from the inner training rows stays at ``−inf``, not NaN)."""
    if w == 1.0:
        return nb
    return w * nb + (1.0 - w) * lr


def _checked_pool(name: str, pool: Any, n_features: int, runs: set[str]) -> Pool:
    if not isinstance(pool, tuple) or len(pool) != 3:
        raise InputError(f"train[{name!r}]: expected a tuple (X, y, groups)")
    Xp = as_f64(f"train[{name!r}] X", pool[0], 2)
    yp = np.asarray(pool[1]).astype(np.str_)
    gp = np.asarray(pool[2]).astype(np.str_)
    if Xp.shape[1] != n_features:
        raise ShapeError(
            f"train[{name!r}]: {Xp.shape[1]} features, the judged windows have {n_features}"
        )
    if yp.shape != (Xp.shape[0],) or gp.shape != (Xp.shape[0],):
        raise ShapeError(f"train[{name!r}]: y, groups: expected shape ({Xp.shape[0]},)")
    missing = sorted(runs - set(gp.tolist()))
    if missing:
        raise InputError(f"train[{name!r}]: no window of the runs {missing}")
    return Xp, yp, gp


@dataclass
class _Setup:
    X: Array
    y: npt.NDArray[np.str_]
    groups: npt.NDArray[np.str_]
    order: Array
    pools: dict[str, Pool]
    classes: npt.NDArray[np.str_]
    vs_grid: tuple[float, ...]
    C_grid: tuple[float, ...]
    w_grid: tuple[float, ...]
    inner_splits: int


def _setup(
    X: Any,
    y: Any,
    groups: Any,
    order: Any,
    train: Mapping[str, tuple[Any, Any, Any]] | None,
    var_smoothing: Any,
    C: Any,
    weights: Any,
    inner_splits: int,
    min_runs: int,
) -> _Setup:
    Xa = as_f64("X", X, 2)
    ya, ga, oa = window_labels(Xa.shape[0], y, groups, order)
    runs = np.unique(ga)
    if runs.size < min_runs:
        what = "nested leave-one-run-out" if min_runs > 2 else "grouped cross-validation"
        raise InputError(f"groups: {what} needs {min_runs} or more runs")
    for arg, grid in (("var_smoothing", var_smoothing), ("C", C), ("weights", weights)):
        if len(tuple(grid)) == 0:
            raise InputError(f"{arg}: no candidate")
    w_grid = tuple(check_weight(w) for w in weights)
    pools = {"windows": (Xa, ya, ga)} if train is None else dict(train)
    if not pools:
        raise InputError("train: no training pool")
    checked = {k: _checked_pool(k, v, Xa.shape[1], set(runs.tolist())) for k, v in pools.items()}
    return _Setup(
        Xa,
        ya,
        ga,
        oa,
        checked,
        np.unique(ya),
        tuple(var_smoothing),
        tuple(C),
        w_grid,
        inner_splits,
    )


def _choose_and_fit(
    st: _Setup, tr: npt.NDArray[np.intp]
) -> tuple[PooledNaiveBayes, dict[str, Any]]:
    """The choices by ``GroupKFold`` over the runs of the judged windows ``tr`` and the
    pool fitted on the chosen training pool's windows of those runs."""
    classes = st.classes
    yt, gt = st.y[tr], st.groups[tr]
    yi = np.searchsorted(classes, yt)
    k = min(st.inner_splits, len(np.unique(gt)))
    splits = cv_splits(yt, scheme="group", groups=gt, k=k)
    best: tuple[float, str, int, int, float, Array] | None = None
    for name, pool in st.pools.items():
        nb_in = [np.zeros((tr.size, classes.size)) for _ in st.vs_grid]
        lr_in = [np.zeros((tr.size, classes.size)) for _ in st.C_grid]
        for itr, ite in splits:
            nb, lr = _member_log_probas(
                pool, np.unique(gt[itr]), st.X[tr][ite], classes, st.C_grid, st.vs_grid
            )
            for a, b in zip(nb_in, nb, strict=True):
                a[ite] = b
            for a, b in zip(lr_in, lr, strict=True):
                a[ite] = b
        i = int(np.argmax([np.mean(p.argmax(1) == yi) for p in nb_in]))
        j = int(np.argmax([np.mean(p.argmax(1) == yi) for p in lr_in]))
        accs = [np.mean(_mix(w, nb_in[i], lr_in[j]).argmax(1) == yi) for w in st.w_grid]
        m = int(np.argmax(accs))
        if best is None or accs[m] > best[0]:
            w = st.w_grid[m]
            best = (float(accs[m]), name, i, j, w, _mix(w, nb_in[i], lr_in[j]))
    assert best is not None
    acc, name, i, j, w, lp_in = best
    Xp, yp, gp = st.pools[name]
    rows = np.isin(gp, np.unique(gt))
    est = PooledNaiveBayes(weight=w, var_smoothing=st.vs_grid[i], C=st.C_grid[j])
    est.fit(Xp[rows], yp[rows])
    p_in = np.exp(lp_in - lp_in.max(axis=1, keepdims=True))
    p_in /= p_in.sum(axis=1, keepdims=True)
    fuse_acc = {
        c: float(np.mean(bayes_filter(p_in, gt, st.order[tr], *c).argmax(axis=1) == yi))
        for c in FUSION_GRID
    }
    s_best, t_best = max(FUSION_GRID, key=lambda c: fuse_acc[c])
    return est, {
        "pool": name,
        "var_smoothing": st.vs_grid[i],
        "C": st.C_grid[j],
        "weight": w,
        "inner_accuracy": acc,
        "switch_prob": s_best,
        "fusion_temperature": t_best,
        "inner_fused_accuracy": fuse_acc[(s_best, t_best)],
    }


def fit_pool(
    X: Any,
    y: Any,
    groups: Any,
    order: Any,
    train: Mapping[str, tuple[Any, Any, Any]] | None = None,
    *,
    var_smoothing: Any = POOL_VAR_SMOOTHING,
    C: Any = POOL_C,
    weights: Any = POOL_WEIGHTS,
    inner_splits: int = 5,
) -> tuple[PooledNaiveBayes, dict[str, Any]]:
    """The pool chosen by grouped cross-validation over all the given runs (one outer
    fold of :func:`nested_pool_by_run` with every run in training) and fitted on the
    chosen training pool's windows: ``(estimator, chosen)``, ``chosen`` as
    :attr:`PoolResult.chosen`'s entries (with the Bayes filter chosen for the stream).
    ``export_sklearn(estimator, ...)`` is its Rust model. Arguments as
    :func:`nested_pool_by_run`; needs two or more runs."""
    st = _setup(X, y, groups, order, train, var_smoothing, C, weights, inner_splits, 2)
    return _choose_and_fit(st, np.arange(st.X.shape[0]))


def nested_pool_by_run(
    X: Any,
    y: Any,
    groups: Any,
    order: Any,
    train: Mapping[str, tuple[Any, Any, Any]] | None = None,
    *,
    var_smoothing: Any = POOL_VAR_SMOOTHING,
    C: Any = POOL_C,
    weights: Any = POOL_WEIGHTS,
    inner_splits: int = 5,
) -> PoolResult:
    """Nested leave-one-run-out of the naive Bayes + logistic regression pool (module
    docstring) on the judged windows ``X`` ``(n, f)``, labels ``y``, runs ``groups``,
    time ``order`` within a run. ``train``: candidate training pools ``{name: (X_pool,
    y_pool, groups_pool)}`` of the same runs and features (default: the judged windows
    themselves, ``{"windows": (X, y, groups)}``); ``var_smoothing``, ``C``, ``weights``:
    the candidates; ``inner_splits``: the inner ``GroupKFold``'s folds."""
    st = _setup(X, y, groups, order, train, var_smoothing, C, weights, inner_splits, 3)
    classes, n = st.classes, st.X.shape[0]
    res = PoolResult(
        classes=classes,
        pred=np.empty(n, dtype=classes.dtype),
        proba=np.zeros((n, classes.size)),
        pred_fused=np.empty(n, dtype=classes.dtype),
        proba_fused=np.zeros((n, classes.size)),
    )
    for tr, te in cv_splits(st.y, scheme="logo", groups=st.groups):
        est, chosen = _choose_and_fit(st, tr)
        pt = np.zeros((te.size, classes.size))
        pt[:, np.searchsorted(classes, est.classes_)] = est.predict_proba(st.X[te])
        res.proba[te] = pt
        res.pred[te] = classes[pt.argmax(axis=1)]
        fused = bayes_filter(
            pt, st.groups[te], st.order[te], chosen["switch_prob"], chosen["fusion_temperature"]
        )
        res.proba_fused[te] = fused
        res.pred_fused[te] = classes[fused.argmax(axis=1)]
        res.chosen[str(st.groups[te][0])] = chosen
    return res
