"""Temporal pooling of the novelty score over the consecutive windows of one run.

Ground persists for seconds, so a window's novelty score (:mod:`hexfeat.models.novelty`)
can be judged together with its predecessors in the same run. :func:`pool_scores`
applies a :class:`Pooling` to the windows of each run in time order (docs/math.md §8),
causally (window ``t`` uses windows up to ``t`` only, in a fixed order of operations on
doubles, so that a stream could give the same numbers):

- ``"mean"`` over the last ``windows`` windows (fewer at the start of a run), the sum
  taken left to right from the oldest window, divided by the count;
- ``"ewma"``: ``p_0 = s_0``, ``p_t = (1 - alpha) * p_{t-1} + alpha * s_t``;
- ``"cusum"``: ``c_t = max(0, (c_{t-1} + s_t) - reference)``, ``c_{-1} = 0``: the
  accumulated excess of the score over a ``reference`` (fitted on training scores,
  :meth:`Pooling.fitted`), which grows without bound on a run unlike the training runs.

A new run starts the pool again; missing windows (no row) neither enter nor reset it.
This is an evaluation tool (``hexfeat.evaluation.novelty.nested_pooled_novelty``): on
BorealTC and the simulator it did not separate unknown terrain better than each window
alone (docs/any-sensor.md), so model files and streams do not carry it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, ShapeError

__all__ = ["POOLINGS", "Pooling", "pool_scores"]

Array = npt.NDArray[np.float64]

#: The kinds of :class:`Pooling`.
POOLINGS: tuple[str, ...] = ("mean", "ewma", "cusum")


def _real(name: str, v: Any) -> float:
    """``v`` as a finite float; bools, strings and non-finite numbers are refused."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ConfigError(f"pooling.{name}: expected a finite number, got {v!r}")
    if not math.isfinite(float(v)):
        raise ConfigError(f"pooling.{name}: expected a finite number, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Pooling:
    """A pooling rule (module docstring): ``kind`` with its ``windows`` (``"mean"``, an
    integer >= 1), ``alpha`` (``"ewma"``, in ``(0, 1]``) or ``reference`` (``"cusum"``,
    a finite number; ``quantile`` says which quantile of the training scores
    :meth:`fitted` makes it)."""

    kind: str
    windows: int = 1
    alpha: float = 1.0
    reference: float = 0.0
    quantile: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in POOLINGS:
            raise ConfigError(f"pooling.kind: expected one of {POOLINGS}, got {self.kind!r}")
        w = self.windows
        if isinstance(w, bool) or not isinstance(w, (int, np.integer)) or w < 1:
            raise ConfigError(f"pooling.windows: expected an integer >= 1, got {w!r}")
        if not 0.0 < _real("alpha", self.alpha) <= 1.0:
            raise ConfigError(f"pooling.alpha: expected a number in (0, 1], got {self.alpha!r}")
        _real("reference", self.reference)
        if not 0.0 < _real("quantile", self.quantile) < 1.0:
            raise ConfigError(
                f"pooling.quantile: expected a number in (0, 1), got {self.quantile!r}"
            )

    @classmethod
    def parse(cls, name: str) -> Pooling:
        """``"mean:K"``, ``"ewma:ALPHA"`` or ``"cusum:Q"`` (the reference is then the
        ``Q`` quantile of the training scores, :meth:`fitted`)."""
        kind, _, arg = name.partition(":")
        try:
            if kind == "mean":
                return cls("mean", windows=int(arg))
            if kind == "ewma":
                return cls("ewma", alpha=float(arg))
            if kind == "cusum":
                return cls("cusum", quantile=float(arg))
        except ValueError:
            raise ConfigError(f"pooling: cannot read {name!r} (e.g. 'mean:4')") from None
        raise ConfigError(f"pooling: expected 'mean:K', 'ewma:ALPHA' or 'cusum:Q', got {name!r}")

    def fitted(self, train_scores: Any) -> Pooling:
        """The rule with its ``reference`` from training scores (``"cusum"``: their
        ``quantile``; the other kinds are returned unchanged)."""
        if self.kind != "cusum":
            return self
        s = as_f64("train_scores", train_scores, 1)
        return Pooling(
            "cusum", reference=float(np.quantile(s, self.quantile)), quantile=self.quantile
        )

    def run(self, scores: list[float]) -> list[float]:
        """The pooled scores of one run's window scores in time order (Python floats,
        in a fixed order of operations)."""
        out: list[float] = []
        if self.kind == "mean":
            buf: deque[float] = deque(maxlen=int(self.windows))
            for s in scores:
                buf.append(s)
                total = 0.0
                for v in buf:
                    total += v
                out.append(total / len(buf))
        elif self.kind == "ewma":
            a = float(self.alpha)
            p = 0.0
            for i, s in enumerate(scores):
                p = s if i == 0 else (1.0 - a) * p + a * s
                out.append(p)
        else:
            r = float(self.reference)
            c = 0.0
            for s in scores:
                c = max(0.0, (c + s) - r)
                out.append(c)
        return out


def pool_scores(scores: Any, groups: Any, order: Any, pooling: Pooling | None) -> Array:
    """The pooled novelty scores ``(n,)`` of per-window ``scores`` ``(n,)``: the windows
    of each run (``groups``) pooled in time order (``order``, e.g. the window index or
    start time; ties keep the rows' order). Rows of the result follow the rows of
    ``scores``; ``pooling`` None returns a copy of the scores."""
    s = as_f64("scores", scores, 1)
    g = np.asarray(groups)
    o = as_f64("order", order, 1)
    if g.shape != s.shape or o.shape != s.shape:
        raise ShapeError(
            f"groups, order: expected shape {s.shape} (one per score), got {g.shape} and {o.shape}"
        )
    out = s.copy()
    if pooling is None:
        return out
    for run in dict.fromkeys(g.tolist()):
        idx = np.flatnonzero(g == run)
        idx = idx[np.argsort(o[idx], kind="stable")]
        out[idx] = pooling.run(s[idx].tolist())
    return out
