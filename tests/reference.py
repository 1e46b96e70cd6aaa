"""Independent NumPy/SciPy reference for docs/math.md §1.

Written from ``docs/math.md`` (the project's copy of the feature spec) alone, not
from the Rust code, so that the tests comparing hexfeat against it are a genuine independent check.

It also serves as the speed-benchmark baseline: a vectorized NumPy/SciPy
implementation of the same spec, with no Python loop over samples (loops over
servos, phase bins, minima and windows only).

Every formula is written in the literal operation order of the spec, because
phase values sit on bin boundaries and the boundary decision must be
reproducible to the last bit.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import PchipInterpolator

__all__ = [
    "RefConfigError",
    "RefEmptyPhaseBinError",
    "RefError",
    "RefGaitPhaseError",
    "RefWindowError",
    "make_servo_log",
    "ref_candidates",
    "ref_feature_names",
    "ref_features_from_grid",
    "ref_gait_phase",
    "ref_minima",
    "ref_n_grid",
    "ref_pchip",
    "ref_phase_bins",
    "ref_phase_stats",
    "ref_recording_features",
    "ref_spacing",
    "ref_spectral_shape",
    "ref_spectrum",
    "ref_window_features",
    "ref_window_starts",
    "round_half_away",
]

STATS = ("min", "max", "mean", "median", "std")
SHAPE = ("centroid", "spread", "skewness", "kurtosis")


class RefError(ValueError):
    """Base of the reference's own errors (all are ValueError)."""


class RefGaitPhaseError(RefError):
    """No gait minimum in the window (M = 0)."""


class RefEmptyPhaseBinError(RefGaitPhaseError):
    """A phase bin received no sample."""


class RefWindowError(RefError):
    """Grid not covered by the data, or recording shorter than one window."""


class RefConfigError(RefError):
    """Bad configuration value (e.g. K > N//2 + 1)."""


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------


def round_half_away(x: float) -> int:
    """Round to nearest, ties away from zero, exactly like Rust's ``f64::round``.

    ``x - floor(x)`` is exact in binary floating point, so unlike
    ``floor(x + 0.5)`` this has no double-rounding error just below .5.
    """
    x = float(x)
    if not math.isfinite(x):
        raise RefConfigError(f"cannot round non-finite value {x!r}")
    a = abs(x)
    r = math.floor(a)
    if a - r >= 0.5:
        r += 1
    return int(r) if x >= 0 else -int(r)


def ref_n_grid(cycles_per_window: float = 3, gait_period: float = 0.9, fs: float = 100.0) -> int:
    """N = round(W * fs) with W = cycles_per_window * gait_period."""
    window_s = cycles_per_window * gait_period
    return round_half_away(window_s * fs)


def ref_spacing(gait_period: float = 0.9, fs: float = 100.0) -> int:
    """D = max(1, round(0.5 * P * fs))."""
    return max(1, round_half_away(0.5 * gait_period * fs))


def _digits(n: int) -> int:
    return max(2, len(str(max(int(n), 0))))


# ---------------------------------------------------------------------------
# interpolation
# ---------------------------------------------------------------------------


