"""A novelty score per window ("unknown terrain"), fitted on training data only.

:class:`NoveltyScore` (docs/math.md §8): features z-scored with the training
mean and standard deviation; with the default ``"loglik"`` method, a Gaussian naive
Bayes over the known classes on the z-scored features (``var_smoothing=1e-3``) and the
score ``-max_c log p(z, c)``; ``"mahalanobis"``: one mean ``μ_c`` per known class, one
covariance ``Σ`` pooled over the classes and shrunk by Ledoit-Wolf, the score
``min_c sqrt((z - μ_c)ᵀ Σ⁻¹ (z - μ_c))``; ``"knn"``: the mean distance to the 5 nearest
training windows. :func:`grouped_threshold` chooses the threshold on training data
only: the ``quantile`` of the scores of training windows scored by models fitted
without their own run (grouped CV), so that about ``1 - quantile`` of the windows of a
new run of a known terrain are lost. The ``"loglik"`` score travels in a model file
(:meth:`NoveltyScore.payload`) and runs in Rust.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.covariance import LedoitWolf
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import NearestNeighbors

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, InputError, ModelError, ShapeError

__all__ = ["METHODS", "NoveltyScore", "grouped_threshold"]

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


def novelty_payload(score: NoveltyScore, threshold: float) -> dict[str, Any]:
    """The ``novelty`` object of a model file (``docs/model-format.md``) of a fitted
    ``"loglik"`` :class:`NoveltyScore` and its ``threshold``."""
    if score.method != "loglik":
        raise ModelError(
            f"novelty: only the 'loglik' score runs in Rust and travels in a model file, "
            f"not {score.method!r}"
        )
    if not hasattr(score, "gnb_"):
        raise ModelError("novelty: the NoveltyScore is not fitted (call fit first)")
    return {
        "method": "loglik",
        "mean": score.mean_.tolist(),
        "scale": score.scale_.tolist(),
        "theta": score.gnb_.theta_.tolist(),
        "var": score.gnb_.var_.tolist(),
        "class_prior": score.gnb_.class_prior_.tolist(),
        "threshold": float(threshold),
    }
