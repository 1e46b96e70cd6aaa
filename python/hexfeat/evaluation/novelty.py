"""A novelty score per window ("unknown terrain") and its leave-one-terrain-out test.

:class:`NoveltyScore` (docs/math.md §8): features z-scored with the training
mean and standard deviation, one mean ``μ_c`` per known class, one covariance ``Σ``
pooled over the classes and shrunk by Ledoit-Wolf; the score of a window ``z`` is its
distance to the nearest class, ``min_c sqrt((z - μ_c)ᵀ Σ⁻¹ (z - μ_c))``. The threshold is
chosen on training data only: the ``quantile`` (default 0.95) of the scores of training
windows scored by models fitted without their own run (grouped CV), so that about
``1 - quantile`` of the windows of a new run of a known terrain are lost.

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
from sklearn.covariance import LedoitWolf
from sklearn.metrics import roc_auc_score
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import NearestNeighbors

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, InputError, ShapeError

__all__ = ["METHODS", "NoveltyResult", "NoveltyScore", "grouped_threshold", "leave_one_terrain_out"]

Array = npt.NDArray[np.float64]


METHODS: tuple[str, ...] = ("loglik", "mahalanobis", "knn")


class NoveltyScore:
    """How far a window is from the known classes in the z-scored feature space."""

    def __init__(self, method: str = "loglik") -> None:
        if method not in METHODS:
            raise ConfigError(f"method: unknown novelty score {method!r} (known: {METHODS})")
        self.method = method

    def fit(self, X: Any, y: Any) -> NoveltyScore:
        """Fit on training features ``X`` ``(n, f)`` and labels ``y`` ``(n,)``."""
        Xa = as_f64("X", X, 2)
        ya = np.asarray(y)
        if ya.shape != (Xa.shape[0],):
            raise ShapeError(f"y: expected shape ({Xa.shape[0]},), got {ya.shape}")
        if Xa.shape[0] < 2:
            raise InputError("X: at least two training windows are needed")
        self.mean_ = Xa.mean(axis=0)
        sd = Xa.std(axis=0)
        self.scale_ = np.where(sd > 0, sd, 1.0)
        Z = (Xa - self.mean_) / self.scale_
        self.classes_ = np.unique(ya)
        if self.method == "loglik":
            self.gnb_ = GaussianNB(var_smoothing=1e-3).fit(Z, ya)
            return self
        if self.method == "knn":
            self.nn_ = NearestNeighbors(n_neighbors=min(5, Z.shape[0])).fit(Z)
            return self
        self.centers_ = np.stack([Z[ya == c].mean(axis=0) for c in self.classes_])
        resid = Z - self.centers_[np.searchsorted(self.classes_, ya)]
        cov = LedoitWolf(assume_centered=True).fit(resid).covariance_
        self.precision_ = np.linalg.pinv(cov, hermitian=True)
        return self

    def score(self, X: Any) -> Array:
        """The novelty score ``(n,)`` of ``X`` ``(n, f)``: larger is stranger."""
        Z = (as_f64("X", X, 2) - self.mean_) / self.scale_
        if self.method == "loglik":
            jll = self.gnb_.predict_joint_log_proba(Z)
            return np.asarray(-jll.max(axis=1), dtype=np.float64)
        if self.method == "knn":
            return np.asarray(self.nn_.kneighbors(Z)[0].mean(axis=1), dtype=np.float64)
        d2 = np.stack(
            [np.einsum("ij,jk,ik->i", Z - c, self.precision_, Z - c) for c in self.centers_]
        )
        return np.asarray(np.sqrt(np.maximum(d2.min(axis=0), 0.0)), dtype=np.float64)


def grouped_threshold(
    X: Any, y: Any, groups: Any, quantile: float = 0.95, n_splits: int = 5, method: str = "loglik"
) -> float:
    """The novelty threshold from training data only: the ``quantile`` of the scores of
    the training windows, each scored by a :class:`NoveltyScore` fitted without
    its group (``GroupKFold`` with ``min(n_splits, n_groups)`` folds)."""
    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if not 0.0 < quantile < 1.0:
        raise ConfigError(f"quantile: expected a number in (0, 1), got {quantile!r}")
    k = min(n_splits, len(np.unique(ga)))
    if k < 2:
        raise InputError("groups: a grouped threshold needs two or more runs")
    s = np.empty(len(ya))
    for tr, te in GroupKFold(n_splits=k).split(Xa, ya, ga):
        s[te] = NoveltyScore(method).fit(Xa[tr], ya[tr]).score(Xa[te])
    return float(np.quantile(s, quantile))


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
