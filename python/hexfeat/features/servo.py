"""The servo-error window features of Best et al. 2013 (docs/math.md §1).

All functions take timestamps ``t`` in seconds, shape ``(n,)`` shared by all servos or
``(n, S)`` one column per servo, and ``goal`` / ``actual`` positions of shape ``(n, S)``
in any unit (AX-12 ticks, radians). The heavy lifting runs in Rust.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError

FeatureConfig = _native.FeatureConfig
DEFAULT_CONFIG = FeatureConfig()

__all__ = [
    "DEFAULT_CONFIG",
    "FeatureConfig",
    "gait_phase",
    "pchip",
    "recording_features",
    "window_error",
    "window_features",
]

Array = npt.NDArray[np.float64]


def _config(config: Any) -> FeatureConfig:
    if config is None:
        return DEFAULT_CONFIG
    if not isinstance(config, FeatureConfig):
        raise ConfigError(f"config: expected a hexfeat.FeatureConfig, got {type(config).__name__}")
    return config


def pchip(x: Any, y: Any, xq: Any) -> Array:
    """Monotone piecewise cubic Hermite interpolation, as ``scipy.interpolate.PchipInterpolator``.

    ``x`` (strictly increasing) and ``y`` are 1-D of equal length >= 2. ``xq`` may have
    any shape, as in SciPy: the result has the shape of ``xq`` (a scalar ``xq`` gives a
    0-d array). Every query must lie inside ``[x[0], x[-1]]`` (no extrapolation).
    """
    q = as_f64("xq", xq)
    out = _native.pchip(as_f64("x", x, 1), as_f64("y", y, 1), q.reshape(-1))
    return out.reshape(q.shape)


def gait_phase(g: Any, config: FeatureConfig | None = None) -> Array:
    """Gait phase in degrees of every sample of ``g``, NaN where unused.

    ``g`` is the reference servo's goal on the window grid (1-D). Minima of ``g`` at
    least ``config.min_spacing`` samples apart start the cycles (docs/math.md §1 "Gait phase").
    Raises :class:`~hexfeat.GaitPhaseError` when ``g`` has no minimum.
    """
    return _native.gait_phase(as_f64("g", g, 1), _config(config))


def window_features(
    t: Any, goal: Any, actual: Any, t_start: float, config: FeatureConfig | None = None
) -> Array:
    """The ``config.n_features`` features (660 by default) of the window starting at ``t_start``.

    The window covers ``config.n_grid`` grid points ``t_start + k / fs``; all of them
    must lie inside every servo's timestamps. Pass the samples around the window (or
    the whole recording: the result is the same).
    """
    return _native.window_features(
        as_f64("t", t, (1, 2)),
        as_f64("goal", goal, 2),
        as_f64("actual", actual, 2),
        t_start,
        _config(config),
    )


def recording_features(
    t: Any,
    goal: Any,
    actual: Any,
    config: FeatureConfig | None = None,
    hop: float | None = None,
    *,
    on_phase_error: str = "raise",
) -> tuple[Array, Array]:
    """Features of every window of a recording, computed in parallel with the GIL released.

    Windows start at ``t_first + m * hop`` (``t_first``: the latest first timestamp of
    the servos) while they fit before the earliest last timestamp. ``hop`` defaults to
    the gait period. ``on_phase_error="skip"`` leaves out windows whose gait phase
    cannot be found (robot standing still) instead of raising.

    Returns ``(X, starts)``: ``X`` of shape ``(n_windows, n_features)`` and the window
    start times in seconds.
    """
    cfg = _config(config)
    if on_phase_error not in ("raise", "skip"):
        raise ConfigError(f"on_phase_error: expected 'raise' or 'skip', got {on_phase_error!r}")
    return _native.recording_features(
        as_f64("t", t, (1, 2)),
        as_f64("goal", goal, 2),
        as_f64("actual", actual, 2),
        cfg,
        cfg.gait_period if hop is None else hop,
        on_phase_error == "skip",
    )


def window_error(
    t: Any, goal: Any, actual: Any, t_start: float, config: FeatureConfig | None = None
) -> tuple[Array, Array, Array]:
    """The servo error and gait phase on a window's grid, for plots and inspection.

    Returns ``(grid_t, e, phase)``: grid times ``(N,)`` in seconds, the error
    ``actual - goal`` of shape ``(N, S)``, and the phase in degrees ``(N,)`` (NaN where
    unused).
    """
    cfg = _config(config)
    e, phase = _native.window_error(
        as_f64("t", t, (1, 2)), as_f64("goal", goal, 2), as_f64("actual", actual, 2), t_start, cfg
    )
    grid = float(t_start) + np.arange(cfg.n_grid) / cfg.fs  # t_start checked by the native call
    return grid, e, phase
