"""Feature extraction (docs/math.md §1): hexfeat against the reference of tests/reference.py.

Cases:

1. ``window_features``: one window through the Python API, the raw 20 Hz samples around it
   in (~62 rows x 6 servos), 660 features out. Target: median <= 20 us.
   Beside the vectorised NumPy/SciPy reference (target >= 100x it) also the plain-Python
   loop reference (``loop_reference.py``, target >= 300x it; ~0.1 s a window, so a few
   rounds only).
2. ``recording_features``: every window (664) of a 10-minute recording (12 000 samples).
   Target: >= 50 000 windows/s on 2 cores.
3. ``recording_features`` on 2 cores against the same call with the process pinned to
   one CPU (every thread, rayon's included). Target: >= 1.8x.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from bench_meta import tag
from loop_reference import loop_window_features
from reference import ref_recording_features, ref_window_features

import hexfeat

WINDOW_CASE = "window_features: one window, ~62 raw samples x 6 servos -> 660 features"
RECORDING_CASE = "recording_features: 10-min recording, 12 000 samples -> 664 windows"
CORES_CASE = "recording_features: 2 cores against the same call pinned to 1 CPU"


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


@pytest.mark.benchmark(group="1 window_features")
def test_window_features_loop(benchmark, window_slices, config):
    """The plain-Python loop reference: a few rounds of a few windows (~0.1 s each)."""
    tag_window(benchmark, "loop reference", "loop_reference.loop_window_features (plain Python)")
    lists = [(t.tolist(), g.tolist(), a.tolist(), s) for t, g, a, s in window_slices[:4]]
    for (t, g, a, s), (tn, gn, an, _) in zip(lists, window_slices, strict=False):
        _check_close(np.array(loop_window_features(t, g, a, s)), ref_window_features(tn, gn, an, s))
    it = itertools.cycle(lists)

    def call():
        t, g, a, s = next(it)
        return loop_window_features(t, g, a, s)

    out = benchmark.pedantic(call, rounds=8, iterations=1)
    assert len(out) == config.n_features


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


# --- case 3: two cores against one ------------------------------------------------------


@contextmanager
def _one_cpu() -> Iterator[None]:
    """Every thread of this process (rayon's pool included) pinned to one CPU."""
    tasks = [int(t) for t in os.listdir("/proc/self/task")]
    before = {t: os.sched_getaffinity(t) for t in tasks}
    cpu = min(os.sched_getaffinity(0))
    for t in tasks:
        os.sched_setaffinity(t, {cpu})
    try:
        yield
    finally:
        for t, cpus in before.items():
            try:
                os.sched_setaffinity(t, cpus)
            except OSError:  # the thread has ended
                pass


def _tag_cores(benchmark, impl: str, label: str, n_windows: int) -> None:
    tag(
        benchmark,
        CORES_CASE,
        impl,
        items=n_windows,
        unit="window",
        target="≥ 1.8× the one-CPU rate",
        label=label,
    )
    benchmark.extra_info["target_min_ratio"] = 1.8


CORES = dict(group="2b recording_features cores", warmup=True)


@pytest.mark.skipif(
    not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2,
    reason="needs two CPUs and sched_setaffinity",
)
@pytest.mark.benchmark(**CORES)
def test_recording_cores_hexfeat(benchmark, recording, config):
    t, goal, actual = recording
    _, starts = hexfeat.recording_features(t, goal, actual, config)  # the pool exists
    _tag_cores(benchmark, "hexfeat", "hexfeat.recording_features (2 CPUs)", len(starts))
    benchmark.pedantic(hexfeat.recording_features, args=(t, goal, actual, config), rounds=10)


@pytest.mark.skipif(
    not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2,
    reason="needs two CPUs and sched_setaffinity",
)
@pytest.mark.benchmark(**CORES)
def test_recording_cores_baseline(benchmark, recording, config):
    t, goal, actual = recording
    X2, starts = hexfeat.recording_features(t, goal, actual, config)  # the pool exists
    _tag_cores(benchmark, "baseline", "hexfeat.recording_features pinned to 1 CPU", len(starts))
    with _one_cpu():
        X1, _ = benchmark.pedantic(
            hexfeat.recording_features, args=(t, goal, actual, config), rounds=10
        )
    np.testing.assert_array_equal(X1, X2)
