"""Naive Bayes' ``proba_and_novelty`` in one pass over the rows, against scikit-learn.

A Gaussian naive Bayes carrying the ``loglik`` novelty score computes both joint log
likelihoods of each row in the same pass (``GaussianNaiveBayes::proba_and_neg_max_jll``).
References, independent of hexfeat: the probabilities against scikit-learn's
``GaussianNB.predict_proba`` (to 1e-12); the novelty score against a NumPy
reference built from scikit-learn alone (the rows z-scored with the training mean and
standard deviation, ``GaussianNB(var_smoothing=1e-3)`` on them, the score
``-max_k predict_joint_log_proba``). Row counts across the parallel pass's chunk of
256 rows; the model with and without its own scaler (a ``StandardScaler`` pipeline);
the fused pass's errors name ``X`` as the two-pass ones do.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

import hexfeat
from hexfeat.errors import ModelError, NonFiniteError
from hexfeat.models.exported import export_sklearn


def data(n: int, seed: int):
    rng = np.random.default_rng(seed)
    y = np.array(list("abcde"))[rng.integers(0, 5, n)]
    X = rng.normal(size=(n, 13)) * np.linspace(0.1, 30.0, 13) + 4.0
    X += np.searchsorted(np.unique(y), y)[:, None] * np.linspace(0.0, 3.0, 13)
    return X, y, np.arange(n) % 6


def reference_novelty(X: np.ndarray, y: np.ndarray, Xt: np.ndarray) -> np.ndarray:
    """The ``loglik`` score from NumPy and scikit-learn alone."""
    mean = X.mean(axis=0)
    sd = X.std(axis=0)
    scale = np.where(sd > 0, sd, 1.0)
    gnb = GaussianNB(var_smoothing=1e-3).fit((X - mean) / scale, y)
    return -gnb.predict_joint_log_proba((Xt - mean) / scale).max(axis=1)


@pytest.fixture(scope="module", params=["plain", "scaled"])
def fitted(request):
    X, y, groups = data(600, seed=11)
    est = (
        GaussianNB() if request.param == "plain" else make_pipeline(StandardScaler(), GaussianNB())
    )
    est.fit(X, y)
    m = hexfeat.with_novelty(export_sklearn(est), X, y, groups)
    assert isinstance(m, hexfeat.GaussianNaiveBayes) and m.novelty_threshold is not None
    return est, m, X, y


@pytest.mark.parametrize("n", [1, 2, 255, 256, 257, 1500])
def test_fused_pass_equals_sklearn_and_numpy(fitted, n):
    est, m, X, y = fitted
    Xt, _, _ = data(n, seed=100 + n)
    Xt[: n // 3] += 40.0  # some strange rows: large scores
    p, s = m.proba_and_novelty(Xt)
    assert p.shape == (n, 5) and s.shape == (n,)
    np.testing.assert_allclose(p, est.predict_proba(Xt), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s, reference_novelty(X, y, Xt), rtol=1e-12, atol=1e-9)
    # each row of the batch is its own one-row result, bit for bit (the row order and
    # the chunking into parallel tasks change nothing)
    for i in {0, n // 2, n - 1}:
        p1, s1 = m.proba_and_novelty(Xt[i])
        assert np.array_equal(p1, p[i : i + 1]) and np.array_equal(s1, s[i : i + 1])


def test_fused_errors_name_x(fitted):
    _, m, X, _ = fitted
    bad = X[:300].copy()
    bad[280, 3] = np.nan
    before = bad.copy()
    with pytest.raises(NonFiniteError, match="X: non-finite value NaN at index 3643"):
        m.proba_and_novelty(bad)  # index 280 * 13 + 3 of the flattened rows
    with pytest.raises(ModelError, match="X: the model expects 13 features per row, got 5"):
        m.proba_and_novelty(X[:4, :5])
    huge = X[:300].copy()
    huge[290] = 1e300  # the squared distance overflows: a log likelihood of -inf only
    p, s = m.proba_and_novelty(huge)
    assert np.isfinite(p[:290]).all() and s[290] == np.inf
    assert np.array_equal(bad, before, equal_nan=True)  # the input is not modified


@pytest.mark.parametrize("method", ["temperature", "top_label_novelty"])
def test_one_pass_under_a_calibration_map_is_the_map_of_the_two_passes(method):
    """A naive Bayes carrying a calibration map (the shipped file's kind among them) and
    a novelty score: the one pass's probabilities go through the map, equal to
    ``predict_proba`` and ``novelty_score`` called apart, and the temperature map's
    probabilities to ``softmax(log q / T)`` of scikit-learn's ``predict_proba``."""
    X, y, groups = data(300, seed=11)
    m = hexfeat.with_novelty(
        hexfeat.calibrate(GaussianNB(), X, y, groups, method=method), X, y, groups
    )
    p, s = m.proba_and_novelty(X)
    assert np.array_equal(p, m.predict_proba(X)) and np.array_equal(s, m.novelty_score(X))
    p1, s1 = m.proba_and_novelty(X[7])  # the one-vector road
    assert np.array_equal(np.ravel(p1), p[7]) and np.array_equal(np.ravel(s1), s[7:8])
    np.testing.assert_allclose(s, reference_novelty(X, y, X), rtol=1e-12)
    if method == "temperature":
        t = json.loads(m.to_json())["model"]["calibration"]["temperature"]
        L = np.log(np.maximum(GaussianNB().fit(X, y).predict_proba(X), 1e-300)) / t
        E = np.exp(L - L.max(axis=1, keepdims=True))
        np.testing.assert_allclose(p, E / E.sum(axis=1, keepdims=True), rtol=0, atol=1e-12)
