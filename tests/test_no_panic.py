"""Random and hostile input never panics in Rust: it works or raises a HexfeatError."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import hexfeat

# Scaled by the profile of tests/conftest.py (HYPOTHESIS_PROFILE=ci bounds it).
N = settings().max_examples
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
small = st.integers(min_value=0, max_value=40)


def _call(fn, *args, **kwargs):
    try:
        fn(*args, **kwargs)
    except hexfeat.HexfeatError:
        pass


@settings(max_examples=2 * N, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=small,
    s=st.integers(1, 7),
    per_servo=st.booleans(),
    t_start=floats,
    fs=st.sampled_from([1.0, 10.0, 100.0, 1e4]),
    period=st.sampled_from([0.05, 0.3, 0.9]),
    bins=st.integers(1, 40),
    k=st.integers(1, 20),
    data=st.data(),
)
def test_window_functions_never_panic(n, s, per_servo, t_start, fs, period, bins, k, data):
    try:
        cfg = hexfeat.FeatureConfig(
            n_servos=s, fs=fs, gait_period=period, n_phase_bins=bins, n_freq_bins=k
        )
    except hexfeat.ConfigError:
        cfg = hexfeat.FeatureConfig(n_servos=s)
    t_shape = (n, s) if per_servo else (n,)
    t = data.draw(hnp.arrays(np.float64, t_shape, elements=floats))
    if data.draw(st.booleans()):
        t = np.sort(t, axis=0)
    goal = data.draw(hnp.arrays(np.float64, (n, s), elements=floats))
    actual = data.draw(hnp.arrays(np.float64, (n, data.draw(st.integers(1, 7))), elements=floats))
    _call(hexfeat.window_features, t, goal, actual, t_start, cfg)
    _call(hexfeat.recording_features, t, goal, actual, cfg, hop=data.draw(floats))
    _call(hexfeat.window_error, t, goal, actual, t_start, cfg)
    _call(hexfeat.gait_phase, goal[:, 0] if n else goal.ravel(), cfg)
    _call(hexfeat.pchip, t.ravel(), goal.ravel(), actual.ravel())


@settings(max_examples=2 * N)
@given(
    x=hnp.arrays(np.float64, st.integers(0, 12), elements=floats),
    y=hnp.arrays(np.float64, st.integers(0, 12), elements=floats),
    xq=hnp.arrays(np.float64, st.integers(0, 12), elements=floats),
)
def test_pchip_never_panics(x, y, xq):
    _call(hexfeat.pchip, x, y, xq)
    _call(hexfeat.pchip, np.sort(x), y[: len(x)], xq)


@settings(max_examples=2 * N)
@given(
    rows=st.integers(0, 5),
    cols=st.integers(0, 8),
    values=floats,
)
def test_predictor_never_panics(rows, cols, values):
    native = hexfeat._native.LinearOvoSvm(
        ["a", "b", "c"], np.ones((3, 4)), np.zeros(3), feature_names=list("wxyz")
    )
    model = hexfeat.LinearOvoSvm(native)
    X = np.full((rows, cols), values)
    _call(model.predict, X)
    _call(model.decision_function, X)
    _call(model.predict, X.ravel())


# Anything a caller may pass where a scalar is expected.
scalars = st.one_of(
    floats,
    st.integers(-5, 50),  # small: a huge but valid config would take a while to plan
    st.integers(2**60, 2**80),
    st.integers(-(2**80), -(2**60)),
    st.booleans(),
    st.none(),
    st.complex_numbers(allow_nan=True),
    st.text(max_size=4),
    st.binary(max_size=4),
    st.lists(floats, max_size=2),
    floats.map(np.float64),
    st.floats(width=32).map(np.float32),
    st.integers(-(2**63), 2**63 - 1).map(np.int64),
    st.booleans().map(np.bool_),
    floats.map(np.array),
    st.lists(floats, min_size=1, max_size=2).map(np.array),
)
FIELDS = ["n_servos", "fs", "gait_period", "cycles_per_window", "n_phase_bins", "n_freq_bins"]


@settings(max_examples=4 * N, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(FIELDS), value=scalars, other=scalars)
def test_scalar_arguments_work_or_raise_hexfeat_errors(field, value, other, tmp_path_factory):
    _call(hexfeat.FeatureConfig, **{field: value})
    t = np.arange(60) * 0.05
    g = np.tile(np.cos(2 * np.pi * t / 0.9)[:, None], (1, 6)) * 100
    _call(hexfeat.window_features, t, g, g, value)
    _call(hexfeat.window_error, t, g, g, other)
    _call(hexfeat.recording_features, t, g, g, hop=value)
    feet = np.array([[0.2, 0.15, -0.1], [0.0, 0.2, -0.1], [-0.2, 0.15, -0.1]])
    _call(hexfeat.level_body, feet, value)
    _call(hexfeat.pchip, [0.0, 1.0, 2.0], [0.0, 1.0, 4.0], value)
    model = hexfeat.LinearOvoSvm(
        hexfeat._native.LinearOvoSvm(["a", "b"], np.ones((1, 2)), np.zeros(1))
    )
    _call(model.predict, value)
    _call(model.decision_function, [value, other])
    _call(hexfeat._native.LinearOvoSvm, [value, other], np.ones((1, 2)), np.zeros(1))
    path = tmp_path_factory.mktemp("m") / "m.json"
    model.save(path)
    _call(hexfeat.LinearOvoSvm.load, path, max_bytes=value)
