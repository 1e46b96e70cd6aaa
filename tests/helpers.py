"""Helpers shared by the tests that compare hexfeat with the reference."""

from __future__ import annotations

import re

import numpy as np
from reference import ref_n_grid
from scipy.interpolate import PchipInterpolator

import hexfeat

DEFAULTS = dict(
    n_servos=6,
    fs=100.0,
    gait_period=0.9,
    cycles_per_window=3,
    n_phase_bins=16,
    n_freq_bins=25,
    phase_servo=0,
)


def make_cfg(**kw):
    """(hexfeat.FeatureConfig, full keyword dict for the reference functions)."""
    full = {**DEFAULTS, **kw}
    return hexfeat.FeatureConfig(**full), full


def grid_error_scale(t, goal, actual, t_start, fs=100.0, gait_period=0.9, cycles_per_window=3, **_):
    """max(1, max|e|) of the window's grid error, computed with SciPy."""
    t = np.asarray(t, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    actual = np.asarray(actual, dtype=np.float64)
    n = ref_n_grid(cycles_per_window, gait_period, fs)
    grid = float(t_start) + np.arange(n) / fs
    if t.ndim == 1:
        e = PchipInterpolator(t, actual, axis=0)(grid) - PchipInterpolator(t, goal, axis=0)(grid)
    else:
        e = np.column_stack(
            [
                PchipInterpolator(t[:, s], actual[:, s])(grid)
                - PchipInterpolator(t[:, s], goal[:, s])(grid)
                for s in range(goal.shape[1])
            ]
        )
    return max(1.0, float(np.max(np.abs(e))))


def assert_features_close(got, ref, scale):
    """Relative agreement to 1e-9.

    The absolute term 1e-9*scale (scale = max(1, max|e|)) covers features that are
    zero by cancellation -- e.g. the std of a constant error, a tiny spectral
    amplitude of a bin that leaks almost nothing, a centroid/skewness of a nearly
    symmetric spectrum -- where any two correct implementations differ by rounding
    noise of order eps*scale, which is huge *relative* to a true value of ~0.
    """
    got = np.asarray(got)
    ref = np.asarray(ref)
    assert got.shape == ref.shape, (got.shape, ref.shape)
    assert got.dtype == np.float64, got.dtype
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9 * scale)


def names_arg(exc_info, name):
    """True if the exception message names the argument `name` as a whole word."""
    msg = str(exc_info.value)
    return re.search(r"(?<![A-Za-z0-9_])" + re.escape(name) + r"(?![A-Za-z0-9_])", msg) is not None
