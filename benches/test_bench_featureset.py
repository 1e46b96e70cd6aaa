"""Feature time per BorealTC window through a feature set, against NumPy/SciPy.

The ten runs of ``tests/data/borealtc-mini`` are resampled to 100 Hz and cut into
1.7-s windows (hop 1.7 s) once; then timed:

- ``hexfeat``: :meth:`hexfeat.FeatureSet.transform` of the BorealTC feature set
  (Hoffmann's 19 period features of the 10 channels, 190 per window; one
  ``period_features_batch`` call per run);
- ``baseline``: the same 190 features by the NumPy/SciPy reference of
  ``tests/features/test_period_features.py`` (``ref_period``), window after window.

The report gives both per window and their ratio; a third row times the Rust kernel
alone (``hexfeat._native.period_features_batch`` of each run's grid, no feature set):
issue 17's target is ``FeatureSet.transform`` within 1.3x of it.

A second case times a window from the recordings themselves: ``cut_windows`` (its
default, the window rule: both sensors PCHIP-interpolated at each window's 100-Hz grid,
the windows stacked, in the core) and the transform, against SciPy's
``PchipInterpolator`` at the same grid times and ``ref_period`` (``window_baseline.py``:
the window rule in NumPy). Target (issue 17):
<= 50 µs a window.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag
from test_period_features import ref_period
from window_baseline import window_features_scipy

from hexfeat import _native
from hexfeat.evaluation.borealtc import RATE_HZ, BorealRun, default_feature_set, read_borealtc
from hexfeat.features.channels import Segments, cut_windows

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
CASE = "feature set: BorealTC 1.7-s window, 10 channels -> 190 period features"
CUT_CASE = "BorealTC window from the recording: resample, cut, 190 period features"


@pytest.fixture(scope="module")
def runs() -> list[BorealRun]:
    return read_borealtc(MINI)


@pytest.fixture(scope="module")
def segments(runs) -> list[Segments]:
    return [cut_windows(r.recording, 1.7, 1.7, RATE_HZ) for r in runs]


def _n(segs: list[Segments]) -> int:
    return sum(len(s) for s in segs)


def _baseline(segs: list[Segments]) -> np.ndarray:
    rows = [
        ref_period(s.x[a : a + n], s.rate_hz)
        for s in segs
        for a, n in zip(s.starts.tolist(), s.lengths.tolist(), strict=True)
    ]
    return np.stack(rows)


@pytest.mark.benchmark(group="featureset borealtc", min_rounds=10, warmup=True)
def test_featureset_borealtc_hexfeat(benchmark, segments):
    tag(benchmark, CASE, "hexfeat", items=_n(segments), unit="window", label="FeatureSet.transform")
    X, names = default_feature_set().transform(segments)
    np.testing.assert_allclose(X, _baseline(segments), rtol=1e-9, atol=1e-9)
    fs = default_feature_set()
    out = benchmark(lambda: fs.transform(segments)[0])
    assert out.shape == (_n(segments), 190) and len(names) == 190


@pytest.mark.benchmark(group="featureset borealtc")
def test_featureset_borealtc_baseline(benchmark, segments):
    tag(
        benchmark,
        CASE,
        "baseline",
        items=_n(segments),
        unit="window",
        label="ref_period per window (NumPy/SciPy)",
    )
    out = benchmark.pedantic(lambda: _baseline(segments), rounds=3, iterations=1)
    assert out.shape == (_n(segments), 190)


@pytest.mark.benchmark(group="featureset borealtc", min_rounds=10, warmup=True)
def test_featureset_borealtc_kernels(benchmark, segments):
    tag(
        benchmark,
        CASE,
        "kernel alone",
        items=_n(segments),
        unit="window",
        label="_native.period_features_batch per run (no feature set)",
    )

    def kernels() -> list[np.ndarray]:
        return [
            _native.period_features_batch(s.x, s.rate_hz, s.starts, s.lengths) for s in segments
        ]

    out = benchmark(kernels)
    np.testing.assert_array_equal(np.vstack(out), default_feature_set().transform(segments)[0])


def _cut_baseline(runs: list[BorealRun]) -> np.ndarray:
    """SciPy PCHIP of every sensor at each window's grid (the window rule in NumPy), then
    ``ref_period`` (``window_baseline.py``)."""
    return window_features_scipy([r.recording for r in runs], 1.7, 1.7, RATE_HZ)


@pytest.mark.benchmark(group="featureset borealtc cut", min_rounds=10, warmup=True)
def test_featureset_borealtc_cut_hexfeat(benchmark, runs, segments):
    tag(
        benchmark,
        CUT_CASE,
        "hexfeat",
        items=_n(segments),
        unit="window",
        target="≤ 50 µs a window",
        target_max_median_s=50e-6 * _n(segments),
        label="cut_windows + FeatureSet.transform per run",
    )
    fs = default_feature_set()

    def cut_and_transform() -> np.ndarray:
        return fs.transform([cut_windows(r.recording, 1.7, 1.7, RATE_HZ) for r in runs])[0]

    np.testing.assert_allclose(cut_and_transform(), _cut_baseline(runs), rtol=1e-7, atol=1e-7)
    out = benchmark(cut_and_transform)
    assert out.shape == (_n(segments), 190)


@pytest.mark.benchmark(group="featureset borealtc cut")
def test_featureset_borealtc_cut_baseline(benchmark, runs, segments):
    tag(
        benchmark,
        CUT_CASE,
        "baseline",
        items=_n(segments),
        unit="window",
        label="SciPy PchipInterpolator onto the grid + ref_period per window",
    )
    out = benchmark.pedantic(lambda: _cut_baseline(runs), rounds=3, iterations=1)
    assert out.shape == (_n(segments), 190)
