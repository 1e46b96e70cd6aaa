"""The run-transfer feature blocks (docs/math.md §5) against NumPy/SciPy, and the
rotation invariance of the gravity-aligned channels."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_period_features import ref_channel

from hexfeat.errors import InputError, ModelFormatError, ShapeError
from hexfeat.features import (
    Demeaned,
    FeatureSet,
    GravityAligned,
    MultiChannelRecording,
    Sensor,
    SpeedNormalised,
    cut_windows,
    gravity_aligned,
)
from hexfeat.features.period import PERIOD_FEATURES

IMU = ["imu.ax", "imu.ay", "imu.az", "imu.wx", "imu.wy", "imu.wz"]


def _recording(seed: int = 0, n: int = 700, rot: np.ndarray | None = None) -> MultiChannelRecording:
    """A tilted, vibrating IMU at 100 Hz and wheel speeds, optionally rotated by ``rot``."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    a = np.column_stack(
        [
            0.8 + 0.3 * np.sin(7 * t) + 0.2 * rng.standard_normal(n),
            -0.5 + 0.2 * rng.standard_normal(n),
            9.7 + 0.4 * np.sin(3 * t) + 0.3 * rng.standard_normal(n),
        ]
    )
    w = np.column_stack(
        [0.05 * rng.standard_normal(n), 0.1 * np.cos(2 * t), 0.2 + 0.05 * rng.standard_normal(n)]
    )
    if rot is not None:
        a, w = a @ rot.T, w @ rot.T
    v = np.column_stack([0.3 + 0.05 * np.sin(t), -0.1 + 0.02 * rng.standard_normal(n)])
    return MultiChannelRecording(
        [
            Sensor("imu", t, np.column_stack([a, w]), ["ax", "ay", "az", "wx", "wy", "wz"]),
            Sensor("pro", t, v, ["velL", "velR"]),
        ]
    )


