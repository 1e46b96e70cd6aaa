"""FeatureSet.transform through the core in one call per recording
(``_native.feature_set_segments``) against the extractors' own path, segment by segment
(forced here by subclasses, which the core does not take): bit for bit, and every error
still the extractors' own, naming the segment."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexfeat import _native
from hexfeat.errors import EmptyPhaseBinError, NonFiniteError, ShapeError
from hexfeat.evaluation.borealtc import read_borealtc
from hexfeat.features.channels import Segments, cut_windows
from hexfeat.features.featureset import FeatureSet, PeriodStats, PhaseBins, Spectrum

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


class OwnPeriodStats(PeriodStats):
    """PeriodStats through its Python transform (a subclass: not the core's)."""


class OwnPhaseBins(PhaseBins):
    pass


class OwnSpectrum(Spectrum):
    pass


def both(channels: list[str], reference: str) -> tuple[FeatureSet, FeatureSet]:
    def make(p: type, b: type, s: type) -> FeatureSet:
        return FeatureSet(
            [
                p(channels=channels),
                b(channels=channels[::-1], reference=reference, n_bins=3, gait_period_s=0.5),
                s(channels=channels[:1], n_bins=6),
            ]
        )

    return make(PeriodStats, PhaseBins, Spectrum), make(OwnPeriodStats, OwnPhaseBins, OwnSpectrum)


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


def test_borealtc_bit_for_bit() -> None:
    segs = [cut_windows(r.recording, 1.7, 0.85, 100.0) for r in read_borealtc(BOREAL)]
    core, own = both(["imu.*", "pro.*"], "imu.az")
    X, names = core.transform(segs)
    Y, names_own = own.transform(segs)
    assert names == names_own and X.shape[0] > 20
    np.testing.assert_array_equal(bits(X), bits(Y))
    assert len(core._specs) == 1 and next(iter(core._specs.values())) is not None
    assert all(v is None for v in own._specs.values())  # subclasses never reach the core
    again = pickle.loads(pickle.dumps(core))  # the native spec is not pickled, made anew
    assert again._specs == {}
    np.testing.assert_array_equal(bits(again.transform(segs)[0]), bits(X))


def segments(x: np.ndarray, rate: float, n: int, hop: int) -> Segments:
    starts = np.arange(0, x.shape[0] - n + 1, hop, dtype=np.int64)
    return Segments(
        t=np.arange(x.shape[0]) / rate,
        x=np.ascontiguousarray(x),
        channels=[f"s.c{j}" for j in range(x.shape[1])],
        rate_hz=rate,
        starts=starts,
        lengths=np.full(starts.size, n, dtype=np.int64),
    )


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_channels=st.integers(1, 4),
    n=st.integers(20, 120),
    hop=st.integers(7, 60),
)
def test_random_recordings_bit_for_bit(seed: int, n_channels: int, n: int, hop: int) -> None:
    rng = np.random.default_rng(seed)
    t = np.arange(400) / 50.0
    x = np.sin(2 * np.pi * 2.0 * t[:, None] + rng.uniform(0, 6, n_channels)) + rng.normal(
        scale=0.3, size=(400, n_channels)
    )
    seg = segments(x, 50.0, n, hop)
    core, own = both(seg.channels, seg.channels[0])
    try:
        want = own.transform(seg)[0]
    except (EmptyPhaseBinError, ValueError) as exc:
        # the core path fails the same way, with the extractors' message
        with pytest.raises(type(exc), match="segment" if "segment" in str(exc) else None):
            core.transform(seg)
        return
    np.testing.assert_array_equal(bits(core.transform(seg)[0]), bits(want))


def test_errors_are_the_extractors_own() -> None:
    rng = np.random.default_rng(3)
    x = rng.normal(size=(300, 2))
    seg = segments(x, 50.0, 60, 60)
    x[130, 1] = np.nan
    core, own = both(seg.channels, seg.channels[0])
    with pytest.raises(NonFiniteError) as got:
        core.transform(seg)
    with pytest.raises(NonFiniteError) as want:
        own.transform(seg)
    assert str(got.value) == str(want.value)
    # a flat reference: no gait cycle in the windows, named by segment as before
    flat = segments(np.ones((300, 2)), 50.0, 60, 60)
    with pytest.raises(ValueError) as got2:
        core.transform(flat)
    with pytest.raises(ValueError) as want2:
        own.transform(flat)
    assert type(got2.value) is type(want2.value) and str(got2.value) == str(want2.value)


def test_native_batch_checks_its_arguments() -> None:
    x = np.random.default_rng(0).normal(size=(100, 2))
    spec = FeatureSet([PeriodStats(channels=["*"])], rate_hz=50.0).native_spec(["a", "b"])
    s = np.array([0, 40], dtype=np.int64)
    n = np.array([40, 60], dtype=np.int64)
    out = _native.feature_set_segments(spec, x, s, n)
    assert out.shape == (2, 38)
    np.testing.assert_array_equal(out[1], _native.period_features(x[40:100].copy(), 50.0))
    with pytest.raises(ShapeError, match="expected 2 channels"):
        _native.feature_set_segments(spec, x[:, :1].copy(), s, n)
    with pytest.raises(ShapeError, match="one length per start"):
        _native.feature_set_segments(spec, x, s, n[:1].copy())
    with pytest.raises(ShapeError, match="must not be negative"):
        _native.feature_set_segments(spec, x, np.array([-1, 0], dtype=np.int64), n)
    with pytest.raises(ShapeError, match=r"starts\[1\]"):
        _native.feature_set_segments(spec, x, s, np.array([40, 61], dtype=np.int64))
    assert _native.feature_set_segments(spec, x, s[:0].copy(), n[:0].copy()).shape == (0, 38)
