"""hexfeat.evaluation.folds: the one cross-validation road, against scikit-learn."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import accuracy_score, f1_score
from sklearn.model_selection import (
    GroupKFold,
    LeaveOneGroupOut,
    RepeatedStratifiedKFold,
    StratifiedKFold,
    cross_val_predict,
    cross_val_score,
)
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hexfeat.errors import InputError
from hexfeat.evaluation.calibration import expected_calibration_error
from hexfeat.evaluation.folds import cross_validate_predictions, cv_splits


def _data(n: int = 90, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = np.array(["a", "b", "c"])[rng.integers(0, 3, n)]
    X = rng.normal(size=(n, 4)) * [1.0, 10.0, 0.1, 3.0]
    X[:, 0] += (y == "b") * 1.5
    X[:, 2] += (y == "c") * 0.2
    groups = np.array([f"run{i % 6}" for i in range(n)])
    return X, y, groups


def _same_splits(a: list, b: list) -> None:
    assert len(a) == len(b)
    for (tr1, te1), (tr2, te2) in zip(a, b, strict=True):
        np.testing.assert_array_equal(tr1, tr2)
        np.testing.assert_array_equal(te1, te2)


def test_splits_are_scikit_learns() -> None:
    X, y, g = _data()
    _same_splits(
        cv_splits(y, scheme="stratified", k=5, seed=3),
        list(StratifiedKFold(5, shuffle=True, random_state=3).split(X, y)),
    )
    _same_splits(
        cv_splits(y, scheme="stratified", k=4, repeats=3, seed=2),
        list(RepeatedStratifiedKFold(n_splits=4, n_repeats=3, random_state=2).split(X, y)),
    )
    _same_splits(cv_splits(y, scheme="logo", groups=g), list(LeaveOneGroupOut().split(X, y, g)))
    _same_splits(cv_splits(y, scheme="group", groups=g, k=3), list(GroupKFold(3).split(X, y, g)))


@pytest.mark.parametrize(
    ("scheme", "cv"),
    [
        ("logo", LeaveOneGroupOut()),
        ("group", GroupKFold(3)),
        ("stratified", StratifiedKFold(5, shuffle=True, random_state=0)),
    ],
)
def test_predictions_equal_cross_val_predict(scheme: str, cv: object) -> None:
    X, y, g = _data()
    est = make_pipeline(StandardScaler(), LogisticRegression(max_iter=500))
    res = cross_validate_predictions(
        est, X, y, scheme=scheme, groups=g, k=3 if scheme == "group" else 5, proba=True
    )
    gk = None if scheme == "stratified" else g
    want = cross_val_predict(est, X, y, groups=gk, cv=cv)
    np.testing.assert_array_equal(res.predictions(), want)
    pw = cross_val_predict(est, X, y, groups=gk, cv=cv, method="predict_proba")
    np.testing.assert_allclose(res.probabilities(), pw, rtol=1e-12, atol=1e-15)
    assert res.accuracy() == pytest.approx(accuracy_score(y, want), abs=1e-15)
    assert res.macro_f1() == pytest.approx(f1_score(y, want, average="macro"), abs=1e-12)
    assert res.confusion().accuracy == pytest.approx(accuracy_score(y, want), abs=1e-15)
    assert res.ece(n_bins=5) == expected_calibration_error(pw, y, np.unique(y), n_bins=5)


def test_mean_fold_accuracy_is_cross_val_score_with_repeats() -> None:
    X, y, _ = _data()
    est = make_pipeline(StandardScaler(), GaussianNB())
    cv = RepeatedStratifiedKFold(n_splits=5, n_repeats=3, random_state=7)
    want = cross_val_score(est, X, y, cv=cv)
    res = cross_validate_predictions(est, X, y, scheme="stratified", k=5, repeats=3, seed=7)
    np.testing.assert_array_equal(res.fold_accuracies(), want)
    assert res.mean_fold_accuracy() == float(np.mean(want))
    # each repeat tests every row once
    for r in range(3):
        assert res.predictions(r).shape == y.shape
    with pytest.raises(InputError, match="repeat"):
        res.predictions(3)


def test_scaler_is_fitted_on_the_training_folds_only() -> None:
    # one huge test row would shift a scaler fitted on all rows
    X, y, g = _data()
    X = X.copy()
    X[0] = 1e6
    est = make_pipeline(StandardScaler(), GaussianNB())
    res = cross_validate_predictions(est, X, y, scheme="logo", groups=g)
    np.testing.assert_array_equal(
        res.predictions(), cross_val_predict(est, X, y, groups=g, cv=LeaveOneGroupOut())
    )


def test_parallel_folds_give_the_same_predictions() -> None:
    X, y, g = _data()
    est = make_pipeline(StandardScaler(), GaussianNB())
    a = cross_validate_predictions(est, X, y, scheme="group", groups=g, k=3)
    b = cross_validate_predictions(est, X, y, scheme="group", groups=g, k=3, n_jobs=2)
    np.testing.assert_array_equal(a.predictions(), b.predictions())


def test_bad_input_is_refused() -> None:
    X, y, g = _data()
    est = GaussianNB()
    with pytest.raises(InputError, match="scheme"):
        cv_splits(y, scheme="kfold")
    with pytest.raises(InputError, match="groups"):
        cv_splits(y, scheme="logo")
    with pytest.raises(InputError, match="groups"):
        cv_splits(y, scheme="logo", groups=np.zeros(len(y)))
    with pytest.raises(InputError, match="k: 7 grouped folds"):
        cv_splits(y, scheme="group", groups=g, k=7)
    with pytest.raises(InputError, match="k: stratified"):
        cv_splits(y[:5], scheme="stratified", k=5)
    with pytest.raises(InputError, match="k"):
        cv_splits(y, scheme="stratified", k=1)
    with pytest.raises(InputError, match="X, y"):
        cross_validate_predictions(est, X[:10], y, scheme="logo", groups=g)
    res = cross_validate_predictions(est, X, y, scheme="logo", groups=g)
    with pytest.raises(InputError, match="proba"):
        res.probabilities()
