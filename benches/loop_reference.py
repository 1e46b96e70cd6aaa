"""A plain-Python loop implementation of one servo window (docs/math.md §1), the "loop
reference" of the window target (≥ 300× it).

Written from the spec, like ``tests/reference.py``, but as a program without NumPy
would be: Python floats and lists, a loop over every sample, interval, bin and
frequency. PCHIP is Fritsch–Carlson with SciPy's end slopes; the spectrum is the
direct sum of the first ``K`` bins of the DFT (only those are features). It agrees
with the vectorised reference to rounding (the benchmark checks it, rtol 1e-7); it is
not used for any conformance test.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

__all__ = ["loop_window_features"]


def _round_half_away(x: float) -> int:
    a = abs(x)
    r = math.floor(a)
    if a - r >= 0.5:
        r += 1
    return int(r) if x >= 0 else -int(r)


def _sign(v: float) -> int:
    return (v > 0) - (v < 0)


def _edge(h0: float, h1: float, m0: float, m1: float) -> float:
    """SciPy's one-sided three-point end slope, shape preserving."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if _sign(d) != _sign(m0):
        return 0.0
    if _sign(m0) != _sign(m1) and abs(d) > abs(3 * m0):
        return 3 * m0
    return d


def _slopes(x: Sequence[float], y: Sequence[float]) -> list[float]:
    n = len(x)
    h = [x[k + 1] - x[k] for k in range(n - 1)]
    m = [(y[k + 1] - y[k]) / h[k] for k in range(n - 1)]
    if n == 2:
        return [m[0], m[0]]
    d = [0.0] * n
    for k in range(1, n - 1):
        a, b = m[k - 1], m[k]
        if a == 0 or b == 0 or _sign(a) != _sign(b):
            continue
        w1 = 2 * h[k] + h[k - 1]
        w2 = h[k] + 2 * h[k - 1]
        d[k] = (w1 + w2) / (w1 / a + w2 / b)
    d[0] = _edge(h[0], h[1], m[0], m[1])
    d[-1] = _edge(h[-1], h[-2], m[-1], m[-2])
    return d


def _pchip(x: Sequence[float], y: Sequence[float], xq: Sequence[float]) -> list[float]:
    d = _slopes(x, y)
    out = []
    last = len(x) - 2
    for q in xq:
        k = min(max(bisect.bisect_right(x, q) - 1, 0), last)
        h = x[k + 1] - x[k]
        s = (q - x[k]) / h
        s2, s3 = s * s, s * s * s
        out.append(
            (2 * s3 - 3 * s2 + 1) * y[k]
            + (s3 - 2 * s2 + s) * h * d[k]
            + (-2 * s3 + 3 * s2) * y[k + 1]
            + (s3 - s2) * h * d[k + 1]
        )
    return out


