"""The ``"votes"`` calibration of an SVM's one-vs-one decisions, in the model file.

References: the out-of-run decisions computed here by scikit-learn alone (a clone per
``GroupKFold`` fold, ``decision_function``), the votes counted in the test from
libsvm's rule (pair ``(i, j)`` votes ``i`` when its decision is > 0; two classes: class
1 when ``d >= 0``), the temperature minimising their log-loss found by
``scipy.optimize.minimize_scalar`` (Brent's method over ``T``), and ``softmax(v / T)``
in NumPy of the full scikit-learn model's decisions. The argmax must be scikit-learn's
``predict``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from sklearn.base import clone
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB
from sklearn.svm import SVC

import hexfeat
from hexfeat.errors import ConfigError, ModelError, ShapeError
from hexfeat.models.exported import export_sklearn, paper_svm
from hexfeat.models.extras import fit_calibration, ovo_votes
from tests.models.test_proba_novelty import data

SVMS = {
    "rbf": lambda: paper_svm().set_params(svc__decision_function_shape="ovo"),
    "linear": lambda: SVC(kernel="linear", C=0.1, decision_function_shape="ovo"),
}


def votes(D, k):
    """libsvm's votes, one row at a time."""
    V = np.zeros((len(D), k))
    for r, d in enumerate(D):
        if k == 2:
            V[r, 1 if d[0] >= 0 else 0] = 1
            continue
        p = 0
        for i in range(k):
            for j in range(i + 1, k):
                V[r, i if d[p] > 0 else j] += 1
                p += 1
    return V


def softmax_t(V, t):
    E = np.exp(V / t - (V / t).max(axis=1, keepdims=True))
    return E / E.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("method", [None, "votes"])  # an SVM's default is "votes"
@pytest.mark.parametrize("svm", list(SVMS))
@pytest.mark.parametrize("n_classes", [2, 4])
def test_votes_keeps_the_svms_prediction(svm, n_classes, method, tmp_path):
    X, y, groups = data(n_classes, seed=4)
    X = X + np.random.default_rng(9).normal(scale=1.5, size=X.shape) * X.std(axis=0)
    make = SVMS[svm]
    m = hexfeat.calibrate(make(), X, y, groups, method=method)
    cal = json.loads(m.to_json())["model"]["calibration"]
    assert set(cal) == {"method", "temperature"}
    assert cal["method"] == "votes"
    t = cal["temperature"]
    classes = np.unique(y)
    D = np.empty((len(X), 1 if n_classes == 2 else n_classes * (n_classes - 1) // 2))
    for tr, te in GroupKFold(n_splits=5).split(X, y, groups):
        D[te] = np.asarray(clone(make()).fit(X[tr], y[tr]).decision_function(X[te])).reshape(
            len(te), -1
        )
    V, idx = votes(D, n_classes), np.searchsorted(classes, y)

    def nll(v):
        return float(-np.log(softmax_t(V, v)[np.arange(len(y)), idx]).mean())

    ref = minimize_scalar(nll, bracket=(0.3, 1.0), method="brent")
    np.testing.assert_allclose(t, ref.x, rtol=2e-3)
    full = clone(make()).fit(X, y)
    Dfull = np.asarray(full.decision_function(X)).reshape(len(X), -1)
    p = m.predict_proba(X)
    np.testing.assert_allclose(p, softmax_t(votes(Dfull, n_classes), t), rtol=0, atol=1e-12)
    assert (classes[p.argmax(axis=1)] == full.predict(X)).all()  # the SVM's own label
    assert (m.predict(X) == full.predict(X)).all()
    m.save(tmp_path / "m.json")
    back = hexfeat.load_model(tmp_path / "m.json")
    assert back == m and np.array_equal(back.predict_proba(X), p)


def test_the_sums_temperature_stays_on_request():
    X, y, groups = data(3, seed=5)
    cal = fit_calibration(paper_svm(), X, y, groups, method="temperature")
    assert cal["method"] == "logistic"


def test_ovo_votes_by_hand():
    d = np.array([[1.0, -2.0, 0.3], [0.1, 5.0, -0.2], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(ovo_votes(d, 3), [[1, 1, 1], [2, 0, 1], [0, 1, 2]])
    np.testing.assert_array_equal(ovo_votes([[0.0], [-0.1]], 2), [[0, 1], [1, 0]])
    with pytest.raises(ShapeError, match="d:"):
        ovo_votes(np.zeros((2, 2)), 3)


def test_votes_refuses_a_model_with_probabilities():
    X, y, groups = data(3)
    with pytest.raises(ConfigError, match="method: 'votes'"):
        fit_calibration(GaussianNB(), X, y, groups, method="votes")
    m = export_sklearn(GaussianNB().fit(X, y))
    with pytest.raises(ModelError, match=r"calibration\.method"):
        m.with_extras(calibration={"method": "votes", "temperature": 1.0})
    svm = export_sklearn(paper_svm().fit(X, y))
    with pytest.raises(ModelError, match=r"calibration\.temperature"):
        svm.with_extras(calibration={"method": "votes", "temperature": -1.0})
    with pytest.raises(ModelError, match=r"calibration\.temperature: missing"):
        svm.with_extras(calibration={"method": "votes"})
