"""The run-transfer blocks ``Demeaned``, ``SpeedNormalised`` and ``GravityAligned``
(docs/math.md §5) as the core computes them, against NumPy references written here
(demeaning, the division by ``v̄ + floor``, the gravity-aligned channels) over the
period features' NumPy/SciPy reference (``test_period_features.ref_channel``), on
BorealTC-mini and on hypothesis data; their description checked by the core; every
road (``transform``, the window rule, the stream) the same numbers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_period_features import ref_channel

import hexfeat
from hexfeat import _native
from hexfeat.evaluation.borealtc import IMU_CHANNELS, read_borealtc
from hexfeat.features import (
    Demeaned,
    FeatureSet,
    GravityAligned,
    PeriodStats,
    Segments,
    SpeedNormalised,
    cut_windows,
)
from hexfeat.features.invariant import DEMEANED_FEATURES, SPEED_SCALED_FEATURES
from hexfeat.features.period import PERIOD_FEATURES

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"
KEEP_DEMEANED = [PERIOD_FEATURES.index(f) for f in DEMEANED_FEATURES]
KEEP_SCALED = [PERIOD_FEATURES.index(f) for f in SPEED_SCALED_FEATURES]


def ref_demeaned(x: np.ndarray, fs: float) -> np.ndarray:
    """17 features per column of the window ``x`` ``(n, k)``: the period features of
    the column minus its NumPy mean."""
    return np.concatenate(
        [ref_channel(x[:, j] - x[:, j].mean(), fs)[KEEP_DEMEANED] for j in range(x.shape[1])]
    )


def ref_speed_normalised(x: np.ndarray, v: np.ndarray, fs: float, floor: float) -> np.ndarray:
    """8 features per column of ``x`` ``(n, k)``: the scale features over ``mean |v| +
    floor``, the mean over every sample of the speed columns ``v`` ``(n, J)``."""
    vbar = float(np.mean(np.abs(v)))
    return np.concatenate(
        [ref_channel(x[:, j], fs)[KEEP_SCALED] / (vbar + floor) for j in range(x.shape[1])]
    )


def ref_gravity(a: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The six gravity-aligned channels in NumPy: ``ĝ`` from the mean, the projection
    and the rejection by matrix products."""
    m = a.mean(axis=0)
    g = m / np.linalg.norm(m)
    cols = []
    for v in (a, w):
        vert = v @ g
        cols += [np.linalg.norm(v, axis=1), vert, np.linalg.norm(v - np.outer(vert, g), axis=1)]
    return np.column_stack(cols)


def _close(got: np.ndarray, want: np.ndarray, scale: np.ndarray) -> float:
    """The largest difference relative to ``scale`` (a column's largest magnitude)."""
    return float(np.max(np.abs(got - want) / np.maximum(scale, 1e-300)))


@pytest.fixture(scope="module")
def boreal_segments() -> list[Segments]:
    return [cut_windows(r.recording, 1.7, 1.7, 100.0) for r in read_borealtc(BOREAL)]


def test_demeaned_and_speed_normalised_on_borealtc_mini(boreal_segments) -> None:
    fs = FeatureSet(
        [Demeaned(["pro.*", "imu.a*"]), SpeedNormalised(["imu.*", "pro.cur*"], floor_mps=0.05)],
        rate_hz=100.0,
    )
    n_windows, worst = 0, 0.0
    for seg in boreal_segments:
        X, names = fs.transform(seg)
        # pattern after pattern, each in the recording's order
        dem = [
            seg.channels.index(c)
            for p in ("pro.", "imu.a")
            for c in seg.channels
            if c.startswith(p)
        ]
        per = [
            seg.channels.index(c)
            for p in ("imu.", "pro.cur")
            for c in seg.channels
            if c.startswith(p)
        ]
        sp = [seg.channels.index("pro.velL"), seg.channels.index("pro.velR")]
        assert len(names) == 17 * len(dem) + 8 * len(per) == X.shape[1]
        want = np.array(
            [
                np.concatenate(
                    [
                        ref_demeaned(seg.x[s : s + n, dem], 100.0),
                        ref_speed_normalised(
                            seg.x[s : s + n, per], seg.x[s : s + n, sp], 100.0, 0.05
                        ),
                    ]
                )
                for s, n in zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)
            ]
        )
        worst = max(worst, _close(X, want, np.abs(want).max(axis=0)))
        n_windows += len(seg)
    assert n_windows > 100
    # the reference's SciPy kurtosis, Hilbert envelope and FFT round otherwise: 1e-9
    # of a column's largest value (the period features' own test tolerance)
    assert worst < 1e-9, worst


