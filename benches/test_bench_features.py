"""Feature extraction (docs/math.md §1): hexfeat against the reference of tests/reference.py.

Cases:

1. ``window_features``: one window through the Python API, the raw 20 Hz samples around it
   in (~62 rows x 6 servos), 660 features out. Target: median <= 20 us.
2. ``recording_features``: every window (664) of a 10-minute recording (12 000 samples).
   Target: >= 50 000 windows/s on 2 cores.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bench_meta import tag
from reference import ref_recording_features, ref_window_features

import hexfeat

WINDOW_CASE = "window_features: one window, ~62 raw samples x 6 servos -> 660 features"
RECORDING_CASE = "recording_features: 10-min recording, 12 000 samples -> 664 windows"


def _check_close(got: np.ndarray, want: np.ndarray) -> None:
    """Sanity check (not a conformance test): both sides computed the same numbers."""
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-7 * max(1.0, np.abs(want).max()))


def _cycled(fn, slices):
    it = itertools.cycle(slices)

    def call():
        t, goal, actual, start = next(it)
        return fn(t, goal, actual, start)

    return call


# --- case 1: one window -----------------------------------------------------------------


def tag_window(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        WINDOW_CASE,
        impl,
        items=1,
        unit="window",
        target="median ≤ 20 µs",
        target_max_median_s=20e-6,
        label=label,
    )


@pytest.mark.benchmark(group="1 window_features", min_time=0.0002, warmup=True)
def test_window_features_hexfeat(benchmark, window_slices, config):
    for t, goal, actual, start in window_slices:
        _check_close(
            hexfeat.window_features(t, goal, actual, start, config),
            ref_window_features(t, goal, actual, start),
        )
    tag_window(benchmark, "hexfeat", "hexfeat.window_features")
    out = benchmark(_cycled(hexfeat.window_features, window_slices))
    assert out.shape == (config.n_features,)


@pytest.mark.benchmark(group="1 window_features", warmup=True)
def test_window_features_baseline(benchmark, window_slices, config):
    tag_window(benchmark, "baseline", "reference.ref_window_features (NumPy/SciPy)")
    out = benchmark(_cycled(ref_window_features, window_slices))
    assert out.shape == (config.n_features,)


# --- case 2: a whole recording ----------------------------------------------------------


def tag_recording(benchmark, impl: str, label: str, n_windows: int) -> None:
    tag(
        benchmark,
        RECORDING_CASE,
        impl,
        items=n_windows,
        unit="window",
        target="≥ 50 000 windows/s (2 cores)",
        target_min_rate=50_000.0,
        label=label,
    )


@pytest.mark.benchmark(group="2 recording_features", min_rounds=20, warmup=True)
def test_recording_features_hexfeat(benchmark, recording, config):
    t, goal, actual = recording
    _, starts = hexfeat.recording_features(t, goal, actual, config)
    tag_recording(benchmark, "hexfeat", "hexfeat.recording_features", len(starts))
    X, _ = benchmark(hexfeat.recording_features, t, goal, actual, config)
    assert X.shape == (len(starts), config.n_features)


@pytest.mark.benchmark(group="2 recording_features")
def test_recording_features_baseline(benchmark, recording, config):
    t, goal, actual = recording
    # ~0.7 s a call: a few rounds only
    R, starts = benchmark.pedantic(
        ref_recording_features, args=(t, goal, actual), rounds=3, iterations=1
    )
    tag_recording(
        benchmark, "baseline", "reference.ref_recording_features (NumPy/SciPy)", len(starts)
    )
    X, starts_hex = hexfeat.recording_features(t, goal, actual, config)
    np.testing.assert_array_equal(starts_hex, starts)
    _check_close(X, R)
