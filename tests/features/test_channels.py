"""Multi-channel recordings: validation, the CSV reader, PCHIP resampling, cutting."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from hexfeat.errors import (
    ColumnError,
    ConfigError,
    GaitPhaseError,
    InputError,
    NonFiniteError,
    RowError,
    ShapeError,
    TimestampError,
    WindowError,
)
from hexfeat.features.channels import (
    MultiChannelRecording,
    Sensor,
    cut_gait_cycles,
    cut_periods,
    cut_windows,
    read_sensor_csv,
)

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def _uniform(name: str, t0: float, t1: float, rate: float, chans: list[str]) -> Sensor:
    n = round((t1 - t0) * rate) + 1
    t = t0 + np.arange(n) / rate
    data = np.column_stack([np.sin(t * (i + 1)) for i in range(len(chans))])
    return Sensor(name, t, data, chans)


# --- validation -------------------------------------------------------------------------


def test_sensor_refuses_bad_input_naming_it() -> None:
    t = np.array([0.0, 0.1, 0.1, 0.3])
    with pytest.raises(TimestampError, match=r"imu\.t\[2\].*strictly increasing"):
        Sensor("imu", t, np.zeros((4, 1)), ["wx"])
    with pytest.raises(NonFiniteError, match=r"imu\.wy\[1\]"):
        Sensor("imu", [0, 1, 2], [[0, 0], [0, np.nan], [0, 0]], ["wx", "wy"])
    with pytest.raises(InputError, match="duplicate channel name 'wx'"):
        Sensor("imu", [0, 1], np.zeros((2, 2)), ["wx", "wx"])
    with pytest.raises(ShapeError, match=r"expected shape \(3, 2\)"):
        Sensor("imu", [0, 1, 2], np.zeros((3, 3)), ["wx", "wy"])
    with pytest.raises(InputError, match=r"no '\.'"):
        Sensor("imu", [0, 1], np.zeros((2, 1)), ["a.b"])
    with pytest.raises(InputError, match="duplicate sensor name 'imu'"):
        MultiChannelRecording([_uniform("imu", 0, 1, 10, ["a"]), _uniform("imu", 0, 1, 10, ["b"])])
    with pytest.raises(WindowError, match="no time is covered"):
        _ = MultiChannelRecording(
            [_uniform("a", 0, 1, 10, ["x"]), _uniform("b", 2, 3, 10, ["x"])]
        ).span


def test_sensor_copies_and_leaves_the_callers_arrays_alone() -> None:
    t = np.array([0.0, 0.5, 1.0])
    d = np.array([[1.0], [2.0], [3.0]])
    s = Sensor("p", t, d, ["x"])
    t[0] = -5.0
    d[0, 0] = 99.0
    assert s.t[0] == 0.0 and s.data[0, 0] == 1.0
    assert not s.data.flags.writeable


# --- reader -----------------------------------------------------------------------------


def test_reader_columns_and_rates_of_the_fixture() -> None:
    imu = read_sensor_csv(MINI / "ICE" / "imu_04.csv", "imu")
    pro = read_sensor_csv(MINI / "ICE" / "pro_04.csv", "pro")
    assert imu.channels == ("wx", "wy", "wz", "ax", "ay", "az")
    assert pro.channels == ("curL", "curR", "velL", "velR")
    assert imu.median_rate_hz == pytest.approx(100.0, rel=1e-6)
    assert pro.median_rate_hz == pytest.approx(6.5, rel=1e-6)
    raw = np.loadtxt(MINI / "ICE" / "imu_04.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(imu.t, raw[:, 0])
    np.testing.assert_array_equal(imu.data, raw[:, 1:])


def test_reader_malformed_file_is_a_clear_error_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "pro_01.csv"
    bad.write_text("time,curL\n0.0,1\n0.1,x\n", encoding="utf-8")
    with pytest.raises(RowError, match=r"pro_01\.csv: line 3: not a number"):
        read_sensor_csv(bad, "pro")
    bad.write_text("time,curL\n0.0,1\n0.1\n", encoding="utf-8")
    with pytest.raises(RowError, match=r"pro_01\.csv: line 3: expected 2 values"):
        read_sensor_csv(bad, "pro")
    bad.write_text("stamp,curL\n0.0,1\n", encoding="utf-8")
    with pytest.raises(ColumnError, match=r"pro_01\.csv: line 1"):
        read_sensor_csv(bad, "pro")
    bad.write_text("time,curL\n0.0,1\n0.0,2\n", encoding="utf-8")
    with pytest.raises(TimestampError, match=r"pro_01\.csv: .*strictly increasing"):
        read_sensor_csv(bad, "pro")
    bad.write_text("time,curL\n0.0,1\n0.1,inf\n", encoding="utf-8")
    with pytest.raises(RowError, match=r"line 3: non-finite"):
        read_sensor_csv(bad, "pro")


# --- resampling -------------------------------------------------------------------------


def test_resampling_matches_scipy_pchip_without_extrapolation() -> None:
    rng = np.random.default_rng(3)
    t_fast = np.cumsum(rng.uniform(0.008, 0.012, 600))
    t_slow = 0.05 + np.cumsum(rng.uniform(0.12, 0.18, 38))
    fast = Sensor("imu", t_fast, rng.normal(size=(600, 2)), ["a", "b"])
    slow = Sensor("pro", t_slow, rng.normal(size=(38, 1)), ["c"])
    rec = MultiChannelRecording([fast, slow])
    assert rec.channels == ["imu.a", "imu.b", "pro.c"]
    rate = rec.default_rate_hz()
    assert rate == pytest.approx(1 / np.median(np.diff(t_fast)))
    t, x = rec.resample(50.0)
    t0, t1 = max(t_fast[0], t_slow[0]), min(t_fast[-1], t_slow[-1])
    assert t[0] == t0 and t[-1] <= t1 and t[-1] + 1 / 50 > t1
    np.testing.assert_allclose(np.diff(t), 1 / 50, rtol=1e-9)
    want = np.column_stack(
        [
            PchipInterpolator(t_fast, fast.data[:, 0])(t),
            PchipInterpolator(t_fast, fast.data[:, 1])(t),
            PchipInterpolator(t_slow, slow.data[:, 0])(t),
        ]
    )
    np.testing.assert_allclose(x, want, rtol=1e-12, atol=1e-12)


# --- fixed windows ----------------------------------------------------------------------


def test_fixed_windows_count_and_starts_by_hand() -> None:
    rec = MultiChannelRecording([_uniform("imu", 0.0, 10.0, 100.0, ["x"])])
    # the window rule: window m at m * hop while m * hop + 1.7 <= 10, each window its
    # own 170 grid samples stacked
    seg = cut_windows(rec, 1.7)
    np.testing.assert_allclose(seg.start_times, 1.7 * np.arange(5), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(seg.starts, 170 * np.arange(5))
    seg = cut_windows(rec, 1.7, hop_s=0.5)
    np.testing.assert_allclose(seg.start_times, 0.5 * np.arange(17), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(seg.lengths, [170] * 17)
    # a slow sensor covering 1.0..6.0 s: grid 1..6 s (501 samples), windows at 1, 2.7
    rec2 = MultiChannelRecording(
        [_uniform("imu", 0.0, 10.0, 100.0, ["x"]), _uniform("pro", 1.0, 6.0, 6.5, ["y"])]
    )
    seg = cut_windows(rec2, 1.7, rate_hz=100.0)
    assert seg.t[0] == 1.0
    np.testing.assert_allclose(seg.start_times, [1.0, 2.7])
    # N = round(W fs) takes halves away from zero: 2.25 s at 50 Hz is 113 samples
    seg = cut_windows(rec, 2.25, rate_hz=50.0)
    assert set(seg.lengths.tolist()) == {113}
    with pytest.raises(ConfigError, match="grid"):
        cut_windows(rec, 1.7, grid="common")  # one window rule


def test_borealtc_windows_by_the_rule_match_scipy() -> None:
    """``cut_windows``, the window rule, on the ten BorealTC-mini runs: every window's
    channels are SciPy's PCHIP of each sensor at that window's grid ``t_m + k / rate``
    (on the offsets to the whole second of ``t0``) to SciPy's own rounding, and the 190
    period features are those of the SciPy windows to the rounding of the slopes."""
    from hexfeat.evaluation.borealtc import default_feature_set, read_borealtc

    n_windows = 0
    for run in read_borealtc(MINI):
        rec = run.recording
        rule = cut_windows(rec, 1.7, 1.7, 100.0)
        assert len(rule) > 0
        t0 = rec.span[0]
        t_ref = float(np.trunc(t0))
        k = np.arange(170) / 100.0
        wants = []
        for m, a in enumerate(rule.starts.tolist()):
            grid = ((t0 - t_ref) + m * 1.7) + k
            want = np.hstack(
                [PchipInterpolator(s.t - t_ref, s.data, axis=0)(grid) for s in rec.sensors]
            )
            # SciPy's slopes round otherwise than the core's (3e-11 relative at most here)
            np.testing.assert_allclose(rule.x[a : a + 170], want, rtol=1e-10, atol=1e-11)
            wants.append(want)
        fs = default_feature_set()
        x_rule, _ = fs.transform(rule)
        scipy_seg = dataclasses.replace(rule, x=np.vstack(wants))
        x_scipy, _ = fs.transform(scipy_seg)
        np.testing.assert_allclose(x_rule, x_scipy, rtol=1e-9, atol=1e-11)
        n_windows += len(rule)
    assert n_windows == 113


# --- periods after gait changes ---------------------------------------------------------


def _labelled(t1: float, times: list[float], labels: list[str]) -> MultiChannelRecording:
    return MultiChannelRecording(
        [_uniform("leg", 0.0, t1, 100.0, ["knee"])], label_times=times, label_values=labels
    )


def test_periods_keep_all_but_the_first_after_each_change() -> None:
    # epochs: a [0, 2), b [2, 4.5) (the repeated b at 4 starts none), c [4.5, 7), a [7, 10]
    rec = _labelled(10.0, [0, 2, 4, 4.5, 7], ["a", "b", "b", "c", "a"])
    seg = cut_periods(rec, 1.0)
    np.testing.assert_allclose(seg.start_times, [1.0, 3.0, 5.5, 8.0, 9.0])
    assert seg.labels == ["a", "b", "c", "a", "a"]
    np.testing.assert_array_equal(seg.lengths, [100] * 5)
    assert seg.n_dropped == 0
    # a second sensor ending at 9.5 s: the period [9, 10) is not covered by both, so it
    # is dropped and counted
    rec = MultiChannelRecording(
        [*rec.sensors, _uniform("imu", 0.0, 9.5, 100.0, ["ax"])],
        label_times=rec.label_times,
        label_values=rec.label_values,
    )
    seg = cut_periods(rec, 1.0)
    np.testing.assert_allclose(seg.start_times, [1.0, 3.0, 5.5, 8.0])
    assert seg.n_dropped == 1


def test_hoffmann_two_second_epochs_keep_exactly_their_second_period() -> None:
    times = [0.0, 2.0, 4.0, 6.0, 8.0]
    rec = _labelled(10.0, times, ["tripod", "wave", "tripod", "ripple", "wave"])
    seg = cut_periods(rec, 1.0)
    np.testing.assert_allclose(seg.start_times, [1.0, 3.0, 5.0, 7.0, 9.0])
    assert seg.labels == ["tripod", "wave", "tripod", "ripple", "wave"]
    assert len(cut_periods(rec, 1.0, discard=0)) == 10


def test_periods_need_labels() -> None:
    rec = MultiChannelRecording([_uniform("leg", 0.0, 3.0, 100.0, ["knee"])])
    with pytest.raises(InputError, match="labels"):
        cut_periods(rec)
    with pytest.raises(ShapeError, match="label_values"):
        MultiChannelRecording([_uniform("leg", 0, 3, 100, ["k"])], [0.0, 1.0], ["a"])


# --- gait cycles ------------------------------------------------------------------------


def test_gait_cycles_start_at_the_minima_of_a_sine_reference() -> None:
    t = np.arange(601) / 100.0
    ref = -np.cos(2 * np.pi * (t - 0.25))  # minima at 0.25, 1.25, ..., 5.25 s
    other = np.sin(7 * t)
    rec = MultiChannelRecording([Sensor("leg", t, np.column_stack([ref, other]), ["hip", "knee"])])
    seg = cut_gait_cycles(rec, "leg.hip", gait_period_s=1.0)
    np.testing.assert_array_equal(seg.starts, [25, 125, 225, 325, 425])
    np.testing.assert_array_equal(seg.lengths, [100] * 5)
    with pytest.raises(InputError, match=r"unknown channel 'leg\.ankle'"):
        cut_gait_cycles(rec, "leg.ankle", 1.0)
    flat = MultiChannelRecording([Sensor("leg", t, np.zeros((601, 1)), ["hip"])])
    with pytest.raises(GaitPhaseError):
        cut_gait_cycles(flat, "leg.hip", 1.0)
