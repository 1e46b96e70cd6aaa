"""The log-linear pool of naive Bayes and logistic regression (hexfeat.models.pooled):
the pooled GaussianNB against the pool computed from scikit-learn's own log
probabilities (SciPy's logsumexp), through Rust, and its errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import logsumexp
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from test_kernel_svm import problem

import hexfeat
from hexfeat import ConfigError, GaussianNaiveBayes, InputError, ModelError
from hexfeat.models.exported import export_sklearn
from hexfeat.models.pooled import PooledNaiveBayes, pool_naive_bayes


def reference_log_proba(model: PooledNaiveBayes, X, weight):
    """``w log p_NB + (1 - w) log p_LR``, normalised, from scikit-learn's members."""
    Z = model.pipeline_[0].transform(X)
    lp = weight * model.naive_bayes_.predict_log_proba(Z)
    lp = lp + (1.0 - weight) * model.logistic_.predict_log_proba(Z)
    return lp - logsumexp(lp, axis=1, keepdims=True)


@pytest.mark.parametrize("n_classes", [2, 3, 5])
@pytest.mark.parametrize("weight", [0.03, 0.3, 1.0])
@pytest.mark.parametrize("C", [0.01, 1.0])
def test_pool_equals_the_pooled_log_probabilities(n_classes, weight, C):
    X, y = problem(n_classes, seed=n_classes)
    Xt, _ = problem(n_classes, n=200, seed=40 + n_classes)
    m = PooledNaiveBayes(weight=weight, C=C).fit(X, y)
    ref = reference_log_proba(m, Xt, weight)
    np.testing.assert_allclose(m.predict_proba(Xt), np.exp(ref), rtol=0, atol=1e-9)
    err = np.abs(m.predict_log_proba(Xt) - ref) / np.maximum(1.0, np.abs(ref))
    assert err.max() <= 1e-8, err.max()
    clear = np.sort(ref, axis=1)[:, -1] - np.sort(ref, axis=1)[:, -2] > 1e-6
    np.testing.assert_array_equal(m.predict(Xt)[clear], m.classes_[ref.argmax(axis=1)][clear])
    assert m.classes_.tolist() == sorted(set(y.tolist()))


def test_weight_one_is_the_naive_bayes():
    X, y = problem(3, seed=2)
    m = PooledNaiveBayes(weight=1.0, var_smoothing=1e-3).fit(X, y)
    Z = m.pipeline_[0].transform(X)
    np.testing.assert_allclose(
        m.predict_proba(X), m.naive_bayes_.predict_proba(Z), rtol=1e-12, atol=1e-300
    )


@pytest.mark.parametrize("n_classes", [2, 4])
def test_exported_pool_predicts_in_rust(n_classes):
    X, y = problem(n_classes, seed=7 + n_classes)
    Xt, _ = problem(n_classes, n=150, seed=70 + n_classes)
    m = PooledNaiveBayes(weight=0.1, C=0.1).fit(X, y)
    model = export_sklearn(m.pipeline_)
    assert isinstance(model, GaussianNaiveBayes)
    ref = reference_log_proba(m, Xt, 0.1)
    np.testing.assert_allclose(model.predict_proba(Xt), np.exp(ref), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(model.predict(Xt), m.predict(Xt))


def test_members_are_not_modified_and_clone_keeps_params():
    X, y = problem(3, seed=3)
    sc_X = X.copy()
    nb = GaussianNB().fit(X, y)
    lr = LogisticRegression(C=0.5, max_iter=2000).fit(X, y)
    before = (nb.theta_.copy(), nb.var_.copy(), nb.class_prior_.copy(), lr.coef_.copy())
    pooled = pool_naive_bayes(nb, lr, 0.2)
    after = (nb.theta_, nb.var_, nb.class_prior_, lr.coef_)
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(X, sc_X)
    lp = 0.2 * nb.predict_log_proba(X) + 0.8 * lr.predict_log_proba(X)
    np.testing.assert_allclose(
        pooled.predict_proba(X), np.exp(lp - logsumexp(lp, axis=1, keepdims=True)), atol=1e-9
    )
    assert clone(PooledNaiveBayes(weight=0.3, C=2.0)).get_params()["weight"] == 0.3


@pytest.mark.parametrize("weight", [0.0, -0.1, 1.5, float("nan"), "a", None])
def test_bad_weight(weight):
    X, y = problem(3, seed=1)
    with pytest.raises(ConfigError, match="weight"):
        PooledNaiveBayes(weight=weight).fit(X, y)
    nb = GaussianNB().fit(X, y)
    lr = LogisticRegression(max_iter=500).fit(X, y)
    with pytest.raises(ConfigError, match="weight"):
        pool_naive_bayes(nb, lr, weight)


def test_bad_members_and_rows():
    X, y = problem(3, seed=1)
    nb = GaussianNB().fit(X, y)
    lr = LogisticRegression(max_iter=500).fit(X, y)
    with pytest.raises(ModelError, match="nb"):
        pool_naive_bayes(GaussianNB(), lr, 0.5)
    with pytest.raises(ModelError, match="lr"):
        pool_naive_bayes(nb, LogisticRegression(), 0.5)
    with pytest.raises(ModelError, match="classes"):
        other = LogisticRegression(max_iter=500).fit(X, np.where(y == "c0", "c1", y))
        pool_naive_bayes(nb, other, 0.5)
    with pytest.raises(ModelError, match="features"):
        pool_naive_bayes(nb, LogisticRegression(max_iter=500).fit(X[:, :3], y), 0.5)
    with pytest.raises(ModelError, match="not fitted"):
        PooledNaiveBayes().predict(X)
    with pytest.raises(InputError, match="y"):
        PooledNaiveBayes().fit(X, y[:-1])
    with pytest.raises(InputError, match="two classes"):
        PooledNaiveBayes().fit(X, np.full(len(y), "a"))
    m = PooledNaiveBayes().fit(X, y)
    with pytest.raises(InputError, match="features"):
        m.predict(X[:, :2])


def test_export_sklearn_takes_the_pool_and_the_file_round_trips(tmp_path):
    X, y = problem(3, seed=11)
    Xt, _ = problem(3, n=100, seed=12)
    m = PooledNaiveBayes(weight=0.3, C=0.1).fit(X, y)
    model = export_sklearn(m, metadata={"trained_on": "test"})
    assert isinstance(model, GaussianNaiveBayes)
    assert model.metadata["pool"] == m.describe()
    assert model.metadata["trained_on"] == "test"
    path = tmp_path / "pool.json"
    model.save(path)
    back = hexfeat.load_model(path)
    ref = np.exp(reference_log_proba(m, Xt, 0.3))
    np.testing.assert_allclose(back.predict_proba(Xt), ref, rtol=0, atol=1e-9)
    with pytest.raises(ModelError, match="not fitted"):
        export_sklearn(PooledNaiveBayes())
