"""Nested leave-one-run-out of the naive Bayes + logistic regression pool
(hexfeat.evaluation.pooled): the choices against a scikit-learn reference
(cross_val_predict with GroupKFold), the outer model against PooledNaiveBayes, the
training pools, the filter's output and the errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import logsumexp
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold, LeaveOneGroupOut, cross_val_predict
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hexfeat import ConfigError, InputError, ShapeError
from hexfeat.evaluation.pooled import (
    POOL_C,
    POOL_VAR_SMOOTHING,
    POOL_WEIGHTS,
    fit_pool,
    nested_pool_by_run,
)
from hexfeat.models.pooled import PooledNaiveBayes


def runs_problem(n_runs_per_class=3, n_classes=3, per_run=8, f=4, seed=0):
    """Windows of runs: a class mean plus a per-run offset plus noise."""
    rng = np.random.default_rng(seed)
    centers = rng.normal(scale=3.0, size=(n_classes, f))
    X, y, g, order = [], [], [], []
    for c in range(n_classes):
        for r in range(n_runs_per_class):
            off = rng.normal(scale=0.3, size=f)
            X.append(centers[c] + off + rng.normal(size=(per_run, f)) * (0.5 + 0.2 * np.arange(f)))
            y += [f"t{c}"] * per_run
            g += [f"t{c}/{r}"] * per_run
            order += list(range(per_run))
    return np.vstack(X) * 5 + 2, np.array(y), np.array(g), np.array(order, dtype=float)


def reference_choice(X, y, g, k=5):
    """The choices of one outer fold by scikit-learn's cross_val_predict (GroupKFold)."""
    k = min(k, len(np.unique(g)))
    cv = list(GroupKFold(n_splits=k).split(X, y, g))

    def oof(est):
        return cross_val_predict(est, X, y, cv=cv, method="predict_log_proba")

    classes = np.unique(y)
    yi = np.searchsorted(classes, y)
    nb = [
        oof(make_pipeline(StandardScaler(), GaussianNB(var_smoothing=v)))
        for v in POOL_VAR_SMOOTHING
    ]
    lr = [
        oof(make_pipeline(StandardScaler(), LogisticRegression(C=c, max_iter=2000))) for c in POOL_C
    ]
    i = int(np.argmax([np.mean(p.argmax(1) == yi) for p in nb]))
    j = int(np.argmax([np.mean(p.argmax(1) == yi) for p in lr]))
    accs = [
        np.mean((nb[i] if w == 1 else w * nb[i] + (1 - w) * lr[j]).argmax(1) == yi)
        for w in POOL_WEIGHTS
    ]
    return POOL_VAR_SMOOTHING[i], POOL_C[j], POOL_WEIGHTS[int(np.argmax(accs))], max(accs)


def test_choices_and_outer_model_equal_the_references():
    X, y, g, order = runs_problem()
    r = nested_pool_by_run(X, y, g, order)
    assert set(r.chosen) == set(np.unique(g))
    for tr, te in LeaveOneGroupOut().split(X, y, g):
        run = g[te][0]
        vs, C, w, acc = reference_choice(X[tr], y[tr], g[tr])
        ch = r.chosen[run]
        assert (ch["var_smoothing"], ch["C"], ch["weight"]) == (vs, C, w), run
        assert ch["inner_accuracy"] == pytest.approx(acc)
        est = PooledNaiveBayes(weight=w, var_smoothing=vs, C=C).fit(X[tr], y[tr])
        np.testing.assert_allclose(r.proba[te], est.predict_proba(X[te]), atol=1e-12)
        # and the pool is the normalised log-linear mix of scikit-learn's members
        sc = StandardScaler().fit(X[tr])
        lp = w * GaussianNB(var_smoothing=vs).fit(sc.transform(X[tr]), y[tr]).predict_log_proba(
            sc.transform(X[te])
        )
        if w < 1:
            lr = LogisticRegression(C=C, max_iter=2000).fit(sc.transform(X[tr]), y[tr])
            lp = lp + (1 - w) * lr.predict_log_proba(sc.transform(X[te]))
        np.testing.assert_allclose(
            r.proba[te], np.exp(lp - logsumexp(lp, axis=1, keepdims=True)), atol=1e-9
        )
    np.testing.assert_array_equal(r.pred, r.classes[r.proba.argmax(axis=1)])
    np.testing.assert_allclose(r.proba_fused.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(r.pred_fused, r.classes[r.proba_fused.argmax(axis=1)])
    assert np.mean(r.pred == y) > 0.8  # the problem is easy: the pool learns it


def test_fit_pool_chooses_over_all_runs():
    X, y, g, order = runs_problem(seed=5)
    est, chosen = fit_pool(X, y, g, order)
    vs, C, w, acc = reference_choice(X, y, g)
    assert (chosen["var_smoothing"], chosen["C"], chosen["weight"]) == (vs, C, w)
    assert chosen["inner_accuracy"] == pytest.approx(acc)
    ref = PooledNaiveBayes(weight=w, var_smoothing=vs, C=C).fit(X, y)
    np.testing.assert_allclose(est.predict_proba(X), ref.predict_proba(X), atol=1e-12)
    with pytest.raises(InputError, match="2 or more runs"):
        fit_pool(X[g == "t0/0"], y[g == "t0/0"], g[g == "t0/0"], order[g == "t0/0"])


def test_training_pools_are_chosen_inside():
    X, y, g, order = runs_problem(seed=3)
    grids = {"var_smoothing": (1e-9,), "C": (0.1,)}
    default = nested_pool_by_run(X, y, g, order, **grids)
    same = nested_pool_by_run(
        X, y, g, order, train={"copy": (X.copy(), y.copy(), g.copy())}, **grids
    )
    np.testing.assert_array_equal(default.proba, same.proba)
    rng = np.random.default_rng(1)
    noise = (X, rng.permutation(y), g)  # labels shuffled: it cannot win the inner folds
    r = nested_pool_by_run(X, y, g, order, train={"shuffled": noise, "windows": (X, y, g)}, **grids)
    assert {c["pool"] for c in r.chosen.values()} == {"windows"}
    np.testing.assert_array_equal(r.proba, default.proba)


def test_errors():
    X, y, g, order = runs_problem()
    with pytest.raises(InputError, match="no window of the runs"):
        keep = g != "t0/0"
        nested_pool_by_run(X, y, g, order, train={"p": (X[keep], y[keep], g[keep])})
    with pytest.raises(ShapeError, match="features"):
        nested_pool_by_run(X, y, g, order, train={"p": (X[:, :2], y, g)})
    with pytest.raises(InputError, match="tuple"):
        nested_pool_by_run(X, y, g, order, train={"p": X})
    with pytest.raises(InputError, match="no training pool"):
        nested_pool_by_run(X, y, g, order, train={})
    with pytest.raises(ConfigError, match="weight"):
        nested_pool_by_run(X, y, g, order, weights=(0.5, 0.0))
    with pytest.raises(InputError, match="no candidate"):
        nested_pool_by_run(X, y, g, order, C=())
    with pytest.raises(ShapeError, match="order"):
        nested_pool_by_run(X, y, g, order[:-1])
    two = np.isin(g, ["t0/0", "t1/0"])
    with pytest.raises(InputError, match="3 or more runs"):
        nested_pool_by_run(X[two], y[two], g[two], order[two])
