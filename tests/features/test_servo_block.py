"""The ServoError block and the window rule: Best's 660 servo features as one more block
of a FeatureSet, bit for bit recording_features / window_features; the rule's windows
against SciPy's PCHIP."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import PchipInterpolator

import hexfeat
from hexfeat.errors import ConfigError, InputError
from hexfeat.features.channels import cut_windows, servo_recording
from hexfeat.features.featureset import FeatureSet, PeriodStats, PhaseBins, ServoError, Spectrum
from hexfeat.models import model_from_json
from hexfeat.synthetic import servo_log


def _log(seconds=40.0, rate=20.0, n_servos=6, period=0.9, seed=0, t0=0.0):
    t, g, a = servo_log(seconds, rate_hz=rate, n_servos=n_servos, gait_period=period, seed=seed)
    return t + t0, g, a


@pytest.mark.parametrize("t0", [0.0, 0.37, 1.7e9 + 0.125])
@pytest.mark.parametrize("hop", [0.9, 0.45, 0.3, 2.7, 3.1])
def test_servo_error_is_recording_features_bit_for_bit(t0, hop):
    t, g, a = _log(seed=1, t0=t0)
    cfg = hexfeat.FeatureConfig(fs=20.0)
    X, starts = hexfeat.recording_features(t, g, a, cfg, hop=hop)
    rec = servo_recording(t, g, a)
    fs = FeatureSet([ServoError()], rate_hz=20.0)
    Z, st_ = fs.transform_recording(rec, hop_s=hop)
    assert np.array_equal(Z, X) and np.array_equal(st_, starts)
    seg = cut_windows(rec, cfg.window_s, hop, 20.0, grid="window")
    Y, names = fs.transform(seg)
    assert np.array_equal(Y, X) and np.array_equal(seg.start_times, starts)
    assert names == [f"servo_error.{n}" for n in cfg.feature_names()]
    # one window: window_features at the window's start (exact for |t0| < 1)
    if abs(t0) < 1:
        m = len(starts) // 2
        assert np.array_equal(hexfeat.window_features(t, g, a, starts[m], cfg), X[m])


def test_per_servo_timestamps():
    t, g, a = _log(seed=2)
    tt = np.column_stack([t + 0.0013 * i for i in range(6)])
    cfg = hexfeat.FeatureConfig(fs=20.0)
    X, starts = hexfeat.recording_features(tt, g, a, cfg, hop=0.45)
    rec = servo_recording(tt, g, a)
    assert rec.channels[:2] == ["s0.goal", "s0.actual"]
    fs = FeatureSet([ServoError(goal=["*.goal"], actual=["*.actual"])], rate_hz=20.0)
    Z, st_ = fs.transform_recording(rec, hop_s=0.45)
    assert np.array_equal(Z, X) and np.array_equal(st_, starts)


def test_phase_errors_skip_as_recording_features():
    t, g, a = _log(seconds=30.0, seed=4)
    g = g.copy()
    a = a.copy()
    # the robot stands still for 8 s: no gait minimum in the windows there
    still = (t > 10.0) & (t < 18.0)
    g[still] = g[still][0]
    a[still] = a[still][0]
    cfg = hexfeat.FeatureConfig(fs=20.0)
    X, starts = hexfeat.recording_features(t, g, a, cfg, hop=0.45, on_phase_error="skip")
    fs = FeatureSet([ServoError()], rate_hz=20.0)
    Z, st_ = fs.transform_recording(servo_recording(t, g, a), hop_s=0.45, on_phase_error="skip")
    all_windows = len(cut_windows(servo_recording(t, g, a), 2.7, 0.45, 20.0, grid="window"))
    assert 0 < len(starts) < all_windows
    assert np.array_equal(Z, X) and np.array_equal(st_, starts)
    with pytest.raises(hexfeat.GaitPhaseError):
        fs.transform_recording(servo_recording(t, g, a), hop_s=0.45)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n_servos=st.integers(1, 6),
    rate=st.sampled_from([20.0, 50.0]),
    period=st.floats(0.6, 1.2),
    cycles=st.integers(2, 4),
    bins=st.integers(1, 8),
    freq=st.integers(1, 12),
    phase_servo=st.integers(0, 5),
    hop=st.floats(0.2, 3.0),
    seed=st.integers(0, 1000),
)
def test_hypothesis_configs(n_servos, rate, period, cycles, bins, freq, phase_servo, hop, seed):
    phase_servo = phase_servo % n_servos
    kw = dict(
        gait_period=period,
        cycles_per_window=cycles,
        n_phase_bins=bins,
        n_freq_bins=freq,
        phase_servo=phase_servo,
    )
    cfg = hexfeat.FeatureConfig(n_servos=n_servos, fs=rate, **kw)
    t, g, a = _log(seconds=12.0, rate=rate, n_servos=n_servos, period=period, seed=seed)
    X, starts = hexfeat.recording_features(t, g, a, cfg, hop=hop, on_phase_error="skip")
    fs = FeatureSet([ServoError(**kw)], rate_hz=rate)
    Z, st_ = fs.transform_recording(servo_recording(t, g, a), hop_s=hop, on_phase_error="skip")
    assert np.array_equal(Z, X) and np.array_equal(st_, starts)


def test_composed_set_is_the_blocks_side_by_side():
    t, g, a = _log(seed=5)
    rec = servo_recording(t, g, a)
    blocks = [
        PeriodStats(["goal.s1", "actual.*"]),
        ServoError(n_phase_bins=8, n_freq_bins=10),
        Spectrum(["actual.s2"], n_bins=12),
        PhaseBins(["goal.s3"], reference="goal.s0", n_bins=4),
    ]
    fs = FeatureSet(blocks, rate_hz=20.0)
    Z, starts = fs.transform_recording(rec, 2.7, 0.9)
    seg = cut_windows(rec, 2.7, 0.9, 20.0, grid="window")
    parts = [FeatureSet([b], rate_hz=20.0).transform(seg)[0] for b in blocks]
    assert np.array_equal(Z, np.hstack(parts))
    assert np.array_equal(fs.transform(seg)[0], Z)
    assert np.array_equal(starts, seg.start_times)
    cfg = hexfeat.FeatureConfig(fs=20.0, n_phase_bins=8, n_freq_bins=10)
    X, _ = hexfeat.recording_features(t, g, a, cfg, hop=0.9)
    w = parts[0].shape[1]
    assert np.array_equal(Z[:, w : w + X.shape[1]], X)
    # a set with a servo block survives its dict
    again = FeatureSet.from_dict(fs.to_dict())
    assert again == fs
    assert np.array_equal(again.transform_recording(rec, 2.7, 0.9)[0], Z)


def test_rule_windows_are_scipy_pchip_at_each_windows_grid():
    rng = np.random.default_rng(0)
    ta = np.cumsum(rng.uniform(0.008, 0.012, 600)) + 0.3
    tb = np.cumsum(rng.uniform(0.1, 0.2, 40))
    da = np.column_stack([np.sin(ta * 3.0), np.cos(ta * 1.3)])
    db = np.sin(tb)[:, None] ** 3
    rec = hexfeat.MultiChannelRecording(
        [hexfeat.Sensor("a", ta, da, ["x", "y"]), hexfeat.Sensor("b", tb, db, ["z"])]
    )
    seg = cut_windows(rec, 0.5, 0.37, 50.0, grid="window")
    t_first = max(ta[0], tb[0])
    t_last = min(ta[-1], tb[-1])
    m = np.arange(len(seg))
    assert np.array_equal(seg.start_times, t_first + m * 0.37)
    assert seg.start_times[-1] + 0.5 <= t_last < seg.start_times[-1] + 0.37 + 0.5
    ref = [PchipInterpolator(ta, da[:, j]) for j in range(2)] + [PchipInterpolator(tb, db[:, 0])]
    for i, s in enumerate(seg.starts.tolist()):
        grid = seg.start_times[i] + np.arange(25) / 50.0
        want = np.column_stack([f(grid) for f in ref])
        # the reference is evaluated at t_m + k / rate in absolute time, the rule on
        # offsets to the window start: equal to rounding
        np.testing.assert_allclose(seg.x[s : s + 25], want, rtol=1e-12, atol=1e-12)


def test_bad_servo_blocks_are_clear_errors():
    t, g, a = _log(seconds=10.0)
    rec = servo_recording(t, g, a)
    with pytest.raises(InputError, match="goal, actual"):
        FeatureSet([ServoError(goal=["goal.s0"])], rate_hz=20.0).transform_recording(rec)
    with pytest.raises(ConfigError):
        FeatureSet([ServoError()], rate_hz=20.0).transform_recording(rec, window_s=2.0)
    with pytest.raises(ConfigError, match="grid"):
        cut_windows(rec, 2.7, grid="nope")
    with pytest.raises(ConfigError, match="window_s"):
        FeatureSet([PeriodStats(["goal.*"])], rate_hz=20.0).transform_recording(rec)


def test_a_servo_error_model_exports():
    from sklearn.naive_bayes import GaussianNB

    t, g, a = _log(seed=6)
    rec = servo_recording(t, g, a)
    fs = FeatureSet([ServoError(), PeriodStats(["actual.s0"])], rate_hz=100.0)
    X, _ = fs.transform_recording(rec, hop_s=0.9)
    y = np.arange(len(X)) % 2
    assert fs.names is not None
    model = hexfeat.GaussianNaiveBayes.from_sklearn(
        GaussianNB().fit(X, y),
        feature_names=fs.names,
        feature_set=fs,
        metadata={"window_s": "2.7", "hop_s": "0.9"},
    )
    again = model_from_json(model.to_json())
    assert again.feature_set == fs
    np.testing.assert_array_equal(again.predict(X), model.predict(X))


def test_the_rule_batch_is_transform_of_the_rule_windows_with_external_blocks():
    """transform_recording (the core's batch, an external block called window by window)
    equals transform of cut_windows(grid="window"), and differs from the common grid by
    float rounding only (the BorealTC windows: hop * rate = 170 samples)."""
    from pathlib import Path

    from hexfeat.evaluation.borealtc import read_borealtc, transfer_feature_set

    mini = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"
    rec = read_borealtc(mini)[0].recording
    fs = transfer_feature_set()
    Z, starts = fs.transform_recording(rec, 1.7, 1.7)
    seg = cut_windows(rec, 1.7, 1.7, 100.0, grid="window")
    assert np.array_equal(fs.transform(seg)[0], Z)
    assert np.array_equal(seg.start_times, starts)
    common, _ = fs.transform(cut_windows(rec, 1.7, 1.7, 100.0))
    assert common.shape == Z.shape
    np.testing.assert_allclose(Z, common, rtol=1e-8, atol=1e-10)


def test_a_recording_shorter_than_one_window():
    t, g, a = _log(seconds=2.0)
    rec = servo_recording(t, g, a)
    seg = cut_windows(rec, 2.7, 0.9, 20.0, grid="window")
    assert len(seg) == 0 and seg.x.shape == (0, 12)
    assert len(cut_windows(rec, 2.7, 0.9, 20.0)) == 0  # as the common grid
    with pytest.raises(hexfeat.WindowError):  # as recording_features
        FeatureSet([ServoError()], rate_hz=20.0).transform_recording(rec)
    with pytest.raises(hexfeat.WindowError):
        hexfeat.recording_features(t, g, a, hexfeat.FeatureConfig(fs=20.0))


def test_half_integer_window_rounds_as_the_servo_config():
    """W fs = 2.25 s * 50 Hz = 112.5: the servo config's N = round(W fs) takes the half
    away from zero (113, as ``f64::round``; Python's ``round`` would give 112), and the
    window rule cuts the same N, so the block equals the servo path."""
    kw = dict(gait_period=0.75, cycles_per_window=3, n_phase_bins=4, n_freq_bins=10)
    cfg = hexfeat.FeatureConfig(n_servos=2, fs=50.0, **kw)
    assert cfg.n_grid == 113
    t, g, a = _log(seconds=12.0, rate=50.0, n_servos=2, period=0.75, seed=1)
    X, starts = hexfeat.recording_features(t, g, a, cfg, hop=0.9, on_phase_error="skip")
    fs = FeatureSet([ServoError(**kw)], rate_hz=50.0)
    rec = servo_recording(t, g, a)
    Z, st_ = fs.transform_recording(rec, hop_s=0.9, on_phase_error="skip")
    assert X.shape[0] > 0 and np.array_equal(Z, X) and np.array_equal(st_, starts)
    seg = cut_windows(rec, 2.25, 0.9, 50.0, grid="window")
    assert set(seg.lengths.tolist()) == {113}
