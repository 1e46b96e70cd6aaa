"""The window rule's two offline roads: BorealTC windows from the recordings.

The ten runs of ``tests/data/borealtc-mini`` (1.7-s windows, hop 1.7 s, 100 Hz, the 190
period features), from the recordings, resampling and cutting included:

- ``stacked windows``: :func:`hexfeat.cut_windows` (the windows interpolated and
  stacked) then :meth:`FeatureSet.transform`;
- ``window rule``: :meth:`FeatureSet.transform_recording` (each window on its own grid
  ``t_m + k / rate``, slopes once per recording, windows in parallel in the core,
  nothing stacked);
- the interpolation alone: ``_native.resample_sensors`` (one common grid, as
  ``cut_periods`` cuts) against ``_native.rule_windows``.

The features of the two roads are equal bit for bit (checked here; the period features
are checked against their NumPy reference in ``test_bench_featureset.py``). Issue 17's
target: <= 50 us a window.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag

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
    tag(
        benchmark,
        CASE,
        "window rule",
        items=_n(recs),
        unit="window",
        label="transform_recording",
        target="<= 50 us a window",
    )
    a, b = _stacked(recs), _rule(recs)
    assert a.shape == b.shape
    np.testing.assert_array_equal(b, a)
    out = benchmark(lambda: _rule(recs))
    assert out.shape[1] == 190


def _args(r: MultiChannelRecording) -> tuple[list[np.ndarray], list[np.ndarray]]:
    return [s.t for s in r.sensors], [s.data for s in r.sensors]


@pytest.mark.benchmark(group="window rule interpolation", min_rounds=5, warmup=True)
def test_interpolation_common_grid(benchmark, recs):
    tag(benchmark, CASE_I, "common grid", items=_n(recs), unit="window", label="resample_sensors")
    args = [_args(r) for r in recs]
    benchmark(lambda: [_native.resample_sensors(t, d, RATE_HZ) for t, d in args])


@pytest.mark.benchmark(group="window rule interpolation", min_rounds=5, warmup=True)
def test_interpolation_window_rule(benchmark, recs):
    tag(benchmark, CASE_I, "window rule", items=_n(recs), unit="window", label="rule_windows")
    args = [_args(r) for r in recs]
    benchmark(lambda: [_native.rule_windows(t, d, 1.7, 1.7, RATE_HZ) for t, d in args])
