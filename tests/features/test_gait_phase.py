"""hexfeat.gait_phase against the NumPy transcription of spec 1 'Gait phase' rules 1-3."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import make_cfg, names_arg
from hypothesis import given
from hypothesis import strategies as st
from reference import ref_gait_phase, ref_minima, ref_phase_bins

import hexfeat


def check(g, **cfg_kw):
    cfg_kw.setdefault("n_freq_bins", 1)  # the phase does not depend on K; keep small configs valid
    cfg, full = make_cfg(**cfg_kw)
    g = np.asarray(g)
    g_copy = g.copy()
    got = hexfeat.gait_phase(g, config=cfg)
    np.testing.assert_array_equal(g, g_copy)
    ref = ref_gait_phase(g, full["fs"], full["gait_period"])
    assert isinstance(got, np.ndarray) and got.dtype == np.float64 and got.shape == ref.shape
    # NaN exactly where unused
    np.testing.assert_array_equal(np.isnan(got), np.isnan(ref))
    # the formulas are literal, so values agree to the last bits; bins must agree exactly
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=0)
    for b in (full["n_phase_bins"], 7, 360):
        np.testing.assert_array_equal(ref_phase_bins(got, b), ref_phase_bins(ref, b))
    return got


def v_signal(n, minima, depth=None):
    k = np.arange(n)
    g = np.min(np.abs(k[:, None] - np.asarray(minima)[None, :]), axis=1).astype(float)
    if depth is not None:
        for m, d in zip(minima, depth, strict=True):
            g[m] = -d
    return g


@pytest.mark.parametrize("seed", range(8))
def test_random_walk_float(seed):
    rng = np.random.default_rng(seed)
    g = np.cumsum(rng.normal(size=int(rng.integers(50, 600))))
    try:
        ref_gait_phase(g)
    except ValueError:
        pytest.skip("walk without an interior minimum")
    check(g)


@pytest.mark.parametrize("seed", range(8))
def test_random_walk_integer_plateaus(seed):
    # integer random walk with steps in {-1, 0, 1}: many plateaus, also at minima
    rng = np.random.default_rng(100 + seed)
    g = np.cumsum(rng.integers(-1, 2, 400)).astype(float)
    check(g)
    check(g.astype(np.int64))  # integer input is accepted and converted


def test_sine_with_plateaus_at_minima():
    k = np.arange(270)
    g = np.round(20 * np.cos(2 * np.pi * k / 90.0 + 0.3))  # plateaus of several samples at -20
    assert np.sum(g == g.min()) > 3
    check(g)
    assert ref_minima(g).size == 3


def test_single_minimum_uses_p_fs():
    g = v_signal(270, [130])
    phi = check(g)
    # T = P*fs = 90: valid on [130 - 90, 130 + 90)
    assert np.isnan(phi[:40]).all() and np.isnan(phi[220:]).all()
    assert not np.isnan(phi[40:220]).any()
    assert phi[130] == 0.0 and phi[40] == 0.0


def test_single_minimum_non_integer_p_fs():
    g = v_signal(200, [90])
    check(g, gait_period=0.873, fs=100.0)  # T = 87.3 (not an integer)
    check(g, gait_period=1.0, fs=45.0)  # D = round(22.5) = 23 (ties away from zero)


def test_minima_closer_than_d():
    # default D = 45: minima at 100 (deeper) and 130 -> 130 dropped; 200 kept
    g = v_signal(270, [30, 100, 130, 200], depth=[1.0, 5.0, 3.0, 1.0])
    check(g)
    assert ref_minima(g).tolist() == [30, 100, 200]  # |30-100| = 70 >= 45


def test_spacing_exactly_d_and_d_minus_1():
    g = v_signal(270, [100, 145], depth=[2.0, 1.0])
    check(g)
    assert ref_minima(g).tolist() == [100, 145]
    g = v_signal(270, [100, 144], depth=[2.0, 1.0])
    check(g)
    assert ref_minima(g).tolist() == [100]


def test_spacing_tie_half_away_from_zero():
    # fs = 50, P = 0.9: 0.5*P*fs is exactly 22.5 -> D = 23 (banker's rounding would give 22)
    g = v_signal(135, [40, 62], depth=[2.0, 1.0])  # 22 apart: second dropped if D = 23
    check(g, fs=50.0)
    assert ref_minima(g, 50.0, 0.9).tolist() == [40]
    g = v_signal(135, [40, 63], depth=[2.0, 1.0])
    check(g, fs=50.0)


def test_equal_valued_minima_tie_goes_to_earlier_index():
    g = v_signal(270, [100, 120], depth=[3.0, 3.0])
    phi = check(g)
    assert ref_minima(g).tolist() == [100]
    assert phi[100] == 0.0
    # an equal-valued but later minimum loses even when it comes first in the array scan order
    g = v_signal(270, [60, 80, 100], depth=[1.0, 3.0, 3.0])
    check(g)
    assert ref_minima(g).tolist() == [80]


def test_every_kept_index_is_checked():
    # visit 100 (kept), 200 (kept), then 120: 80 from the last kept index but only 20
    # from 100 -> dropped (the check is against every kept index)
    g = v_signal(300, [100, 120, 200], depth=[5.0, 3.0, 4.0])
    check(g)
    assert ref_minima(g).tolist() == [100, 200]


def test_even_count_median_gap():
    # gaps 80, 90, 95, 100 -> T = 92.5 (mean of the two middle values)
    g = v_signal(420, [20, 100, 190, 285, 385])
    phi = check(g)
    assert np.isnan(phi[:20]).sum() == 0  # before m_1: phase 360*(k-(20-92.5))/92.5 >= 0
    assert phi[0] == 360.0 * (0 - (20 - 92.5)) / 92.5


def test_run_rules_at_the_edges():
    # run touching index 0 or N-1 is not a candidate; a plateau that steps down is not either
    g = np.array([0.0, 0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 0.5, 0.5, 0.5, 4.0, 5.0, 6.0, 7.0, 3.0, 3.0])
    check(g, fs=10.0, gait_period=0.5)
    assert ref_minima(g, 10.0, 0.5).tolist() == [8]


def test_bin_boundaries():
    # gap 90 with 16 bins: 360*k/90 = 4k degrees; 4k*16/360 hits integers at k multiple of 45/8
    # gap 45 and 72 put phases exactly on bin edges
    g = v_signal(300, [10, 55, 127, 217])
    phi = check(g)
    assert phi[55 + 36] == 180.0


@pytest.mark.parametrize(
    "g",
    [
        np.ones(20),
        np.arange(20.0),
        np.arange(20.0)[::-1].copy(),
        np.array([0.0, 1.0, 2.0, 1.0, 0.0]),  # minima only at the ends
        np.array([3.0, 2.0, 2.0, 2.0]),  # plateau reaching N-1
        np.array([0.0, 1.0, 1.0, 0.5]),
    ],
)
def test_no_minimum_raises(g):
    if ref_minima(g).size:
        pytest.fail("bad test input")
    with pytest.raises(hexfeat.GaitPhaseError) as ei:
        hexfeat.gait_phase(g, config=hexfeat.FeatureConfig())
    assert isinstance(ei.value, ValueError)
    assert isinstance(ei.value, hexfeat.HexfeatError)


def test_nonfinite_g_raises():
    g = v_signal(100, [50])
    g[10] = np.nan
    with pytest.raises(hexfeat.NonFiniteError) as ei:
        hexfeat.gait_phase(g, config=hexfeat.FeatureConfig())
    assert names_arg(ei, "g"), str(ei.value)


@st.composite
def signals(draw):
    n = draw(st.integers(3, 400))
    kind = draw(st.sampled_from(["walk", "ticks", "periodic"]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    if kind == "walk":
        g = np.cumsum(rng.normal(size=n))
    elif kind == "ticks":
        g = np.cumsum(rng.integers(-2, 3, n)).astype(float)
    else:
        period = draw(st.floats(20.0, 150.0))
        g = np.round(
            draw(st.floats(1.0, 50.0))
            * np.cos(2 * np.pi * np.arange(n) / period + rng.uniform(0, 6))
        )
        g += np.round(rng.normal(0, draw(st.floats(0.0, 2.0)), n))
    fs = draw(st.sampled_from([100.0, 50.0, 20.0, 125.0]))
    period = draw(st.sampled_from([0.9, 0.5, 1.0, 1.3, 0.45]))
    return g, fs, period


def test_minus_zero_is_equal_to_zero_in_the_spacing_rule():
    """Rule 2 visits equal ``g`` earliest first, and ``-0.0 == 0.0``: a rounded signal with
    a ``-0.0`` minimum two samples after a ``0.0`` one keeps the earlier (found by
    hypothesis: the core had ordered ``-0.0`` before ``0.0``)."""
    g = np.array([3.0, 2.0, 1.0, 0.0, 1.0, -0.0, 1.0] + [2.0, 3.0] * 4 + [1.0, -1.0, 1.0, 2.0])
    check(g, fs=20.0, gait_period=0.9)
    phi = hexfeat.gait_phase(
        g, config=hexfeat.FeatureConfig(fs=20.0, gait_period=0.9, n_freq_bins=1)
    )
    assert phi[3] == 0.0 and phi[5] != 0.0


@given(signals())
def test_hypothesis_vs_reference(data):
    g, fs, period = data
    cfg = hexfeat.FeatureConfig(fs=fs, gait_period=period, n_freq_bins=1)
    if ref_minima(g, fs, period).size == 0:
        with pytest.raises(hexfeat.GaitPhaseError):
            hexfeat.gait_phase(g, config=cfg)
    else:
        check(g, fs=fs, gait_period=period, n_freq_bins=1)