def ref_pchip(x, y, xq) -> np.ndarray:
    """Fritsch-Carlson monotone cubic (MATLAB ``pchip``) = SciPy's PchipInterpolator."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    xq = np.asarray(xq, dtype=np.float64)
    return np.asarray(PchipInterpolator(x, y, extrapolate=False)(xq), dtype=np.float64)


# ---------------------------------------------------------------------------
# gait phase (spec 1, "Gait phase", rules 1-4)
# ---------------------------------------------------------------------------


def ref_candidates(g) -> np.ndarray:
    """Rule 1: candidate minima floor((a+b)/2) of maximal equal-valued runs g[a..b]
    with a >= 1, b <= N-2, g[a-1] > g[a], g[b+1] > g[b]."""
    g = np.asarray(g, dtype=np.float64)
    n = g.size
    if n < 3:
        return np.zeros(0, dtype=np.int64)
    change = np.flatnonzero(g[1:] != g[:-1]) + 1  # first index of each new run
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change - 1, [n - 1]))
    ok = (starts >= 1) & (ends <= n - 2)
    a = starts[ok]
    b = ends[ok]
    ok2 = (g[a - 1] > g[a]) & (g[b + 1] > g[b])
    a = a[ok2]
    b = b[ok2]
    return ((a + b) // 2).astype(np.int64)


def ref_minima(g, fs: float = 100.0, gait_period: float = 0.9) -> np.ndarray:
    """Rules 1-2: the kept minima m_1 < ... < m_M (may be empty)."""
    g = np.asarray(g, dtype=np.float64)
    cand = ref_candidates(g)
    d = ref_spacing(gait_period, fs)
    # lowest g first; equal g: earlier index first
    order = np.lexsort((cand, g[cand]))
    kept: list[int] = []
    for c in cand[order]:  # loop over minima, not samples
        c = int(c)
        if all(abs(c - k) >= d for k in kept):
            kept.append(c)
    return np.array(sorted(kept), dtype=np.int64)


def ref_gait_phase(g, fs: float = 100.0, gait_period: float = 0.9) -> np.ndarray:
    """Rule 3: phase in degrees per sample of g; NaN outside [0, 360)."""
    g = np.asarray(g, dtype=np.float64)
    n = g.size
    m = ref_minima(g, fs, gait_period)
    if m.size == 0:
        raise RefGaitPhaseError("no gait minimum in the window")
    k = np.arange(n, dtype=np.int64)
    phi = np.full(n, np.nan)
    if m.size == 1:
        big_t = gait_period * fs
    else:
        big_t = float(np.median(np.diff(m)))
    m1 = int(m[0])
    mm = int(m[-1])
    # between minima: phi = 360 * (k - m_j) / (m_{j+1} - m_j), m_j <= k < m_{j+1}
    mid = (k >= m1) & (k < mm)
    km = k[mid]
    j = np.searchsorted(m, km, side="right") - 1
    mj = m[j]
    mj1 = m[j + 1]
    phi[mid] = 360.0 * (km - mj).astype(np.float64) / (mj1 - mj).astype(np.float64)
    # before m_1: phi = 360 * (k - (m_1 - T)) / T
    pre = k < m1
    phi[pre] = 360.0 * (k[pre].astype(np.float64) - (m1 - big_t)) / big_t
    # from m_M on: phi = 360 * (k - m_M) / T
    post = k >= mm
    phi[post] = 360.0 * (k[post] - mm).astype(np.float64) / big_t
    phi[(phi < 0.0) | (phi >= 360.0)] = np.nan
    return phi


def ref_phase_bins(phi, n_bins: int) -> np.ndarray:
    """Rule 4: bin = min(floor(phi * B / 360), B - 1); -1 where phi is NaN."""
    phi = np.asarray(phi, dtype=np.float64)
    out = np.full(phi.shape, -1, dtype=np.int64)
    ok = ~np.isnan(phi)
    b = np.floor(phi[ok] * n_bins / 360)
    out[ok] = np.minimum(b, n_bins - 1).astype(np.int64)
    return out


# ---------------------------------------------------------------------------
# per-window features from grid values
# ---------------------------------------------------------------------------


def ref_phase_stats(e, bins, n_bins: int) -> np.ndarray:
    """(S, B, 5) array of min, max, mean, median, std(ddof=1; 0 for one sample)."""
    e = np.asarray(e, dtype=np.float64)
    n_servos = e.shape[1]
    out = np.empty((n_servos, n_bins, 5))
    for b in range(n_bins):  # loop over bins; vectorized over samples and servos
        sel = e[bins == b]
        if sel.shape[0] == 0:
            raise RefEmptyPhaseBinError(f"phase bin {b} has no sample")
        out[:, b, 0] = sel.min(axis=0)
        out[:, b, 1] = sel.max(axis=0)
        out[:, b, 2] = sel.mean(axis=0)
        out[:, b, 3] = np.median(sel, axis=0)
        out[:, b, 4] = sel.std(axis=0, ddof=1) if sel.shape[0] > 1 else 0.0
    return out


def ref_spectrum(e, fs: float, n_freq_bins: int):
    """Single-sided Hamming-windowed amplitudes A (S, K) and bin frequencies f (K,)."""
    e = np.asarray(e, dtype=np.float64)
    n = e.shape[0]
    if n_freq_bins > n // 2 + 1:
        raise RefConfigError(f"n_freq_bins={n_freq_bins} > N//2+1={n // 2 + 1}")
    w = np.hamming(n)
    x = np.fft.rfft(w[:, None] * e, axis=0)[:n_freq_bins]  # (K, S)
    c = np.full(n_freq_bins, 2.0)
    if n_freq_bins:
        c[0] = 1.0
    amp = (c[:, None] * np.abs(x) / np.sum(w)).T  # (S, K)
    f = np.arange(n_freq_bins) * fs / n
    return amp, f


def ref_spectral_shape(amp, f) -> np.ndarray:
    """(S, 4) centroid, spread, skewness, kurtosis (not excess), with the zero rules."""
    amp = np.atleast_2d(np.asarray(amp, dtype=np.float64))
    f = np.asarray(f, dtype=np.float64)
    out = np.zeros((amp.shape[0], 4))
    for s in range(amp.shape[0]):  # loop over servos
        a = amp[s]
        total = a.sum()
        if total == 0.0:
            continue
        p = a / total
        mu = np.sum(f * p)
        dev = f - mu
        sigma = math.sqrt(np.sum(dev**2 * p))
        out[s, 0] = mu
        out[s, 1] = sigma
        if sigma == 0.0:
            continue
        out[s, 2] = np.sum(dev**3 * p) / sigma**3
        out[s, 3] = np.sum(dev**4 * p) / sigma**4
    return out


def ref_features_from_grid(
    g,
    e,
    fs: float = 100.0,
    gait_period: float = 0.9,
    n_phase_bins: int = 16,
    n_freq_bins: int = 25,
) -> np.ndarray:
    """Feature vector from the reference servo's grid goal g (N,) and error e (N, S)."""
    e = np.asarray(e, dtype=np.float64)
    phi = ref_gait_phase(g, fs, gait_period)
    bins = ref_phase_bins(phi, n_phase_bins)
    stats = ref_phase_stats(e, bins, n_phase_bins)  # (S, B, 5)
    amp, f = ref_spectrum(e, fs, n_freq_bins)  # (S, K)
    shape = ref_spectral_shape(amp, f)  # (S, 4)
    energy = np.sum(amp**2, axis=1)  # (S,)
    return np.concatenate([stats.ravel(), amp.ravel(), shape.ravel(), energy])