def _phase(g: Sequence[float], fs: float, gait_period: float) -> list[float]:
    """Gait phase in degrees per grid sample, NaN outside [0, 360)."""
    n = len(g)
    cand = []
    a = 0
    while a < n:
        b = a
        while b + 1 < n and g[b + 1] == g[a]:
            b += 1
        if a >= 1 and b <= n - 2 and g[a - 1] > g[a] and g[b + 1] > g[b]:
            cand.append((a + b) // 2)
        a = b + 1
    spacing = max(1, _round_half_away(0.5 * gait_period * fs))
    kept: list[int] = []
    for c in sorted(cand, key=lambda i: (g[i], i)):
        if all(abs(c - k) >= spacing for k in kept):
            kept.append(c)
    if not kept:
        raise ValueError("no gait minimum in the window")
    m = sorted(kept)
    if len(m) == 1:
        period = gait_period * fs
    else:
        diffs = sorted(m[j + 1] - m[j] for j in range(len(m) - 1))
        h = len(diffs) // 2
        period = float(diffs[h]) if len(diffs) % 2 else (diffs[h - 1] + diffs[h]) / 2
    phi = []
    j = 0
    for k in range(n):
        if k < m[0]:
            p = 360.0 * (k - (m[0] - period)) / period
        elif k >= m[-1]:
            p = 360.0 * (k - m[-1]) / period
        else:
            while m[j + 1] <= k:
                j += 1
            p = 360.0 * (k - m[j]) / (m[j + 1] - m[j])
        phi.append(p if 0.0 <= p < 360.0 else math.nan)
    return phi


def _bin_stats(v: list[float]) -> list[float]:
    n = len(v)
    mean = sum(v) / n
    std = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1)) if n > 1 else 0.0
    s = sorted(v)
    median = s[n // 2] if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2
    return [s[0], s[-1], mean, median, std]


def loop_window_features(
    t: Sequence[float],
    goal: Sequence[Sequence[float]],
    actual: Sequence[Sequence[float]],
    t_start: float,
    fs: float = 100.0,
    gait_period: float = 0.9,
    cycles_per_window: float = 3,
    n_phase_bins: int = 16,
    n_freq_bins: int = 25,
    phase_servo: int = 0,
) -> list[float]:
    """The ``S * (5B + K + 5)`` features of the window at ``t_start`` (shared times
    ``t``; ``goal``, ``actual`` as rows of ``S`` servos), in the layout of
    ``window_features``."""
    t = [float(v) for v in t]
    n_servos = len(goal[0])
    n = _round_half_away(cycles_per_window * gait_period * fs)
    grid = [t_start + k / fs for k in range(n)]
    if grid[0] < t[0] or grid[-1] > t[-1]:
        raise ValueError("t_start: grid not covered by the data")
    errors, goal_0 = [], []
    for s in range(n_servos):
        gq = _pchip(t, [float(r[s]) for r in goal], grid)
        aq = _pchip(t, [float(r[s]) for r in actual], grid)
        errors.append([a - b for a, b in zip(aq, gq, strict=True)])
        if s == phase_servo:
            goal_0 = gq
    phi = _phase(goal_0, fs, gait_period)
    bins = [
        -1 if math.isnan(p) else min(math.floor(p * n_phase_bins / 360), n_phase_bins - 1)
        for p in phi
    ]
    window = [0.54 - 0.46 * math.cos(2 * math.pi * k / (n - 1)) for k in range(n)]
    w_sum = sum(window)
    freqs = [j * fs / n for j in range(n_freq_bins)]
    stats: list[float] = []
    amps: list[float] = []
    shapes: list[float] = []
    energies: list[float] = []
    for e in errors:
        for b in range(n_phase_bins):
            v = [x for x, k in zip(e, bins, strict=True) if k == b]
            if not v:
                raise ValueError(f"phase bin {b} has no sample")
            stats.extend(_bin_stats(v))
        amp = []
        for j in range(n_freq_bins):
            re = im = 0.0
            for k in range(n):
                x = window[k] * e[k]
                angle = 2 * math.pi * j * k / n
                re += x * math.cos(angle)
                im -= x * math.sin(angle)
            amp.append((1.0 if j == 0 else 2.0) * math.hypot(re, im) / w_sum)
        amps.extend(amp)
        shape = [0.0] * 4
        total = sum(amp)
        if total != 0.0:
            p = [a / total for a in amp]
            mu = sum(f * q for f, q in zip(freqs, p, strict=True))
            sigma = math.sqrt(sum((f - mu) ** 2 * q for f, q in zip(freqs, p, strict=True)))
            shape[0], shape[1] = mu, sigma
            if sigma != 0.0:
                shape[2] = sum((f - mu) ** 3 * q for f, q in zip(freqs, p, strict=True)) / sigma**3
                shape[3] = sum((f - mu) ** 4 * q for f, q in zip(freqs, p, strict=True)) / sigma**4
        shapes.extend(shape)
        energies.append(sum(a * a for a in amp))
    return stats + amps + shapes + energies
