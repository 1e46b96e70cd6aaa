"""Sanity of the NumPy reference itself against hand-derived values from the spec.

These tests do not import hexfeat, so they run before the package is built.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference import (
    RefConfigError,
    RefEmptyPhaseBinError,
    RefGaitPhaseError,
    RefWindowError,
    make_servo_log,
    ref_candidates,
    ref_feature_names,
    ref_gait_phase,
    ref_minima,
    ref_n_grid,
    ref_pchip,
    ref_phase_bins,
    ref_recording_features,
    ref_spacing,
    ref_spectral_shape,
    ref_spectrum,
    ref_window_features,
    ref_window_starts,
    round_half_away,
)

# ---------------------------------------------------------------------------
# rounding, grid size, spacing
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "x, r",
    [
        (22.5, 23),
        (2.5, 3),
        (3.5, 4),
        (0.5, 1),
        (-2.5, -3),
        (0.49999999999999994, 0),
        (44.999, 45),
        (270.0, 270),
    ],
)
def test_round_half_away(x, r):
    assert round_half_away(x) == r


def test_grid_and_spacing_defaults():
    assert ref_n_grid() == 270
    assert ref_spacing() == 45
    # 0.5 * 0.9 * 50 is exactly 22.5 in binary: ties away from zero -> 23 (banker's would give 22)
    assert 0.5 * 0.9 * 50 == 22.5
    assert ref_spacing(0.9, 50.0) == 23
    assert ref_spacing(0.001, 100.0) == 1  # max(1, round(0.05))
    # N = round(1 * 0.5 * 45) = round(22.5) = 23
    assert ref_n_grid(1, 0.5, 45.0) == 23


# ---------------------------------------------------------------------------
# PCHIP: SciPy vs a loop-based transcription of the spec's description
# ---------------------------------------------------------------------------


def _spec_pchip(x, y, xq):
    """Straight transcription of spec 'Interpolation' (loops; test-only)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n = x.size
    h = np.diff(x)
    delta = np.diff(y) / h
    d = np.zeros(n)
    if n == 2:
        d[:] = delta[0]
    else:
        for k in range(1, n - 1):
            if delta[k - 1] == 0 or delta[k] == 0 or np.sign(delta[k - 1]) != np.sign(delta[k]):
                d[k] = 0.0
            else:
                w1 = 2 * h[k] + h[k - 1]
                w2 = h[k] + 2 * h[k - 1]
                d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k])

        def end(h0, h1, m0, m1):
            dd = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
            if np.sign(dd) != np.sign(m0):
                return 0.0
            if np.sign(m0) != np.sign(m1) and abs(dd) > abs(3 * m0):
                return 3 * m0
            return dd

        d[0] = end(h[0], h[1], delta[0], delta[1])
        d[-1] = end(h[-1], h[-2], delta[-1], delta[-2])
    out = np.empty(len(xq))
    for i, q in enumerate(xq):
        k = min(max(np.searchsorted(x, q, side="right") - 1, 0), n - 2)
        s = (q - x[k]) / h[k]
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        out[i] = h00 * y[k] + h10 * h[k] * d[k] + h01 * y[k + 1] + h11 * h[k] * d[k + 1]
    return out


@pytest.mark.parametrize("seed", range(8))
def test_scipy_pchip_matches_spec_description(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 15))
    x = np.cumsum(rng.uniform(0.1, 3.0, n))
    y = rng.choice([rng.normal(size=n) * 10, np.round(rng.normal(size=n) * 2)])
    xq = np.concatenate([x, rng.uniform(x[0], x[-1], 50)])
    np.testing.assert_allclose(
        ref_pchip(x, y, xq), _spec_pchip(x, y, xq), rtol=1e-12, atol=1e-12 * (1 + np.abs(y).max())
    )


def test_pchip_two_points_is_line_and_flat_segment_is_constant():
    x = np.array([1.0, 3.0])
    y = np.array([2.0, 6.0])
    q = np.linspace(1, 3, 11)
    np.testing.assert_allclose(ref_pchip(x, y, q), 2.0 + 2.0 * (q - 1.0), rtol=1e-15)
    x = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([5.0, 3.0, 3.0, 7.0])
    q = np.linspace(1, 2, 17)
    assert np.all(ref_pchip(x, y, q) == 3.0)  # flat segment: slopes 0, exactly the value


# ---------------------------------------------------------------------------
# gait phase
# ---------------------------------------------------------------------------


def test_candidates_hand():
    g = [5, 3, 4, 2, 2, 2, 6, 1, 1, 7]
    # runs: [3] at 1 -> 1; [2,2,2] at 3..5 -> 4; [1,1] at 7..8 -> floor(15/2) = 7
    assert ref_candidates(g).tolist() == [1, 4, 7]
    assert ref_candidates([1, 1, 2, 3]).tolist() == []  # run touches index 0
    assert ref_candidates([3, 2, 1, 1]).tolist() == []  # run touches N-1


