"""The window rule against the common grid: BorealTC windows from the recordings.

The ten runs of ``tests/data/borealtc-mini`` (1.7-s windows, hop 1.7 s, 100 Hz, the 190
period features), from the recordings, resampling and cutting included:

- ``common grid``: :func:`hexfeat.cut_windows` (one global PCHIP resampling, windows
  on grid samples ``round(m hop rate)``) then :meth:`FeatureSet.transform`;
- ``window rule``: :meth:`FeatureSet.transform_recording` (each window on its own grid
  ``t_m + k / rate``, slopes once per recording, windows in parallel in the core);
- the interpolation alone: ``_native.resample_sensors`` against ``_native.rule_windows``.

The features of the two rules differ by float rounding only (checked here against each
other to 1e-9 relative; the period features are checked against their NumPy reference
in ``test_bench_featureset.py``). Issue 17's target: <= 50 us a window.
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


def _common(recs: list[MultiChannelRecording]) -> np.ndarray:
    fs = default_feature_set()
    return np.vstack(
        [fs.transform(cut_windows(r, 1.7, 1.7, RATE_HZ, grid="common"))[0] for r in recs]
    )


def _rule(recs: list[MultiChannelRecording]) -> np.ndarray:
    fs = default_feature_set()
    return np.vstack([fs.transform_recording(r, 1.7, 1.7)[0] for r in recs])


@pytest.mark.benchmark(group="window rule borealtc", min_rounds=5, warmup=True)
def test_common_grid(benchmark, recs):
    tag(
        benchmark,
        CASE,
        "common grid",
        items=_n(recs),
        unit="window",
        label="cut_windows + transform",
    )
    out = benchmark(lambda: _common(recs))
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
    a, b = _common(recs), _rule(recs)
    assert a.shape == b.shape
    np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9)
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
