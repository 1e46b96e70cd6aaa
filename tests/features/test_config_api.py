"""FeatureConfig arguments, pickling and scalar arguments of the feature functions."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import hexfeat


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"cycles_per_window": 2.5}, "cycles_per_window"),
        ({"n_servos": True}, "n_servos"),
        ({"n_servos": -1}, "n_servos"),
        ({"n_servos": 10**9}, "n_servos"),
        ({"n_phase_bins": "16"}, "n_phase_bins"),
        ({"fs": "100"}, "fs"),
        ({"gait_period": None}, None),  # None means the default
        ({"fs": float("inf")}, "fs"),
        ({"phase_servo": 6}, "phase_servo"),
        ({"n_freq_bins": 137}, "n_freq_bins"),
    ],
)
def test_bad_config_values_are_config_errors(kwargs, field):
    if field is None:
        assert hexfeat.FeatureConfig(**kwargs) == hexfeat.FeatureConfig()
        return
    with pytest.raises(hexfeat.ConfigError, match=field) as info:
        hexfeat.FeatureConfig(**kwargs)
    assert isinstance(info.value, ValueError)


def test_config_round_trips_and_compares():
    cfg = hexfeat.FeatureConfig(n_servos=3, fs=50.0, n_phase_bins=8, n_freq_bins=10)
    for other in (pickle.loads(pickle.dumps(cfg)), copy.deepcopy(cfg)):
        assert other == cfg
        assert other.feature_names() == cfg.feature_names()
    assert hexfeat.FeatureConfig(**cfg.to_dict()) == cfg
    assert cfg != hexfeat.FeatureConfig()
    # S * (5B + K + 5) by hand
    assert cfg.n_features == 3 * (5 * 8 + 10 + 5)
    assert cfg.n_grid == round(3 * 0.9 * 50.0)
    assert "n_servos=3" in repr(cfg)


@pytest.mark.parametrize("bad", ["1.0", True, None, [1.0]])
def test_t_start_must_be_a_number(bad):
    t = np.arange(100) * 0.05
    g = np.zeros((100, 6))
    with pytest.raises(hexfeat.InputError, match="t_start"):
        hexfeat.window_features(t, g, g, bad)


def test_hop_must_be_positive():
    t = np.arange(200) * 0.05
    g = np.tile(np.cos(2 * np.pi * t / 0.9)[:, None], (1, 6)) * 100
    for hop in (0.0, -1.0, float("nan")):
        with pytest.raises(hexfeat.ConfigError, match="hop"):
            hexfeat.recording_features(t, g, g, hop=hop)
    with pytest.raises(hexfeat.ConfigError, match="on_phase_error"):
        hexfeat.recording_features(t, g, g, on_phase_error="ignore")