def test_candidates_hand_two_plateaus():
    g = [3, 1, 1, 2, 1, 1, 3]
    # [1,1] at 1..2 (3 > 1, 2 > 1) -> 1; [1,1] at 4..5 (2 > 1, 3 > 1) -> floor(9/2) = 4
    assert ref_candidates(g).tolist() == [1, 4]
    # a plateau that steps down is not a minimum: [2,2] at 1..2 has g[3] = 1 < 2
    assert ref_candidates([3, 2, 2, 1, 4]).tolist() == [3]
    assert ref_candidates([2.0, 2.0, 2.0]).tolist() == []


def test_minima_spacing_and_ties():
    # fs = 10, P = 1 -> D = 5
    g = np.full(20, 10.0)
    for idx, v in [(2, 0.0), (5, -1.0), (9, 0.0), (14, 0.0)]:
        g[idx] = v
    # visit 5 (-1), then 2, 9, 14 (0, by index): 2 and 9 are within 4 of 5, 14 is kept
    assert ref_minima(g, fs=10.0, gait_period=1.0).tolist() == [5, 14]
    # equal values: the earlier index wins
    g = np.full(20, 10.0)
    g[10] = g[13] = 1.0
    assert ref_minima(g, fs=10.0, gait_period=1.0).tolist() == [10]
    # exactly D apart: both kept
    g = np.full(20, 10.0)
    g[4] = g[9] = 1.0
    assert ref_minima(g, fs=10.0, gait_period=1.0).tolist() == [4, 9]
    # the kept check is against *every* kept index, not just the last one
    g = np.full(30, 10.0)
    g[10], g[14], g[6] = 0.0, 1.0, 2.0
    assert ref_minima(g, fs=10.0, gait_period=1.0).tolist() == [10]


def _v_signal(n, minima):
    k = np.arange(n)
    return np.min(np.abs(k[:, None] - np.asarray(minima)[None, :]), axis=1).astype(float)


def test_phase_equal_gaps():
    # fs = 10, P = 2: D = 10, P*fs = 20
    g = _v_signal(60, [10, 30, 50])
    assert ref_minima(g, 10.0, 2.0).tolist() == [10, 30, 50]
    phi = ref_gait_phase(g, 10.0, 2.0)
    assert phi[10] == 0.0 and phi[15] == 90.0 and phi[29] == 342.0 and phi[30] == 0.0
    assert phi[0] == 180.0 and phi[5] == 270.0  # before m_1: T = 20
    assert phi[50] == 0.0 and phi[59] == 162.0
    assert not np.isnan(phi).any()


def test_phase_unequal_gaps_median_and_nan():
    g = _v_signal(80, [10, 30, 55])
    phi = ref_gait_phase(g, 10.0, 2.0)
    # T = median(20, 25) = 22.5
    assert phi[0] == 360.0 * (0 - (10 - 22.5)) / 22.5 == 200.0
    assert phi[40] == 360.0 * 10 / 25
    assert phi[77] == 360.0 * 22 / 22.5
    assert np.isnan(phi[78]) and np.isnan(phi[79])  # 368, 384 >= 360
    assert np.isnan(phi).sum() == 2


def test_phase_single_minimum_uses_p_fs():
    g = _v_signal(60, [30])
    phi = ref_gait_phase(g, 10.0, 2.0)  # T = 20
    assert np.isnan(phi[:10]).all() and np.isnan(phi[50:]).all()
    assert phi[10] == 0.0 and phi[30] == 0.0 and phi[49] == 342.0 and phi[20] == 180.0


def test_phase_no_minimum():
    for g in [np.arange(10.0), np.ones(10), np.arange(10.0)[::-1], [1.0, 0.0]]:
        with pytest.raises(RefGaitPhaseError):
            ref_gait_phase(g, 10.0, 1.0)


def test_phase_bins():
    phi = np.array([0.0, 22.5, 22.499999, 359.9999, np.nan, 180.0, np.nextafter(360.0, 0.0)])
    assert ref_phase_bins(phi, 16).tolist() == [0, 1, 0, 15, -1, 8, 15]


# ---------------------------------------------------------------------------
# spectrum and spectral shape
# ---------------------------------------------------------------------------


def test_hamming_formula():
    for n in (2, 5, 270, 271):
        k = np.arange(n)
        np.testing.assert_allclose(
            np.hamming(n), 0.54 - 0.46 * np.cos(2 * np.pi * k / (n - 1)), rtol=0, atol=1e-15
        )