# ---------------------------------------------------------------------------
# windows
# ---------------------------------------------------------------------------


def _as_inputs(t, goal, actual, n_servos: int):
    t = np.asarray(t, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    actual = np.asarray(actual, dtype=np.float64)
    if goal.ndim != 2 or actual.shape != goal.shape:
        raise RefError("goal and actual must both be (n, S)")
    if goal.shape[1] != n_servos:
        raise RefConfigError(f"n_servos={n_servos} but data has {goal.shape[1]} columns")
    if t.ndim == 1:
        if t.shape[0] != goal.shape[0]:
            raise RefError("t length differs from goal")
        t2 = np.broadcast_to(t[:, None], goal.shape)
    elif t.shape == goal.shape:
        t2 = t
    else:
        raise RefError("t must be (n,) or (n, S)")
    for arr in (t2, goal, actual):
        if not np.all(np.isfinite(arr)):
            raise RefError("non-finite input")
    if t2.shape[0] < 2 or np.any(np.diff(t2, axis=0) <= 0):
        raise RefError("t must be strictly increasing with >= 2 samples")
    return t, t2, goal, actual


def _check_config(n_servos, phase_servo, n_grid, n_freq_bins, n_phase_bins):
    if not 0 <= phase_servo < n_servos:
        raise RefConfigError(f"phase_servo={phase_servo} out of range for {n_servos} servos")
    if n_phase_bins < 1:
        raise RefConfigError("n_phase_bins must be >= 1")
    if n_freq_bins > n_grid // 2 + 1:
        raise RefConfigError(f"n_freq_bins={n_freq_bins} > N//2+1={n_grid // 2 + 1}")


def _grid(t_start: float, n_grid: int, fs: float) -> np.ndarray:
    # t_m + k/fs, k = 0..N-1
    return t_start + np.arange(n_grid) / fs


def _interp_on(t, t2, goal, actual, grid):
    """Interpolate every goal/actual column on its own timestamps, evaluate at grid.

    grid may be any shape; results have shape grid.shape + (S,)."""
    lo = grid.min()
    hi = grid.max()
    if np.any(lo < t2[0]) or np.any(hi > t2[-1]):
        raise RefWindowError("t_start: grid not covered by the data")
    if t.ndim == 1:
        # one interpolator per array, vectorized over all servos
        gq = PchipInterpolator(t, goal, axis=0)(grid)
        aq = PchipInterpolator(t, actual, axis=0)(grid)
    else:
        gq = np.empty((*grid.shape, goal.shape[1]))
        aq = np.empty_like(gq)
        for s in range(goal.shape[1]):  # loop over servos
            gq[..., s] = PchipInterpolator(t[:, s], goal[:, s])(grid)
            aq[..., s] = PchipInterpolator(t[:, s], actual[:, s])(grid)
    return gq, aq


def ref_window_features(
    t,
    goal,
    actual,
    t_start,
    n_servos: int = 6,
    fs: float = 100.0,
    gait_period: float = 0.9,
    cycles_per_window: float = 3,
    n_phase_bins: int = 16,
    n_freq_bins: int = 25,
    phase_servo: int = 0,
) -> np.ndarray:
    """The (S*(5B+K+5),) feature vector of the window starting at t_start."""
    t, t2, goal, actual = _as_inputs(t, goal, actual, n_servos)
    n_grid = ref_n_grid(cycles_per_window, gait_period, fs)
    _check_config(n_servos, phase_servo, n_grid, n_freq_bins, n_phase_bins)
    if not math.isfinite(float(t_start)):
        raise RefError("t_start must be finite")
    grid = _grid(float(t_start), n_grid, fs)
    gq, aq = _interp_on(t, t2, goal, actual, grid)
    e = aq - gq
    return ref_features_from_grid(gq[:, phase_servo], e, fs, gait_period, n_phase_bins, n_freq_bins)


def ref_feature_names(
    n_servos: int = 6, n_phase_bins: int = 16, n_freq_bins: int = 25
) -> list[str]:
    """Feature names in layout order."""
    wb = _digits(n_phase_bins - 1)
    wk = _digits(n_freq_bins - 1)
    names = [
        f"s{s}.phase{b:0{wb}d}.{st}"
        for s in range(n_servos)
        for b in range(n_phase_bins)
        for st in STATS
    ]
    names += [f"s{s}.amp{k:0{wk}d}" for s in range(n_servos) for k in range(n_freq_bins)]
    names += [f"s{s}.{q}" for s in range(n_servos) for q in SHAPE]
    names += [f"s{s}.energy" for s in range(n_servos)]
    return names


def ref_window_starts(t, window_s, hop) -> np.ndarray:
    """t_m = t_first + m*hop for every m with t_m + W <= t_last."""
    t = np.asarray(t, dtype=np.float64)
    if t.ndim == 1:
        t_first = float(t[0])
        t_last = float(t[-1])
    else:
        t_first = float(np.max(t[0]))
        t_last = float(np.min(t[-1]))
    hop = float(hop)
    window_s = float(window_s)
    if not (hop > 0 and math.isfinite(hop)):
        raise RefConfigError("hop must be positive and finite")
    # a safe upper bound for the count, then the literal test t_m + W <= t_last
    # (t_m is non-decreasing in m, so the kept starts are a leading run)
    guess = (t_last - window_s - t_first) / hop
    m_max = math.floor(guess) + 3 if guess > -1 else 1
    starts = t_first + np.arange(max(m_max, 1)) * hop
    return starts[starts + window_s <= t_last]


def ref_recording_features(
    t,
    goal,
    actual,
    hop=None,
    n_servos: int = 6,
    fs: float = 100.0,
    gait_period: float = 0.9,
    cycles_per_window: float = 3,
    n_phase_bins: int = 16,
    n_freq_bins: int = 25,
    phase_servo: int = 0,
):
    """(X (n_windows, n_features), starts (n_windows,)) for a whole recording.

    The interpolants are built once per signal and evaluated on all window grids
    at once; per-window work is vectorized over samples."""
    t, t2, goal, actual = _as_inputs(t, goal, actual, n_servos)
    n_grid = ref_n_grid(cycles_per_window, gait_period, fs)
    _check_config(n_servos, phase_servo, n_grid, n_freq_bins, n_phase_bins)
    if hop is None:
        hop = gait_period
    window_s = cycles_per_window * gait_period
    starts = ref_window_starts(t2, window_s, hop)
    if starts.size == 0:
        raise RefWindowError("recording shorter than one window")
    grids = starts[:, None] + np.arange(n_grid)[None, :] / fs  # same values as _grid
    gq, aq = _interp_on(t, t2, goal, actual, grids)  # (n_windows, N, S)
    e = aq - gq
    rows = [
        ref_features_from_grid(
            gq[i, :, phase_servo], e[i], fs, gait_period, n_phase_bins, n_freq_bins
        )
        for i in range(starts.size)  # loop over windows
    ]
    return np.vstack(rows), starts


# ---------------------------------------------------------------------------
# synthetic data
# ---------------------------------------------------------------------------


def _goal_traj(t, s, gait_period, rng_params):
    """Tripod-gait-like goal of servo s at times t (AX-12 ticks around 512)."""
    off, a1, a2, p2, a3, p3, bias = rng_params[s]
    # tripod: servos 0, 3, 4 in one group, 1, 2, 5 in the other (half a period apart)
    group = 0.0 if s % 6 in (0, 3, 4) else 0.5
    th = 2 * np.pi * (t / gait_period + group + off)
    # one dominant harmonic; a1 >= 80, a2 <= 8, a3 <= 3 make |f'| > 0 wherever
    # |sin| > 0.31 and f'' of one sign elsewhere: exactly one minimum per period
    return bias + a1 * np.cos(th) + a2 * np.cos(2 * th + p2) + a3 * np.cos(3 * th + p3)


def make_servo_log(
    seconds,
    rate_hz: float = 20.0,
    n_servos: int = 6,
    jitter: float = 0.0,
    quantize: bool = False,
    seed: int = 0,
    gait_period: float = 0.9,
    per_servo_t: bool = False,
    lag: float = 0.03,
    noise: float = 1.5,
):
    """Synthetic servo log (t, goal, actual).

    t: (n,) shared timestamps, or (n, S) one column per servo if per_servo_t
    (servos read one after another on the bus, each with its own jitter).
    goal: tripod-gait-like periodic trajectory per servo (ticks around 512,
    amplitude ~100). actual: goal lagged by ``lag`` s, plus a load-dependent
    error during stance and Gaussian noise. jitter: std of timestamp jitter (s),
    clipped so timestamps stay strictly increasing. quantize: integer ticks.
    """
    rng = np.random.default_rng(seed)
    n = round(seconds * rate_hz) + 1
    dt = 1.0 / rate_hz
    base = np.arange(n) * dt
    params = [
        (
            rng.uniform(0, 1),
            rng.uniform(80, 120),
            rng.uniform(0, 8),
            rng.uniform(0, 2 * np.pi),
            rng.uniform(0, 3),
            rng.uniform(0, 2 * np.pi),
            512 + rng.uniform(-40, 40),
        )
        for _ in range(n_servos)
    ]

    def jittered(offset):
        jit = rng.normal(0.0, jitter, n) if jitter > 0 else np.zeros(n)
        jit = np.clip(jit, -0.3 * dt, 0.3 * dt)
        return base + offset + jit

    if per_servo_t:
        t = np.column_stack([jittered(s * dt / (n_servos + 1)) for s in range(n_servos)])
    else:
        t = jittered(0.0)
    t2 = t if t.ndim == 2 else np.broadcast_to(t[:, None], (n, n_servos))
    goal = np.empty((n, n_servos))
    actual = np.empty((n, n_servos))
    for s in range(n_servos):
        ts = t2[:, s]
        goal[:, s] = _goal_traj(ts, s, gait_period, params)
        lagged = _goal_traj(ts - lag, s, gait_period, params)
        group = 0.0 if s % 6 in (0, 3, 4) else 0.5
        stance = np.sin(2 * np.pi * (ts / gait_period + group)) > 0
        load = rng.uniform(3.0, 12.0)
        actual[:, s] = lagged + load * stance + rng.normal(0.0, noise, n)
    if quantize:
        goal = np.round(goal)
        actual = np.round(actual)
    return t, goal, actual


def ref_level_body(
    p: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """docs/math.md §4 in NumPy: lstsq plane, unit basis, translation, leveled feet.

    Returns ``(rotation, translation, leveled feet, plane (a, b, c))`` for feet ``(n, 3)``.
    """
    a_mat = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
    (a, b, c), *_ = np.linalg.lstsq(a_mat, p[:, 2], rcond=None)
    bx, by, bz = np.array([1, 0, a]), np.array([-a * b, a * a + 1, b]), np.array([-a, -b, 1])
    rot = np.column_stack([v / np.linalg.norm(v) for v in (bx, by, bz)])
    n = len(p)
    sx, sy, sz = p.sum(axis=0)
    t = np.array(
        [
            (sx + a * sz) / (n * np.linalg.norm(bx)),
            (-a * b * sx + (a * a + 1) * sy + b * sz) / (n * np.linalg.norm(by)),
            c / np.linalg.norm(bz) + h,
        ]
    )
    return rot, t, p @ rot - t, np.array([a, b, c])
