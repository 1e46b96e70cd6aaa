"""LinearOvoSvm against scikit-learn's SVC: predictions, ovo decisions, files, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import LinearOvoSvm

F = hexfeat.FeatureConfig().n_features


def _problem(labels, n=240, f=F, seed=0, sep=0.08):
    rng = np.random.default_rng(seed)
    y = np.asarray(labels)[rng.integers(0, len(labels), n)]
    codes = np.searchsorted(np.unique(y), y)
    X = rng.normal(size=(n, f)) * rng.uniform(0.5, 20, size=f) + rng.normal(0, 50, size=f)
    X[:, : f // 3] += sep * codes[:, None] * 10
    return X, y


def _fit(X, y, scale=True):
    scaler = StandardScaler().fit(X) if scale else None
    Z = scaler.transform(X) if scaler is not None else X
    svc = SVC(kernel="linear", C=0.5, decision_function_shape="ovo").fit(Z, y)
    return svc, scaler


def _decisions_sklearn(svc, scaler, X):
    Z = scaler.transform(X) if scaler is not None else X
    d = svc.decision_function(Z)
    return d.reshape(len(X), -1)


def _rel(a, b):
    return np.abs(a - b).max() / max(1.0, np.abs(b).max())


@pytest.mark.parametrize(
    "labels",
    [
        ["concrete", "free", "grass", "mulch", "rocks"],
        [0, 1, 2, 3],
        [7, 3, 11],
        ["rocks", "mulch"],
        [-1, 1],
        ["a", "b", "c", "d", "e", "f", "g"],
    ],
)
@pytest.mark.parametrize("scale", [True, False])
def test_matches_sklearn(labels, scale):
    X, y = _problem(labels)
    svc, scaler = _fit(X, y, scale)
    model = LinearOvoSvm.from_sklearn(svc, scaler)
    Xt, _ = _problem(labels, n=1500, seed=1)
    Zt = scaler.transform(Xt) if scaler is not None else Xt
    np.testing.assert_array_equal(model.predict(Xt), svc.predict(Zt))
    np.testing.assert_array_equal(model.classes_, svc.classes_)
    d = model.decision_function(Xt)
    k = len(np.unique(y))
    assert d.shape == (len(Xt), max(1, k * (k - 1) // 2))
    assert _rel(d, _decisions_sklearn(svc, scaler, Xt)) <= 1e-9
    # single vector (1-D) path equals the batch path
    np.testing.assert_array_equal(model.predict(Xt[3]), model.predict(Xt[3:4]))
    assert _rel(model.decision_function(Xt[3]), d[3:4]) <= 1e-12


def test_two_class_sign_convention():
    X, y = _problem(["free", "grass"], seed=4)
    svc, scaler = _fit(X, y)
    model = LinearOvoSvm.from_sklearn(svc, scaler)
    d = model.decision_function(X)[:, 0]
    pred = model.predict(X)
    # d > 0 means classes_[1], as scikit-learn
    np.testing.assert_array_equal(pred == "grass", d > 0)
    np.testing.assert_array_equal(pred, svc.predict(scaler.transform(X)))


def test_tie_goes_to_lowest_index():
    # Hand-built 3-class model whose three pairs each vote for a different class.
    svc, scaler = _fit(*_problem(["a", "b", "c"], f=4, seed=2))
    svc_coef = np.zeros((3, 4))
    native = hexfeat._native.LinearOvoSvm(["a", "b", "c"], svc_coef, np.array([1.0, -1.0, 1.0]))
    model = LinearOvoSvm(native)
    # pair (a,b): +1 -> a; (a,c): -1 -> c; (b,c): +1 -> b. One vote each -> a.
    assert model.predict(np.zeros(4))[0] == "a"
    del svc, scaler


@settings(max_examples=max(5, settings().max_examples // 2))
@given(
    n_classes=st.integers(2, 6),
    f=st.integers(1, 40),
    seed=st.integers(0, 2**31 - 1),
)
def test_random_models_match_sklearn(n_classes, f, seed):
    labels = list(range(n_classes))
    X, y = _problem(labels, n=30 * n_classes, f=f, seed=seed, sep=0.3)
    if len(np.unique(y)) < 2:
        return
    svc, scaler = _fit(X, y)
    model = LinearOvoSvm.from_sklearn(svc, scaler, feature_names=[f"x{i}" for i in range(f)])
    Xt, _ = _problem(labels, n=200, f=f, seed=seed + 1)
    np.testing.assert_array_equal(model.predict(Xt), svc.predict(scaler.transform(Xt)))
    assert _rel(model.decision_function(Xt), _decisions_sklearn(svc, scaler, Xt)) <= 1e-9


def test_save_load_round_trip(tmp_path):
    X, y = _problem(["concrete", "grass", "rocks"])
    svc, scaler = _fit(X, y)
    model = LinearOvoSvm.from_sklearn(svc, scaler, metadata={"site": "test"})
    path = tmp_path / "m.json"
    model.save(path)
    back = LinearOvoSvm.load(path)
    assert back == model
    np.testing.assert_array_equal(back.predict(X), model.predict(X))
    np.testing.assert_array_equal(back.decision_function(X), model.decision_function(X))
    assert back.config == hexfeat.FeatureConfig()
    assert back.feature_names == hexfeat.FeatureConfig().feature_names()
    assert back.metadata["site"] == "test"
    doc = json.loads(path.read_text())
    assert doc["format"] == "hexfeat-linear-ovo-svm" and doc["version"] == 1
    assert len(doc["model"]["coef"]) == 3 and len(doc["model"]["coef"][0]) == F
    # re-indenting keeps the file valid
    path.write_text(json.dumps(doc, indent=1))
    assert LinearOvoSvm.load(path) == model


@pytest.fixture()
def saved(tmp_path):
    X, y = _problem([1, 2, 3])
    svc, scaler = _fit(X, y)
    path = tmp_path / "m.json"
    LinearOvoSvm.from_sklearn(svc, scaler).save(path)
    return path


def test_truncated_file(saved):
    text = saved.read_text()
    saved.write_text(text[: len(text) // 3])
    with pytest.raises(hexfeat.ModelFormatError, match="truncated"):
        LinearOvoSvm.load(saved)


def test_edited_number(saved):
    doc = json.loads(saved.read_text())
    doc["model"]["intercept"][0] += 1e-6
    saved.write_text(json.dumps(doc))
    with pytest.raises(hexfeat.ModelFormatError, match="checksum"):
        LinearOvoSvm.load(saved)


def test_edited_label(saved):
    doc = json.loads(saved.read_text())
    doc["model"]["classes"][0] = 9
    saved.write_text(json.dumps(doc))
    with pytest.raises(hexfeat.ModelFormatError):
        LinearOvoSvm.load(saved)


def test_other_version(saved):
    doc = json.loads(saved.read_text())
    doc["version"] = 2
    saved.write_text(json.dumps(doc))
    with pytest.raises(hexfeat.ModelFormatError, match="version 2"):
        LinearOvoSvm.load(saved)


def test_not_a_model(tmp_path):
    p = tmp_path / "x.json"
    p.write_text('{"hello": 1}')
    with pytest.raises(hexfeat.ModelFormatError, match="format"):
        LinearOvoSvm.load(p)
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(hexfeat.ModelFormatError):
        LinearOvoSvm.load(p)
    with pytest.raises(FileNotFoundError):
        LinearOvoSvm.load(tmp_path / "missing.json")


def test_feature_count_mismatch():
    X, y = _problem(["a", "b", "c"])
    svc, scaler = _fit(X, y)
    model = LinearOvoSvm.from_sklearn(svc, scaler)
    with pytest.raises(hexfeat.ModelError, match="X") as info:
        model.predict(X[:, :-1])
    assert isinstance(info.value, ValueError)
    with pytest.raises(hexfeat.ModelError, match="config"):
        LinearOvoSvm.from_sklearn(svc, scaler, hexfeat.FeatureConfig(n_phase_bins=8))
    with pytest.raises(hexfeat.NonFiniteError, match="X"):
        bad = X[:2].copy()
        bad[1, 5] = np.nan
        model.predict(bad)


def test_config_mismatch():
    X, y = _problem(["a", "b"])
    model = LinearOvoSvm.from_sklearn(*_fit(X, y))
    model.check_config(hexfeat.FeatureConfig())
    with pytest.raises(hexfeat.ModelError, match="config"):
        model.check_config(hexfeat.FeatureConfig(gait_period=1.0))


def test_refuses_non_linear_and_unfitted():
    X, y = _problem(["a", "b"], f=5)
    rbf = SVC(kernel="rbf").fit(X, y)
    with pytest.raises(hexfeat.ModelError, match="linear"):
        LinearOvoSvm.from_sklearn(rbf, feature_names=list("abcde"))
    with pytest.raises(hexfeat.ModelError, match="fitted"):
        LinearOvoSvm.from_sklearn(SVC(kernel="linear"))
    yb = y == "a"
    svc = SVC(kernel="linear").fit(X, yb)
    with pytest.raises(hexfeat.ModelError, match="classes"):
        LinearOvoSvm.from_sklearn(svc, feature_names=list("abcde"))


def test_input_not_modified():
    X, y = _problem(["a", "b", "c"])
    model = LinearOvoSvm.from_sklearn(*_fit(X, y))
    Xf = np.asfortranarray(X[:50])
    X32 = X[:50].astype(np.float32)
    before = (Xf.copy(), X32.copy())
    p1 = model.predict(Xf)
    p2 = model.predict(X32)
    np.testing.assert_array_equal(Xf, before[0])
    np.testing.assert_array_equal(X32, before[1])
    np.testing.assert_array_equal(p1, model.predict(np.ascontiguousarray(X[:50])))
    assert p2.shape == (50,)


def test_terrain_classifier_in_pipeline_and_cv():
    labels = ["concrete", "grass", "rocks"]
    X, y = _problem(labels, n=150, sep=0.3)
    clf = hexfeat.TerrainClassifier(C=0.5)
    scores = cross_val_score(clf, X, y, cv=3)
    assert scores.shape == (3,) and np.all(scores > 0.5)
    groups = np.arange(len(y)) % 5
    scores = cross_val_score(clf, X, y, groups=groups, cv=GroupKFold(n_splits=5))
    assert scores.shape == (5,)
    # the estimator equals the sklearn pipeline it stands for
    clf.fit(X, y)
    pipe = make_pipeline(StandardScaler(), SVC(kernel="linear", C=0.5)).fit(X, y)
    np.testing.assert_array_equal(clf.predict(X), pipe.predict(X))
    model = clf.export()
    assert isinstance(model, LinearOvoSvm)
    with pytest.raises(hexfeat.ModelError, match="X"):
        hexfeat.TerrainClassifier().fit(X[:, :10], y)


def test_train_from_recordings(tmp_path):
    from reference import make_servo_log

    recs, labels = [], []
    for i, (lag, noise) in enumerate([(0.02, 0.5), (0.06, 3.0)] * 2):
        recs.append(make_servo_log(40, seed=i, lag=lag, noise=noise))
        labels.append("hard" if lag < 0.05 else "soft")
    model = hexfeat.train(recs, labels, path=tmp_path / "m.json")
    assert (tmp_path / "m.json").exists()
    t, g, a = recs[1]
    pred, starts = model.predict_recording(t, g, a)
    assert len(pred) == len(starts) > 30
    assert np.mean(pred == "soft") > 0.9
    assert model.predict_window(t, g, a, starts[0]) == pred[0]
