"""One rule for each kind of argument across the Python API: scalars, labels, 0-d
arrays, non-finite positions, overflowing decisions, and the native class names."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import LinearOvoSvm
from hexfeat.models.linear import check_labels

FEET = np.array([[0.2, 0.15, -0.1], [0.0, 0.2, -0.1], [-0.2, 0.15, -0.1], [0.0, -0.2, -0.1]])
NOT_REAL = [None, 1j, [0.1], np.array([0.1]), "0.1", b"0.1", True, np.True_, np.array(True)]


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_non_real_scalars_are_shape_errors_naming_the_argument(bad):
    t = np.arange(100) * 0.05
    g = np.zeros((100, 6))
    with pytest.raises(hexfeat.ShapeError, match="height_m"):
        hexfeat.level_body(FEET, bad)
    with pytest.raises(hexfeat.ShapeError, match="t_start"):
        hexfeat.window_features(t, g, g, bad)
    with pytest.raises(hexfeat.ShapeError, match="t_start"):
        hexfeat.window_error(t, g, g, bad)
    if bad is not None:  # hop=None means one gait period
        with pytest.raises(hexfeat.ShapeError, match="hop"):
            hexfeat.recording_features(t, g, g, hop=bad)


@pytest.mark.parametrize("good", [0.1, np.float32(0.1), np.float64(0.1), np.array(0.1)], ids=repr)
def test_real_scalars_of_any_kind_are_accepted(good):
    r = hexfeat.level_body(FEET, good)
    assert r.feet[:, 2] == pytest.approx(-float(good), abs=1e-12)


@pytest.mark.parametrize("field", ["fs", "gait_period"])
@pytest.mark.parametrize("bad", [True, np.True_, np.array(True), 1j, "1.0", [1.0]], ids=repr)
def test_config_reals_refuse_every_kind_of_bool(field, bad):
    with pytest.raises(hexfeat.ConfigError, match=field):
        hexfeat.FeatureConfig(**{field: bad})


@pytest.mark.parametrize("bad", [True, np.True_, 2.0, np.float64(6.0), "6"], ids=repr)
def test_config_counts_refuse_bools_and_floats(bad):
    with pytest.raises(hexfeat.ConfigError, match="n_servos: must be an integer"):
        hexfeat.FeatureConfig(n_servos=bad)


def test_config_accepts_numpy_numbers():
    cfg = hexfeat.FeatureConfig(n_servos=np.int64(3), fs=np.float32(50.0), phase_servo=np.uint8(2))
    assert (cfg.n_servos, cfg.fs, cfg.phase_servo) == (3, 50.0, 2)
    assert type(cfg.n_servos) is int and type(cfg.fs) is float


def test_too_large_integers_say_so():
    with pytest.raises(hexfeat.ConfigError) as info:
        hexfeat.FeatureConfig(n_servos=2**64)
    assert str(info.value) == (
        "n_servos: too large: at most 18446744073709551615 (got 18446744073709551616)"
    )
    with pytest.raises(hexfeat.ConfigError, match="fs: too large"):
        hexfeat.FeatureConfig(fs=10**400)
    with pytest.raises(hexfeat.ConfigError, match="must not be negative"):
        hexfeat.FeatureConfig(n_servos=-3)


def test_config_repr_and_pickle_use_every_field_once():
    cfg = hexfeat.FeatureConfig(n_servos=3, fs=1e4, gait_period=0.3, n_phase_bins=4)
    assert repr(cfg) == (
        "FeatureConfig(n_servos=3, fs=10000.0, gait_period=0.3, cycles_per_window=3, "
        "n_phase_bins=4, n_freq_bins=25, phase_servo=0)"
    )
    assert list(cfg.to_dict()) == [
        "n_servos",
        "fs",
        "gait_period",
        "cycles_per_window",
        "n_phase_bins",
        "n_freq_bins",
        "phase_servo",
    ]
    assert cfg.__reduce__()[1] == tuple(cfg.to_dict().values())


def test_pchip_scalar_and_nd_queries_have_scipys_shape():
    x = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([0.0, 1.0, 4.0, 9.0])
    ref = PchipInterpolator(x, y)
    for xq in (1.5, np.float64(0.25), np.array(2.5), np.array([[0.5, 1.5], [2.5, 3.0]])):
        got = hexfeat.pchip(x, y, xq)
        want = ref(xq)
        assert got.shape == np.shape(want)
        np.testing.assert_allclose(got, want, rtol=1e-12)


def test_zero_d_arrays_are_not_made_one_element():
    model = _model()
    with pytest.raises(hexfeat.ShapeError, match="X"):
        model.predict(np.float64(1.0))
    with pytest.raises(hexfeat.ShapeError, match="g"):
        hexfeat.gait_phase(np.array(1.0))
    with pytest.raises(hexfeat.ShapeError, match="feet"):
        hexfeat.level_body(np.array(1.0))


def test_non_finite_values_are_located_by_row_and_column():
    t = np.arange(100) * 0.05
    g = np.zeros((100, 6))
    bad = g.copy()
    bad[12, 3] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match=r"goal\[12, 3\]"):
        hexfeat.window_features(t, bad, g, 0.0)
    with pytest.raises(hexfeat.NonFiniteError, match=r"actual\[12, 3\]"):
        hexfeat.recording_features(t, g, bad)
    feet = FEET.copy()
    feet[2, 1] = np.inf
    with pytest.raises(hexfeat.NonFiniteError, match=r"feet\[2, 1\]"):
        hexfeat.level_body(feet)


def test_collinear_feet_are_an_input_error_not_a_shape_error():
    line = np.array([[0.0, 0.0, -0.1], [0.1, 0.1, -0.1], [0.2, 0.2, -0.12]])
    with pytest.raises(hexfeat.InputError, match="collinear") as info:
        hexfeat.level_body(line)
    assert not isinstance(info.value, hexfeat.ShapeError)


# ---------------------------------------------------------------------------
# labels: one rule on export, in the native model and on load
# ---------------------------------------------------------------------------


def _model(classes=("a", "b", "c"), f=4):
    return LinearOvoSvm(
        hexfeat._native.LinearOvoSvm(
            list(classes), np.ones((3, f)), np.zeros(3), feature_names=[f"x{i}" for i in range(f)]
        )
    )


def test_native_class_has_the_python_name():
    assert hexfeat._native.LinearOvoSvm.__name__ == "LinearOvoSvm"
    idx = _model()._native.predict_indices(np.zeros((2, 4)))
    assert idx.dtype == np.uintp


@pytest.mark.parametrize(
    "labels",
    [[True, False], [np.True_, np.False_], [0, "a"], ["a", 1], [1.0, 2.0], [None, 1]],
    ids=repr,
)
def test_bad_labels_are_refused_everywhere(labels):
    with pytest.raises(hexfeat.ModelError, match="y"):
        check_labels("y", np.asarray(labels, dtype=object))
    with pytest.raises(hexfeat.ModelError, match="classes"):
        hexfeat._native.LinearOvoSvm(labels, np.ones((1, 2)), np.zeros(1))


def test_labels_beyond_64_bits_are_refused_natively():
    with pytest.raises(hexfeat.ModelError, match=r"classes: .*too large"):
        hexfeat._native.LinearOvoSvm([1, 2**70], np.ones((1, 2)), np.zeros(1))


def test_good_labels_keep_their_kind():
    assert check_labels("y", np.array(["b", "a", "b"])) == ["b", "a"]
    assert check_labels("y", np.array([3, 1, 3], dtype=np.int16)) == [3, 1]
    assert check_labels("y", np.array([np.int64(2), 5], dtype=object)) == [2, 5]
    with pytest.raises(hexfeat.ModelError, match=r"y: .*dtype bool"):
        check_labels("y", np.array([True, False]))
    with pytest.raises(hexfeat.ModelError, match=r"y: .*dtype float64"):
        check_labels("y", np.array([1.0, 2.0]))


def test_bool_labels_are_refused_on_export():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, 3))
    svc = SVC(kernel="linear").fit(X, X[:, 0] > 0)
    with pytest.raises(hexfeat.ModelError, match="classes_"):
        LinearOvoSvm.from_sklearn(svc, feature_names=list("abc"))


# ---------------------------------------------------------------------------
# non-finite decisions from finite input
# ---------------------------------------------------------------------------


def test_decisions_that_overflow_are_an_error_naming_the_row():
    model = _model()
    X = np.zeros((5, 4))
    X[3] = [1e308, 1e308, 0.0, 0.0]
    with pytest.raises(hexfeat.ModelError, match=r"X: decision values overflow for row 3 "):
        model.decision_function(X)
    with pytest.raises(hexfeat.ModelError, match="row 0"):
        model.predict(X[3])


def test_large_inputs_follow_sklearn_when_z_scoring_keeps_them_finite():
    # Features near 1e308 around a mean of 5e307: the weights folded with the scaler
    # (w / s) times x overflow, the z-scored form of scikit-learn does not.
    Z = np.array([[-1.0], [-0.5], [0.5], [1.0]])
    y = np.array(["down", "down", "up", "up"])
    svc = SVC(kernel="linear", C=100.0, decision_function_shape="ovo").fit(Z, y)
    scaler = StandardScaler().fit(Z)
    scaler.mean_, scaler.scale_ = np.array([5e307]), np.array([1.0])
    model = LinearOvoSvm.from_sklearn(svc, scaler, feature_names=["a"])
    Xt = 5e307 + np.linspace(-1e307, 5e307, 61)[:, None]
    with np.errstate(over="ignore"):
        assert np.isinf(svc.coef_[0, 0] / scaler.scale_[0] * Xt).any()
    zt = scaler.transform(Xt)
    want = svc.decision_function(zt)
    assert np.all(np.isfinite(want))
    np.testing.assert_allclose(model.decision_function(Xt)[:, 0], want, rtol=1e-9)
    np.testing.assert_array_equal(model.predict(Xt), svc.predict(zt))


def test_an_exact_two_class_tie_is_class_one_as_sklearn():
    Z = np.array([[-1.0], [-0.5], [0.5], [1.0]])
    svc = SVC(kernel="linear", C=100.0).fit(Z, ["down", "down", "up", "up"])
    assert svc.decision_function([[0.0]])[0] == 0.0
    model = LinearOvoSvm.from_sklearn(svc, feature_names=["a"])
    for x in ([0.0], [[0.0]], [[-0.0]]):
        np.testing.assert_array_equal(model.predict(x), svc.predict(np.reshape(x, (-1, 1))))


def test_models_with_non_finite_or_subnormal_numbers_are_refused_at_export():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(40, 3))
    y = np.where(X[:, 0] > 0, "up", "down")
    scaler = StandardScaler().fit(X)
    svc = SVC(kernel="linear").fit(scaler.transform(X), y)
    scaler.scale_ = np.array([1.0, 1e-310, 1.0])
    with pytest.raises(hexfeat.ModelError, match=r"scaler.scale"):
        LinearOvoSvm.from_sklearn(svc, scaler, feature_names=list("abc"))
    scaler.scale_ = np.ones(3)
    scaler.mean_ = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(hexfeat.ModelError, match=r"scaler.mean"):
        LinearOvoSvm.from_sklearn(svc, scaler, feature_names=list("abc"))
