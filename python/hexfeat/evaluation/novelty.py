"""The leave-one-terrain-out test of the novelty score ("unknown terrain").

The score itself, :class:`NoveltyScore`, and its threshold, :func:`grouped_threshold`,
live in :mod:`hexfeat.models.novelty` (re-exported here); see docs/math.md §8.

:func:`leave_one_terrain_out`: for each terrain ``T``, the score is fitted without
``T``; ``T``'s windows are the positives, the known terrains' windows (each scored by a
model fitted without its own run, grouped k-fold) the negatives; the AUROC measures the
separation, and the share of known windows above the threshold (chosen without ``T``
and without the window's run) is what the score costs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.metrics import roc_auc_score
from sklearn.model_selection import GroupKFold

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ShapeError
from hexfeat.evaluation.score_pooling import Pooling, pool_scores
from hexfeat.models.novelty import METHODS, NoveltyScore, grouped_threshold

__all__ = [
    "CANDIDATES",
    "METHODS",
    "POOLING_GRID",
    "NestedNovelty",
    "NoveltyResult",
    "NoveltyScore",
    "PooledNovelty",
    "grouped_threshold",
    "leave_one_terrain_out",
    "make_score",
    "nested_novelty",
    "nested_pooled_novelty",
]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class NoveltyResult:
    """Per left-out terrain: ``auroc`` and the share of known windows ``lost`` (score
    above the threshold); ``mean_auroc`` and ``mean_lost`` over the terrains."""

    auroc: dict[str, float]
    lost: dict[str, float]

    @property
    def mean_auroc(self) -> float:
        return float(np.mean(list(self.auroc.values())))

    @property
    def mean_lost(self) -> float:
        return float(np.mean(list(self.lost.values())))


def leave_one_terrain_out(
    X: Any, y: Any, groups: Any, quantile: float = 0.95, method: str = "loglik", n_splits: int = 5
) -> NoveltyResult:
    """The leave-one-terrain-out test of :class:`NoveltyScore` (module docstring): the
    known windows are scored out of run by ``GroupKFold`` with ``n_splits`` folds over
    the known runs, their threshold chosen inside each fold's training runs. Needs three
    or more terrains."""
    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if ya.shape != (Xa.shape[0],) or ga.shape != (Xa.shape[0],):
        raise ShapeError(f"y, groups: expected shape ({Xa.shape[0]},)")
    terrains = np.unique(ya)
    if len(terrains) < 3:
        raise InputError("y: leave-one-terrain-out needs three or more terrains")
    auroc: dict[str, float] = {}
    lost: dict[str, float] = {}
    for t in terrains.tolist():
        known = ya != t
        Xk, yk, gk = Xa[known], ya[known], ga[known]
        pos = NoveltyScore(method).fit(Xk, yk).score(Xa[~known])
        neg = np.empty(int(known.sum()))
        out = np.empty(int(known.sum()), dtype=bool)
        k = min(n_splits, len(np.unique(gk)))
        for tr, te in GroupKFold(n_splits=k).split(Xk, yk, gk):
            neg[te] = NoveltyScore(method).fit(Xk[tr], yk[tr]).score(Xk[te])
            thr = grouped_threshold(Xk[tr], yk[tr], gk[tr], quantile, n_splits, method)
            out[te] = neg[te] > thr
        labels = np.concatenate([np.ones(pos.size), np.zeros(neg.size)])
        auroc[str(t)] = float(roc_auc_score(labels, np.concatenate([pos, neg])))
        lost[str(t)] = float(out.mean())
    return NoveltyResult(auroc=auroc, lost=lost)


# --- Nested choice of the score -----------------------------------------------------

#: The scores :func:`nested_novelty` chooses among: those of
#: :class:`NoveltyScore` and the classifier's own doubt (``"max_proba"``: ``1 - max p``,
#: ``"entropy"``: ``-Σ p log p``, both of the shipped ``GaussianNB()`` on the raw
#: features) and ``"mahalanobis_class"``: ``min_c`` of the Mahalanobis distance to
#: class ``c`` under its own Ledoit-Wolf covariance (z-scored features). A name with
#: ``"@block"`` is the score on the columns ``blocks["block"]`` only.
CANDIDATES: tuple[str, ...] = (
    "loglik",
    "mahalanobis",
    "knn",
    "max_proba",
    "entropy",
    "mahalanobis_class",
)


class _Doubt:
    """``1 - max p`` or the entropy of ``GaussianNB()``'s probabilities."""

    def __init__(self, method: str) -> None:
        self.method = method

    def fit(self, X: Array, y: Any) -> _Doubt:
        from sklearn.naive_bayes import GaussianNB

        self.gnb_ = GaussianNB().fit(X, y)
        return self

    def score(self, X: Array) -> Array:
        p = self.gnb_.predict_proba(X)
        if self.method == "max_proba":
            return np.asarray(1.0 - p.max(axis=1), dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            h = -np.where(p > 0, p * np.log(p), 0.0).sum(axis=1)
        return np.asarray(h, dtype=np.float64)


class _ClassMahalanobis:
    """``min_c sqrt((z - μ_c)ᵀ Σ_c⁻¹ (z - μ_c))``, ``Σ_c`` Ledoit-Wolf per class."""

    def fit(self, X: Array, y: Any) -> _ClassMahalanobis:
        from sklearn.covariance import LedoitWolf

        self.mean_ = X.mean(axis=0)
        sd = X.std(axis=0)
        self.scale_ = np.where(sd > 0, sd, 1.0)
        Z = (X - self.mean_) / self.scale_
        ya = np.asarray(y)
        self.parts_ = []
        for c in np.unique(ya):
            Zc = Z[ya == c]
            mu = Zc.mean(axis=0)
            cov = LedoitWolf(assume_centered=True).fit(Zc - mu).covariance_
            self.parts_.append((mu, np.linalg.pinv(cov, hermitian=True)))
        return self

    def score(self, X: Array) -> Array:
        Z = (X - self.mean_) / self.scale_
        d2 = np.stack([np.einsum("ij,jk,ik->i", Z - m, P, Z - m) for m, P in self.parts_])
        return np.asarray(np.sqrt(np.maximum(d2.min(axis=0), 0.0)), dtype=np.float64)


class _Columns:
    """A score on some columns of the features."""

    def __init__(self, inner: Any, cols: npt.NDArray[np.intp]) -> None:
        self.inner, self.cols = inner, cols

    def fit(self, X: Array, y: Any) -> _Columns:
        self.inner.fit(X[:, self.cols], y)
        return self

    def score(self, X: Array) -> Array:
        s: Array = self.inner.score(X[:, self.cols])
        return s


def make_score(name: str, blocks: dict[str, Any] | None = None) -> Any:
    """An unfitted score (``fit(X, y)``, ``score(X)``) of name ``name``
    (:data:`CANDIDATES`, optionally ``"@block"`` with the column indices in ``blocks``)."""
    base, _, block = name.partition("@")
    if base in METHODS:
        s: Any = NoveltyScore(base)
    elif base in ("max_proba", "entropy"):
        s = _Doubt(base)
    elif base == "mahalanobis_class":
        s = _ClassMahalanobis()
    else:
        raise InputError(f"candidates: unknown novelty score {name!r} (known: {CANDIDATES})")
    if not block:
        return s
    if blocks is None or block not in blocks:
        raise InputError(f"candidates: {name!r} names block {block!r}, not given in blocks")
    return _Columns(s, np.asarray(blocks[block], dtype=np.intp))


def _out_of_run(
    name: str, blocks: dict[str, Any] | None, X: Array, y: Any, g: Any, n_splits: int
) -> Array:
    out = np.empty(len(X))
    k = min(n_splits, len(np.unique(g)))
    for tr, te in GroupKFold(n_splits=k).split(X, y, g):
        out[te] = make_score(name, blocks).fit(X[tr], y[tr]).score(X[te])
    return out


def _lot_auroc(
    name: str, blocks: dict[str, Any] | None, X: Array, y: Any, g: Any, n_splits: int
) -> dict[str, float]:
    """Leave-one-terrain-out AUROC of score ``name`` by terrain (no threshold)."""
    res: dict[str, float] = {}
    for t in np.unique(y).tolist():
        kn = y != t
        pos = make_score(name, blocks).fit(X[kn], y[kn]).score(X[~kn])
        neg = _out_of_run(name, blocks, X[kn], y[kn], g[kn], n_splits)
        lab = np.concatenate([np.ones(pos.size), np.zeros(neg.size)])
        res[str(t)] = float(roc_auc_score(lab, np.concatenate([pos, neg])))
    return res


@dataclass(frozen=True)
class NestedNovelty(NoveltyResult):
    """Nested leave-one-terrain-out: per left-out terrain its ``auroc`` and the known
    windows ``lost`` (as :class:`NoveltyResult`) for the score ``chosen`` by the inner
    leave-one-terrain-out over the known terrains (``inner_auroc`` by candidate);
    ``flat_auroc`` the (not nested) mean AUROC of every candidate, for comparison."""

    chosen: dict[str, str]
    inner_auroc: dict[str, dict[str, float]]
    flat_auroc: dict[str, float]


def nested_novelty(
    X: Any,
    y: Any,
    groups: Any,
    candidates: tuple[str, ...] = CANDIDATES,
    blocks: dict[str, Any] | None = None,
    quantile: float = 0.95,
    n_splits: int = 5,
) -> NestedNovelty:
    """For each terrain ``T``: the candidate with the best mean AUROC of the
    leave-one-terrain-out over the *other* terrains only (their windows and runs; needs
    four or more terrains) is chosen; then, as :func:`leave_one_terrain_out`, ``T``'s
    windows (scored by the chosen score fitted on the known terrains) against the known
    windows (scored out of run, ``GroupKFold`` over the known runs), and the share of
    known windows above the threshold (the ``quantile`` of out-of-run scores of each
    fold's training runs)."""
    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if ya.shape != (Xa.shape[0],) or ga.shape != (Xa.shape[0],):
        raise ShapeError(f"y, groups: expected shape ({Xa.shape[0]},)")
    terrains = np.unique(ya)
    if len(terrains) < 4:
        raise InputError("y: a nested leave-one-terrain-out needs four or more terrains")
    if not candidates:
        raise InputError("candidates: no novelty score to choose from")
    for c in candidates:
        make_score(c, blocks)  # names checked before any work
    flat = {c: _lot_auroc(c, blocks, Xa, ya, ga, n_splits) for c in candidates}
    chosen: dict[str, str] = {}
    inner: dict[str, dict[str, float]] = {}
    auroc: dict[str, float] = {}
    lost: dict[str, float] = {}
    for t in terrains.tolist():
        kn = ya != t
        Xk, yk, gk = Xa[kn], ya[kn], ga[kn]
        inner[str(t)] = {
            c: float(np.mean(list(_lot_auroc(c, blocks, Xk, yk, gk, n_splits).values())))
            for c in candidates
        }
        best = max(candidates, key=lambda c: inner[str(t)][c])
        chosen[str(t)] = best
        auroc[str(t)] = flat[best][str(t)]
        out = np.empty(int(kn.sum()), dtype=bool)
        k = min(n_splits, len(np.unique(gk)))
        for tr, te in GroupKFold(n_splits=k).split(Xk, yk, gk):
            s_te = make_score(best, blocks).fit(Xk[tr], yk[tr]).score(Xk[te])
            thr = float(
                np.quantile(_out_of_run(best, blocks, Xk[tr], yk[tr], gk[tr], n_splits), quantile)
            )
            out[te] = s_te > thr
        lost[str(t)] = float(out.mean())
    return NestedNovelty(
        chosen=chosen,
        inner_auroc=inner,
        auroc=auroc,
        lost=lost,
        flat_auroc={c: float(np.mean(list(v.values()))) for c, v in flat.items()},
    )


# --- Temporal pooling over the consecutive windows of a run -------------------------

#: The pooling rules :func:`nested_pooled_novelty` chooses among (fixed before any
#: measurement): none (``"none"``, each window alone), the mean over the last 2, 3, 5
#: or 8 windows, the exponential average with ``alpha`` 0.5 or 0.25, and the CUSUM with
#: the reference at the median or the 0.8 quantile of the training scores.
POOLING_GRID: tuple[str, ...] = (
    "none",
    "mean:2",
    "mean:3",
    "mean:5",
    "mean:8",
    "ewma:0.5",
    "ewma:0.25",
    "cusum:0.5",
    "cusum:0.8",
)


def _rule(name: str) -> Pooling | None:
    return None if name == "none" else Pooling.parse(name)


def _oor_raw(X: Array, y: Any, g: Any, method: str, n_splits: int) -> Array:
    out = np.empty(len(X))
    k = min(n_splits, len(np.unique(g)))
    for tr, te in GroupKFold(n_splits=k).split(X, y, g):
        out[te] = NoveltyScore(method).fit(X[tr], y[tr]).score(X[te])
    return out


def _fit_rule(
    rule: Pooling | None, X: Array, y: Any, g: Any, method: str, n_splits: int
) -> Pooling | None:
    """The rule with its reference fitted on the out-of-run scores of ``X`` (cusum)."""
    if rule is None or rule.kind != "cusum":
        return rule
    return rule.fitted(_oor_raw(X, y, g, method, n_splits))


def _pooled_oor(
    rule: Pooling | None, X: Array, y: Any, g: Any, r: Any, o: Array, method: str, n_splits: int
) -> Array:
    """Pooled out-of-run scores: each fold's runs scored, and the rule fitted, without
    them (``GroupKFold`` over ``g``), then pooled per run in the order ``o``."""
    out = np.empty(len(X))
    k = min(n_splits, len(np.unique(g)))
    for tr, te in GroupKFold(n_splits=k).split(X, y, g):
        raw = NoveltyScore(method).fit(X[tr], y[tr]).score(X[te])
        fitted = _fit_rule(rule, X[tr], y[tr], g[tr], method, n_splits)
        out[te] = pool_scores(raw, r[te], o[te], fitted)
    return out


def _pooled_positives(
    rule: Pooling | None,
    X: Array,
    y: Any,
    g: Any,
    r: Any,
    o: Array,
    t: Any,
    method: str,
    n_splits: int,
) -> Array:
    kn = y != t
    raw = NoveltyScore(method).fit(X[kn], y[kn]).score(X[~kn])
    fitted = _fit_rule(rule, X[kn], y[kn], g[kn], method, n_splits)
    return pool_scores(raw, r[~kn], o[~kn], fitted)


def _pooled_lot_auroc(
    rule: Pooling | None, X: Array, y: Any, g: Any, r: Any, o: Array, method: str, n_splits: int
) -> dict[str, float]:
    res: dict[str, float] = {}
    for t in np.unique(y).tolist():
        kn = y != t
        pos = _pooled_positives(rule, X, y, g, r, o, t, method, n_splits)
        neg = _pooled_oor(rule, X[kn], y[kn], g[kn], r[kn], o[kn], method, n_splits)
        lab = np.concatenate([np.ones(pos.size), np.zeros(neg.size)])
        res[str(t)] = float(roc_auc_score(lab, np.concatenate([pos, neg])))
    return res


@dataclass(frozen=True)
class PooledNovelty(NoveltyResult):
    """Nested leave-one-terrain-out of a pooled score (:func:`nested_pooled_novelty`):
    per left-out terrain its window ``auroc`` and known windows ``lost`` (as
    :class:`NoveltyResult`) for the pooling ``chosen`` by the inner leave-one-terrain-out
    (``inner_auroc`` by rule); ``flagged`` the share of the left-out terrain's windows
    above the threshold, ``delay`` per run of it the windows until the first flagged one
    (1 = its first window; None: never flagged); ``flat_auroc`` the (not nested) mean
    AUROC of every rule; ``run_auroc`` the AUROC over whole runs of the run-mean raw score
    (the limit of pooling: one score per run)."""

    chosen: dict[str, str]
    inner_auroc: dict[str, dict[str, float]]
    flat_auroc: dict[str, float]
    flagged: dict[str, float]
    delay: dict[str, dict[str, int | None]]
    run_auroc: dict[str, float]


def nested_pooled_novelty(
    X: Any,
    y: Any,
    groups: Any,
    order: Any = None,
    runs: Any = None,
    poolings: tuple[str, ...] = POOLING_GRID,
    quantile: float = 0.95,
    n_splits: int = 5,
    method: str = "loglik",
) -> PooledNovelty:
    """For each terrain ``T``: the pooling rule of ``poolings`` (names as
    :data:`POOLING_GRID`) with the best mean AUROC of the leave-one-terrain-out among
    the *other* terrains is chosen (needs four or more terrains); then ``T``'s windows
    (scored by the ``method`` score fitted on the known terrains, pooled per run in time
    ``order``, default the row order, within each of ``runs``, default ``groups``: a
    group may hold several runs) against the known windows (scored and pooled out
    of run, ``GroupKFold`` over the known runs); the threshold is the ``quantile`` of the
    pooled out-of-run scores of each fold's training runs (lost) or of all known runs
    (flagged, delay). Every window keeps one (pooled) score, so the windows of a run are
    not independent: the AUROC is one of run segments of up to the pooled length."""
    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    n = Xa.shape[0]
    oa = np.arange(n, dtype=np.float64) if order is None else as_f64("order", order, 1)
    ra = ga if runs is None else np.asarray(runs)
    if ya.shape != (n,) or ga.shape != (n,) or oa.shape != (n,) or ra.shape != (n,):
        raise ShapeError(f"y, groups, order, runs: expected shape ({n},)")
    terrains = np.unique(ya)
    if len(terrains) < 4:
        raise InputError("y: a nested leave-one-terrain-out needs four or more terrains")
    if not poolings:
        raise InputError("poolings: no pooling rule to choose from")
    rules = {p: _rule(p) for p in poolings}  # names checked before any work
    flat = {p: _pooled_lot_auroc(u, Xa, ya, ga, ra, oa, method, n_splits) for p, u in rules.items()}
    chosen: dict[str, str] = {}
    inner: dict[str, dict[str, float]] = {}
    auroc: dict[str, float] = {}
    lost: dict[str, float] = {}
    flagged: dict[str, float] = {}
    delay: dict[str, dict[str, int | None]] = {}
    run_auroc: dict[str, float] = {}
    for t in terrains.tolist():
        kn = ya != t
        Xk, yk, gk, rk, ok = Xa[kn], ya[kn], ga[kn], ra[kn], oa[kn]
        inner[str(t)] = {
            p: float(
                np.mean(list(_pooled_lot_auroc(u, Xk, yk, gk, rk, ok, method, n_splits).values()))
            )
            for p, u in rules.items()
        }
        best = max(poolings, key=lambda p: inner[str(t)][p])
        rule = rules[best]
        chosen[str(t)] = best
        auroc[str(t)] = flat[best][str(t)]
        out = np.empty(int(kn.sum()), dtype=bool)
        k = min(n_splits, len(np.unique(gk)))
        for tr, te in GroupKFold(n_splits=k).split(Xk, yk, gk):
            raw = NoveltyScore(method).fit(Xk[tr], yk[tr]).score(Xk[te])
            fitted = _fit_rule(rule, Xk[tr], yk[tr], gk[tr], method, n_splits)
            s_te = pool_scores(raw, rk[te], ok[te], fitted)
            neg_tr = _pooled_oor(rule, Xk[tr], yk[tr], gk[tr], rk[tr], ok[tr], method, n_splits)
            thr = float(np.quantile(neg_tr, quantile))
            out[te] = s_te > thr
        lost[str(t)] = float(out.mean())
        # flagged and delay: the threshold of all known runs, as a model file would carry
        neg_all = _pooled_oor(rule, Xk, yk, gk, rk, ok, method, n_splits)
        thr_all = float(np.quantile(neg_all, quantile))
        pos = _pooled_positives(rule, Xa, ya, ga, ra, oa, t, method, n_splits)
        gp, op = ra[~kn], oa[~kn]
        flagged[str(t)] = float((pos > thr_all).mean())
        delay[str(t)] = {}
        for run in dict.fromkeys(gp.tolist()):
            idx = np.flatnonzero(gp == run)
            hit = np.flatnonzero(pos[idx[np.argsort(op[idx], kind="stable")]] > thr_all)
            delay[str(t)][str(run)] = int(hit[0]) + 1 if hit.size else None
        # one score per run: the run-mean of the raw scores (positives fitted without T,
        # known runs out of run)
        raw_pos = NoveltyScore(method).fit(Xk, yk).score(Xa[~kn])
        raw_neg = _oor_raw(Xk, yk, gk, method, n_splits)
        rp = [raw_pos[gp == r].mean() for r in dict.fromkeys(gp.tolist())]
        rn = [raw_neg[rk == r].mean() for r in dict.fromkeys(rk.tolist())]
        lab = np.concatenate([np.ones(len(rp)), np.zeros(len(rn))])
        run_auroc[str(t)] = float(roc_auc_score(lab, np.concatenate([rp, rn])))
    return PooledNovelty(
        auroc=auroc,
        lost=lost,
        chosen=chosen,
        inner_auroc=inner,
        flat_auroc={p: float(np.mean(list(v.values()))) for p, v in flat.items()},
        flagged=flagged,
        delay=delay,
        run_auroc=run_auroc,
    )
