"""KernelOvoSvm against scikit-learn's SVC: predict exactly, decision_function to 1e-9
relative (one-vs-one layout and sign, two-class case), labels, scalers, kernels, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import KernelOvoSvm
from hexfeat.models.exported import paper_svm

RTOL = 1e-9


def problem(n_classes: int, n: int = 120, f: int = 6, seed: int = 0, labels=None):
    rng = np.random.default_rng(seed)
    y_idx = rng.integers(0, n_classes, size=n)
    y_idx[:n_classes] = np.arange(n_classes)
    centers = rng.normal(scale=2.0, size=(n_classes, f))
    X = centers[y_idx] + rng.normal(size=(n, f)) * (1.0 + np.arange(f))
    X = X * 10.0 + 3.0  # features not z-scored: the scaler matters
    names = labels if labels is not None else [f"c{i}" for i in range(n_classes)]
    y = np.asarray(names)[y_idx]
    return X, y


def assert_equal_to_sklearn(model: KernelOvoSvm, est, X):
    np.testing.assert_array_equal(model.predict(X), est.predict(X))
    ref = est.decision_function(X)
    got = model.decision_function(X)
    assert got.shape == ref.shape
    scale = np.maximum(1.0, np.abs(ref))
    err = np.max(np.abs(got - ref) / scale)
    assert err <= RTOL, err


@pytest.mark.parametrize("n_classes", [2, 3, 5])
@pytest.mark.parametrize("int_labels", [False, True])
@pytest.mark.parametrize("scaled", ["pipeline", "scaler", "none"])
def test_rbf_equals_sklearn(n_classes, int_labels, scaled):
    labels = [3 * i - 4 for i in range(n_classes)] if int_labels else None
    X, y = problem(n_classes, labels=labels, seed=n_classes)
    Xt, _ = problem(n_classes, n=300, labels=labels, seed=100 + n_classes)
    if scaled == "pipeline":
        est = make_pipeline(StandardScaler(), SVC(decision_function_shape="ovo")).fit(X, y)
        model = KernelOvoSvm.from_sklearn(est)
    elif scaled == "scaler":
        sc = StandardScaler().fit(X)
        svc = SVC(decision_function_shape="ovo").fit(sc.transform(X), y)
        est = make_pipeline(sc, svc)
        model = KernelOvoSvm.from_sklearn(svc, scaler=sc)
    else:
        est = SVC(gamma=1e-3, decision_function_shape="ovo").fit(X, y)
        model = KernelOvoSvm.from_sklearn(est)
    assert model.classes_.tolist() == est.classes_.tolist()
    assert model.n_features_in_ == X.shape[1]
    assert_equal_to_sklearn(model, est, Xt)
    # one vector: the fast path gives the same
    for row in Xt[:5]:
        assert model.predict(row)[0] == est.predict(row[None])[0]


@pytest.mark.parametrize(
    "svc",
    [
        SVC(kernel="linear", C=0.5, decision_function_shape="ovo"),
        SVC(kernel="poly", degree=3, gamma=0.1, coef0=1.0, decision_function_shape="ovo"),
        SVC(kernel="poly", degree=2, gamma="scale", decision_function_shape="ovo"),
        SVC(kernel="sigmoid", gamma=0.01, coef0=-0.5, decision_function_shape="ovo"),
        SVC(kernel="rbf", gamma="scale", C=10.0, decision_function_shape="ovo"),
    ],
    ids=lambda s: f"{s.kernel}",
)
def test_other_kernels_equal_sklearn(svc):
    X, y = problem(4, seed=7)
    Xt, _ = problem(4, n=200, seed=8)
    est = make_pipeline(StandardScaler(), svc).fit(X, y)
    assert_equal_to_sklearn(KernelOvoSvm.from_sklearn(est), est, Xt)


def test_paper_svm_gamma_is_one_over_n_features():
    X, y = problem(3, f=9)
    est = paper_svm().fit(X, y)
    model = KernelOvoSvm.from_sklearn(est)
    assert model.gamma == 1.0 / 9  # scikit-learn's gamma="auto" is 1 / n_features
    assert model.kernel == "rbf"
    est.set_params(svc__decision_function_shape="ovo")
    assert_equal_to_sklearn(model, est, X)


def test_two_class_sign_and_shape():
    X, y = problem(2, seed=3, labels=["rock", "sand"])
    est = SVC(gamma=1e-3).fit(X, y)
    model = KernelOvoSvm.from_sklearn(est)
    d = model.decision_function(X)
    assert d.shape == (len(X),)
    np.testing.assert_array_equal(np.where(d >= 0, "sand", "rock"), model.predict(X))
    assert_equal_to_sklearn(model, est, X)


def test_ovr_shape_is_refused_only_with_break_ties():
    X, y = problem(3)
    with pytest.raises(hexfeat.ModelError, match="break_ties"):
        KernelOvoSvm.from_sklearn(SVC(break_ties=True).fit(X, y))
    # the default ovr shape only reshapes scores: the one-vs-one vote is the same
    est = SVC(gamma=1e-3).fit(X, y)
    np.testing.assert_array_equal(KernelOvoSvm.from_sklearn(est).predict(X), est.predict(X))


def test_file_round_trip_is_bit_exact(tmp_path):
    X, y = problem(4, seed=11)
    est = make_pipeline(StandardScaler(), SVC(gamma=0.37)).fit(X, y)
    model = KernelOvoSvm.from_sklearn(est, metadata={"robot": "phantomx"})
    path = tmp_path / "k.json"
    model.save(path)
    back = KernelOvoSvm.load(path)
    assert back == model
    assert back.to_json() == model.to_json()
    assert back.metadata["robot"] == "phantomx"
    np.testing.assert_array_equal(back.decision_function(X), model.decision_function(X))
    np.testing.assert_array_equal(back.support_vectors_, est[-1].support_vectors_)
    np.testing.assert_array_equal(back.dual_coef_, est[-1].dual_coef_)
    assert KernelOvoSvm.from_json(model.to_json()) == model


def test_bad_estimators_and_inputs_are_clear_errors():
    X, y = problem(3)
    with pytest.raises(hexfeat.ModelError, match="not fitted"):
        KernelOvoSvm.from_sklearn(SVC())
    with pytest.raises(hexfeat.ModelError, match="precomputed"):
        KernelOvoSvm.from_sklearn(SVC(kernel="precomputed").fit(X @ X.T, y))
    with pytest.raises(hexfeat.ModelError, match=r"expected a fitted sklearn\.svm\.SVC"):
        KernelOvoSvm.from_sklearn(StandardScaler().fit(X))
    est = SVC().fit(X, y)
    with pytest.raises(hexfeat.ModelError, match="scaler: fitted on 2 features"):
        KernelOvoSvm.from_sklearn(est, scaler=StandardScaler().fit(X[:, :2]))
    with pytest.raises(hexfeat.ModelError, match="Pipeline that holds its own scaler"):
        KernelOvoSvm.from_sklearn(make_pipeline(StandardScaler(), SVC()).fit(X, y), scaler=1)
    model = KernelOvoSvm.from_sklearn(est)
    with pytest.raises(hexfeat.ModelError, match="expects 6 features per row, got 5"):
        model.predict(X[:, :5])
    with pytest.raises(hexfeat.ModelError, match="6 features"):
        model.predict(X[0, :5])
    bad = X.copy()
    bad[2, 1] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match="X"):
        model.predict(bad)
    with pytest.raises(hexfeat.ShapeError, match="X"):
        model.decision_function("abc")
    before = X.copy()
    model.predict(X)
    np.testing.assert_array_equal(X, before)  # the caller's array is untouched


def test_non_finite_models_are_refused_naming_the_field():
    sv = np.array([[0.0, 1.0], [1.0, np.nan]])
    with pytest.raises(hexfeat.ModelError, match="support_vectors: non-finite"):
        hexfeat._native.KernelOvoSvm(
            ["a", "b"], "rbf", sv, [1, 1], np.array([[1.0, -1.0]]), np.zeros(1), gamma=0.5
        )
    with pytest.raises(hexfeat.ModelError, match="kernel: expected"):
        hexfeat._native.KernelOvoSvm(
            ["a", "b"], "cubic", np.zeros((2, 2)), [1, 1], np.ones((1, 2)), np.zeros(1)
        )
    with pytest.raises(hexfeat.ModelError, match="n_support"):
        hexfeat._native.KernelOvoSvm(
            ["a", "b"], "rbf", np.zeros((2, 2)), [2, 1], np.ones((1, 2)), np.zeros(1)
        )


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n_classes=st.integers(2, 5),
    f=st.integers(1, 8),
    seed=st.integers(0, 2**31 - 1),
    gamma=st.floats(1e-3, 2.0),
    c=st.floats(0.05, 20.0),
)
def test_random_problems_equal_sklearn(n_classes, f, seed, gamma, c):
    X, y = problem(n_classes, n=60, f=f, seed=seed)
    Xt, _ = problem(n_classes, n=80, f=f, seed=seed + 1)
    est = make_pipeline(StandardScaler(), SVC(gamma=gamma, C=c, decision_function_shape="ovo")).fit(
        X, y
    )
    assert_equal_to_sklearn(KernelOvoSvm.from_sklearn(est), est, Xt)
