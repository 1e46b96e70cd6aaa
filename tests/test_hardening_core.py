"""Hostile-input regressions of the Rust core (issue 7): sizes, scaling, epochs, leveling,
non-finite results. Every number is checked against NumPy/SciPy or a hand-derived value."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_features_close, grid_error_scale
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import make_servo_log, ref_window_features

import hexfeat

# --- 1. allocations bounded before they are made -------------------------------------


def test_hop_giving_a_huge_matrix_is_a_config_error():
    cfg = hexfeat.FeatureConfig()
    t, z = np.array([0.0, 1e6]), np.zeros((2, 6))
    with pytest.raises(hexfeat.ConfigError, match="hop"):
        hexfeat.recording_features(t, z, z, cfg, hop=0.0201)  # was: 262 GB, abort
    n = 2 * 3600 * 20
    t = np.arange(n) / 20.0
    z = np.zeros((n, 6))
    with pytest.raises(hexfeat.ConfigError, match="hop"):
        hexfeat.recording_features(t, z, z, cfg, hop=1e-3)  # was: 38 GB


def test_feature_count_is_bounded_by_the_config():
    with pytest.raises(hexfeat.ConfigError, match="n_servos"):
        hexfeat.FeatureConfig(n_servos=100_000, n_phase_bins=100_000)  # 5e10 features
    # the limit is on the product: many servos with few bins are fine
    cfg = hexfeat.FeatureConfig(n_servos=100_000, n_phase_bins=1, n_freq_bins=1)
    assert cfg.n_features == 100_000 * (5 + 1 + 5)
    assert len(cfg.feature_names()) == cfg.n_features


# --- 2. large windows and signals in O(n log n) ------------------------------------------


def test_a_million_point_window_matches_the_reference():
    # N = round(2.7 s * fs) = 10**6 grid points in 16 bins of ~62 500 samples each.
    fs = 1e6 / 2.7
    t, goal, actual = make_servo_log(6.0, seed=11, n_servos=2)
    kw = dict(n_servos=2, fs=fs, gait_period=0.9, cycles_per_window=3)
    cfg = hexfeat.FeatureConfig(**kw)
    assert cfg.n_grid == 10**6
    got = hexfeat.window_features(t, goal, actual, 1.0, cfg)
    full = dict(n_phase_bins=16, n_freq_bins=25, phase_servo=0, **kw)
    ref = ref_window_features(t, goal, actual, 1.0, **full)
    assert_features_close(got, ref, grid_error_scale(t, goal, actual, 1.0, **full))


def test_gait_phase_of_a_long_zigzag_is_hand_derived():
    # g = 1, 0, 1, 0, ...: candidates at every odd index, all equal, so the earliest
    # come first and the kept minima are 1 + 46 j (D = 45 at the defaults), T = 46.
    n = 1_600_000
    g = np.tile([1.0, 0.0], n // 2)
    cfg = hexfeat.FeatureConfig()
    assert cfg.min_spacing == 45
    phi = hexfeat.gait_phase(g, cfg)
    k = np.arange(n)
    last = 1 + 46 * ((n - 2) // 46)
    want = 360.0 * ((k - 1) % 46) / 46.0
    want[0] = 360.0 * (0 - (1 - 46)) / 46.0
    tail = k >= last
    want[tail] = 360.0 * (k[tail] - last) / 46.0
    want[want >= 360.0] = np.nan
    np.testing.assert_array_equal(phi, want)


# --- 3. Unix-epoch timestamps -------------------------------------------------------------

EPOCH = 1.7e9


def _lattice_log(seed, quantize, per_servo_t=False):
    """A log whose timestamps lie on a 1/1024 s lattice: t and t + 1.7e9 are both exact."""
    t, goal, actual = make_servo_log(
        12.0, jitter=0.004, quantize=quantize, seed=seed, per_servo_t=per_servo_t
    )
    t = np.round(t * 1024.0) / 1024.0
    return t, goal, actual


@pytest.mark.parametrize("quantize", [False, True])
@pytest.mark.parametrize("per_servo_t", [False, True])
def test_shifting_timestamps_by_an_epoch_leaves_window_features(quantize, per_servo_t):
    t, goal, actual = _lattice_log(21, quantize, per_servo_t)
    shifted = t + EPOCH
    assert np.array_equal(shifted - EPOCH, t)  # the shift is exact
    cfg = hexfeat.FeatureConfig()
    for t_start in (0.5, 3.0, 8.25):
        a = hexfeat.window_features(t, goal, actual, t_start, cfg)
        b = hexfeat.window_features(shifted, goal, actual, t_start + EPOCH, cfg)
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9 * np.abs(a).max())
        _, ea, pa = hexfeat.window_error(t, goal, actual, t_start, cfg)
        _, eb, pb = hexfeat.window_error(shifted, goal, actual, t_start + EPOCH, cfg)
        np.testing.assert_allclose(eb, ea, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(pb, pa)  # same minima, plateaus included


def test_epoch_features_match_the_unshifted_reference():
    # Quantized goal: plateaus at the minima, whose equality rule needs exact PCHIP.
    t, goal, actual = _lattice_log(22, quantize=True)
    full = dict(
        n_servos=6,
        fs=100.0,
        gait_period=0.9,
        cycles_per_window=3,
        n_phase_bins=16,
        n_freq_bins=25,
        phase_servo=0,
    )
    ref = ref_window_features(t, goal, actual, 2.0, **full)
    got = hexfeat.window_features(t + EPOCH, goal, actual, 2.0 + EPOCH, hexfeat.FeatureConfig())
    assert_features_close(got, ref, grid_error_scale(t, goal, actual, 2.0, **full))


def test_shifting_a_recording_by_an_epoch_leaves_its_features():
    t, goal, actual = _lattice_log(23, quantize=True)
    cfg = hexfeat.FeatureConfig()
    hop = 57 / 64  # on the lattice, so t_first + m * hop is exact after the shift too
    xa, sa = hexfeat.recording_features(t, goal, actual, cfg, hop=hop)
    xb, sb = hexfeat.recording_features(t + EPOCH, goal, actual, cfg, hop=hop)
    np.testing.assert_array_equal(sb - EPOCH, sa)
    np.testing.assert_allclose(xb, xa, rtol=1e-9, atol=1e-9 * np.abs(xa).max())


# --- 4. body leveling, stable at every scale ------------------------------------------------

FEET = np.array(
    [[0.2, 0.15, -0.1], [0.0, 0.2, -0.12], [-0.2, 0.15, -0.09], [0.2, -0.15, -0.11]],
)


def _lstsq_plane(feet):
    design = np.column_stack([feet[:, 0], feet[:, 1], np.ones(len(feet))])
    return np.linalg.lstsq(design, feet[:, 2], rcond=None)[0]


def test_small_close_feet_give_the_exact_plane():
    feet = np.array([[0.008, -0.005, -0.001], [0.008, -0.006, 0.0], [0.007, -0.007, 0.0]])
    r = hexfeat.level_body(feet, height_m=0.1)
    # z = x - y - 0.014 passes through all three (hand-derived)
    np.testing.assert_allclose(r.plane, [1.0, -1.0, -0.014], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r.feet[:, 2], -0.1, rtol=0, atol=1e-14)


@pytest.mark.parametrize("scale", [1e-200, 1e-3, 1e-2, 0.2, 1e3, 1e154])
def test_plane_at_every_scale_against_numpy_lstsq(scale):
    # The reference is solved at order-one scale, where lstsq is well conditioned; the
    # slopes are scale-free and the intercept scales with the feet.
    a, b, c = _lstsq_plane(FEET)
    r = hexfeat.level_body(FEET * scale, height_m=0.1 * scale)
    np.testing.assert_allclose(r.plane[:2], [a, b], rtol=1e-12, atol=1e-14)
    assert r.plane[2] / scale == pytest.approx(c, rel=1e-12)
    np.testing.assert_allclose(r.feet[:, :2].mean(axis=0) / scale, 0.0, atol=1e-12)


def test_collinear_feet_are_judged_relative_to_their_spread():
    line = np.array([[0.0, 0.0, -0.1], [0.1, 0.1, -0.1], [0.2, 0.2, -0.12]])
    for scale in (1e-200, 1.0, 1e154):
        with pytest.raises(hexfeat.InputError, match="collinear"):
            hexfeat.level_body(line * scale)


@settings(max_examples=80, deadline=None)
@given(
    scale_exp=st.integers(-6, 3),
    spread=st.floats(1e-3, 1.0),
    a=st.floats(-1.0, 1.0),
    b=st.floats(-1.0, 1.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_plane_matches_lstsq_on_centred_data(scale_exp, spread, a, b, seed):
    # Feet spread by `spread` around an offset point: lstsq of the centred problem
    # (well conditioned) is the reference; hexfeat must match it at any offset scale.
    rng = np.random.default_rng(seed)
    centred = rng.uniform(-1.0, 1.0, (6, 2)) * spread
    centred -= centred.mean(axis=0)
    z = a * centred[:, 0] + b * centred[:, 1] + rng.normal(0.0, 0.01 * spread, 6)
    ref = np.linalg.lstsq(centred, z - z.mean(), rcond=None)[0]
    xy = centred + rng.uniform(-1.0, 1.0, 2)  # the feet around an offset point
    s = 10.0**scale_exp
    feet = np.column_stack([xy, z]) * s
    r = hexfeat.level_body(feet, height_m=0.1 * s)
    np.testing.assert_allclose(r.plane[:2], ref, rtol=1e-8, atol=1e-8)


# --- 5. finite input, non-finite results: errors ------------------------------------------


def test_pchip_overflow_is_an_error_not_nan():
    with pytest.raises(hexfeat.NonFiniteError, match="y"):
        hexfeat.pchip(np.array([0.0, 1e-300, 1.0]), np.array([-1e308, 1e308, 0.0]), np.array([0.5]))


def test_energy_overflow_is_an_error_naming_the_feature():
    t, goal, actual = make_servo_log(6.0, seed=31)
    actual = actual.copy()
    actual[:, 2] = goal[:, 2] + 1e155 * np.sign(np.sin(np.arange(len(t))) + 0.5)
    cfg = hexfeat.FeatureConfig()
    with pytest.raises(hexfeat.NonFiniteError, match=r"s2\.") as info:
        hexfeat.window_features(t, goal, actual, 1.0, cfg)
    assert "goal/actual" in str(info.value)
    with pytest.raises(hexfeat.NonFiniteError, match="goal/actual"):
        hexfeat.recording_features(t, goal, actual, cfg, hop=0.9)


def test_error_overflow_in_window_error_is_an_error():
    t, goal, actual = make_servo_log(6.0, seed=32)
    goal, actual = goal.copy(), actual.copy()
    goal[:, 1] = -1e308
    actual[:, 1] = 1e308
    with pytest.raises(hexfeat.NonFiniteError, match="goal/actual"):
        hexfeat.window_error(t, goal, actual, 1.0, hexfeat.FeatureConfig())


def test_leveling_overflow_is_an_error():
    feet = np.array([[1.7e308, 0.0, 0.0], [1.7e308, 1.7e308, 0.0], [1e308, 1.7e308, 0.0]])
    with pytest.raises(hexfeat.NonFiniteError, match="feet"):
        hexfeat.level_body(feet)


@pytest.mark.parametrize("scale", [1e-3, 1e-2, 0.2])
@pytest.mark.parametrize("seed", range(5))
def test_three_close_feet_against_centred_lstsq(scale, seed):
    # Three feet a thousandth of their distance from the body apart (the case the old
    # [x y 1] solve lost digits on): the reference solves the centred 3 x 2 system.
    rng = np.random.default_rng(seed)
    centred = rng.uniform(-1e-3, 1e-3, (3, 2)) * scale
    centred -= centred.mean(axis=0)
    a, b = rng.uniform(-0.5, 0.5, 2)
    z = a * centred[:, 0] + b * centred[:, 1] - 0.5 * scale
    ref = np.linalg.lstsq(centred, z - z.mean(), rcond=None)[0]
    feet = np.column_stack([centred + np.array([1.0, -0.7]) * scale, z])
    r = hexfeat.level_body(feet, height_m=0.1)
    np.testing.assert_allclose(r.plane[:2], ref, rtol=1e-9, atol=1e-9)


def test_a_fortran_ordered_array_reaching_the_binding_is_refused_not_misread():
    """rust-numpy's ``as_slice`` takes a Fortran-ordered array too; read flat, its
    data would be in the wrong order. The bindings refuse it by name."""
    from hexfeat import _native
    from hexfeat.errors import ShapeError

    x = np.asfortranarray(np.arange(40.0).reshape(20, 2))
    with pytest.raises(ShapeError, match="x: must be a C-contiguous array"):
        _native.spectrum_block(x, 50.0, 4)
    direct = np.arange(40.0).reshape(20, 2)
    np.testing.assert_array_equal(
        _native.spectrum_block(np.ascontiguousarray(x), 50.0, 4),
        _native.spectrum_block(direct, 50.0, 4),
    )
