"""The ``"svm_top_label"`` calibration of an SVM's vote, in the model file.

References built here from scikit-learn and NumPy alone: the out-of-run decisions (a
clone per ``GroupKFold`` fold, ``decision_function``), the votes, winner, runner-up,
margin and duel counted one row at a time from libsvm's rule, the votes' temperature
by ``scipy.optimize.minimize_scalar``, ``LogisticRegression`` of "the vote is right" on
``(margin, sign(duel) log1p(|duel|) [, sign(s) log1p(|s|)])``, and the probabilities in
NumPy (the winner's confidence, the others' votes softmax flattened below it). The
argmax must be scikit-learn's ``SVC.predict``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.errors import ConfigError, ModelError
from hexfeat.models.exported import export_sklearn, paper_svm
from hexfeat.models.extras import fit_calibration, svm_top_label_proba
from tests.models.test_calibration_top_label import novelty
from tests.models.test_calibration_votes import SVMS, softmax_t, votes
from tests.models.test_proba_novelty import data


def vote_rows(D, k):
    """winner, runner-up, margin, duel of each row, one row at a time."""
    V = votes(D, k)
    pair = {(i, j): p for p, (i, j) in enumerate((i, j) for i in range(k) for j in range(i + 1, k))}
    out = []
    for d, v in zip(D, V, strict=True):
        w = int(np.argmax(v))  # the first maximum
        r = max((c for c in range(k) if c != w), key=lambda c: (v[c], -c))
        if k == 2:
            duel = d[0] if w == 1 else -d[0]
        else:
            dp = d[pair[(min(w, r), max(w, r))]]
            duel = dp if w < r else -dp
        out.append((w, r, v[w] - v[r], duel))
    return V, np.array(out)


def tl(x):
    return np.sign(x) * np.log1p(np.abs(x))


def reference_proba(D, k, coef, b, t, s=None):
    V, F = vote_rows(D, k)
    w = F[:, 0].astype(int)
    z = coef[0] * F[:, 2] + coef[1] * tl(F[:, 3]) + b
    if s is not None:
        z = z + coef[2] * tl(s)
    c = np.clip(1 / (1 + np.exp(-z)), 1 / k + 1e-9, 1.0)
    P = np.zeros((len(D), k))
    u = 1 / (k - 1)
    for n in range(len(D)):
        o = [j for j in range(k) if j != w[n]]
        e = np.exp(V[n, o] / t - (V[n, o] / t).max())
        om = e / e.sum()
        rest = 1 - c[n]
        hat = (c[n] + rest * u) / 2
        lam = 1.0 if rest * om.max() <= hat else (hat - rest * u) / (rest * (om.max() - u))
        P[n, o] = rest * (lam * om + (1 - lam) * u)
        P[n, w[n]] = c[n]
    return P


def noisy(n_classes, seed):
    X, y, groups = data(n_classes, seed=seed)
    return (
        X + np.random.default_rng(seed + 1).normal(scale=1.5, size=X.shape) * X.std(axis=0),
        y,
        groups,
    )


@pytest.mark.parametrize("with_novelty", [False, True])
@pytest.mark.parametrize("svm", list(SVMS))
@pytest.mark.parametrize("n_classes", [2, 4])
def test_svm_top_label_equals_the_sklearn_reference(svm, n_classes, with_novelty, tmp_path):
    X, y, groups = noisy(n_classes, seed=11)
    make = SVMS[svm]
    method = "svm_top_label_novelty" if with_novelty else "svm_top_label"
    m = hexfeat.calibrate(make(), X, y, groups, method=method)
    cal = json.loads(m.to_json())["model"]["calibration"]
    assert cal["method"] == "svm_top_label" and len(cal["coef"]) == 2 + with_novelty
    classes, k = np.unique(y), n_classes
    idx = np.searchsorted(classes, y)
    D = np.empty((len(X), 1 if k == 2 else k * (k - 1) // 2))
    s = np.empty(len(X))
    for tr, te in GroupKFold(n_splits=5).split(X, y, groups):
        fold = clone(make()).fit(X[tr], y[tr])
        D[te] = np.asarray(fold.decision_function(X[te])).reshape(len(te), -1)
        s[te] = novelty(X[tr], y[tr], X[te])
    V, F = vote_rows(D, k)

    def nll(t):
        return float(-np.log(softmax_t(V, t)[np.arange(len(y)), idx]).mean())

    if k > 2:  # with two classes the rest is the other class whatever T
        ref_t = minimize_scalar(nll, bracket=(0.3, 1.0), method="brent").x
        np.testing.assert_allclose(cal["temperature"], ref_t, rtol=2e-3)
    feats = [F[:, 2], tl(F[:, 3])] + ([tl(s)] if with_novelty else [])
    right = (F[:, 0] == idx).astype(float)
    assert 0 < right.mean() < 1
    lr = LogisticRegression(max_iter=5000).fit(np.column_stack(feats), right)
    np.testing.assert_allclose(cal["coef"], lr.coef_[0], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(cal["intercept"], lr.intercept_[0], rtol=1e-6, atol=1e-8)

    full = clone(make()).fit(X, y)
    Dfull = np.asarray(full.decision_function(X)).reshape(len(X), -1)
    sfull = novelty(X, y, X) if with_novelty else None
    want = reference_proba(Dfull, k, lr.coef_[0], lr.intercept_[0], cal["temperature"], sfull)
    p = m.predict_proba(X)
    np.testing.assert_allclose(p, want, rtol=0, atol=1e-6)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-12)
    assert (classes[p.argmax(axis=1)] == full.predict(X)).all()  # the SVM's own label
    assert (m.predict(X) == full.predict(X)).all()
    m.save(tmp_path / "m.json")
    back = hexfeat.load_model(tmp_path / "m.json")
    assert back == m and np.array_equal(back.predict_proba(X), p)


@pytest.mark.parametrize("n_classes", [3, 5])
def test_any_coefficients_keep_the_vote_and_match_numpy(n_classes):
    """Random maps on a fitted SVM, low confidences among them: the NumPy formula to
    1e-12 and the argmax always the SVM's prediction (the flattening of the rest)."""
    X, y, _ = noisy(n_classes, seed=3)
    full = clone(SVMS["rbf"]()).fit(X, y)
    svm = export_sklearn(full)
    D = np.asarray(full.decision_function(X)).reshape(len(X), -1)
    rng = np.random.default_rng(0)
    for _ in range(6):
        coef = rng.normal(scale=2.0, size=2)
        b, t = rng.normal(scale=3.0), float(np.exp(rng.uniform(-3, 2)))
        cal = {"method": "svm_top_label", "coef": coef.tolist(), "intercept": b, "temperature": t}
        p = svm.with_extras(calibration=cal).predict_proba(X)
        np.testing.assert_allclose(p, reference_proba(D, n_classes, coef, b, t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(svm_top_label_proba(D, n_classes, cal), p, rtol=0, atol=1e-12)
        assert (np.unique(y)[p.argmax(axis=1)] == full.predict(X)).all()


def test_svm_top_label_errors_name_the_field():
    X, y, groups = data(3, seed=8)
    with pytest.raises(ConfigError, match="method: 'svm_top_label'"):
        fit_calibration(GaussianNB(), X, y, groups, method="svm_top_label")
    nb = export_sklearn(GaussianNB().fit(X, y))
    ok = {"method": "svm_top_label", "coef": [1.0, 0.5], "intercept": 0.0, "temperature": 1.0}
    with pytest.raises(ModelError, match=r"calibration\.method"):
        nb.with_extras(calibration=ok)
    svm = export_sklearn(paper_svm().fit(X, y))
    assert svm.with_extras(calibration=ok).predict_proba(X).shape == (len(X), 3)
    for bad, field in [
        ({**ok, "coef": [1.0, 0.5, 0.25]}, r"calibration\.coef"),  # no novelty score
        ({**ok, "coef": [1.0]}, r"calibration\.coef"),
        ({**ok, "intercept": "x"}, r"calibration\.intercept"),
        ({**ok, "temperature": 0.0}, r"calibration\.temperature"),
        ({k: v for k, v in ok.items() if k != "temperature"}, r"calibration\.temperature: missing"),
    ]:
        with pytest.raises(ModelError, match=field):
            svm.with_extras(calibration=bad)
