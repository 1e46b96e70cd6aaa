"""The window rule's two offline roads: BorealTC windows from the recordings.

The ten runs of ``tests/data/borealtc-mini`` (1.7-s windows, hop 1.7 s, 100 Hz, the 190
period features), from the recordings, resampling and cutting included:

- ``hexfeat``: :meth:`FeatureSet.transform_recording` (each window on its own grid
  ``t_m + k / rate``, slopes once per recording, windows in parallel in the core,
  nothing stacked);
- ``stacked windows`` (context): :func:`hexfeat.cut_windows` (the windows interpolated
  and stacked) then :meth:`FeatureSet.transform`;
- ``baseline``: the same spec in NumPy/SciPy (``window_baseline.py``: the window rule,
  ``scipy.interpolate.PchipInterpolator`` of each sensor at every window's grid,
  ``ref_period`` per window);
- the interpolation alone: ``_native.rule_windows`` (``hexfeat``) against SciPy's PCHIP
  at the same grids (``baseline``) and ``_native.resample_sensors`` (one common grid, as
  ``cut_periods`` cuts; context).

The features of the two roads are equal bit for bit and within 1e-7 of the baseline
(checked here). Issue 17's target: <= 50 us a window.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag
from window_baseline import rule_windows_scipy, window_features_scipy

from hexfeat import _native
from hexfeat.evaluation.borealtc import RATE_HZ, default_feature_set, read_borealtc
from hexfeat.features.channels import MultiChannelRecording, cut_windows

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
CASE = "BorealTC 1.7-s windows from the recordings (resample + cut + 190 features)"
CASE_I = "BorealTC 1.7-s windows: the interpolation alone"


@pytest.fixture(scope="module")
def recs() -> list[MultiChannelRecording]:
    return [r.recording for r in read_borealtc(MINI)]


def _n(recs: list[MultiChannelRecording]) -> int:
    return sum(len(cut_windows(r, 1.7, 1.7, RATE_HZ, grid="window")) for r in recs)


def _stacked(recs: list[MultiChannelRecording]) -> np.ndarray:
    fs = default_feature_set()
    return np.vstack([fs.transform(cut_windows(r, 1.7, 1.7, RATE_HZ))[0] for r in recs])


def _rule(recs: list[MultiChannelRecording]) -> np.ndarray:
    fs = default_feature_set()
    return np.vstack([fs.transform_recording(r, 1.7, 1.7)[0] for r in recs])


def _baseline(recs: list[MultiChannelRecording]) -> np.ndarray:
    return window_features_scipy(recs, 1.7, 1.7, RATE_HZ)


@pytest.mark.benchmark(group="window rule borealtc", min_rounds=5, warmup=True)
def test_stacked_windows(benchmark, recs):
    tag(
        benchmark,
        CASE,
        "stacked windows",
        items=_n(recs),
        unit="window",
        label="cut_windows + transform",
    )
    out = benchmark(lambda: _stacked(recs))
    assert out.shape[1] == 190


@pytest.mark.benchmark(group="window rule borealtc", min_rounds=5, warmup=True)
def test_window_rule(benchmark, recs):
    n = _n(recs)
    tag(
        benchmark,
        CASE,
        "hexfeat",
        items=n,
        unit="window",
        label="transform_recording",
        target="≤ 50 µs a window",
        target_max_median_s=50e-6 * n,
    )
    a, b = _stacked(recs), _rule(recs)
    assert a.shape == b.shape
    np.testing.assert_array_equal(b, a)
    np.testing.assert_allclose(b, _baseline(recs), rtol=1e-7, atol=1e-7)
    out = benchmark(lambda: _rule(recs))
    assert out.shape[1] == 190


@pytest.mark.benchmark(group="window rule borealtc")
def test_window_rule_baseline(benchmark, recs):
    tag(
        benchmark,
        CASE,
        "baseline",
        items=_n(recs),
        unit="window",
        label="the window rule + SciPy PchipInterpolator + ref_period per window",
    )
    out = benchmark.pedantic(lambda: _baseline(recs), rounds=3, iterations=1)
    assert out.shape == (_n(recs), 190)


def _args(r: MultiChannelRecording) -> tuple[list[np.ndarray], list[np.ndarray]]:
    return [s.t for s in r.sensors], [s.data for s in r.sensors]


@pytest.mark.benchmark(group="window rule interpolation", min_rounds=5, warmup=True)
def test_interpolation_common_grid(benchmark, recs):
    tag(benchmark, CASE_I, "common grid", items=_n(recs), unit="window", label="resample_sensors")
    args = [_args(r) for r in recs]
    benchmark(lambda: [_native.resample_sensors(t, d, RATE_HZ) for t, d in args])


@pytest.mark.benchmark(group="window rule interpolation", min_rounds=5, warmup=True)
def test_interpolation_window_rule(benchmark, recs):
    tag(benchmark, CASE_I, "hexfeat", items=_n(recs), unit="window", label="rule_windows")
    args = [_args(r) for r in recs]
    for (t, d), r in zip(args, recs, strict=True):
        x, _ = rule_windows_scipy(r.sensors, 1.7, 1.7, RATE_HZ)
        got = _native.rule_windows(t, d, 1.7, 1.7, RATE_HZ)[0]
        np.testing.assert_allclose(got, x, rtol=1e-9, atol=1e-9)
    benchmark(lambda: [_native.rule_windows(t, d, 1.7, 1.7, RATE_HZ) for t, d in args])


@pytest.mark.benchmark(group="window rule interpolation", min_rounds=5, warmup=True)
def test_interpolation_baseline(benchmark, recs):
    tag(
        benchmark,
        CASE_I,
        "baseline",
        items=_n(recs),
        unit="window",
        label="the window rule + SciPy PchipInterpolator at every window's grid",
    )
    benchmark(lambda: [rule_windows_scipy(r.sensors, 1.7, 1.7, RATE_HZ) for r in recs])
