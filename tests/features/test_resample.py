"""The core's resampling of several sensors onto one grid and the window rule, against
SciPy's PCHIP and the rule written out in Python."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import PchipInterpolator

import hexfeat
from hexfeat import _native
from hexfeat.features.channels import (
    MultiChannelRecording,
    Sensor,
    cut_windows,
    grid_count,
    grid_size,
)


def _sensor(rng: np.random.Generator, t0: float, rate: float, n: int, c: int):
    t = t0 + np.cumsum(rng.uniform(0.5, 1.5, n)) / rate
    return t, rng.normal(size=(n, c))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), rate=st.sampled_from([50.0, 100.0, 123.4]))
def test_each_channel_equals_scipy_pchip_on_the_common_grid(seed: int, rate: float) -> None:
    rng = np.random.default_rng(seed)
    sensors = [_sensor(rng, rng.uniform(0, 0.2), r, n, c) for r, n, c in ((90, 80, 3), (7, 9, 2))]
    t, x = _native.resample_sensors([s[0] for s in sensors], [s[1] for s in sensors], rate)
    t0 = max(s[0][0] for s in sensors)
    t1 = min(s[0][-1] for s in sensors)
    n = math.floor((t1 - t0) * rate + 1e-9) + 1
    while t0 + (n - 1) / rate > t1:
        n -= 1
    np.testing.assert_array_equal(t, t0 + np.arange(n) / rate)
    ref = np.column_stack(
        [PchipInterpolator(ts, d[:, j])(t) for ts, d in sensors for j in range(d.shape[1])]
    )
    np.testing.assert_allclose(x, ref, rtol=1e-12, atol=1e-12)


def _grid_points_by_hand(window_s: float, rate: float) -> int:
    """``N = round(W fs)``, halves away from zero (``x - floor(x)`` is exact here)."""
    x = window_s * rate
    n = math.floor(x)
    return n + 1 if x - n >= 0.5 else n


def _starts_by_hand(span: float, window_s: float, hop: float) -> list[float]:
    out, m = [], 0
    while m * hop + window_s <= span:  # window m at t0 + m hop, t0 = 0
        out.append(m * hop)
        m += 1
    return out


@settings(max_examples=150, deadline=None)
@given(
    span=st.floats(0.5, 30.0),
    window_s=st.floats(0.02, 3.0),
    hop=st.floats(0.01, 3.0),
    rate=st.sampled_from([20.0, 50.0, 100.0, 333.0]),
)
def test_the_window_rule_by_hand(span: float, window_s: float, hop: float, rate: float) -> None:
    """The one window rule (``cut_windows``, ``transform_recording`` and the stream):
    window ``m`` at ``t0 + m hop`` while it ends by ``t1``, ``N = round(W fs)`` samples."""
    t = np.linspace(0.0, span, int(span * 40) + 2)
    rec = MultiChannelRecording([Sensor("imu", t, np.sin(t)[:, None], ["x"])])
    n = _grid_points_by_hand(window_s, rate)
    assert _native.grid_points(window_s, rate) == n
    if n < 2:
        with pytest.raises(hexfeat.ConfigError, match="window_s"):
            cut_windows(rec, window_s, hop_s=hop, rate_hz=rate)
        return
    seg = cut_windows(rec, window_s, hop_s=hop, rate_hz=rate)
    assert seg.start_times.tolist() == _starts_by_hand(span, window_s, hop)
    assert seg.lengths.tolist() == [n] * len(seg)


def test_grid_points_take_halves_away_from_zero() -> None:
    # 2.25 s at 50 Hz = 112.5 -> 113; 0.025 s at 100 Hz = 2.5 -> 3 (not Python's round)
    assert _native.grid_points(2.25, 50.0) == 113
    assert _native.grid_points(0.025, 100.0) == 3
    assert _native.grid_points(0.015, 100.0) == 2


@pytest.mark.parametrize("hop", [1e-300, 0.0, -1.0, float("nan"), float("inf")])
def test_a_hop_that_cannot_cut_is_refused_at_once(hop: float) -> None:
    t = np.linspace(0.0, 10.0, 1001)
    rec = MultiChannelRecording([Sensor("imu", t, np.ones((t.size, 1)), ["x"])])
    with pytest.raises(hexfeat.ConfigError, match="hop_s"):
        cut_windows(rec, 0.1, hop_s=hop, rate_hz=100.0)


def test_bad_sensors_are_clear_errors() -> None:
    t = np.array([0.0, 1.0, 2.0])
    d = np.ones((3, 1))
    with pytest.raises(hexfeat.TimestampError):
        _native.resample_sensors([np.array([0.0, 2.0, 1.0])], [d], 10.0)
    with pytest.raises(hexfeat.ShapeError):
        _native.resample_sensors([t], [np.ones((2, 1))], 10.0)
    with pytest.raises(hexfeat.ShapeError):
        _native.resample_sensors([t, t], [d], 10.0)
    with pytest.raises(hexfeat.ConfigError, match="rate_hz"):
        _native.resample_sensors([t], [d], 1e300)
    with pytest.raises(hexfeat.HexfeatError):
        _native.resample_sensors([t], [d * np.array([[1.0], [1e308], [-1e308]])], 10.0)
    with pytest.raises(hexfeat.WindowError):
        _native.resample_sensors([t, t + 5.0], [d, d], 10.0)


def test_grid_helpers_agree_with_the_core() -> None:
    t0, t1 = 0.013, 7.3
    for rate in (10.0, 100.0, 123.4):
        t, _ = _native.resample_sensors([np.array([t0, t1])], [np.ones((2, 1))], rate)
        assert t.size == grid_size(t0, t1, rate) <= grid_count(t0, t1, rate)
