"""The ``"top_label"`` calibration of a model's own probabilities, in the model file.

References built here from scikit-learn and NumPy alone: the out-of-run probabilities
(a ``GaussianNB`` clone per ``GroupKFold`` fold), the out-of-run novelty score
(``StandardScaler``-like z-scoring and ``GaussianNB(var_smoothing=1e-3)``'s
``-max predict_joint_log_proba``), ``LogisticRegression`` of "the argmax is right" on
``log1p(gap)`` [and ``sign(s) log1p(|s|)``], and the top-label probabilities in NumPy.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.errors import ConfigError, ModelError
from hexfeat.models.exported import paper_svm
from tests.models.test_proba_novelty import data


def novelty(Xt, yt, Z):
    mean, sd = Xt.mean(axis=0), Xt.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    nb = GaussianNB(var_smoothing=1e-3).fit((Xt - mean) / sd, yt)
    return -nb.predict_joint_log_proba((Z - mean) / sd).max(axis=1)


def gap(Q):
    L = np.sort(np.log(np.maximum(Q, 1e-300)), axis=1)
    return np.minimum(L[:, -1] - L[:, -2], 700.0)


def feats(Q, s=None):
    F = [np.log1p(gap(Q))]
    if s is not None:
        F.append(np.sign(s) * np.log1p(np.abs(s)))
    return np.column_stack(F)


def top_label(Q, c):
    k = Q.shape[1]
    c = np.clip(c, 1 / k + 1e-9, 1.0)
    out = np.repeat(((1 - c) / (k - 1))[:, None], k, axis=1)
    out[np.arange(len(Q)), Q.argmax(axis=1)] = c
    return out


@pytest.mark.parametrize("with_novelty", [False, True])
@pytest.mark.parametrize("n_classes", [2, 4])
def test_top_label_equals_the_sklearn_reference(with_novelty, n_classes, tmp_path):
    X, y, groups = data(n_classes, seed=7)
    X = X + np.random.default_rng(3).normal(scale=1.0, size=X.shape) * X.std(axis=0)
    method = "top_label_novelty" if with_novelty else "top_label"
    m = hexfeat.calibrate(GaussianNB(), X, y, groups, method=method)
    cal = json.loads(m.to_json())["model"]["calibration"]
    assert cal["method"] == "top_label" and len(cal["coef"]) == 1 + with_novelty
    assert ("novelty" in json.loads(m.to_json())["model"]) == with_novelty
    Q = np.empty((len(X), n_classes))
    S = np.empty(len(X))
    for tr, te in GroupKFold(n_splits=5).split(X, y, groups):
        Q[te] = clone(GaussianNB()).fit(X[tr], y[tr]).predict_proba(X[te])
        S[te] = novelty(X[tr], y[tr], X[te])
    right = (np.unique(y)[Q.argmax(axis=1)] == y).astype(float)
    s_in = S if with_novelty else None
    lr = LogisticRegression(C=1.0, max_iter=5000).fit(feats(Q, s_in), right)
    np.testing.assert_allclose(cal["coef"], lr.coef_[0], rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(cal["intercept"], lr.intercept_[0], rtol=1e-4, atol=1e-6)
    full = GaussianNB().fit(X, y)
    Qf = full.predict_proba(X)
    s_full = novelty(X, y, X) if with_novelty else None
    z = feats(Qf, s_full) @ np.array(cal["coef"]) + cal["intercept"]
    want = top_label(Qf, 1 / (1 + np.exp(-z)))
    p = m.predict_proba(X)
    np.testing.assert_allclose(p, want, rtol=0, atol=1e-12)
    assert (m.predict(X) == full.predict(X)).all()
    assert (p.argmax(axis=1) == Qf.argmax(axis=1)).all()
    m.save(tmp_path / "m.json")
    back = hexfeat.load_model(tmp_path / "m.json")
    assert back == m and np.array_equal(back.predict_proba(X), p)
    if with_novelty:
        pr, nov = back.proba_and_novelty(X)
        assert np.array_equal(pr, p) and np.array_equal(nov, back.novelty_score(X))


def test_a_top_label_with_novelty_needs_the_files_novelty_score():
    X, y, groups = data(3, seed=8)
    m = hexfeat.calibrate(GaussianNB(), X, y, groups, method="top_label")
    bad = {"method": "top_label", "coef": [1.0, 0.5], "intercept": 0.0}
    with pytest.raises(ModelError, match=r"calibration\.coef"):
        m.with_extras(calibration=bad)
    for cal, field in [
        ({"method": "top_label", "coef": [], "intercept": 0.0}, r"calibration\.coef"),
        ({"method": "top_label", "coef": [1.0], "intercept": "x"}, r"calibration\.intercept"),
        ({"method": "top_label", "coef": [1.0]}, r"calibration\.intercept: missing"),
    ]:
        with pytest.raises(ModelError, match=field):
            m.with_extras(calibration=cal)


def test_an_svm_refuses_a_top_label_map():
    X, y, groups = data(3)
    with pytest.raises(ConfigError, match="method"):
        hexfeat.calibrate(paper_svm(), X, y, groups, method="top_label")
    m = hexfeat.calibrate(paper_svm(), X, y, groups)
    with pytest.raises(ModelError, match=r"calibration\.method"):
        m.with_extras(calibration={"method": "top_label", "coef": [1.0], "intercept": 0.0})
