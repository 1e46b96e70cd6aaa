"""The model file's calibration by nested leave-one-run-out, against a reference built
here from scikit-learn and SciPy alone: per outer run, the inner out-of-run
probabilities of ``GaussianNB`` clones (``GroupKFold``), the temperature minimising
their log-loss (``minimize_scalar``, Brent's method over ``T``), and
``softmax(log q / T)`` in NumPy of the outer model's probabilities."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from sklearn.base import clone
from sklearn.model_selection import GroupKFold, LeaveOneGroupOut
from sklearn.naive_bayes import GaussianNB

from hexfeat.errors import InputError
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.evaluation.calibration import expected_calibration_error
from hexfeat.evaluation.file_calibration import (
    file_calibration_by_run,
    shipped_calibration_report,
)

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def tempered(Q, t):
    L = np.log(np.maximum(Q, 1e-300)) / t
    E = np.exp(L - L.max(axis=1, keepdims=True))
    return E / E.sum(axis=1, keepdims=True)


def data(seed=0):
    rng = np.random.default_rng(seed)
    groups = np.repeat(np.arange(9), 20)
    y = np.array(list("abc"))[groups % 3]
    shift = rng.normal(scale=0.7, size=(9, 4))[groups]  # runs differ: over-confident NB
    X = rng.normal(size=(len(y), 4)) + shift + (groups % 3)[:, None] * 1.0
    return X, y, groups


def reference(X, y, groups, k):
    classes = np.unique(y)
    P = np.zeros((len(y), len(classes)))
    for tr, te in LeaveOneGroupOut().split(X, y, groups):
        Xt, yt, gt = X[tr], y[tr], groups[tr]
        Q = np.zeros((len(tr), len(classes)))
        for a, b in GroupKFold(n_splits=k).split(Xt, yt, gt):
            Q[b] = clone(GaussianNB()).fit(Xt[a], yt[a]).predict_proba(Xt[b])
        idx = np.searchsorted(classes, yt)

        def nll(t, Q=Q, idx=idx):
            return -np.log(tempered(Q, t)[np.arange(len(idx)), idx]).mean()

        t = minimize_scalar(nll, bracket=(0.5, 2.0), method="brent").x
        P[te] = tempered(GaussianNB().fit(Xt, yt).predict_proba(X[te]), t)
    return P


@pytest.mark.parametrize("k", [4, 8])
def test_nested_file_calibration_equals_the_sklearn_scipy_reference(k):
    X, y, groups = data()
    r = file_calibration_by_run(GaussianNB(), X, y, groups, method="temperature", n_splits=k)
    ref = reference(X, y, groups, k)
    np.testing.assert_allclose(r.calibrated, ref, rtol=0, atol=1e-5)
    assert r.raw is not None
    classes = np.unique(y)
    assert r.rows["calibrated"].ece == expected_calibration_error(r.calibrated, y, classes)
    assert r.rows["raw"].ece == expected_calibration_error(r.raw, y, classes)
    assert r.rows["calibrated"].accuracy == r.rows["raw"].accuracy  # the argmax stays
    assert set(r.maps) == {str(g) for g in np.unique(groups)}
    assert all(m["method"] == "temperature" for m in r.maps.values())


def test_raw_is_the_outer_models_own_probabilities():
    X, y, groups = data(1)
    r = file_calibration_by_run(GaussianNB(), X, y, groups, n_splits=4)
    assert r.raw is not None
    for tr, te in LeaveOneGroupOut().split(X, y, groups):
        want = GaussianNB().fit(X[tr], y[tr]).predict_proba(X[te])
        np.testing.assert_allclose(r.raw[te], want, rtol=0, atol=1e-12)


def test_refusals():
    X, y, groups = data()
    with pytest.raises(InputError, match="groups"):
        file_calibration_by_run(GaussianNB(), X[:40], y[:40], groups[:40])
    with pytest.raises(Exception, match="y, groups"):
        file_calibration_by_run(GaussianNB(), X, y[:-1], groups)


def test_the_shipped_model_carries_its_temperature_on_mini():
    ws = borealtc_windows(read_borealtc(MINI))
    m = export_shipped_model(ws)
    plain = export_shipped_model(ws, calibrated=False)
    assert m.has_calibration and not plain.has_calibration
    assert (m.predict(ws.X) == plain.predict(ws.X)).all()
    assert not np.array_equal(m.predict_proba(ws.X), plain.predict_proba(ws.X))
    # two runs per terrain: an outer fold leaves one, so no nested figure
    assert shipped_calibration_report(ws) is None
