"""hexfeat.window_features against ref_window_features (spec 1)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import DEFAULTS as DEFAULTS_KW
from helpers import assert_features_close, grid_error_scale, make_cfg
from hypothesis import given
from hypothesis import strategies as st
from reference import make_servo_log, ref_feature_names, ref_n_grid, ref_window_features
from scipy.interpolate import PchipInterpolator

import hexfeat


def window_clock_reference(t, goal, actual, t_start, **full):
    """The reference on the window's own clock: timestamps ``t - t_start``, start 0.

    The same numbers as the spec's ``t_start + k/fs`` grid in exact arithmetic, and the
    clock hexfeat computes a single window on (``WindowExtractor::window_into``). The
    spec's minima rule (features.md §1, rule 1: maximal runs of *equal* grid values, equal
    ``g`` visited earliest first) is discontinuous at rounding level on a quantized goal
    whose samples fall on the grid: on absolute times a grid point and a knot differ
    by one ulp where on the window's clock they coincide, and a plateau's run, or the
    order of equal minima, flips (``test_rule_is_discontinuous_at_rounding_level``).
    """
    t = np.asarray(t, dtype=np.float64)
    return ref_window_features(t - t_start, goal, actual, 0.0, **full)


def compare(t, goal, actual, t_start, **cfg_kw):
    """Run hexfeat and the reference on the same input and compare."""
    cfg, full = make_cfg(**cfg_kw)
    arrays = [np.asarray(a) for a in (t, goal, actual)]
    copies = [a.copy() for a in arrays]
    got = hexfeat.window_features(*arrays, t_start, config=cfg)
    for a, c in zip(arrays, copies, strict=True):  # caller arrays are never modified
        np.testing.assert_array_equal(a, c)
        assert a.dtype == c.dtype
    ref = window_clock_reference(*arrays, t_start, **full)
    assert isinstance(got, np.ndarray) and got.shape == (cfg.n_features,) == ref.shape
    assert_features_close(got, ref, grid_error_scale(*arrays, t_start, **full))
    return got, ref


# ---------------------------------------------------------------------------
# config properties and names
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw",
    [
        {},
        dict(
            n_servos=3,
            fs=50.0,
            gait_period=1.1,
            cycles_per_window=2,
            n_phase_bins=8,
            n_freq_bins=10,
        ),
        dict(n_servos=1, n_phase_bins=101, n_freq_bins=136),
        dict(n_servos=12, n_phase_bins=4, n_freq_bins=1, phase_servo=11),
        dict(fs=45.0, gait_period=0.5, cycles_per_window=1, n_freq_bins=3),  # N = round(22.5) = 23
    ],
)
def test_config_properties_and_names(kw):
    cfg, full = make_cfg(**kw)
    s, b, k = full["n_servos"], full["n_phase_bins"], full["n_freq_bins"]
    assert cfg.n_features == s * (5 * b + k + 5)
    assert cfg.n_grid == ref_n_grid(full["cycles_per_window"], full["gait_period"], full["fs"])
    assert cfg.window_s == full["cycles_per_window"] * full["gait_period"]
    names = cfg.feature_names()
    assert list(names) == ref_feature_names(s, b, k)
    assert len(names) == cfg.n_features


def test_default_config():
    cfg = hexfeat.FeatureConfig()
    assert cfg.n_features == 660
    assert cfg.n_grid == 270
    assert cfg.window_s == 3 * 0.9
    assert cfg.feature_names() == ref_feature_names()


# ---------------------------------------------------------------------------
# comparisons
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_synthetic_smooth(seed):
    t, goal, actual = make_servo_log(10.0, seed=seed)
    compare(t, goal, actual, 0.0)
    compare(t, goal, actual, 3.3317)


@pytest.mark.parametrize("seed", range(3))
def test_random_errors(seed):
    # phase servo from the synthetic log; everything else white noise of different scales
    rng = np.random.default_rng(seed)
    t, goal, _ = make_servo_log(8.0, seed=10 + seed)
    goal[:, 1:] = rng.normal(0, 50, goal[:, 1:].shape)
    actual = goal + rng.normal(0, 1, goal.shape) * np.array([1, 10, 0.01, 100, 5, 1e3])
    compare(t, goal, actual, 1.234)


@pytest.mark.parametrize("rate", [20.0, 100.0])
def test_quantized_integer_ticks(rate):
    # at 100 Hz, integer ticks leave plateaus at the minima of the reference goal
    t, goal, actual = make_servo_log(10.0, rate_hz=rate, quantize=True, seed=3)
    gi = goal.astype(np.int64)
    ai = actual.astype(np.int64)
    for ts in (0.0, 1.05, 4.5):
        got, _ = compare(t, gi, ai, ts)
        got64 = hexfeat.window_features(t, goal, actual, ts, config=hexfeat.FeatureConfig())
        np.testing.assert_array_equal(got, got64)  # int is converted to float64 exactly


def test_quantized_plateaus_exist_at_minima():
    # guard that the previous test really exercises plateau runs at the minima
    _t, goal, _ = make_servo_log(10.0, rate_hz=100.0, quantize=True, seed=3)
    g = goal[:, 0]
    interior_min = (
        (g[1:-1] <= g[:-2]) & (g[1:-1] <= g[2:]) & ((g[1:-1] == g[:-2]) | (g[1:-1] == g[2:]))
    )
    assert interior_min.sum() >= 5


@pytest.mark.parametrize("jitter", [0.002, 0.01])
def test_jittered_timestamps(jitter):
    t, goal, actual = make_servo_log(10.0, jitter=jitter, seed=4)
    compare(t, goal, actual, float(t[0]) + 0.5)
    t, goal, actual = make_servo_log(10.0, jitter=jitter, quantize=True, seed=5)
    compare(t, goal, actual, 2.0)


def test_per_servo_timestamps():
    t, goal, actual = make_servo_log(10.0, jitter=0.004, seed=6, per_servo_t=True)
    assert t.shape == goal.shape
    compare(t, goal, actual, float(t[0].max()))
    compare(t, goal, actual, 3.0)
    # (n, S) timestamps that are all equal give the same result as (n,)
    t1, goal, actual = make_servo_log(10.0, jitter=0.004, seed=7)
    t2 = np.repeat(t1[:, None], 6, axis=1)
    cfg = hexfeat.FeatureConfig()
    a = hexfeat.window_features(t1, goal, actual, 2.0, config=cfg)
    b = hexfeat.window_features(t2, goal, actual, 2.0, config=cfg)
    np.testing.assert_allclose(
        a, b, rtol=1e-12, atol=1e-12 * grid_error_scale(t1, goal, actual, 2.0)
    )


def test_float32_input():
    t, goal, actual = make_servo_log(10.0, jitter=0.002, seed=8)
    t32, g32, a32 = (x.astype(np.float32) for x in (t, goal, actual))
    got, _ = compare(t32, g32, a32, 1.5)
    # float32 is converted exactly to float64: identical to passing the converted arrays
    got64 = hexfeat.window_features(
        t32.astype(np.float64),
        g32.astype(np.float64),
        a32.astype(np.float64),
        1.5,
        config=hexfeat.FeatureConfig(),
    )
    np.testing.assert_array_equal(got, got64)


def test_int32_positions_and_mixed_dtypes():
    t, goal, actual = make_servo_log(8.0, quantize=True, seed=9)
    compare(t, goal.astype(np.int32), actual, 1.0)
    compare(t, goal, actual.astype(np.int16), 1.0)


def test_noncontiguous_inputs():
    t, goal, actual = make_servo_log(8.0, seed=10)
    gf = np.asfortranarray(goal)
    big = np.zeros((goal.shape[0], 12))
    big[:, ::2] = actual
    av = big[:, ::2]  # strided view
    assert not av.flags.c_contiguous and not gf.flags.c_contiguous
    got, _ = compare(t, gf, av, 1.0)
    np.testing.assert_array_equal(
        got, hexfeat.window_features(t, goal, actual, 1.0, config=hexfeat.FeatureConfig())
    )


def test_constant_error():
    # actual = goal + c_s: adding a constant leaves PCHIP's slopes unchanged, so e = c_s
    t, goal, _ = make_servo_log(8.0, seed=11)
    c = np.array([2.0, -3.5, 0.25, 10.0, -1.0, 7.0])
    actual = goal + c
    got, _ref = compare(t, goal, actual, 1.0)
    b_, k_, s_ = 16, 25, 6
    phase = got[: 5 * b_ * s_].reshape(s_, b_, 5)
    amp = got[5 * b_ * s_ : 5 * b_ * s_ + k_ * s_].reshape(s_, k_)
    for s in range(s_):
        np.testing.assert_allclose(
            phase[s, :, :4], c[s], rtol=0, atol=1e-9
        )  # min, max, mean, median
        np.testing.assert_allclose(phase[s, :, 4], 0.0, rtol=0, atol=1e-9)  # std
        assert amp[s, 0] == pytest.approx(abs(c[s]), rel=1e-9)
    # NOT "only DC": the symmetric Hamming window's own transform leaks into the other bins
    # (main lobe: A[1] = 2|W(1)|/W(0) ~ 0.856 |c|); hexfeat must reproduce that leakage
    n = 270
    w = np.hamming(n)
    leak = 2 * np.abs(np.fft.rfft(w)[:k_]) / w.sum()
    leak[0] = 1.0
    np.testing.assert_allclose(amp, np.abs(c)[:, None] * leak[None, :], rtol=1e-9, atol=1e-9 * 10)


def test_zero_error_is_all_zero():
    # e = 0 exactly: all phase stats 0, all amplitudes 0, shape 0 by the sum(A) = 0 rule, energy 0
    t, goal, _ = make_servo_log(8.0, seed=12)
    actual = goal.copy()
    actual[:, 3] += 1.0  # one servo with an error, to be sure the rule is per servo
    got, _ = compare(t, goal, actual, 2.0)
    names = ref_feature_names()
    for i, nm in enumerate(names):
        if not nm.startswith("s3."):
            assert got[i] == 0.0, nm


def test_single_frequency_bin_sigma_zero_rule():
    # K = 1: p = [1], centroid = f[0] = 0, spread 0 -> skewness and kurtosis are 0 exactly
    t, goal, actual = make_servo_log(8.0, seed=13)
    got, _ = compare(t, goal, actual, 1.0, n_freq_bins=1)
    names = ref_feature_names(6, 16, 1)
    for i, nm in enumerate(names):
        if nm.split(".")[1] in ("centroid", "spread", "skewness", "kurtosis"):
            assert got[i] == 0.0, nm
    amp0 = got[480:486]
    energy = got[-6:]
    np.testing.assert_allclose(energy, amp0**2, rtol=1e-12)


def test_single_sample_bins_std_zero():
    # one-cycle windows (N = 90, a single minimum, T = P*fs = 90) with 90 bins of 4 degrees:
    # every bin holds exactly one sample -> min = max = mean = median and std = 0 exactly
    t, goal, actual = make_servo_log(6.0, seed=20)
    done = 0
    for ts in np.arange(0.05, 2.0, 0.17):
        kw = dict(cycles_per_window=1, n_phase_bins=90, n_freq_bins=10)
        try:
            ref_window_features(t, goal, actual, ts, **{**DEFAULTS_KW, **kw})
        except ValueError:
            continue  # the window's only minimum is at an edge: no gait cycle
        got, _ = compare(t, goal, actual, ts, **kw)
        phase = got[: 5 * 90 * 6].reshape(6, 90, 5)
        assert np.all(phase[:, :, 4] == 0.0)
        assert np.all(phase[:, :, 0] == phase[:, :, 1])
        done += 1
    assert done >= 5


def test_scalar_t_start_types():
    t, goal, actual = make_servo_log(6.0, seed=21)
    cfg = hexfeat.FeatureConfig()
    ref = hexfeat.window_features(t, goal, actual, 1.0, config=cfg)
    for ts in (1, np.float64(1.0), np.float32(1.0), np.int64(1)):
        np.testing.assert_array_equal(hexfeat.window_features(t, goal, actual, ts, config=cfg), ref)


def test_max_frequency_bins_includes_nyquist():
    # K = N//2 + 1 = 136 is allowed; c_k = 2 also at the Nyquist bin k = N/2 (spec 1)
    t, goal, actual = make_servo_log(8.0, seed=14)
    compare(t, goal, actual, 1.0, n_freq_bins=136)
    compare(
        t, goal, actual, 1.0, n_freq_bins=136, cycles_per_window=3, gait_period=0.903
    )  # N = 271, odd


def test_phase_servo_other_than_zero():
    t, goal, actual = make_servo_log(8.0, seed=15)
    a, _ = compare(t, goal, actual, 1.0, phase_servo=3)
    b, _ = compare(t, goal, actual, 1.0, phase_servo=0)
    assert not np.allclose(a[:480], b[:480])  # the phase reference matters


def test_other_config():
    t, goal, actual = make_servo_log(12.0, rate_hz=30.0, n_servos=3, gait_period=1.1, seed=16)
    compare(
        t,
        goal,
        actual,
        0.7,
        n_servos=3,
        fs=50.0,
        gait_period=1.1,
        cycles_per_window=2,
        n_phase_bins=8,
        n_freq_bins=10,
        phase_servo=1,
    )
    compare(
        t,
        goal,
        actual,
        0.7,
        n_servos=3,
        fs=125.0,
        gait_period=1.1,
        cycles_per_window=4,
        n_phase_bins=32,
    )


def test_grid_starting_at_first_sample():
    t, goal, actual = make_servo_log(4.0, seed=17)
    compare(t, goal, actual, float(t[0]))


def test_many_servos_one_servo():
    t, goal, actual = make_servo_log(6.0, n_servos=1, seed=18)
    compare(t, goal, actual, 0.5, n_servos=1)
    t, goal, actual = make_servo_log(6.0, n_servos=18, seed=19)
    compare(t, goal, actual, 0.5, n_servos=18, phase_servo=17)


# ---------------------------------------------------------------------------
# hypothesis: random logs, windows, configs
# ---------------------------------------------------------------------------


@given(
    seed=st.integers(0, 2**31 - 1),
    jitter=st.sampled_from([0.0, 0.001, 0.005]),
    quantize=st.booleans(),
    per_servo_t=st.booleans(),
    rate=st.sampled_from([20.0, 33.0, 50.0]),
    frac=st.floats(0.0, 1.0),
    bins=st.sampled_from([4, 16, 20]),
    k=st.sampled_from([1, 25, 60]),
)
def test_hypothesis_vs_reference(seed, jitter, quantize, per_servo_t, rate, frac, bins, k):
    t, goal, actual = make_servo_log(
        6.0, rate_hz=rate, jitter=jitter, quantize=quantize, seed=seed, per_servo_t=per_servo_t
    )
    t2 = t if t.ndim == 2 else t[:, None]
    lo = float(t2[0].max())
    hi = float(t2[-1].min()) - 2.7
    t_start = lo + frac * (hi - lo)
    compare(t, goal, actual, t_start, n_phase_bins=bins, n_freq_bins=k)


# Quantized logs whose window ends on the last sample (hypothesis's ``frac = 1.0``): the
# window starts on a sample, so every other grid point falls on a knot. Each of these
# failed against the reference on absolute times (about 8 % of such logs did).
ON_THE_SAMPLES = [(19, 50.0), (29, 33.0), (46, 20.0), (55, 50.0), (15, 20.0)]


@pytest.mark.parametrize(("seed", "rate"), ON_THE_SAMPLES)
@pytest.mark.parametrize("per_servo_t", [False, True])
def test_quantized_window_on_the_samples(seed, rate, per_servo_t):
    t, goal, actual = make_servo_log(
        6.0, rate_hz=rate, quantize=True, seed=seed, per_servo_t=per_servo_t
    )
    t2 = t if t.ndim == 2 else t[:, None]
    compare(t, goal, actual, float(t2[-1].min()) - 2.7, n_phase_bins=20, n_freq_bins=25)


def test_rule_is_discontinuous_at_rounding_level():
    # The same window on two clocks: the reference goal agrees to rounding, the phase
    # features do not (features.md §1 rule 1 compares interpolated floats for equality).
    t, goal, actual = make_servo_log(6.0, rate_hz=50.0, quantize=True, seed=19)
    ts = float(t[-1]) - 2.7
    _, full = make_cfg(n_phase_bins=20, n_freq_bins=25)
    grid = ts + np.arange(270) / 100.0
    g_abs = PchipInterpolator(t, goal[:, 0])(grid)
    g_win = PchipInterpolator(t - ts, goal[:, 0])(grid - ts)
    np.testing.assert_allclose(g_abs, g_win, rtol=1e-12, atol=1e-9)
    absolute = ref_window_features(t, goal, actual, ts, **full)
    window = window_clock_reference(t, goal, actual, ts, **full)
    n_phase = 6 * 5 * 20
    assert not np.allclose(absolute[:n_phase], window[:n_phase], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(absolute[n_phase:], window[n_phase:], rtol=1e-9, atol=1e-9)
