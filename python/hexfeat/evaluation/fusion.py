"""Temporal fusion of consecutive windows: a discrete Bayes filter over the terrain.

Ground persists for seconds, so the terrain of window ``t`` is likely that of window
``t - 1``. The filter (docs/math.md §6) is the forward pass of a hidden Markov model
whose hidden state is the terrain, with a switching prior: the terrain stays with
probability ``1 - switch_prob`` and jumps to any of the ``K`` terrains uniformly with
``switch_prob``. Each window's classifier probabilities ``p_t`` stand in for the
likelihood (as ``p_t ** (1 / temperature)``; a temperature above 1 tempers an
over-confident classifier)::

    prior_t = (1 - s) post_{t-1} + s / K          post_0 prior: uniform
    post_t  ∝ prior_t * p_t ** (1 / T)

The windows of each run are filtered in time order, each run from a uniform prior. The
filter is causal (``post_t`` uses windows up to ``t`` only), so the same rule runs in a
stream: ``hexfeat_core::streaming::fusion`` (``StreamingClassifier(fusion=...)``) gives
these posteriors bit for bit, as both compute in the same order with the same
operations on doubles: ``prior_k = (1 - s) * post_k + s / K``, ``w_k = prior_k *
pow(max(p_k, 1e-12), 1 / T)`` (the C library's ``pow``), the normaliser summed left to
right from 0, ``post_k = w_k / sum``; when the sum underflows to 0, ``post = prior``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64, positive_number
from hexfeat.errors import ConfigError, ShapeError

__all__ = ["bayes_filter"]

Array = npt.NDArray[np.float64]

#: Probabilities below this are raised to it before the product, so that a window the
#: classifier calls impossible for a terrain does not lock the filter out of it forever.
PROB_FLOOR = 1e-12


def bayes_filter(
    proba: Any,
    groups: Any,
    order: Any,
    switch_prob: float,
    temperature: float = 1.0,
) -> Array:
    """The filtered posteriors ``(n, K)`` of per-window probabilities ``proba`` ``(n, K)``.

    ``groups`` ``(n,)``: the run of each window (filtered separately); ``order`` ``(n,)``:
    the time order within a run (window index or start time). ``switch_prob`` in
    ``[0, 1]``; ``temperature`` > 0. The rows of the result follow the rows of ``proba``.
    Raises :class:`~hexfeat.ShapeError` / :class:`~hexfeat.ConfigError` naming the
    argument."""
    p = as_f64("proba", proba, 2)
    n, k = p.shape
    if k < 1:
        raise ShapeError("proba: expected one or more classes (columns), got none")
    if not np.isfinite(p).all() or (p < 0).any():
        raise ShapeError("proba: expected finite probabilities >= 0")
    g = np.asarray(groups)
    o = as_f64("order", order, 1)
    if g.shape != (n,) or o.shape != (n,):
        raise ShapeError(
            f"groups, order: expected shape ({n},) (one per window), got {g.shape} and {o.shape}"
        )
    if isinstance(switch_prob, bool) or not isinstance(switch_prob, (int, float)):
        raise ConfigError(f"switch_prob: expected a number in [0, 1], got {switch_prob!r}")
    s = float(switch_prob)
    if not 0.0 <= s <= 1.0:
        raise ConfigError(f"switch_prob: expected a number in [0, 1], got {switch_prob!r}")
    inv_t = 1.0 / positive_number("temperature", temperature)
    # Python floats and math.pow (the C library's pow), in the stream's order: NumPy's
    # vectorised power and pairwise sums may round differently from the core.
    lik = [[math.pow(max(v, PROB_FLOOR), inv_t) for v in row] for row in p.tolist()]
    out = np.empty_like(p)
    for run in dict.fromkeys(g.tolist()):
        idx = np.flatnonzero(g == run)
        idx = idx[np.argsort(o[idx], kind="stable")]
        post = [1.0 / k] * k
        for i in idx.tolist():
            prior = [(1.0 - s) * q + s / k for q in post]
            w = [a * b for a, b in zip(prior, lik[i], strict=True)]
            total = 0.0
            for v in w:
                total += v
            post = [v / total for v in w] if total > 0.0 else prior
            out[i] = post
    return out