def _ref_aligned(a: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The six channels from the formulas, by an independent route: the horizontal part
    by Pythagoras, the projection by einsum."""
    g = a.sum(axis=0) / a.shape[0]
    g = g / np.sqrt(g @ g)
    cols = []
    for v in (a, w):
        vert = np.einsum("ij,j->i", v, g)
        norm = np.sqrt(np.einsum("ij,ij->i", v, v))
        cols += [norm, vert, np.sqrt(np.maximum(norm**2 - vert**2, 0.0))]
    return np.column_stack(cols)


def test_gravity_aligned_channels_match_the_formulas() -> None:
    rec = _recording()
    x = rec.sensors[0].data
    got = gravity_aligned(x[:, :3], x[:, 3:])
    np.testing.assert_allclose(got, _ref_aligned(x[:, :3], x[:, 3:]), rtol=1e-9, atol=1e-9)
    assert gravity_aligned(x[:, :3]).shape == (x.shape[0], 3)


def test_gravity_aligned_block_is_the_period_features_of_the_channels() -> None:
    rec = _recording()
    seg = cut_windows(rec, 1.7, rate_hz=100.0)
    fs = FeatureSet([GravityAligned(IMU)], rate_hz=100.0)
    X, names = fs.transform(seg)
    assert names[:2] == ["imu.a_norm.min", "imu.a_norm.max"] and len(names) == 6 * 19
    assert names[-1] == "imu.w_horiz.peak3_amp"
    for i, (s, n) in enumerate(zip(seg.starts, seg.lengths, strict=True)):
        win = seg.x[s : s + n]
        ch = _ref_aligned(win[:, :3], win[:, 3:6])
        ref = np.concatenate([ref_channel(ch[:, j], 100.0) for j in range(6)])
        np.testing.assert_allclose(X[i], ref, rtol=1e-8, atol=1e-9)


def test_rotating_the_imu_frame_leaves_the_gravity_block_unchanged() -> None:
    rot = Rotation.from_euler("xyz", [17.0, -9.0, 123.0], degrees=True).as_matrix()
    fs = FeatureSet([GravityAligned(IMU)], rate_hz=100.0)
    X0, _ = fs.transform(cut_windows(_recording(), 1.7, rate_hz=100.0))
    X1, _ = fs.transform(cut_windows(_recording(rot=rot), 1.7, rate_hz=100.0))
    scale = np.maximum(np.abs(X0), 1.0)
    assert np.max(np.abs(X1 - X0) / scale) < 1e-12
    # the raw channels' features do change (the test would see a frame-dependent block)
    raw = FeatureSet([Demeaned(["imu.a*"])], rate_hz=100.0)
    R0, _ = raw.transform(cut_windows(_recording(), 1.7, rate_hz=100.0))
    R1, _ = raw.transform(cut_windows(_recording(rot=rot), 1.7, rate_hz=100.0))
    assert np.max(np.abs(R1 - R0)) > 1e-2


def test_demeaned_block_is_offset_free_and_matches_numpy() -> None:
    rec = _recording()
    seg = cut_windows(rec, 1.7, rate_hz=100.0)
    X, names = FeatureSet([Demeaned(["pro.velL"])], rate_hz=100.0).transform(seg)
    keep = [f for f in PERIOD_FEATURES if f not in ("mean", "integral")]
    assert names == [f"pro.velL.demeaned.{f}" for f in keep]
    j = seg.channels.index("pro.velL")
    for i, (s, n) in enumerate(zip(seg.starts, seg.lengths, strict=True)):
        x = seg.x[s : s + n, j]
        ref = ref_channel(x - x.mean(), 100.0)[[PERIOD_FEATURES.index(f) for f in keep]]
        np.testing.assert_allclose(X[i], ref, rtol=1e-8, atol=1e-12)
    # an offset added to the channel changes nothing (to rounding)
    d = rec.sensors[1].data.copy()
    d[:, 0] += 5.0
    shifted = MultiChannelRecording(
        [rec.sensors[0], Sensor("pro", rec.sensors[1].t, d, ["velL", "velR"])]
    )
    X2, _ = FeatureSet([Demeaned(["pro.velL"])], rate_hz=100.0).transform(
        cut_windows(shifted, 1.7, rate_hz=100.0)
    )
    np.testing.assert_allclose(X2, X, rtol=1e-9, atol=1e-9)


def test_speed_normalised_block_divides_the_scale_features_by_the_speed() -> None:
    rec = _recording()
    seg = cut_windows(rec, 1.7, rate_hz=100.0)
    block = SpeedNormalised(["imu.az"], speed=["pro.vel*"], floor_mps=0.05)
    X, names = FeatureSet([block], rate_hz=100.0).transform(seg)
    feats = ["std", "diff1_max", "diff2_max", "diff1_mean", "diff2_mean"]
    feats += ["peak1_amp", "peak2_amp", "peak3_amp"]
    assert names == [f"imu.az.per_speed.{f}" for f in feats]
    j = seg.channels.index("imu.az")
    v = [seg.channels.index("pro.velL"), seg.channels.index("pro.velR")]
    for i, (s, n) in enumerate(zip(seg.starts, seg.lengths, strict=True)):
        speed = np.mean(np.abs(seg.x[s : s + n][:, v]))
        ref = ref_channel(seg.x[s : s + n, j], 100.0)[[PERIOD_FEATURES.index(f) for f in feats]]
        np.testing.assert_allclose(X[i], ref / (speed + 0.05), rtol=1e-8, atol=1e-12)


def test_blocks_round_trip_through_json() -> None:
    fs = FeatureSet(
        [GravityAligned(IMU), Demeaned(["imu.w*"]), SpeedNormalised(["imu.a*"], floor_mps=0.1)],
        rate_hz=100.0,
    )
    back = FeatureSet.from_dict(json.loads(json.dumps(fs.to_dict())))
    assert back == fs
    seg = cut_windows(_recording(), 1.7, rate_hz=100.0)
    np.testing.assert_array_equal(back.transform(seg)[0], fs.transform(seg)[0])


def test_bad_arguments_are_clear_errors() -> None:
    with pytest.raises(ShapeError, match="channels: expected the accelerometer's 3"):
        GravityAligned(["imu.ax", "imu.ay"])
    seg = cut_windows(_recording(), 1.7, rate_hz=100.0)
    with pytest.raises(InputError, match="must match one channel"):
        FeatureSet([GravityAligned(["imu.a*", "imu.ay", "imu.az"])]).transform(seg)
    with pytest.raises(ShapeError, match="accel: expected shape"):
        gravity_aligned(np.ones((5, 2)))
    with pytest.raises(InputError, match=r"accel: .*no gravity direction"):
        gravity_aligned(np.zeros((5, 3)))
    with pytest.raises(ShapeError, match="gyro: expected shape"):
        gravity_aligned(np.ones((5, 3)), np.ones((4, 3)))
    with pytest.raises(ShapeError, match="speed: expected a list"):
        SpeedNormalised(["imu.ax"], speed="pro.velL")
    with pytest.raises(ModelFormatError, match="extractors\\[0\\]"):
        FeatureSet.from_dict(
            {**FeatureSet([Demeaned(["imu.ax"])]).to_dict(), "extractors": [{"kind": "Demeaned"}]}
        )


def test_caller_arrays_are_not_modified() -> None:
    a = np.random.default_rng(1).standard_normal((50, 3)) + np.array([0.0, 0.0, 9.8])
    w = np.random.default_rng(2).standard_normal((50, 3))
    a0, w0 = a.copy(), w.copy()
    gravity_aligned(a, w)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(w, w0)


def test_a_model_with_the_transfer_blocks_streams_as_offline() -> None:
    from sklearn.naive_bayes import GaussianNB

    import hexfeat
    from hexfeat.evaluation.borealtc import read_borealtc

    runs = read_borealtc(Path(__file__).resolve().parents[1] / "data" / "borealtc-mini")[:4]
    fs = FeatureSet(
        [
            GravityAligned(IMU),
            Demeaned(["pro.cur*"]),
            SpeedNormalised(["imu.a*"], speed=["pro.vel*"]),
        ],
        rate_hz=100.0,
    )
    segs = [cut_windows(r.recording, 1.7, 1.7, 100.0) for r in runs]
    X, names = fs.transform(segs)
    y = np.concatenate([[r.terrain] * len(s) for r, s in zip(runs, segs, strict=True)])
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y),
        feature_names=names,
        feature_set=fs,
        metadata={"window_s": "1.7", "hop_s": "1.7"},
    )
    rec = runs[0].recording
    stream = hexfeat.MultiChannelStreamingClassifier(
        model, {s.name: list(s.channels) for s in rec.sensors}, keep_features=True
    )
    res = []
    for s in rec.sensors:  # one sensor after the other, in chunks of 37 samples
        for i in range(0, s.t.size, 37):
            res += stream.push(s.name, s.t[i : i + 37], s.data[i : i + 37])
    res += stream.finish()
    np.testing.assert_array_equal(np.array([r.features for r in res]), X[: len(segs[0])])


def test_the_cores_gravity_block_refuses_a_window_without_gravity() -> None:
    from hexfeat import _native

    seg = cut_windows(_recording(), 1.7, rate_hz=100.0)
    x = np.array(seg.x)
    x[:, :3] = np.where(np.arange(x.shape[0])[:, None] % 2 == 0, 1.0, -1.0) * [1.0, 2.0, 0.0]
    spec = _native.FeatureSetSpec([("GravityAligned", [0, 1, 2, 3, 4, 5])], x.shape[1], 100.0)
    with pytest.raises(InputError, match="no gravity direction"):
        spec.window(np.ascontiguousarray(x[:170]))
    with pytest.raises(ShapeError, match="accelerometer's 3 channels"):
        _native.FeatureSetSpec([("GravityAligned", [0, 1, 2, 3])], x.shape[1], 100.0)
