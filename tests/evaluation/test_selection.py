"""hexfeat.evaluation.selection: the SVM-scored forward selection (precomputed kernels)
against refitting scikit-learn's scaler + RBF SVM, and the selection table with it."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.model_selection import StratifiedKFold, cross_val_predict
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from hexfeat.errors import InputError
from hexfeat.evaluation.selection import forward_selection, selection_table


def _data(n: int = 120, f: int = 8, seed: int = 3) -> tuple[np.ndarray, np.ndarray, list[str]]:
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 3, n)
    X = rng.normal(size=(n, f))
    X[:, 2] += 0.8 * y
    X[:, min(5, f - 1)] += 1.0 * (y == 1)
    X[:, 0] *= 5.0  # scales differ: the fold's scaler matters
    return X, y, [f"m{j % 2}.c{j}.mean" for j in range(f)]


def _paper_svm() -> object:
    return make_pipeline(StandardScaler(), SVC(kernel="rbf", C=1.0, gamma="auto"))


def test_svm_selection_equals_refitting_the_scaler_and_svm() -> None:
    X, y, names = _data()
    fast = forward_selection(X, y, names, estimator="svm", max_features=3, runs=2, folds=4)
    slow = forward_selection(X, y, names, estimator=_paper_svm(), max_features=3, runs=2, folds=4)
    assert fast.chosen == slow.chosen
    assert fast.scores == slow.scores
    # a step's score is scikit-learn's CV accuracy of the subset (scaler inside the folds)
    sub = fast.chosen[0]
    cv = StratifiedKFold(4, shuffle=True, random_state=0)
    want = np.mean(cross_val_predict(_paper_svm(), X[:, sub], y, cv=cv) == y)
    assert fast.scores[0][-1] == pytest.approx(float(want), abs=1e-12)


def test_svm_selection_in_parallel_and_with_a_full_shortlist_is_the_same() -> None:
    X, y, names = _data(n=90, f=6, seed=4)
    a = forward_selection(X, y, names, estimator="svm", max_features=3, runs=1, folds=3)
    b = forward_selection(
        X, y, names, estimator="svm", max_features=3, runs=1, folds=3, n_jobs=2, shortlist=6
    )
    assert (a.chosen, a.scores) == (b.chosen, b.scores)


def test_shortlist_scores_only_naive_bayes_best_candidates() -> None:
    X, y, names = _data(n=150, f=10, seed=5)
    r = forward_selection(
        X, y, names, estimator="svm", max_features=1, runs=1, folds=3, shortlist=1
    )
    nb = forward_selection(X, y, names, max_features=1, runs=1, folds=3)
    # with one candidate per step the SVM takes naive Bayes' choice
    assert r.chosen[0] == nb.chosen[0]


def test_selection_table_with_the_svm() -> None:
    X, y, names = _data(n=160, f=4, seed=6)
    gaits = np.where(np.arange(160) % 2 == 0, "walk", "bound")
    t = selection_table(
        X, y, gaits, names, estimator="svm", max_features=2, runs=1, folds=3, columns=["all"]
    )
    assert t.scorer == "SVM" and t.columns == ["all"]
    assert t.rows == ["pooled", "per-gait", "walk", "bound"]
    w = forward_selection(
        X[gaits == "walk"],
        y[gaits == "walk"],
        names,
        estimator=_paper_svm(),
        max_features=2,
        runs=1,
        folds=3,
    )
    assert t.nb["walk"]["all"] == w.scores[0][-1]
    assert "SVM after forward selection" in t.to_text()
    assert t.to_json()["modality_counts"]["walk"]["all"]
    with pytest.raises(InputError, match="rows, columns"):
        selection_table(X, y, gaits, names, columns=["nope"])


def test_bad_selection_arguments_are_refused() -> None:
    X, y, names = _data(n=60, f=3)
    with pytest.raises(InputError, match="shortlist"):
        forward_selection(X, y, names, estimator="svm", shortlist=0)
    with pytest.raises(InputError, match="n_jobs"):
        forward_selection(X, y, names, estimator="svm", n_jobs=0)
    with pytest.raises(InputError, match="estimator"):
        forward_selection(X, y, names, estimator="svc")