def test_spectrum_vs_direct_dft():
    rng = np.random.default_rng(3)
    n, kk = 270, 136
    e = rng.normal(size=(n, 2))
    amp, f = ref_spectrum(e, 100.0, kk)
    w = np.hamming(n)
    k = np.arange(kk)
    dft = np.exp(-2j * np.pi * np.outer(k, np.arange(n)) / n) @ (w[:, None] * e)
    c = np.where(k == 0, 1.0, 2.0)  # c_k = 2 for every k >= 1, Nyquist included
    np.testing.assert_allclose(amp, (c[:, None] * np.abs(dft) / w.sum()).T, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(f, k * 100.0 / n)
    with pytest.raises(RefConfigError):
        ref_spectrum(e, 100.0, 137)


def test_spectrum_of_constant_and_sine():
    n = 270
    amp, _ = ref_spectrum(np.full((n, 1), -3.0), 100.0, 25)
    assert amp[0, 0] == pytest.approx(3.0, rel=1e-14)
    # the symmetric Hamming window's own transform leaks into bin 1 (main lobe)
    w = np.hamming(n)
    w1 = abs(np.sum(w * np.exp(-2j * np.pi * np.arange(n) / n)))
    assert amp[0, 1] == pytest.approx(3.0 * 2 * w1 / w.sum(), rel=1e-10)
    assert 0.8 < amp[0, 1] / 3.0 < 0.9
    # a sine on bin 10 of amplitude 5: A[10] ~ 5
    e = 5.0 * np.sin(2 * np.pi * 10 * np.arange(n) / n)[:, None]
    amp, _ = ref_spectrum(e, 100.0, 25)
    assert int(np.argmax(amp[0])) == 10
    assert amp[0, 10] == pytest.approx(5.0, rel=1e-2)


def test_spectral_shape_hand():
    f = np.array([0.0, 1.0, 2.0, 3.0])
    out = ref_spectral_shape(np.array([[0.0, 1.0, 0.0, 1.0]]), f)
    np.testing.assert_allclose(out, [[2.0, 1.0, 0.0, 1.0]], atol=1e-15)
    assert ref_spectral_shape(np.array([[0.0, 0.0, 0.0, 0.0]]), f).tolist() == [[0.0] * 4]
    assert ref_spectral_shape(np.array([[0.0, 0.0, 7.0, 0.0]]), f).tolist() == [
        [2.0, 0.0, 0.0, 0.0]
    ]
    f3 = np.array([0.0, 1.0, 2.0])
    out = ref_spectral_shape(np.array([[1.0, 2.0, 0.0]]), f3)
    mu = 2 / 3
    var = (mu**2) / 3 + ((1 - mu) ** 2) * 2 / 3
    sd = math.sqrt(var)
    skew = ((-mu) ** 3 / 3 + (1 - mu) ** 3 * 2 / 3) / sd**3
    kurt = ((-mu) ** 4 / 3 + (1 - mu) ** 4 * 2 / 3) / sd**4
    np.testing.assert_allclose(out[0], [mu, sd, skew, kurt], rtol=1e-14)


# ---------------------------------------------------------------------------
# names and layout
# ---------------------------------------------------------------------------


def test_names_default():
    names = ref_feature_names()
    assert len(names) == 660 == 6 * (5 * 16 + 25 + 5)
    assert len(set(names)) == 660
    assert names[:6] == [
        "s0.phase00.min",
        "s0.phase00.max",
        "s0.phase00.mean",
        "s0.phase00.median",
        "s0.phase00.std",
        "s0.phase01.min",
    ]
    assert names[2 * 80 + 3 * 5 + 3] == "s2.phase03.median"
    assert names[480] == "s0.amp00"
    assert names[480 + 2 * 25 + 7] == "s2.amp07"
    assert names[630] == "s0.centroid"
    assert names[630 + 5 * 4 + 3] == "s5.kurtosis"
    assert names[654 + 1] == "s1.energy"
    assert names[-1] == "s5.energy"


def test_names_width():
    names = ref_feature_names(n_servos=2, n_phase_bins=101, n_freq_bins=5)
    assert names[0] == "s0.phase000.min" and "s1.phase100.std" in names
    assert "s1.amp04" in names
    names = ref_feature_names(n_servos=1, n_phase_bins=4, n_freq_bins=136)
    assert "s0.phase03.std" in names and "s0.amp000" in names and "s0.amp135" in names


def test_layout_with_constant_errors():
    t, goal, _ = make_servo_log(6.0, seed=4)
    c = np.array([1.5, -2.0, 0.0, 3.0, 4.0, -0.5])
    actual = goal + c
    x = ref_window_features(t, goal, actual, 0.5)
    b_, k_ = 16, 25
    for s in range(6):
        blk = x[s * 5 * b_ : (s + 1) * 5 * b_].reshape(b_, 5)
        np.testing.assert_allclose(blk[:, :4], c[s], atol=1e-10)
        np.testing.assert_allclose(blk[:, 4], 0.0, atol=1e-10)
        amp = x[5 * b_ * 6 + s * k_ : 5 * b_ * 6 + (s + 1) * k_]
        assert amp[0] == pytest.approx(abs(c[s]), abs=1e-10)
        energy = x[5 * b_ * 6 + k_ * 6 + 4 * 6 + s]
        assert energy == pytest.approx(np.sum(amp**2), rel=1e-12, abs=1e-20)
    # servo 2 has e = 0 exactly: everything (including the shape) is 0 by the sum(A) = 0 rule
    zero_idx = [i for i, nm in enumerate(ref_feature_names()) if nm.startswith("s2.")]
    assert np.all(x[zero_idx] == 0.0)


# ---------------------------------------------------------------------------
# windows, errors, recordings, synthetic data
# ---------------------------------------------------------------------------


def test_window_starts_hand():
    t = np.arange(55) / 20  # t_last = 2.7 = W: exactly one window (<= is inclusive)
    assert ref_window_starts(t, 3 * 0.9, 0.9).tolist() == [0.0]
    assert ref_window_starts(np.arange(54) / 20, 3 * 0.9, 0.9).size == 0
    t = np.arange(0, 10.001, 0.05)
    s = ref_window_starts(t, 2.7, 0.9)
    assert s.tolist() == [m * 0.9 for m in range(len(s))]
    assert s[-1] + 2.7 <= 10.0 < s[-1] + 0.9 + 2.7
    t2 = np.column_stack([t + 0.01, t, t - 0.02])  # t_first = 0.01, t_last = 9.98
    s2 = ref_window_starts(t2, 2.7, 0.45)
    assert s2[0] == 0.01 and s2[-1] + 2.7 <= 9.98 < s2[-1] + 0.45 + 2.7


def test_window_errors():
    t, goal, actual = make_servo_log(8.0, seed=5)
    with pytest.raises(RefWindowError):
        ref_window_features(t, goal, actual, 8.0 - 2.6)
    with pytest.raises(RefWindowError):
        ref_window_features(t, goal, actual, -0.01)
    with pytest.raises(RefConfigError):
        ref_window_features(t, goal, actual, 1.0, n_freq_bins=137)
    ref_window_features(t, goal, actual, 1.0, n_freq_bins=136)  # N//2 + 1 is allowed
    with pytest.raises(RefEmptyPhaseBinError):
        ref_window_features(t, goal, actual, 1.0, n_phase_bins=200)
    mono = goal.copy()
    mono[:, 0] = np.linspace(0, 100, len(t))
    with pytest.raises(RefGaitPhaseError):
        ref_window_features(t, mono, actual, 1.0)
    with pytest.raises(RefWindowError):
        ref_recording_features(t[:50], goal[:50], actual[:50])


def test_recording_rows_equal_windows():
    t, goal, actual = make_servo_log(12.0, seed=6, jitter=0.003)
    x, starts = ref_recording_features(t, goal, actual, hop=0.7)
    assert x.shape == (starts.size, 660)
    for i, s in enumerate(starts):
        np.testing.assert_array_equal(x[i], ref_window_features(t, goal, actual, s))
    tp, gp, ap = make_servo_log(12.0, seed=7, per_servo_t=True, jitter=0.003)
    x, starts = ref_recording_features(tp, gp, ap)
    for i in (0, len(starts) - 1):
        np.testing.assert_array_equal(x[i], ref_window_features(tp, gp, ap, starts[i]))


@pytest.mark.parametrize("per_servo_t", [False, True])
@pytest.mark.parametrize("quantize", [False, True])
def test_make_servo_log(per_servo_t, quantize):
    t, goal, actual = make_servo_log(
        30.0, jitter=0.01, quantize=quantize, seed=8, per_servo_t=per_servo_t
    )
    assert goal.shape == actual.shape == (601, 6)
    assert t.shape == ((601, 6) if per_servo_t else (601,))
    assert np.all(np.diff(t, axis=0) > 0)
    if quantize:
        assert np.all(goal == np.round(goal)) and np.all(actual == np.round(actual))
    assert 300 < goal.min() < goal.max() < 720
    # every window has every phase bin populated (no exception) and ~3 minima
    x, starts = ref_recording_features(t, goal, actual)
    assert starts.size == int((30.0 - 2.7) / 0.9) + 1 or starts.size == int((30.0 - 2.7) / 0.9)
    assert np.isfinite(x).all()
