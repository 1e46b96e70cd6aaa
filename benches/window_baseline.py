"""NumPy/SciPy baseline of the window rule (docs/architecture.md "The window rule") and of
the BorealTC features of its windows, for the benchmarks of ``cut_windows``,
``FeatureSet.transform`` over them and ``FeatureSet.transform_recording``.

Written from the rule, independent of hexfeat:

* the span every sensor covers is ``[t_first, t_last]`` (latest first sample, earliest
  last one); window ``m`` starts at ``t_m = t_first + m * hop`` and exists while ``t_m +
  W <= t_last``; its grid is ``t_m + k / rate``, ``k = 0 .. N``, ``N = round(W rate)``
  with halves away from zero;
* times are taken as offsets to the whole second of ``t_first`` (``t_ref``), so that a
  Unix time's resolution never rounds a grid point;
* each sensor's channels are ``scipy.interpolate.PchipInterpolator`` of its samples,
  evaluated at every window's grid (no extrapolation), the windows stacked;
* the features of a window are Hoffmann's 19 period features of each channel
  (``ref_period`` of ``tests/features/test_period_features.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator
from test_period_features import ref_period

__all__ = ["rule_grid", "rule_windows_scipy", "window_features_scipy"]


def rule_grid(
    times: Sequence[np.ndarray], window_s: float, hop_s: float, rate_hz: float
) -> tuple[float, int, np.ndarray]:
    """``(t_ref, N, grid)``: every window's grid times, stacked ``(count * N,)``, as
    offsets to ``t_ref`` (the whole seconds of ``t_first``)."""
    t_first = max(float(t[0]) for t in times)
    t_last = min(float(t[-1]) for t in times)
    t_ref = float(math.trunc(t_first))
    frac, span = t_first - t_ref, t_last - t_ref
    n = math.floor(window_s * rate_hz + 0.5)  # halves away from zero (positive values)
    starts = []
    while frac + len(starts) * hop_s + window_s <= span:
        starts.append(frac + len(starts) * hop_s)
    grid = (np.asarray(starts)[:, None] + np.arange(n) / rate_hz).ravel()
    return t_ref, n, grid


def rule_windows_scipy(
    sensors: Sequence[Any], window_s: float, hop_s: float, rate_hz: float
) -> tuple[np.ndarray, int]:
    """Every channel of ``sensors`` (objects with ``t`` ``(n,)`` and ``data`` ``(n, c)``)
    at every window's grid: ``(x, N)``, ``x`` ``(count * N, C)``, window ``m`` rows ``m N
    .. (m + 1) N``."""
    t_ref, n, grid = rule_grid([s.t for s in sensors], window_s, hop_s, rate_hz)
    cols = [
        PchipInterpolator(s.t - t_ref, s.data, axis=0, extrapolate=False)(grid) for s in sensors
    ]
    return np.hstack(cols), n


def window_features_scipy(
    recordings: Sequence[Any], window_s: float, hop_s: float, rate_hz: float
) -> np.ndarray:
    """The period features (19 per channel) of every window of every recording (objects
    with ``sensors``), by :func:`rule_windows_scipy` and ``ref_period``; rows recording
    after recording."""
    rows = []
    for rec in recordings:
        x, n = rule_windows_scipy(rec.sensors, window_s, hop_s, rate_hz)
        rows += [ref_period(x[a : a + n], rate_hz) for a in range(0, len(x), n)]
    return np.stack(rows)
