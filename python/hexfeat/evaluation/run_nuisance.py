"""How different the runs of one terrain are: the run nuisance, measured on run means.

A window of run ``r`` of terrain ``t`` is modelled as the terrain's mean plus the run's
offset plus the window's own noise. On features z-scored over the windows,
:func:`run_scatter` gives per run its mean's offset from its terrain's mean of run
means and its terrain's offset from the grand mean of run means; the ratio of the two
scatters' traces (:attr:`RunScatter.ratio`) says how large the between-run variation
within a terrain is against the between-terrain variation (near 1: a new run is as far
from its own terrain as two terrains are from each other). :meth:`RunScatter.directions`
are the principal axes of the run offsets: the directions a nuisance attribute
projection (NAP) would remove.

:func:`held_out_capture` asks whether those directions carry over to a run never seen:
for each run, from the other runs only, the share of the held-out run's offset (its
mean less its terrain's mean over the other runs) inside the top-``k`` run directions,
the same share for the top-``k`` principal axes of the other runs' windows (the generic
baseline), and the share of the between-terrain scatter those run directions hold
(what projecting them out would remove). On BorealTC the offsets share their directions
with the terrains (docs/any-sensor.md, "Removing the run nuisance").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ShapeError

__all__ = ["HeldOutCapture", "RunScatter", "held_out_capture", "run_scatter"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class RunScatter:
    """Per run (rows in the order of ``runs``, sorted): its ``terrain``, the ``offsets``
    ``(R, f)`` of its mean from its terrain's mean of run means and the
    ``terrain_offsets`` ``(R, f)`` of its terrain's mean from the grand mean of run means
    (z-scored features, the windows' mean and standard deviation)."""

    runs: npt.NDArray[np.str_]
    terrain: npt.NDArray[np.str_]
    offsets: Array
    terrain_offsets: Array

    @property
    def run_trace(self) -> float:
        """``Σ_r ‖offset_r‖²``: the between-run scatter within the terrains."""
        return float(np.sum(self.offsets**2))

    @property
    def terrain_trace(self) -> float:
        """``Σ_r ‖terrain_offset_r‖²``: the between-terrain scatter (each run counted)."""
        return float(np.sum(self.terrain_offsets**2))

    @property
    def ratio(self) -> float:
        """``run_trace / terrain_trace`` (``inf`` when the terrains share one mean)."""
        t = self.terrain_trace
        return float(self.run_trace / t) if t > 0 else float("inf")

    def directions(self, k: int) -> Array:
        """The top ``k`` principal axes ``(k, f)`` of the run offsets, orthonormal rows,
        by decreasing between-run variance (at most the offsets' rank)."""
        f = self.offsets.shape[1]
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= f:
            raise InputError(f"k: expected an integer in [1, {f}], got {k!r}")
        _, s, vt = np.linalg.svd(self.offsets, full_matrices=False)
        rank = int(np.sum(s > s[0] * 1e-10)) if s.size and s[0] > 0 else 0
        if k > rank:
            raise InputError(f"k: the run offsets have rank {rank}, asked for {k} directions")
        return np.asarray(vt[:k], dtype=np.float64)


def _labels(n: int, y: Any, groups: Any) -> tuple[npt.NDArray[np.str_], npt.NDArray[np.str_]]:
    ya = np.asarray(y).astype(np.str_)
    ga = np.asarray(groups).astype(np.str_)
    if ya.shape != (n,) or ga.shape != (n,):
        raise ShapeError(f"y, groups: expected shape ({n},) (one per window)")
    return ya, ga


def _scatter(Z: Array, ya: npt.NDArray[np.str_], ga: npt.NDArray[np.str_]) -> RunScatter:
    runs = np.unique(ga)
    means = np.empty((runs.size, Z.shape[1]))
    terr = np.empty(runs.size, dtype=ya.dtype)
    for i, r in enumerate(runs):
        rows = ga == r
        labels = np.unique(ya[rows])
        if labels.size != 1:
            raise InputError(f"groups: run {r!s} holds windows of {labels.size} terrains")
        means[i] = Z[rows].mean(axis=0)
        terr[i] = labels[0]
    tmeans = {t: means[terr == t].mean(axis=0) for t in np.unique(terr).tolist()}
    of_run = np.stack([tmeans[t] for t in terr.tolist()])
    return RunScatter(
        runs=runs,
        terrain=terr,
        offsets=means - of_run,
        terrain_offsets=of_run - means.mean(axis=0),
    )


def _zscore(X: Array) -> tuple[Array, Array]:
    sd = X.std(axis=0)
    return X.mean(axis=0), np.where(sd > 0, sd, 1.0)


def run_scatter(X: Any, y: Any, groups: Any) -> RunScatter:
    """The run scatter (module docstring) of windows ``X`` ``(n, f)``, terrains ``y`` and
    runs ``groups`` (each run of one terrain); needs two or more terrains."""
    Xa = as_f64("X", X, 2)
    ya, ga = _labels(Xa.shape[0], y, groups)
    if np.unique(ya).size < 2:
        raise InputError("y: the run scatter needs two or more terrains")
    m, s = _zscore(Xa)
    return _scatter((Xa - m) / s, ya, ga)


@dataclass(frozen=True)
class HeldOutCapture:
    """Per held-out run (``runs``; runs alone in their terrain are skipped) and per
    ``k`` (columns as ``ks``): ``captured``, the share of the run's squared offset in the
    top-``k`` run directions of the other runs; ``window_axes``, the same share for the
    top-``k`` principal axes of the other runs' windows; ``terrain_removed``, the share
    of the other runs' between-terrain scatter in their top-``k`` run directions.
    ``offset_ratio``: the offset's length over the mean distance between two terrain
    means of the other runs."""

    runs: npt.NDArray[np.str_]
    ks: tuple[int, ...]
    captured: Array
    window_axes: Array
    terrain_removed: Array
    offset_ratio: Array


def held_out_capture(
    X: Any, y: Any, groups: Any, ks: Sequence[int] = (1, 2, 5, 10)
) -> HeldOutCapture:
    """For each run, fitted on the other runs only (z-scoring included): how much of its
    offset the run directions of the others capture (:class:`HeldOutCapture`). Needs two
    or more terrains, one of them with two or more runs, and every ``k`` at most the
    rank of the other runs' offsets."""
    Xa = as_f64("X", X, 2)
    ya, ga = _labels(Xa.shape[0], y, groups)
    kt = tuple(ks)
    if not kt:
        raise InputError("ks: no number of directions given")
    for k in kt:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise InputError(f"ks: expected integers >= 1, got {k!r}")
    if np.unique(ya).size < 2:
        raise InputError("y: the run scatter needs two or more terrains")
    _scatter(Xa, ya, ga)  # one terrain per run, checked before any work
    rows_out: list[str] = []
    cap: list[list[float]] = []
    pca: list[list[float]] = []
    rem: list[list[float]] = []
    ratio: list[float] = []
    for r in np.unique(ga).tolist():
        test = ga == r
        t = ya[test][0]
        train = ~test
        if not np.any(train & (ya == t)) or np.unique(ya[train]).size < 2:
            continue  # alone in its terrain, or the other runs hold one terrain
        m, s = _zscore(Xa[train])
        Z = (Xa - m) / s
        sc = _scatter(Z[train], ya[train], ga[train])
        own = [Z[ga == q].mean(axis=0) for q in sc.runs[sc.terrain == t].tolist()]
        o = Z[test].mean(axis=0) - np.mean(own, axis=0)
        _, _, axes = np.linalg.svd(Z[train] - Z[train].mean(axis=0), full_matrices=False)
        terrains = np.unique(sc.terrain).tolist()
        tmeans = np.stack([sc.terrain_offsets[sc.terrain == c][0] for c in terrains])
        pair = [
            float(np.linalg.norm(tmeans[i] - tmeans[j]))
            for i in range(len(terrains))
            for j in range(i + 1, len(terrains))
        ]
        oo = float(o @ o)
        try:
            V_all = sc.directions(max(int(k) for k in kt))
        except InputError as exc:
            raise InputError(f"ks: without run {r!s}, {str(exc).removeprefix('k: ')}") from None
        row_c, row_p, row_r = [], [], []
        for k in kt:
            V = V_all[: int(k)]
            row_c.append(float(np.sum((V @ o) ** 2)) / oo if oo > 0 else 0.0)
            row_p.append(float(np.sum((axes[: int(k)] @ o) ** 2)) / oo if oo > 0 else 0.0)
            tt = sc.terrain_trace
            row_r.append(float(np.sum((sc.terrain_offsets @ V.T) ** 2)) / tt if tt > 0 else 0.0)
        rows_out.append(r)
        cap.append(row_c)
        pca.append(row_p)
        rem.append(row_r)
        ratio.append(float(np.sqrt(oo)) / float(np.mean(pair)))
    if not rows_out:
        raise InputError("groups: no terrain has two or more runs to hold one out")
    return HeldOutCapture(
        runs=np.array(rows_out, dtype=np.str_),
        ks=tuple(int(k) for k in kt),
        captured=np.array(cap),
        window_axes=np.array(pca),
        terrain_removed=np.array(rem),
        offset_ratio=np.array(ratio),
    )
