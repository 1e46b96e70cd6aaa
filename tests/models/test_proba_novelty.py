"""Probabilities and the novelty score in Rust for every exported model.

References: scikit-learn's ``LogisticRegression`` / ``GaussianNB`` ``predict_proba``,
``decision_function`` and ``predict`` (to 1e-12); a calibrated SVM against a pipeline
built here from scikit-learn alone (``SVC(decision_function_shape="ovo")`` per
``GroupKFold`` fold, then ``LogisticRegression`` on the out-of-run scores); the
novelty score against ``hexfeat.models.novelty.NoveltyScore`` (scikit-learn's
``GaussianNB``); model files with hostile calibration/novelty fields refused with a
``ModelFormatError`` naming the field.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

import hexfeat
from hexfeat.errors import ModelError, ModelFormatError
from hexfeat.models.exported import export_sklearn, linear_svm, paper_svm
from hexfeat.models.novelty import NoveltyScore, grouped_threshold
from tests.models.test_model_file import compact, fnv1a64


def data(n_classes: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    n = 240
    y = np.array(list("abcdefg"[:n_classes]))[rng.integers(0, n_classes, n)]
    X = rng.normal(size=(n, 7)) * np.array([1, 5, 0.1, 2, 1, 1, 30.0]) + 3.0
    X += np.searchsorted(np.unique(y), y)[:, None] * np.array([1, 2, 0, 0.1, 0, 0.5, 9])
    groups = np.repeat(np.arange(8), n // 8)
    return X, y, groups


@pytest.mark.parametrize("n_classes", [2, 3, 5])
@pytest.mark.parametrize("scaled", [True, False])
def test_logistic_regression_equals_sklearn(n_classes, scaled, tmp_path):
    X, y, _ = data(n_classes)
    lr = LogisticRegression(C=0.7, max_iter=3000)
    est = make_pipeline(StandardScaler(), lr) if scaled else lr
    est.fit(X, y)
    m = export_sklearn(est)
    assert isinstance(m, hexfeat.LogisticClassifier)
    np.testing.assert_allclose(m.predict_proba(X), est.predict_proba(X), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        m.decision_function(X), est.decision_function(X), rtol=1e-12, atol=1e-12
    )
    assert (m.predict(X) == est.predict(X)).all()
    assert m.predict(X[0]).tolist() == est.predict(X[:1]).tolist()
    m.save(tmp_path / "lr.json")
    back = hexfeat.load_model(tmp_path / "lr.json")
    assert isinstance(back, hexfeat.LogisticClassifier) and back == m
    assert json.loads(m.to_json())["format"] == "hexfeat-logistic-regression"


def test_naive_bayes_proba_equals_sklearn():
    X, y, _ = data(4)
    nb = GaussianNB().fit(X, y)
    m = export_sklearn(nb)
    np.testing.assert_allclose(m.predict_proba(X), nb.predict_proba(X), rtol=0, atol=1e-12)
    assert m.has_proba and not m.has_calibration


def reference_calibration(estimator, X, y, groups, k=5):
    """Out-of-run one-vs-one decisions by scikit-learn alone, then its LogisticRegression."""
    S = None
    for tr, te in GroupKFold(n_splits=k).split(X, y, groups):
        est = clone(estimator).set_params(svc__decision_function_shape="ovo").fit(X[tr], y[tr])
        s = est.decision_function(X[te]).reshape(len(te), -1)
        if S is None:
            S = np.empty((len(X), s.shape[1]))
        S[te] = s
    cal = LogisticRegression(C=1.0, max_iter=5000).fit(S, y)
    full = clone(estimator).set_params(svc__decision_function_shape="ovo").fit(X, y)
    return lambda Z: cal.predict_proba(full.decision_function(Z).reshape(len(Z), -1))


@pytest.mark.parametrize("n_classes", [2, 4])
@pytest.mark.parametrize("make", [paper_svm, linear_svm])
def test_a_calibrated_svm_equals_the_sklearn_pipeline(n_classes, make, tmp_path):
    X, y, groups = data(n_classes, seed=1)
    m = hexfeat.calibrate(make(), X, y, groups, method="logistic")
    assert m.has_calibration and m.has_proba
    ref = reference_calibration(make(), X, y, groups)
    p = m.predict_proba(X)
    np.testing.assert_allclose(p, ref(X), rtol=0, atol=1e-6)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-12)
    m.save(tmp_path / "svm.json")
    back = hexfeat.load_model(tmp_path / "svm.json")
    assert np.array_equal(back.predict_proba(X), p)
    assert (back.predict(X) == m.predict(X)).all()  # the label stays the vote


@pytest.mark.parametrize("n_classes", [2, 4])
def test_the_temperature_map_is_a_log_loss_minimum_of_sklearn_scores(n_classes):
    """The decision-sum temperature of an SVM: softmax of the per-class sums of the one-vs-one
    decisions over one temperature, the minimum of the out-of-run log-loss."""
    X, y, groups = data(n_classes, seed=3)
    m = hexfeat.calibrate(paper_svm(), X, y, groups, method="temperature")
    coef = np.array(json.loads(m.to_json())["model"]["calibration"]["coef"])
    pairs = [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]
    M = np.zeros((n_classes, len(pairs)))
    for p, (i, j) in enumerate(pairs):
        M[i, p], M[j, p] = 1.0, -1.0
    if n_classes == 2:
        M = np.array([[-1.0], [1.0]])
        t = 2.0 / coef[0, 0]
    else:
        t = 1.0 / coef[0, 0]  # M[0, 0] = 1
        np.testing.assert_allclose(coef, M / t, rtol=1e-12)

    def proba(D, temp):
        U = D @ M.T / temp
        E = np.exp(U - U.max(axis=1, keepdims=True))
        return E / E.sum(axis=1, keepdims=True)

    full = clone(paper_svm()).set_params(svc__decision_function_shape="ovo").fit(X, y)
    D = full.decision_function(X).reshape(len(X), -1)
    np.testing.assert_allclose(m.predict_proba(X), proba(D, t), rtol=0, atol=1e-9)
    S = np.empty_like(D)
    for tr, te in GroupKFold(n_splits=5).split(X, y, groups):
        f = clone(paper_svm()).set_params(svc__decision_function_shape="ovo").fit(X[tr], y[tr])
        S[te] = f.decision_function(X[te]).reshape(len(te), -1)
    idx = np.searchsorted(np.unique(y), y)

    def loss(temp):
        return -np.log(proba(S, temp)[np.arange(len(y)), idx]).mean()

    assert loss(t) <= min(loss(t * 1.05), loss(t / 1.05)) + 1e-9


def test_an_svm_without_calibration_has_no_proba():
    X, y, _ = data(3)
    m = export_sklearn(paper_svm().fit(X, y))
    assert not m.has_proba
    with pytest.raises(ModelError, match="calibration"):
        m.predict_proba(X)
    with pytest.raises(ModelError, match="novelty"):
        m.novelty_score(X)


def test_novelty_in_rust_equals_the_python_score(tmp_path):
    X, y, groups = data(3, seed=2)
    for est in (paper_svm(), GaussianNB(), LogisticRegression(max_iter=2000)):
        m = hexfeat.with_novelty(export_sklearn(clone(est).fit(X, y)), X, y, groups)
        ref = NoveltyScore("loglik").fit(X, y)
        np.testing.assert_allclose(m.novelty_score(X), ref.score(X), rtol=1e-12)
        assert m.novelty_threshold == grouped_threshold(X, y, groups)
        if m.has_proba:
            p, s = m.proba_and_novelty(X)
            assert np.array_equal(s, m.novelty_score(X))
            assert np.array_equal(p, m.predict_proba(X))
        far = X[:5] + 1e3
        labels = m.predict_or_unknown(np.vstack([X[:5], far]))
        assert labels[5:].tolist() == ["unknown"] * 5
        m.save(tmp_path / "m.json")
        back = hexfeat.load_model(tmp_path / "m.json")
        assert back.novelty_threshold == m.novelty_threshold
        assert np.array_equal(back.novelty_score(X), m.novelty_score(X))


def tiny():
    """A two-feature logistic regression with a calibration map and a novelty score
    of numbers that Python and Rust write alike."""
    native = hexfeat._native.LogisticRegression(
        ["a", "b", "c"],
        np.array([[1.0, 0.5], [0.25, -1.0], [2.0, 0.0]]),
        np.array([0.5, 0.0, -1.5]),
    )
    m = hexfeat.LogisticClassifier(native)
    cal = {
        "method": "logistic",
        "coef": [[1.0, 0.0, 0.5], [0.0, 1.0, 0.0], [0.5, 0.5, 2.0]],
        "intercept": [0.0, 0.5, -0.5],
    }
    nov = {
        "method": "loglik",
        "mean": [1.0, 2.0],
        "scale": [0.5, 2.0],
        "theta": [[0.0, 1.0], [1.0, 0.0]],
        "var": [[1.0, 0.5], [2.0, 1.0]],
        "class_prior": [0.25, 0.75],
        "threshold": 4.5,
    }
    return m.with_extras(calibration=cal, novelty=nov)


def test_tiny_extras_by_hand():
    m = tiny()
    x = np.array([[0.5, 3.0]])
    d = np.array([[1.0, 0.5], [0.25, -1.0], [2.0, 0.0]]) @ x[0] + [0.5, 0.0, -1.5]
    own = np.exp(d - d.max()) / np.exp(d - d.max()).sum()
    e = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0], [0.5, 0.5, 2.0]]) @ own + [0.0, 0.5, -0.5]
    np.testing.assert_allclose(m.predict_proba(x)[0], np.exp(e) / np.exp(e).sum(), rtol=1e-14)
    z = (x[0] - [1.0, 2.0]) / [0.5, 2.0]
    th, var, pr = (
        np.array([[0.0, 1.0], [1.0, 0.0]]),
        np.array([[1.0, 0.5], [2.0, 1.0]]),
        [0.25, 0.75],
    )
    jll = np.log(pr) - 0.5 * np.log(2 * np.pi * var).sum(1) - 0.5 * ((z - th) ** 2 / var).sum(1)
    np.testing.assert_allclose(m.novelty_score(x), [-jll.max()], rtol=1e-14)


@pytest.mark.parametrize(
    "where, value, field",
    [
        (("calibration", "coef"), [[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]], "calibration.coef"),
        (("calibration", "intercept"), [0.0, 0.5], "calibration.intercept"),
        (("calibration", "method"), "isotonic", "calibration.method"),
        (("calibration", "extra"), 1, "calibration.extra: unknown field"),
        (("novelty", "var"), [[1.0, -0.5], [2.0, 1.0]], "novelty.var"),
        (("novelty", "scale"), [0.5, 0.0], "novelty.scaler.scale"),
        (("novelty", "mean"), [1.0], "novelty.scaler"),
        (("novelty", "theta"), [[0.0, 1.0, 2.0], [1.0, 0.0, 2.0]], "novelty.theta"),
        (("novelty", "class_prior"), [0.25, 0.0], "novelty.class_prior"),
        (("novelty", "method"), "knn", "novelty.method"),
        (("novelty", "threshold"), "high", "novelty.threshold: invalid type"),
        (("novelty", "mean"), "x", "novelty.mean: invalid type"),
    ],
)
def test_hostile_extras_fields_name_the_field(tmp_path, where, value, field):
    doc = json.loads(tiny().to_json())
    doc["model"][where[0]][where[1]] = value
    doc["checksum"] = fnv1a64(compact(doc["model"]))
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc, indent=2))
    with pytest.raises(ModelFormatError) as e:
        hexfeat.load_model(path)
    assert field in str(e.value), str(e.value)


def test_files_without_extras_are_written_as_before():
    X, y, _ = data(3)
    m = export_sklearn(GaussianNB().fit(X, y))
    text = m.to_json()
    assert "calibration" not in text and "novelty" not in text
    assert hexfeat.models.exported.model_from_json(text).to_json() == text
    with pytest.raises(ModelError, match="calibration"):
        m.with_extras(calibration={"method": "logistic", "coef": [[1.0]], "intercept": [0.0]})
