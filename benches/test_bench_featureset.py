"""Feature time per BorealTC window through a feature set, against NumPy/SciPy.

The ten runs of ``tests/data/borealtc-mini`` are resampled to 100 Hz and cut into
1.7-s windows (hop 1.7 s) once; then timed:

- ``hexfeat``: :meth:`hexfeat.FeatureSet.transform` of the BorealTC feature set
  (Hoffmann's 19 period features of the 10 channels, 190 per window; one
  ``period_features_batch`` call per run);
- ``baseline``: the same 190 features by the NumPy/SciPy reference of
  ``tests/features/test_period_features.py`` (``ref_period``), window after window.

The report gives both per window and their ratio. No target: this is the cost of the
generic multi-channel path on real recordings (sampling jitter, two rates).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag
from test_period_features import ref_period

from hexfeat.evaluation.borealtc import RATE_HZ, default_feature_set, read_borealtc
from hexfeat.features.channels import Segments, cut_windows

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
CASE = "feature set: BorealTC 1.7-s window, 10 channels -> 190 period features"


@pytest.fixture(scope="module")
def segments() -> list[Segments]:
    return [cut_windows(r.recording, 1.7, 1.7, RATE_HZ) for r in read_borealtc(MINI)]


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