def test_gravity_aligned_on_borealtc_mini_is_numpys(boreal_segments) -> None:
    """The core's block against the NumPy formulas (the BLAS dot products of ``v @ ĝ``
    round otherwise than the core's sums: a few ulps, the period features' reference
    1e-9)."""
    fs = FeatureSet([GravityAligned(list(IMU_CHANNELS))], rate_hz=100.0)
    worst = 0.0
    for seg in boreal_segments[:4]:
        X, _ = fs.transform(seg)
        idx = [seg.channels.index(c) for c in IMU_CHANNELS]
        want = []
        for s, n in zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True):
            win = seg.x[s : s + n, idx]
            ch = ref_gravity(win[:, :3], win[:, 3:])
            want.append(np.concatenate([ref_channel(ch[:, j], 100.0) for j in range(6)]))
        want_a = np.array(want)
        worst = max(worst, _close(X, want_a, np.abs(want_a).max(axis=0)))
    assert worst < 1e-9, worst


def test_gravity_channels_in_numpy_through_the_period_kernel(boreal_segments) -> None:
    """The NumPy channels (``ref_gravity``) through the same period kernel
    (:func:`hexfeat.period_features_batch`) against the core's block, on every
    BorealTC-mini window: only the channels' rounding differs (NumPy's BLAS dot products
    against the core's sums), a few ulps, 1e-12 of a column's largest value."""
    from hexfeat.features.period import period_features_batch

    fs = FeatureSet([GravityAligned(list(IMU_CHANNELS))], rate_hz=100.0)
    worst, n_windows = 0.0, 0
    for seg in boreal_segments:
        X, _ = fs.transform(seg)
        idx = [seg.channels.index(c) for c in IMU_CHANNELS]
        parts = [
            ref_gravity(seg.x[s : s + n, idx[:3]], seg.x[s : s + n, idx[3:]])
            for s, n in zip(seg.starts.tolist(), seg.lengths.tolist(), strict=True)
        ]
        lengths = np.array([len(p) for p in parts], dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(lengths[:-1])]).astype(np.int64)
        want = period_features_batch(np.ascontiguousarray(np.vstack(parts)), 100.0, starts, lengths)
        worst = max(worst, _close(X, want, np.abs(want).max(axis=0)))
        n_windows += len(seg)
    assert n_windows > 100
    assert worst < 1e-12, worst


def test_every_road_is_the_core_and_gives_the_same_features(boreal_segments) -> None:
    """The three blocks with period features: ``native_spec`` has no Python block
    (``feature_set_segments`` refuses one), and ``transform``, one window of the spec
    and the window rule's ``transform_recording`` agree bit for bit."""
    runs = read_borealtc(BOREAL)[:3]
    fs = FeatureSet(
        [
            PeriodStats(["pro.*"]),
            GravityAligned(list(IMU_CHANNELS)),
            Demeaned(["pro.cur*"]),
            SpeedNormalised(["imu.a*"], speed=["pro.vel*"], floor_mps=0.1),
        ],
        rate_hz=100.0,
    )
    for run in runs:
        seg = cut_windows(run.recording, 1.7, 0.85, 100.0)
        X, _ = fs.transform(seg)
        spec = fs.native_spec(seg.channels)
        batch = _native.feature_set_segments(spec, seg.x, seg.starts, seg.lengths)
        np.testing.assert_array_equal(batch.view(np.uint64), X.view(np.uint64))
        one = spec.window(
            np.ascontiguousarray(seg.x[seg.starts[1] : seg.starts[1] + seg.lengths[1]])
        )
        np.testing.assert_array_equal(one.view(np.uint64), X[1].view(np.uint64))
        Xr, starts = fs.transform_recording(run.recording, 1.7, 0.85)
        np.testing.assert_array_equal(Xr.view(np.uint64), X.view(np.uint64))
        np.testing.assert_array_equal(starts, seg.start_times)


