"""Every error case raises the right hexfeat subclass, is a ValueError, names the argument,
and leaves the caller's arrays untouched."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import names_arg
from reference import make_servo_log

import hexfeat

ALL_ERRORS = [
    "InputError",
    "NonFiniteError",
    "ShapeError",
    "TimestampError",
    "ConfigError",
    "WindowError",
    "GaitPhaseError",
    "EmptyPhaseBinError",
    "ModelError",
    "ModelFormatError",
]


@pytest.mark.parametrize("name", ALL_ERRORS)
def test_error_classes_are_hexfeat_and_value_errors(name):
    cls = getattr(hexfeat, name)
    assert issubclass(cls, hexfeat.HexfeatError)
    assert issubclass(cls, ValueError)


def test_error_hierarchy():
    assert issubclass(hexfeat.HexfeatError, Exception)
    assert issubclass(hexfeat.EmptyPhaseBinError, hexfeat.GaitPhaseError)
    assert issubclass(hexfeat.ModelFormatError, hexfeat.ModelError)
    for name in ("NonFiniteError", "ShapeError", "TimestampError"):
        assert issubclass(getattr(hexfeat, name), hexfeat.InputError), name


# ---------------------------------------------------------------------------
# machinery
# ---------------------------------------------------------------------------


def expect(exc, arg, fn, *arrays, **kwargs):
    """Call fn(*arrays, **kwargs) and check it raises exc naming arg; arrays unchanged."""
    arrays = list(arrays)
    copies = [a.copy() if isinstance(a, np.ndarray) else a for a in arrays]
    with pytest.raises(exc) as ei:
        fn(*arrays, **kwargs)
    assert isinstance(ei.value, ValueError)
    assert isinstance(ei.value, hexfeat.HexfeatError)
    if arg is not None:
        args = (arg,) if isinstance(arg, str) else arg
        assert any(names_arg(ei, a) for a in args), f"message does not name {arg!r}: {ei.value}"
    for a, c in zip(arrays, copies, strict=True):
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, c)
    return ei


CFG = None


def cfg():
    global CFG
    if CFG is None:
        CFG = hexfeat.FeatureConfig()
    return CFG


def wf(t, goal, actual, t_start=1.0, config=None):
    return hexfeat.window_features(t, goal, actual, t_start, config=config or cfg())


def rf(t, goal, actual, config=None, **kw):
    return hexfeat.recording_features(t, goal, actual, config=config or cfg(), **kw)


@pytest.fixture(scope="module")
def log():
    return make_servo_log(8.0, seed=1)


# ---------------------------------------------------------------------------
# non-finite values
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("which", ["t", "goal", "actual"])
@pytest.mark.parametrize("fn", [wf, rf], ids=["window_features", "recording_features"])
def test_nonfinite(log, bad, which, fn):
    t, goal, actual = (a.copy() for a in log)
    arrays = dict(t=t, goal=goal, actual=actual)
    a = arrays[which]
    if a.ndim == 1:
        a[50] = bad
    else:
        a[50, 2] = bad
    expect(hexfeat.NonFiniteError, which, fn, t, goal, actual)


def test_nonfinite_far_from_window(log):
    # a NaN anywhere in the passed arrays is an error, even outside the window
    t, goal, actual = (a.copy() for a in log)
    goal[-1, 5] = np.nan
    expect(hexfeat.NonFiniteError, "goal", wf, t, goal, actual, 0.5)


def test_nonfinite_per_servo_t():
    t, goal, actual = make_servo_log(8.0, seed=2, per_servo_t=True)
    t[3, 4] = np.nan
    expect(hexfeat.NonFiniteError, "t", wf, t, goal, actual)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_nonfinite_t_start(log, bad):
    expect(hexfeat.NonFiniteError, "t_start", wf, *log, bad)


# ---------------------------------------------------------------------------
# timestamps
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("fn", [wf, rf], ids=["window_features", "recording_features"])
def test_non_increasing_t(log, fn):
    t, goal, actual = (a.copy() for a in log)
    t[40], t[41] = t[41], t[40]
    expect(hexfeat.TimestampError, "t", fn, t, goal, actual)


@pytest.mark.parametrize("fn", [wf, rf], ids=["window_features", "recording_features"])
def test_duplicate_t(log, fn):
    t, goal, actual = (a.copy() for a in log)
    t[41] = t[40]
    expect(hexfeat.TimestampError, "t", fn, t, goal, actual)


def test_duplicate_t_outside_window(log):
    t, goal, actual = (a.copy() for a in log)
    t[-1] = t[-2]  # far from the window at 1.0 .. 3.69: still an error, never repaired
    expect(hexfeat.TimestampError, "t", wf, t, goal, actual)


def test_non_increasing_per_servo_t():
    t, goal, actual = make_servo_log(8.0, seed=3, per_servo_t=True)
    t[30, 5] = t[29, 5]
    expect(hexfeat.TimestampError, "t", wf, t, goal, actual)


def test_fewer_than_two_samples():
    t = np.array([0.0])
    g = np.full((1, 6), 500.0)
    expect(hexfeat.TimestampError, "t", wf, t, g, g.copy(), 0.0)
    expect(hexfeat.TimestampError, "t", rf, t, g, g.copy())
    expect(hexfeat.InputError, None, wf, np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6)), 0.0)


# ---------------------------------------------------------------------------
# shapes and dtypes
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("fn", [wf, rf], ids=["window_features", "recording_features"])
def test_goal_actual_shape_mismatch(log, fn):
    t, goal, actual = log
    expect(hexfeat.ShapeError, ("goal", "actual"), fn, t, goal, actual[:, :5])
    expect(hexfeat.ShapeError, ("goal", "actual"), fn, t, goal, actual[:-1])


@pytest.mark.parametrize("fn", [wf, rf], ids=["window_features", "recording_features"])
def test_t_length_mismatch(log, fn):
    t, goal, actual = log
    expect(hexfeat.ShapeError, "t", fn, t[:-1], goal, actual)
    expect(hexfeat.ShapeError, "t", fn, np.column_stack([t] * 5), goal, actual)  # (n, 5) vs S = 6
    expect(hexfeat.ShapeError, "t", fn, t[:, None, None] + np.zeros((1, 6, 2)), goal, actual)


def test_wrong_ndim(log):
    t, goal, actual = log
    expect(hexfeat.ShapeError, "goal", wf, t, goal[:, :, None], actual)
    expect(hexfeat.ShapeError, "actual", wf, t, goal, actual[:, 0])
    expect(hexfeat.ShapeError, "goal", wf, t, goal[:, 0], actual)


@pytest.mark.parametrize("which", ["t", "goal", "actual"])
@pytest.mark.parametrize("kind", ["complex", "object", "str"])
def test_bad_dtype(log, which, kind):
    arrays = dict(zip(("t", "goal", "actual"), log, strict=True))
    a = arrays[which]
    if kind == "complex":
        arrays[which] = a.astype(np.complex128)
    elif kind == "object":
        arrays[which] = a.astype(object)
    else:
        arrays[which] = a.astype(str)
    expect(hexfeat.ShapeError, which, wf, arrays["t"], arrays["goal"], arrays["actual"])


# ---------------------------------------------------------------------------
# config
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw, arg",
    [
        (dict(fs=0.0), "fs"),
        (dict(fs=-100.0), "fs"),
        (dict(fs=math.nan), "fs"),
        (dict(fs=math.inf), "fs"),
        (dict(gait_period=0.0), "gait_period"),
        (dict(gait_period=-0.9), "gait_period"),
        (dict(gait_period=math.nan), "gait_period"),
        (dict(cycles_per_window=0), "cycles_per_window"),
        (dict(n_phase_bins=0), "n_phase_bins"),
        (dict(n_servos=0), "n_servos"),
        (dict(phase_servo=6), "phase_servo"),
        (dict(n_servos=3, phase_servo=3), "phase_servo"),
        (dict(n_freq_bins=137), "n_freq_bins"),  # N = 270: K <= 136
        (dict(fs=50.0, n_freq_bins=69), "n_freq_bins"),  # N = 135: K <= 68
    ],
)
def test_bad_config(log, kw, arg):
    # the error may come from the constructor or from the first use; both are fine
    def build_and_use(t, goal, actual):
        c = hexfeat.FeatureConfig(**kw)
        return hexfeat.window_features(t, goal, actual, 1.0, config=c)

    expect(hexfeat.ConfigError, arg, build_and_use, *log)


def test_good_config_boundaries(log):
    hexfeat.window_features(*log, 1.0, config=hexfeat.FeatureConfig(n_freq_bins=136))
    hexfeat.window_features(*log, 1.0, config=hexfeat.FeatureConfig(phase_servo=5))


@pytest.mark.parametrize("fn", [wf, rf], ids=["window_features", "recording_features"])
def test_n_servos_mismatch(log, fn):
    t, goal, actual = log
    expect(hexfeat.ConfigError, "n_servos", fn, t, goal[:, :5], actual[:, :5])
    c = hexfeat.FeatureConfig(n_servos=8)
    expect(hexfeat.ConfigError, "n_servos", fn, t, goal, actual, config=c)


# ---------------------------------------------------------------------------
# windows
# ---------------------------------------------------------------------------


def test_grid_outside_data(log):
    t, goal, actual = log
    expect(hexfeat.WindowError, "t_start", wf, t, goal, actual, float(t[-1]) - 2.6)
    expect(hexfeat.WindowError, "t_start", wf, t, goal, actual, float(t[0]) - 1e-9)
    expect(hexfeat.WindowError, "t_start", wf, t, goal, actual, -100.0)
    expect(hexfeat.WindowError, "t_start", wf, t, goal, actual, 1e6)


def test_grid_outside_one_servo():
    t, goal, actual = make_servo_log(8.0, seed=4, per_servo_t=True)
    # inside servo 0's span but before the last servo's first timestamp
    assert t[0, 0] < t[0, 5]
    expect(hexfeat.WindowError, "t_start", wf, t, goal, actual, float(t[0, 0]))


def test_recording_shorter_than_a_window():
    t, goal, actual = make_servo_log(2.6, seed=5)
    expect(hexfeat.WindowError, None, rf, t, goal, actual)


@pytest.mark.parametrize("hop", [0.0, -0.9, math.nan, math.inf])
def test_bad_hop(log, hop):
    expect(hexfeat.HexfeatError, "hop", rf, *log, hop=hop)


def test_no_minimum_in_window(log):
    t, goal, actual = (a.copy() for a in log)
    goal[:, 0] = np.linspace(300.0, 700.0, t.size)  # the phase servo's goal is monotone
    ei = expect(hexfeat.GaitPhaseError, None, wf, t, goal, actual)
    assert not isinstance(ei.value, hexfeat.EmptyPhaseBinError)
    expect(hexfeat.GaitPhaseError, None, rf, t, goal, actual)


def test_empty_phase_bin(log):
    # 200 bins of 1.8 deg: with gaps of ~90 samples (4 deg per sample) most bins are empty
    c = hexfeat.FeatureConfig(n_phase_bins=200)
    expect(hexfeat.EmptyPhaseBinError, None, wf, *log, config=c)
    expect(hexfeat.EmptyPhaseBinError, None, rf, *log, config=c)


# ---------------------------------------------------------------------------
# pchip and gait_phase
# ---------------------------------------------------------------------------


X = np.array([0.0, 1.0, 2.0, 3.0])
Y = np.array([0.0, 1.0, 4.0, 9.0])
Q = np.array([0.5, 2.5])


def test_pchip_errors():
    p = hexfeat.pchip
    nan_x = X.copy()
    nan_x[1] = np.nan
    expect(hexfeat.NonFiniteError, "x", p, nan_x, Y, Q)
    inf_y = Y.copy()
    inf_y[2] = np.inf
    expect(hexfeat.NonFiniteError, "y", p, X, inf_y, Q)
    expect(hexfeat.NonFiniteError, "xq", p, X, Y, np.array([0.5, np.nan]))
    expect(hexfeat.TimestampError, "x", p, np.array([0.0, 2.0, 1.0, 3.0]), Y, Q)
    expect(hexfeat.TimestampError, "x", p, np.array([0.0, 1.0, 1.0, 3.0]), Y, Q)
    expect(hexfeat.TimestampError, "x", p, np.array([0.0]), np.array([1.0]), np.array([0.0]))
    expect(hexfeat.ShapeError, ("x", "y"), p, X, Y[:3], Q)
    expect(hexfeat.ShapeError, "x", p, X[:, None], Y, Q)
    expect(hexfeat.ShapeError, "y", p, X, Y.astype(np.complex128), Q)
    expect(hexfeat.ShapeError, "xq", p, X, Y, Q.astype(str))
    expect(hexfeat.InputError, "xq", p, X, Y, np.array([3.5]))


def test_gait_phase_errors():
    c = hexfeat.FeatureConfig()
    gp = hexfeat.gait_phase
    expect(hexfeat.GaitPhaseError, None, gp, np.arange(100.0), config=c)
    g = np.abs(np.arange(100.0) - 50)
    g[3] = np.inf
    expect(hexfeat.NonFiniteError, "g", gp, g, config=c)
    expect(
        hexfeat.ShapeError,
        "g",
        gp,
        np.abs(np.arange(100.0) - 50)[:, None] * np.ones((1, 2)),
        config=c,
    )
    expect(hexfeat.ShapeError, "g", gp, np.abs(np.arange(100.0) - 50).astype(complex), config=c)
