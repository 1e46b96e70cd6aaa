"""The ``VibrationPerSpeed`` block (docs/math.md §5) as the core computes it, against a
NumPy reference written here from the formula (the gravity-aligned channels by matrix
products, ``np.hanning`` and ``np.fft.rfft``, band sums by masks), on BorealTC-mini and
on random windows; invariance under a rotation of the IMU frame; the division by the
speed; the description's round trip, the stream's road and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import hexfeat
from hexfeat import _native
from hexfeat.evaluation.borealtc import (
    IMU_CHANNELS,
    read_borealtc,
    transfer_feature_set,
    transfer_vibration_feature_set,
)
from hexfeat.features import FeatureSet, Segments, VibrationPerSpeed, cut_windows
from hexfeat.features.invariant import VIBRATION_BANDS_HZ, VIBRATION_CHANNELS, VIBRATION_FEATURES

BOREAL = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def ref_vibration(a: np.ndarray, w: np.ndarray, v: np.ndarray, fs: float, floor: float):
    """33 features of one window: accelerometer ``a`` and gyroscope ``w`` ``(n, 3)``,
    speed channels ``v`` ``(n, J)``, by docs/math.md §5's formula in NumPy."""
    g = a.mean(axis=0)
    g = g / np.linalg.norm(g)
    a_vert = a @ g
    chans = {
        "a_vert": a_vert,
        "a_horiz": np.linalg.norm(a - np.outer(a_vert, g), axis=1),
        "w_horiz": np.linalg.norm(w - np.outer(w @ g, g), axis=1),
    }
    ell = np.log(np.mean(np.abs(v)) + floor)
    n = a.shape[0]
    # f_j = j fs / N as the formula writes it (rfftfreq's 1/(N/fs) can land a bin on
    # the other side of a band edge, e.g. 50 Hz at N = 34)
    freqs = np.arange(n // 2 + 1) * fs / n
    out = []
    for name in VIBRATION_CHANNELS:
        d = chans[name] - chans[name].mean()
        power = np.abs(np.fft.rfft(d * np.hanning(n))) ** 2
        power[0] = 0.0
        total = power.sum()
        out += [
            np.log(d.std() + 1e-6) - ell,
            np.log(np.abs(np.diff(d)).mean() + 1e-6) - ell,
            np.log((freqs * power).sum() / (total + 1e-8) + 1e-3) - ell,
        ]
        for lo, hi in VIBRATION_BANDS_HZ:
            e = power[(freqs >= lo) & (freqs < hi)].sum()
            out += [np.log(e + 1e-8) - ell, np.log((e + 1e-8) / (total + 1e-8))]
    return np.array(out)


@pytest.fixture(scope="module")
def boreal_segments() -> list[Segments]:
    return [cut_windows(r.recording, 1.7, 1.7, 100.0) for r in read_borealtc(BOREAL)]


def _cols(seg: Segments, names) -> list[int]:
    return [seg.channels.index(c) for c in names]


def test_names_and_count() -> None:
    assert len(VIBRATION_FEATURES) == 11
    block = VibrationPerSpeed(IMU_CHANNELS)
    names = block.names(list(IMU_CHANNELS))
    assert len(names) == 33 and len(set(names)) == 33
    assert names[0] == "imu.a_vert.vibration.log_std"
    assert names[4] == "imu.a_vert.vibration.log_share_1_5hz"
    assert names[-1] == "imu.w_horiz.vibration.log_share_30_50hz"
    fs = transfer_vibration_feature_set()
    back = FeatureSet.from_dict(fs.to_dict())
    assert back == fs and back.extractors[-1].params() == {
        "speed": ["pro.velL", "pro.velR"],
        "floor_mps": 0.05,
    }


def test_on_borealtc_mini_is_numpys(boreal_segments) -> None:
    fs = FeatureSet([VibrationPerSpeed(IMU_CHANNELS, floor_mps=0.05)], rate_hz=100.0)
    worst, n_windows = 0.0, 0
    for seg in boreal_segments:
        X, _ = fs.transform(seg)
        ia, iw = _cols(seg, IMU_CHANNELS[:3]), _cols(seg, IMU_CHANNELS[3:])
        iv = _cols(seg, ["pro.velL", "pro.velR"])
        for i, (s, n) in enumerate(zip(seg.starts, seg.lengths, strict=True)):
            x = seg.x[s : s + n]
            want = ref_vibration(x[:, ia], x[:, iw], x[:, iv], 100.0, 0.05)
            worst = max(worst, float(np.max(np.abs(X[i] - want))))
        n_windows += len(seg)
    assert n_windows > 100
    assert worst < 1e-9, worst


@settings(deadline=None, max_examples=40)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(6, 300),
    rate=st.sampled_from([50.0, 100.0, 200.0]),
    floor=st.floats(0.01, 1.0),
    speed_scale=st.floats(0.0, 2.0),
)
@example(seed=0, n=34, rate=100.0, floor=1.0, speed_scale=0.0)  # a bin on the 50-Hz edge
def test_random_windows_match_numpy_and_rotation_leaves_them(
    seed, n, rate, floor, speed_scale
) -> None:
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 0.5, (n, 3)) + np.array([0.3, -0.2, 9.8])
    w = rng.normal(0.0, 0.2, (n, 3))
    v = speed_scale * rng.normal(0.3, 0.1, (n, 2))
    x = np.column_stack([w, a, v])  # the BorealTC order: gyro, accel, speed
    spec = _native.FeatureSetSpec(
        [("VibrationPerSpeed", [3, 4, 5, 0, 1, 2], [6, 7], floor)], 8, rate
    )
    got = spec.window(np.ascontiguousarray(x))
    want = ref_vibration(a, w, v, rate, floor)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)
    # a constant rotation of the IMU frame (a tilted mount) leaves every feature
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    xr = np.column_stack([w @ q.T, a @ q.T, v])
    np.testing.assert_allclose(spec.window(np.ascontiguousarray(xr)), got, rtol=0, atol=1e-7)
    # twice the speed plus floor: every per-speed feature falls by ln 2, shares stay
    vbar = float(np.mean(np.abs(v)))
    v2 = v * (2.0 * (vbar + floor) - floor) / vbar if vbar > 0 else v
    if vbar > 1e-6:
        got2 = spec.window(np.ascontiguousarray(np.column_stack([w, a, v2])))
        share = np.array(["share" in f for f in VIBRATION_FEATURES] * 3)
        np.testing.assert_allclose(got[share], got2[share], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[~share] - got2[~share], np.log(2.0), rtol=0, atol=1e-9)


