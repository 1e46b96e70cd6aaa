"""Error messages that name the right argument and print numbers readably (issue 7.9)."""

from __future__ import annotations

import numpy as np
import pytest

import hexfeat

T = np.arange(100) * 0.05
ZEROS = np.zeros((100, 6))


@pytest.mark.parametrize(
    ("kwargs", "shown"),
    [
        ({"gait_period": 1e6}, "gait_period 1000000 s"),
        ({"gait_period": 1e308}, "gait_period 1e308 s"),
        ({"fs": 1e308}, "fs = 1e308 Hz"),
        ({"fs": 1e-300}, "fs = 1e-300 Hz"),
    ],
)
def test_grid_size_error_names_rate_and_period(kwargs: dict[str, float], shown: str) -> None:
    with pytest.raises(hexfeat.ConfigError) as exc:
        hexfeat.FeatureConfig(**kwargs)
    msg = str(exc.value)
    assert msg.startswith("fs, gait_period:")
    assert shown in msg
    assert len(msg) < 200, "no number printed with hundreds of digits"


def test_servo_count_mismatch_says_both_numbers() -> None:
    five = np.zeros((100, 5))
    with pytest.raises(hexfeat.ConfigError) as exc:
        hexfeat.window_features(T, five, five, 0.0)
    msg = str(exc.value)
    assert "n_servos = 6" in msg
    assert "got 5 servo columns" in msg


def test_large_floats_are_short_in_messages() -> None:
    with pytest.raises(hexfeat.WindowError) as exc:
        hexfeat.window_features(T, ZEROS, ZEROS, 1e300)
    assert "t_start = 1e300" in str(exc.value)
    assert len(str(exc.value)) < 200


def test_nan_in_per_servo_timestamps_is_located_by_row_and_column() -> None:
    t = np.repeat(T[:, None], 6, axis=1) + np.arange(6) * 1e-3
    t[7, 2] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match=r"t\[7, 2\]"):
        hexfeat.window_features(t, ZEROS, ZEROS, 0.0)
    t1 = T.copy()
    t1[9] = np.inf
    with pytest.raises(hexfeat.NonFiniteError, match="index 9"):
        hexfeat.window_features(t1, ZEROS, ZEROS, 0.0)
