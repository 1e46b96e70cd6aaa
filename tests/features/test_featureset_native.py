"""FeatureSet.native_spec: the core's feature set over resolved channel indices gives,
window by window, the features of FeatureSet.transform bit for bit (BorealTC-mini, the
simulated quadruped's three extractors, random data and random sets)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hexfeat
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.features.channels import MultiChannelRecording, Segments, Sensor, cut_windows
from hexfeat.features.featureset import Extractor, FeatureSet, PeriodStats, PhaseBins, Spectrum

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def windows_equal(fs: FeatureSet, seg: Segments) -> int:
    X, _ = fs.transform(seg)
    spec = fs.native_spec(seg.channels)
    assert spec.n_features == X.shape[1] and spec.n_channels == len(seg.channels)
    for i, (s, n) in enumerate(zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)):
        f = spec.window(np.ascontiguousarray(seg.x[s : s + n]))
        np.testing.assert_array_equal(f.view(np.uint64), X[i].view(np.uint64))
    return len(seg)


def test_borealtc_windows_bit_for_bit():
    runs = read_borealtc(BOREAL)
    fs = export_shipped_model(borealtc_windows(runs)).feature_set
    assert sum(windows_equal(fs, cut_windows(r.recording, 1.7, 0.85, 100.0)) for r in runs) > 20


def segments(x: np.ndarray, channels: list[str], rate: float, n: int, hop: int) -> Segments:
    starts = np.arange(0, x.shape[0] - n + 1, hop, dtype=np.int64)
    return Segments(
        t=np.arange(x.shape[0]) / rate,
        x=np.ascontiguousarray(x),
        channels=channels,
        rate_hz=rate,
        starts=starts,
        lengths=np.full(starts.size, n, dtype=np.int64),
    )


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_channels=st.integers(1, 5),
    n=st.integers(40, 160),
    rate=st.sampled_from([20.0, 50.0, 100.0, 33.3]),
    n_phase=st.integers(1, 6),
    n_freq=st.integers(1, 12),
    kinds=st.lists(st.sampled_from(["period", "phase", "spectrum"]), min_size=1, max_size=3),
)
def test_random_sets_on_random_data(seed, n_channels, n, rate, n_phase, n_freq, kinds):
    rng = np.random.default_rng(seed)
    k = np.arange(3 * n)[:, None]
    # a gait-like reference (minima every 0.9 s; PhaseBins needs P fs >= 16 for its
    # FeatureConfig) plus noise, other channels random walks
    x = np.cumsum(rng.normal(size=(3 * n, n_channels)), axis=0)
    x[:, 0] = np.sin(2 * np.pi * k[:, 0] / (0.9 * rate)) + 0.05 * rng.normal(size=3 * n)
    channels = [f"s.c{j}" for j in range(n_channels)]
    picked = sorted(set(rng.choice(channels, size=min(2, n_channels), replace=False).tolist()))
    extractors = []
    for kind in dict.fromkeys(kinds):
        if kind == "period":
            extractors.append(PeriodStats(channels=picked))
        elif kind == "phase":
            extractors.append(
                PhaseBins(channels=picked, reference="s.c0", n_bins=n_phase, gait_period_s=0.9)
            )
        elif n_freq <= n // 2 + 1:
            extractors.append(Spectrum(channels=["s.*"], n_bins=n_freq))
    if not extractors:
        extractors.append(PeriodStats(channels=["s.c0"]))
    fs = FeatureSet(extractors, rate_hz=rate)
    seg = segments(x, channels, rate, n, max(1, n // 3))
    try:
        fs.transform(seg)
    except hexfeat.GaitPhaseError:
        # the core raises the same for the same window
        spec = fs.native_spec(channels)
        bad = []
        for s in seg.starts.tolist():
            try:
                spec.window(np.ascontiguousarray(seg.x[s : s + n]))
            except hexfeat.GaitPhaseError:
                bad.append(s)
        assert bad
        return
    windows_equal(fs, seg)


def test_native_spec_errors():
    fs = FeatureSet([PhaseBins(channels=["a.x"], reference="a.y")], rate_hz=10.0)
    with pytest.raises(hexfeat.InputError, match=r"reference: unknown channel 'a\.y'"):
        fs.native_spec(["a.x"])
    with pytest.raises(hexfeat.ConfigError, match="rate_hz"):
        FeatureSet([PeriodStats(channels=["a.x"])]).native_spec(["a.x"])
    spec = FeatureSet([PeriodStats(channels=["a.*"])], rate_hz=10.0).native_spec(["a.x", "a.y"])
    with pytest.raises(hexfeat.ShapeError, match="x: expected 2 channels"):
        spec.window(np.zeros((10, 3)))
    with pytest.raises(hexfeat.NonFiniteError):
        spec.window(np.full((10, 2), np.nan))
    with pytest.raises(hexfeat.ConfigError, match=r"blocks\[0\]"):
        hexfeat._native.FeatureSetSpec([("Wavelet", [0])], 1, 10.0)
    with pytest.raises(hexfeat.HexfeatError):
        hexfeat._native.FeatureSetSpec([("PeriodStats", [3])], 2, 10.0)


def test_sensors_at_other_rates():
    t = np.arange(0, 6, 0.02)
    rec = MultiChannelRecording(
        [
            Sensor("imu", t, np.column_stack([np.sin(7 * t), np.cos(3 * t)]), ["a", "b"]),
            Sensor("leg", t[::3], np.sin(9 * t[::3]) + t[::3], ["knee"]),
        ]
    )
    fs = FeatureSet(
        [
            PeriodStats(channels=["imu.*"]),
            PhaseBins(
                channels=["leg.knee", "imu.a"], reference="imu.a", n_bins=3, gait_period_s=0.9
            ),
            Spectrum(channels=["leg.*"], n_bins=7),
        ],
        rate_hz=50.0,
    )
    assert windows_equal(fs, cut_windows(rec, 1.0, 0.3, 50.0)) > 10


class Boom(Extractor):
    """An extractor the core does not have: the first sample of each channel, or an
    error chosen by the first sample."""

    kind = "Boom"

    def names(self, chans: list[str]) -> list[str]:
        return [f"{c}.first" for c in chans]

    def transform(self, seg: Segments, chans: list[str]) -> np.ndarray:
        if seg.x[0, 0] > 100:
            raise RuntimeError("disk on fire")
        if seg.x[0, 0] < -100:
            raise hexfeat.GaitPhaseError("no cycle here")
        idx = [seg.channels.index(c) for c in chans]
        return np.stack([seg.x[s, idx] for s in seg.starts.tolist()])


def test_an_extractor_the_core_does_not_have_runs_through_its_transform():
    fs = FeatureSet([PeriodStats(channels=["a.x"]), Boom(channels=["a.*"])], rate_hz=10.0)
    x = np.cumsum(np.random.default_rng(3).normal(size=(90, 2)), axis=0)
    assert windows_equal(fs, segments(x, ["a.x", "a.y"], 10.0, 30, 10)) == 7
    spec = fs.native_spec(["a.x", "a.y"])
    with pytest.raises(RuntimeError, match="disk on fire"):
        spec.window(np.full((30, 2), 1000.0))
    with pytest.raises(hexfeat.GaitPhaseError, match="no cycle here"):
        spec.window(np.full((30, 2), -1000.0))
