"""Phase bins and spectra over any channel: a feature set of PhaseBins + Spectrum over
the ten BorealTC-mini channels, against the same blocks in NumPy.

The ten runs of ``tests/data/borealtc-mini`` are resampled to 100 Hz and cut into 1.7-s
windows once; then timed per window:

- ``hexfeat``: :meth:`hexfeat.FeatureSet.transform` of ``PhaseBins`` (16 bins, phase
  from the minima of ``imu.az``, gait period 0.9 s) and ``Spectrum`` (25 bins) over all
  10 channels: 10 × (80 + 30) = 1 100 features a window, in Rust;
- ``baseline``: the same blocks in NumPy (``numpy.median``, ``numpy.std``,
  ``numpy.fft.rfft``), with the same gait phase.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag

from hexfeat.evaluation.borealtc import RATE_HZ, read_borealtc
from hexfeat.features.channels import Segments, cut_windows
from hexfeat.features.featureset import FeatureSet, PhaseBins, Spectrum
from hexfeat.features.servo import FeatureConfig, gait_phase

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
CASE = "feature set: PhaseBins + Spectrum over 10 BorealTC channels, 1.7-s window -> 1 100 features"
FS = FeatureSet(
    [
        PhaseBins(channels=["imu.*", "pro.*"], reference="imu.az", n_bins=16, gait_period_s=0.9),
        Spectrum(channels=["imu.*", "pro.*"], n_bins=25),
    ],
    rate_hz=RATE_HZ,
)


@pytest.fixture(scope="module")
def segments() -> list[Segments]:
    return [cut_windows(r.recording, 1.7, 1.7, RATE_HZ) for r in read_borealtc(MINI)]


def _numpy_phase_bins(x: np.ndarray, phi: np.ndarray, n_bins: int) -> np.ndarray:
    used = np.isfinite(phi) & (phi >= 0.0) & (phi < 360.0)
    bins = np.minimum(np.floor(phi[used] * n_bins / 360.0).astype(np.int64), n_bins - 1)
    xu = x[used]
    out = np.empty((x.shape[1], n_bins, 5))
    for b in range(n_bins):
        v = xu[bins == b]
        out[:, b, 0] = v.min(axis=0)
        out[:, b, 1] = v.max(axis=0)
        out[:, b, 2] = v.mean(axis=0)
        out[:, b, 3] = np.median(v, axis=0)
        out[:, b, 4] = v.std(axis=0, ddof=1) if v.shape[0] > 1 else 0.0
    return out.reshape(-1)


def _numpy_spectrum(x: np.ndarray, fs: float, n_bins: int) -> np.ndarray:
    n = x.shape[0]
    w = np.hamming(n)
    amp = np.abs(np.fft.rfft(w[:, None] * x, axis=0))[:n_bins] / w.sum()
    amp[1:] *= 2.0
    f = np.arange(n_bins) * fs / n
    shape = np.zeros((x.shape[1], 4))
    for j in range(x.shape[1]):
        total = amp[:, j].sum()
        if total == 0.0:
            continue
        p = amp[:, j] / total
        mu = float(f @ p)
        sd = math.sqrt(float(((f - mu) ** 2) @ p))
        shape[j] = [mu, sd, 0.0, 0.0]
        if sd > 0.0:
            shape[j, 2] = float(((f - mu) ** 3) @ p) / sd**3
            shape[j, 3] = float(((f - mu) ** 4) @ p) / sd**4
    return np.concatenate([amp.T.reshape(-1), shape.reshape(-1), (amp**2).sum(axis=0)])


def _baseline(segs: list[Segments]) -> np.ndarray:
    rows = []
    for s in segs:
        r = s.channels.index("imu.az")
        cfg = FeatureConfig(fs=s.rate_hz, gait_period=0.9)
        for a, n in zip(s.starts.tolist(), s.lengths.tolist(), strict=True):
            x = s.x[a : a + n]
            phi = gait_phase(x[:, r], cfg)
            rows.append(
                np.concatenate([_numpy_phase_bins(x, phi, 16), _numpy_spectrum(x, s.rate_hz, 25)])
            )
    return np.stack(rows)


def _n(segs: list[Segments]) -> int:
    return sum(len(s) for s in segs)


@pytest.mark.benchmark(group="featureset blocks", min_rounds=5, warmup=True)
def test_channel_blocks_hexfeat(benchmark, segments):
    X, names = FS.transform(segments)
    np.testing.assert_allclose(X, _baseline(segments), rtol=1e-9, atol=1e-9)
    tag(
        benchmark,
        CASE,
        "hexfeat",
        items=_n(segments),
        unit="window",
        label="FeatureSet.transform (Rust blocks)",
    )
    out = benchmark(lambda: FS.transform(segments)[0])
    assert out.shape == (_n(segments), 1100) and len(names) == 1100


@pytest.mark.benchmark(group="featureset blocks")
def test_channel_blocks_baseline(benchmark, segments):
    tag(
        benchmark,
        CASE,
        "baseline",
        items=_n(segments),
        unit="window",
        label="the same blocks in NumPy",
    )
    out = benchmark.pedantic(lambda: _baseline(segments), rounds=3, iterations=1)
    assert out.shape == (_n(segments), 1100)
