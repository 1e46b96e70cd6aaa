"""The ``"temperature"`` calibration of a model's own probabilities, in the model file.

References: the out-of-run probabilities computed here by scikit-learn alone (a clone
per ``GroupKFold`` fold, ``predict_proba``), the temperature minimising their log-loss
found by ``scipy.optimize.minimize_scalar`` (Brent's method over ``T`` itself, not the
library's bounded search over ``log T``), and ``softmax(log q / T)`` in NumPy of the
full scikit-learn model's ``predict_proba``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from sklearn.base import clone
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.errors import ModelError, ModelFormatError, ShapeError
from hexfeat.models.exported import export_sklearn, paper_svm
from hexfeat.models.extras import fit_calibration, temperature_of
from tests.models.test_model_file import compact, fnv1a64
from tests.models.test_proba_novelty import data

FAMILIES = {
    "naive Bayes": GaussianNB,
    "logistic": lambda: LogisticRegression(C=10.0, max_iter=3000),
    "boosted trees": lambda: HistGradientBoostingClassifier(
        max_iter=10, max_leaf_nodes=8, random_state=0
    ),
}


def out_of_run(est, X, y, groups, k=5):
    Q = np.empty((len(X), len(np.unique(y))))
    for tr, te in GroupKFold(n_splits=k).split(X, y, groups):
        Q[te] = clone(est).fit(X[tr], y[tr]).predict_proba(X[te])
    return Q


def tempered(Q, t):
    L = np.log(np.maximum(Q, 1e-300)) / t
    E = np.exp(L - L.max(axis=1, keepdims=True))
    return E / E.sum(axis=1, keepdims=True)


def nll(Q, idx, t):
    return float(-np.log(tempered(Q, t)[np.arange(len(idx)), idx]).mean())


@pytest.mark.parametrize("family", list(FAMILIES))
@pytest.mark.parametrize("n_classes", [2, 4])
def test_temperature_is_the_log_loss_minimum_and_runs_in_rust(family, n_classes, tmp_path):
    X, y, groups = data(n_classes, seed=4)
    # harder: noise on the class signal, so that the out-of-run log-loss has a minimum
    X = X + np.random.default_rng(9).normal(scale=1.0, size=X.shape) * X.std(axis=0)
    make = FAMILIES[family]
    m = hexfeat.calibrate(make(), X, y, groups, method="temperature")
    cal = json.loads(m.to_json())["model"]["calibration"]
    assert set(cal) == {"method", "temperature"} and cal["method"] == "temperature"
    t = cal["temperature"]
    Q = out_of_run(make(), X, y, groups)
    idx = np.searchsorted(np.unique(y), y)
    ref = minimize_scalar(lambda v: nll(Q, idx, v), bracket=(0.5, 2.0), method="brent")
    assert ref.x > 0
    np.testing.assert_allclose(t, ref.x, rtol=2e-3)
    assert nll(Q, idx, t) <= ref.fun + 1e-7
    full = clone(make()).fit(X, y)
    p = m.predict_proba(X)
    np.testing.assert_allclose(p, tempered(full.predict_proba(X), t), rtol=0, atol=1e-12)
    assert (m.predict(X) == full.predict(X)).all()  # the label is unchanged
    m.save(tmp_path / "m.json")
    back = hexfeat.load_model(tmp_path / "m.json")
    assert back == m and np.array_equal(back.predict_proba(X), p)
    assert json.loads(back.to_json())["model"]["calibration"]["temperature"] == t


def test_temperature_is_the_default_and_softens_an_overconfident_naive_bayes():
    X, y, groups = data(3, seed=6)
    X = X + np.random.default_rng(2).normal(scale=3.0, size=X.shape) * X.std(axis=0)
    cal = fit_calibration(GaussianNB(), X, y, groups)
    assert cal["method"] == "temperature" and cal["temperature"] > 1.0
    assert fit_calibration(GaussianNB(), X, y, groups, method="logistic")["method"] == "logistic"


def test_a_probability_of_zero_is_floored():
    native = hexfeat._native.LogisticRegression(
        ["a", "b", "c"], np.array([[800.0], [0.0], [-800.0]]), np.array([0.0, 0.0, 0.0])
    )
    m = hexfeat.LogisticClassifier(native).with_extras(
        calibration={"method": "temperature", "temperature": 4.0}
    )
    x = np.array([[1.0]])  # own probabilities (1, e^-800, e^-1600): (1.0, 0.0, 0.0)
    assert m._native.predict_proba(x)[0].tolist() == [1.0, 0.0, 0.0]
    r = 1e-300**0.25  # both floored at 1e-300, then to the power 1/4
    want = np.array([1.0, r, r]) / (1 + 2 * r)
    np.testing.assert_allclose(m.predict_proba(x)[0], want, rtol=1e-12)


@pytest.mark.parametrize(
    "cal, field",
    [
        ({"method": "temperature", "temperature": 0.0}, "calibration.temperature"),
        ({"method": "temperature", "temperature": -2.0}, "calibration.temperature"),
        ({"method": "temperature", "temperature": "hot"}, "calibration.temperature"),
        ({"method": "temperature", "temperature": [2.0]}, "calibration.temperature"),
        ({"method": "temperature"}, "calibration.temperature: missing"),
        ({"method": "temperature", "temperature": 2.0, "coef": [[1.0]]}, "calibration.coef"),
        ({"method": "isotonic", "temperature": 2.0}, "calibration.method"),
    ],
)
def test_bad_temperatures_name_the_field(cal, field, tmp_path):
    X, y, _ = data(3)
    m = export_sklearn(GaussianNB().fit(X, y))
    with pytest.raises(ModelError, match=field):
        m.with_extras(calibration=cal)
    # the same in a file
    ok = m.with_extras(calibration={"method": "temperature", "temperature": 2.0})
    doc = json.loads(ok.to_json())
    doc["model"]["calibration"] = cal
    doc["checksum"] = fnv1a64(compact(doc["model"]))
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc, indent=2))
    with pytest.raises(ModelFormatError, match=field):
        hexfeat.load_model(path)


def test_an_svm_refuses_a_temperature_of_its_decisions():
    X, y, _ = data(3)
    m = export_sklearn(paper_svm().fit(X, y))
    with pytest.raises(ModelError, match=r"calibration\.method"):
        m.with_extras(calibration={"method": "temperature", "temperature": 2.0})


def test_temperature_of_checks_shapes():
    with pytest.raises(ShapeError, match="y_idx"):
        temperature_of(np.full((4, 2), 0.5), [0, 1, 0])
    with pytest.raises(ShapeError, match="proba"):
        temperature_of(np.full(4, 0.5), [0, 1, 0, 1])
