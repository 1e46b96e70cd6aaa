"""Calibration of predicted probabilities: expected calibration error and reliability.

The confidence of a window is its largest class probability, the prediction that
class. With the windows split into ``n_bins`` equal-width confidence bins
``((b - 1)/B, b/B]`` (the first bin also holds 0), the expected calibration error is
(docs/math.md §7)::

    ECE = Σ_b (n_b / n) |acc_b - conf_b|

``acc_b`` the share of the bin's windows predicted right and ``conf_b`` their mean
confidence (Guo et al. 2017, "On calibration of modern neural networks").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, ShapeError

__all__ = ["Reliability", "expected_calibration_error", "reliability"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Reliability:
    """Per confidence bin: ``edges`` ``(B + 1,)``, window ``count`` ``(B,)``, mean
    ``confidence`` and ``accuracy`` ``(B,)`` (NaN in an empty bin), and the ``ece``."""

    edges: Array
    count: npt.NDArray[np.int64]
    confidence: Array
    accuracy: Array
    ece: float


def reliability(proba: Any, y_true: Any, classes: Any, n_bins: int = 10) -> Reliability:
    """The reliability table of probabilities ``proba`` ``(n, K)`` (columns in the order
    of ``classes``) against the true labels ``y_true`` ``(n,)``."""
    p = as_f64("proba", proba, 2)
    y = np.asarray(y_true)
    cl = np.asarray(classes)
    if y.shape != (p.shape[0],):
        raise ShapeError(f"y_true: expected shape ({p.shape[0]},), got {y.shape}")
    if cl.shape != (p.shape[1],):
        raise ShapeError(f"classes: expected {p.shape[1]} classes (one per column), got {cl.shape}")
    if isinstance(n_bins, bool) or not isinstance(n_bins, (int, np.integer)) or n_bins < 1:
        raise ConfigError(f"n_bins: expected an integer >= 1, got {n_bins!r}")
    if p.shape[0] == 0:
        raise ShapeError("proba: no window")
    conf = p.max(axis=1)
    right = (cl[p.argmax(axis=1)] == y).astype(np.float64)
    edges = np.linspace(0.0, 1.0, int(n_bins) + 1)
    b = np.clip(np.ceil(conf * n_bins).astype(np.int64) - 1, 0, n_bins - 1)
    count = np.bincount(b, minlength=n_bins).astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mc = np.bincount(b, weights=conf, minlength=n_bins) / count
        ma = np.bincount(b, weights=right, minlength=n_bins) / count
    used = count > 0
    ece = float(np.sum(count[used] / p.shape[0] * np.abs(ma[used] - mc[used])))
    return Reliability(edges=edges, count=count, confidence=mc, accuracy=ma, ece=ece)


def expected_calibration_error(proba: Any, y_true: Any, classes: Any, n_bins: int = 10) -> float:
    """The ECE of :func:`reliability` (0 = calibrated)."""
    return reliability(proba, y_true, classes, n_bins).ece
