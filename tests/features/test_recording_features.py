"""hexfeat.recording_features: window starts, rows, hop, and X against the reference."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_features_close, make_cfg
from hypothesis import given
from hypothesis import strategies as st
from reference import make_servo_log, ref_recording_features, ref_window_starts

import hexfeat


def scale_of(goal, actual):
    # a bound for max|e| over the whole recording (PCHIP does not overshoot the data
    # of a monotone stretch; the factor 2 leaves room for the rest)
    return max(
        1.0, 2.0 * float(np.max(np.abs(np.asarray(actual, float) - np.asarray(goal, float))))
    )


def run(t, goal, actual, hop=None, **cfg_kw):
    cfg, full = make_cfg(**cfg_kw)
    arrays = [np.asarray(a) for a in (t, goal, actual)]
    copies = [a.copy() for a in arrays]
    if hop is None:
        x, starts = hexfeat.recording_features(*arrays, config=cfg)
    else:
        x, starts = hexfeat.recording_features(*arrays, config=cfg, hop=hop)
    for a, c in zip(arrays, copies, strict=True):
        np.testing.assert_array_equal(a, c)
    assert isinstance(x, np.ndarray) and isinstance(starts, np.ndarray)
    assert x.dtype == np.float64 and starts.dtype == np.float64
    assert x.ndim == 2 and x.shape == (starts.size, cfg.n_features)
    return cfg, full, x, starts


@pytest.mark.parametrize("hop", [None, 0.9, 0.45, 0.3, 2.0, 2.7, 3.1])
def test_starts_vs_reference(hop):
    t, goal, actual = make_servo_log(15.0, jitter=0.003, seed=1)
    cfg, full, _x, starts = run(t, goal, actual, hop=hop)
    ref_starts = ref_window_starts(t, cfg.window_s, full["gait_period"] if hop is None else hop)
    np.testing.assert_array_equal(starts, ref_starts)  # t_first + m*hop: exact
    assert starts[0] == t[0]


def test_hop_none_is_gait_period():
    t, goal, actual = make_servo_log(9.0, seed=2)
    _, _, x1, s1 = run(t, goal, actual)
    _, _, x2, s2 = run(t, goal, actual, hop=0.9)
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_array_equal(x1, x2)
    _, _, x3, s3 = run(t, goal, actual, hop=1.1, gait_period=1.1)
    _, _, x4, s4 = run(t, goal, actual, gait_period=1.1)
    np.testing.assert_array_equal(s3, s4)
    np.testing.assert_array_equal(x3, x4)


def test_exact_fit_boundary():
    # t_last - t_first == W exactly: one window (the condition t_m + W <= t_last is inclusive)
    t = np.arange(55) / 20.0
    assert t[-1] == 3 * 0.9
    _, goal, actual = make_servo_log(54 / 20.0, seed=3)
    _, _, x, starts = run(t, goal, actual)
    assert starts.tolist() == [0.0]
    assert x.shape == (1, 660)
    # 2 windows when t_last = 0.9 + 2.7 (= 3.6 in binary as well)
    t = np.arange(73) / 20.0
    _, goal, actual = make_servo_log(72 / 20.0, seed=3)
    _, _, _x, starts = run(t, goal, actual)
    assert starts.tolist() == ref_window_starts(t, 3 * 0.9, 0.9).tolist() == [0.0, 0.9]


def test_rows_equal_window_features():
    t, goal, actual = make_servo_log(12.0, jitter=0.004, quantize=True, seed=4)
    cfg, _full, x, starts = run(t, goal, actual, hop=0.6)
    assert starts.size == ref_window_starts(t, cfg.window_s, 0.6).size
    for i, s in enumerate(starts):
        row = hexfeat.window_features(t, goal, actual, s, config=cfg)
        # same windows; an offline path that shares interpolants may round differently,
        # so allow rounding-level differences only
        np.testing.assert_allclose(x[i], row, rtol=1e-12, atol=1e-12 * scale_of(goal, actual))


def test_rows_equal_window_features_per_servo_t():
    t, goal, actual = make_servo_log(10.0, jitter=0.004, seed=5, per_servo_t=True)
    cfg, _full, x, starts = run(t, goal, actual)
    np.testing.assert_array_equal(starts, ref_window_starts(t, cfg.window_s, 0.9))
    assert starts[0] == t[0].max()  # t_first = the latest first timestamp
    assert starts[-1] + cfg.window_s <= t[-1].min()  # t_last = the earliest last timestamp
    for i in (0, starts.size // 2, starts.size - 1):
        row = hexfeat.window_features(t, goal, actual, starts[i], config=cfg)
        np.testing.assert_allclose(x[i], row, rtol=1e-12, atol=1e-12 * scale_of(goal, actual))


@pytest.mark.parametrize(
    "kw",
    [
        dict(jitter=0.003, quantize=False, per_servo_t=False),
        dict(jitter=0.005, quantize=True, per_servo_t=False),
        dict(jitter=0.003, quantize=False, per_servo_t=True),
    ],
)
def test_sixty_seconds_vs_reference(kw):
    t, goal, actual = make_servo_log(60.0, seed=6, **kw)
    _cfg, full, x, starts = run(t, goal, actual)
    xr, sr = ref_recording_features(t, goal, actual, **full)
    np.testing.assert_array_equal(starts, sr)
    assert x.shape == xr.shape and xr.shape[0] >= 60
    assert_features_close(x, xr, scale_of(goal, actual))


def test_other_config_vs_reference():
    t, goal, actual = make_servo_log(20.0, rate_hz=30.0, n_servos=4, gait_period=1.1, seed=7)
    kw = dict(
        n_servos=4,
        fs=50.0,
        gait_period=1.1,
        cycles_per_window=2,
        n_phase_bins=8,
        n_freq_bins=10,
        phase_servo=2,
    )
    _cfg, full, x, starts = run(t, goal, actual, hop=0.5, **kw)
    xr, sr = ref_recording_features(t, goal, actual, hop=0.5, **full)
    np.testing.assert_array_equal(starts, sr)
    assert_features_close(x, xr, scale_of(goal, actual))


def test_int_and_float32_input():
    t, goal, actual = make_servo_log(10.0, quantize=True, seed=8)
    _, _, x64, s64 = run(t, goal, actual)
    _, _, xi, si = run(t, goal.astype(np.int64), actual.astype(np.int32))
    np.testing.assert_array_equal(x64, xi)
    np.testing.assert_array_equal(s64, si)
    t32 = t.astype(np.float32)
    _, _, x32, s32 = run(t32, goal.astype(np.float32), actual.astype(np.float32))
    _, _, xc, sc = run(t32.astype(np.float64), goal, actual)
    np.testing.assert_array_equal(s32, sc)
    np.testing.assert_array_equal(x32, xc)


@given(
    seed=st.integers(0, 2**31 - 1),
    seconds=st.floats(2.8, 9.0),
    hop=st.one_of(st.none(), st.floats(0.2, 3.0)),
    offset=st.floats(-5.0, 1000.0),
)
def test_hypothesis_starts_and_rows(seed, seconds, hop, offset):
    t, goal, actual = make_servo_log(seconds, seed=seed, jitter=0.002)
    t = t + offset
    cfg, full, x, starts = run(t, goal, actual, hop=hop)
    np.testing.assert_array_equal(
        starts, ref_window_starts(t, cfg.window_s, 0.9 if hop is None else hop)
    )
    xr, _ = ref_recording_features(t, goal, actual, hop=hop, **full)
    assert_features_close(x, xr, scale_of(goal, actual))
