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
from hexfeat.models.novelty import METHODS, NoveltyScore, grouped_threshold

__all__ = ["METHODS", "NoveltyResult", "NoveltyScore", "grouped_threshold", "leave_one_terrain_out"]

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