@settings(deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(6, 120),
    rate=st.sampled_from([20.0, 50.0, 100.0, 33.3]),
    n_channels=st.integers(1, 4),
    offset=st.floats(-1e3, 1e3),
    floor=st.floats(1e-3, 2.0),
)
def test_blocks_on_random_windows_match_numpy(seed, n, rate, n_channels, offset, floor) -> None:
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(size=(2 * n, n_channels)), axis=0) + offset
    v = rng.normal(scale=0.5, size=(2 * n, 2))
    chans = [f"s.c{j}" for j in range(n_channels)] + ["w.vL", "w.vR"]
    data = np.ascontiguousarray(np.column_stack([x, v]))
    starts = np.array([0, n // 2, n], dtype=np.int64)
    seg = Segments(
        t=np.arange(2 * n) / rate,
        x=data,
        channels=chans,
        rate_hz=rate,
        starts=starts,
        lengths=np.full(3, n, dtype=np.int64),
    )
    fs = FeatureSet(
        [Demeaned(["s.*"]), SpeedNormalised(["s.*"], speed=["w.*"], floor_mps=floor)],
        rate_hz=rate,
    )
    X, _ = fs.transform(seg)
    for i, s in enumerate(starts.tolist()):
        win = data[s : s + n]
        want = np.concatenate(
            [
                ref_demeaned(win[:, :n_channels], rate),
                ref_speed_normalised(win[:, :n_channels], win[:, n_channels:], rate, floor),
            ]
        )
        # relative to the window's scale: the demeaned signal's size, the features' own
        scale = np.maximum(np.abs(want), 1e-9 * np.abs(want).max() + 1e-300)
        np.testing.assert_array_less(np.abs(X[i] - want), 1e-7 * scale + 1e-9 * np.abs(want).max())
    # an offset of the channels leaves Demeaned unchanged (to the rounding of x − x̄)
    shifted = Segments(
        t=seg.t,
        x=np.ascontiguousarray(data + np.r_[np.full(n_channels, 7.5), 0.0, 0.0]),
        channels=chans,
        rate_hz=rate,
        starts=starts,
        lengths=seg.lengths,
    )
    X2, _ = FeatureSet([Demeaned(["s.*"])], rate_hz=rate).transform(shifted)
    k = 17 * n_channels
    big = np.abs(X[:, :k]).max() + 1e-300
    assert np.max(np.abs(X2 - X[:, :k])) <= 1e-8 * big + 1e-12 * (abs(offset) + 8.0)


def test_bad_blocks_and_windows_are_clear_errors() -> None:
    seg = cut_windows(read_borealtc(BOREAL)[0].recording, 1.7, 1.7, 100.0)
    c = len(seg.channels)
    with pytest.raises(hexfeat.ShapeError, match=r"blocks\[0\]\.speed"):
        _native.FeatureSetSpec([("SpeedNormalised", [0], [], 0.05)], c, 100.0)
    with pytest.raises(hexfeat.ShapeError, match=r"blocks\[0\]\.speed"):
        _native.FeatureSetSpec([("SpeedNormalised", [0], [c], 0.05)], c, 100.0)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(hexfeat.ConfigError, match=r"blocks\[0\]\.floor_mps"):
            _native.FeatureSetSpec([("SpeedNormalised", [0], [1], bad)], c, 100.0)
    with pytest.raises(hexfeat.ConfigError, match=r"blocks\[0\]"):
        _native.FeatureSetSpec([("SpeedNormalised", [0], [1])], c, 100.0)
    with pytest.raises(hexfeat.HexfeatError, match=r"blocks\[0\]"):
        _native.FeatureSetSpec([("Demeaned", [c])], c, 100.0)
    with pytest.raises(hexfeat.InputError, match=r"speed: pattern 'wheel\.\*' matches no channel"):
        FeatureSet([SpeedNormalised(["imu.az"], speed=["wheel.*"])], rate_hz=100.0).transform(seg)
    # a non-finite speed sample: the segment named, never NaN features
    x = np.array(seg.x)
    x[seg.starts[2] + 5, seg.channels.index("pro.velR")] = np.nan
    bad_seg = Segments(
        t=seg.t,
        x=x,
        channels=seg.channels,
        rate_hz=100.0,
        starts=seg.starts,
        lengths=seg.lengths,
    )
    with pytest.raises(hexfeat.NonFiniteError, match=r"segment 2 \(start .*speed"):
        FeatureSet([SpeedNormalised(["imu.az"])], rate_hz=100.0).transform(bad_seg)
    x[seg.starts[2] + 5, seg.channels.index("pro.velR")] = 0.0
    x[seg.starts[3] + 1, seg.channels.index("pro.curL")] = np.inf
    with pytest.raises(hexfeat.NonFiniteError, match=r"segment 3 \(start"):
        FeatureSet([Demeaned(["pro.cur*"])], rate_hz=100.0).transform(bad_seg)
    # gravity_aligned names the argument holding a non-finite sample
    from hexfeat.features import gravity_aligned

    acc = np.tile([0.1, 0.2, 9.8], (20, 1))
    gyro = np.zeros((20, 3))
    gyro[7, 1] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match="gyro: holds a non-finite"):
        gravity_aligned(acc, gyro)
    acc[3, 0] = np.inf
    with pytest.raises(hexfeat.NonFiniteError, match="accel: holds a non-finite"):
        gravity_aligned(acc)
    # windows too short for the period features
    with pytest.raises(hexfeat.HexfeatError, match="at least 6 samples"):
        FeatureSet([Demeaned(["pro.curL"])], rate_hz=100.0).native_spec(seg.channels).window(
            np.ascontiguousarray(seg.x[:5])
        )
