"""GaussianNaiveBayes against scikit-learn's GaussianNB: predict exactly, predict_proba
and predict_log_proba to 1e-9, labels, scalers, priors, errors, file round trips."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from test_kernel_svm import problem

import hexfeat
from hexfeat import GaussianNaiveBayes
from hexfeat.models.exported import paper_naive_bayes

RTOL = 1e-9


def assert_equal_to_sklearn(model: GaussianNaiveBayes, est, X):
    np.testing.assert_array_equal(model.predict(X), est.predict(X))
    np.testing.assert_allclose(model.predict_proba(X), est.predict_proba(X), rtol=RTOL, atol=1e-300)
    ref = est.predict_log_proba(X)
    err = np.max(np.abs(model.predict_log_proba(X) - ref) / np.maximum(1.0, np.abs(ref)))
    assert err <= RTOL, err
    nb, Xn = (est[-1], est[:-1].transform(X)) if hasattr(est, "steps") else (est, X)
    ref = nb.predict_joint_log_proba(Xn)
    err = np.max(np.abs(model.predict_joint_log_proba(X) - ref) / np.maximum(1.0, np.abs(ref)))
    assert err <= RTOL, err


@pytest.mark.parametrize("n_classes", [2, 3, 6])
@pytest.mark.parametrize("int_labels", [False, True])
@pytest.mark.parametrize("scaled", ["pipeline", "scaler", "none"])
def test_gaussian_nb_equals_sklearn(n_classes, int_labels, scaled):
    labels = [10 * i for i in range(n_classes)] if int_labels else None
    X, y = problem(n_classes, labels=labels, seed=n_classes)
    Xt, _ = problem(n_classes, n=300, labels=labels, seed=50 + n_classes)
    if scaled == "pipeline":
        est = make_pipeline(StandardScaler(), GaussianNB()).fit(X, y)
        model = GaussianNaiveBayes.from_sklearn(est)
    elif scaled == "scaler":
        sc = StandardScaler().fit(X)
        nb = GaussianNB().fit(sc.transform(X), y)
        est = make_pipeline(sc, nb)
        model = GaussianNaiveBayes.from_sklearn(nb, scaler=sc)
    else:
        est = paper_naive_bayes().fit(X, y)
        model = GaussianNaiveBayes.from_sklearn(est)
    assert model.classes_.tolist() == est.classes_.tolist()
    assert_equal_to_sklearn(model, est, Xt)
    for row in Xt[:5]:
        assert model.predict(row)[0] == est.predict(row[None])[0]


def test_given_priors_and_far_rows():
    X, y = problem(3, seed=4)
    est = GaussianNB(priors=[0.2, 0.5, 0.3], var_smoothing=1e-6).fit(X, y)
    model = GaussianNaiveBayes.from_sklearn(est)
    far = np.vstack([X[:3] * 1e4, X[:3] - 1e5])
    assert_equal_to_sklearn(model, est, np.vstack([X, far]))
    np.testing.assert_allclose(model.predict_proba(far).sum(axis=1), 1.0, rtol=1e-12)


def test_file_round_trip_is_bit_exact(tmp_path):
    X, y = problem(4, seed=2)
    model = GaussianNaiveBayes.from_sklearn(make_pipeline(StandardScaler(), GaussianNB()).fit(X, y))
    path = tmp_path / "nb.json"
    model.save(path)
    back = GaussianNaiveBayes.load(path)
    assert back == model and back.to_json() == model.to_json()
    np.testing.assert_array_equal(back.predict_proba(X), model.predict_proba(X))
    np.testing.assert_array_equal(back.var_, model.var_)


def test_bad_estimators_and_inputs_are_clear_errors():
    X, y = problem(3)
    with pytest.raises(hexfeat.ModelError, match="not fitted"):
        GaussianNaiveBayes.from_sklearn(GaussianNB())
    with pytest.raises(hexfeat.ModelError, match=r"expected a fitted sklearn\.naive_bayes"):
        GaussianNaiveBayes.from_sklearn(StandardScaler().fit(X))
    model = GaussianNaiveBayes.from_sklearn(GaussianNB().fit(X, y))
    with pytest.raises(hexfeat.ModelError, match="expects 6 features per row, got 7"):
        model.predict_proba(np.hstack([X, X[:, :1]]))
    bad = X.copy()
    bad[0, 0] = np.inf
    with pytest.raises(hexfeat.NonFiniteError):
        model.predict(bad)
    with pytest.raises(hexfeat.ModelError, match="var: variances must be positive"):
        hexfeat._native.GaussianNaiveBayes(
            ["a", "b"], np.zeros((2, 1)), np.array([[1.0], [0.0]]), np.array([0.5, 0.5])
        )
    with pytest.raises(hexfeat.ModelError, match="class_prior"):
        hexfeat._native.GaussianNaiveBayes(
            [0, 1], np.zeros((2, 1)), np.ones((2, 1)), np.array([0.5, 0.5, 0.0])
        )
    with pytest.raises(hexfeat.ShapeError, match="var"):
        hexfeat._native.GaussianNaiveBayes(
            [0, 1], np.zeros((2, 1)), np.ones((2, 2)), np.array([0.5, 0.5])
        )


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n_classes=st.integers(2, 6),
    f=st.integers(1, 10),
    seed=st.integers(0, 2**31 - 1),
    smoothing=st.sampled_from([1e-9, 1e-6, 1e-2]),
)
def test_random_problems_equal_sklearn(n_classes, f, seed, smoothing):
    X, y = problem(n_classes, n=50, f=f, seed=seed)
    Xt, _ = problem(n_classes, n=60, f=f, seed=seed + 1)
    est = GaussianNB(var_smoothing=smoothing).fit(X, y)
    assert_equal_to_sklearn(GaussianNaiveBayes.from_sklearn(est), est, Xt)