def test_every_road_gives_the_same_features(boreal_segments) -> None:
    """``transform``, one window of the spec and the window rule agree bit for bit."""
    fs = transfer_vibration_feature_set()
    run = read_borealtc(BOREAL)[0]
    seg = cut_windows(run.recording, 1.7, 0.85, 100.0)
    X, names = fs.transform(seg)
    assert X.shape[1] == 304 + 33 == len(names)
    assert names[:304] == transfer_feature_set().transform(seg)[1]
    spec = fs.native_spec(seg.channels)
    one = spec.window(np.ascontiguousarray(seg.x[seg.starts[1] : seg.starts[1] + seg.lengths[1]]))
    np.testing.assert_array_equal(one.view(np.uint64), X[1].view(np.uint64))
    Xr, _ = fs.transform_recording(run.recording, 1.7, 0.85)
    np.testing.assert_array_equal(Xr.view(np.uint64), X.view(np.uint64))


def test_bad_blocks_and_windows_are_clear_errors(boreal_segments) -> None:
    seg = boreal_segments[0]
    c = len(seg.channels)
    with pytest.raises(hexfeat.ShapeError, match="gyroscope's 3"):
        VibrationPerSpeed(IMU_CHANNELS[:3])
    with pytest.raises(hexfeat.ShapeError, match="speed"):
        VibrationPerSpeed(IMU_CHANNELS, speed="pro.velL")
    with pytest.raises(hexfeat.ConfigError, match="floor_mps"):
        VibrationPerSpeed(IMU_CHANNELS, floor_mps=0.0)
    with pytest.raises(hexfeat.InputError, match="must match one channel of its own"):
        FeatureSet([VibrationPerSpeed(["imu.a*"] * 6)], rate_hz=100.0).transform(seg)
    with pytest.raises(hexfeat.InputError, match=r"speed: pattern 'wheel\.\*' matches no channel"):
        FeatureSet([VibrationPerSpeed(IMU_CHANNELS, speed=["wheel.*"])], rate_hz=100.0).transform(
            seg
        )
    with pytest.raises(hexfeat.ShapeError, match=r"blocks\[0\]\.channels"):
        _native.FeatureSetSpec([("VibrationPerSpeed", [3, 4, 5], [8], 0.05)], c, 100.0)
    with pytest.raises(hexfeat.ShapeError, match=r"blocks\[0\]\.speed"):
        _native.FeatureSetSpec([("VibrationPerSpeed", [3, 4, 5, 0, 1, 2], [], 0.05)], c, 100.0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(hexfeat.ConfigError, match=r"blocks\[0\]\.floor_mps"):
            _native.FeatureSetSpec([("VibrationPerSpeed", [3, 4, 5, 0, 1, 2], [8], bad)], c, 100.0)
    # a non-finite speed sample names the segment; a still accelerometer has no gravity
    x = np.array(seg.x)
    x[seg.starts[2] + 5, seg.channels.index("pro.velR")] = np.nan
    bad_seg = Segments(
        t=seg.t, x=x, channels=seg.channels, rate_hz=100.0, starts=seg.starts, lengths=seg.lengths
    )
    fs = FeatureSet([VibrationPerSpeed(IMU_CHANNELS)], rate_hz=100.0)
    with pytest.raises(hexfeat.NonFiniteError, match=r"segment 2 \(start .*speed"):
        fs.transform(bad_seg)
    x[seg.starts[2] + 5, seg.channels.index("pro.velR")] = 0.0
    x[:, _cols(seg, IMU_CHANNELS[:3])] = 0.0
    with pytest.raises(hexfeat.HexfeatError, match=r"gravity|zero"):
        fs.transform(bad_seg)
    # the caller's array is never modified
    before = np.array(seg.x)
    fs.transform(seg)
    np.testing.assert_array_equal(seg.x, before)
