"""hexfeat.evaluation.study: the gait-conditioned classifier, forward selection, PCA, the table."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_score
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier
from sklearn.utils.estimator_checks import parametrize_with_checks

from hexfeat.errors import InputError, ModelError
from hexfeat.evaluation.study import (
    GaitConditionedClassifier,
    GaitModels,
    accuracy_table,
    export_estimator,
    forward_selection,
    modality_of,
    pca_components,
    selection_table,
    with_gait,
)

#: Checks the default (unknown_gait="error") cannot pass, and why: both predict on
#: rows whose gait code (a random float in the checks) never occurred in training.
EXPECTED_FAILED = {
    "check_classifiers_one_label": "predicts on gait codes never seen in training",
    "check_fit_idempotent": "predicts on gait codes never seen in training",
}


def _expected(est: Any) -> dict[str, str]:
    return EXPECTED_FAILED if est.unknown_gait == "error" else {}


@parametrize_with_checks(
    [GaitConditionedClassifier(unknown_gait="pooled"), GaitConditionedClassifier()],
    expected_failed_checks=_expected,
)
def test_sklearn_estimator_checks(estimator: Any, check: Any) -> None:
    check(estimator)


def _flipped(n: int = 240, seed: int = 0) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Two gaits whose class depends on feature 0 with opposite signs: one classifier
    for both cannot do better than chance; one per gait is nearly perfect."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    gaits = ["walk" if i % 2 else "bound" for i in range(n)]
    sign = np.where(np.array(gaits) == "walk", 1.0, -1.0)
    y = np.where(sign * X[:, 0] > 0, "rubber", "foil")
    return X, y, gaits


def test_routes_each_sample_to_its_gait_clone() -> None:
    X, y, gaits = _flipped()
    Xg, codes = with_gait(X, gaits)
    assert codes == ["bound", "walk"]
    np.testing.assert_array_equal(Xg[:, :3], X)
    np.testing.assert_array_equal(Xg[:, 3], [codes.index(g) for g in gaits])
    clf = GaitConditionedClassifier(SVC(kernel="linear")).fit(Xg, y)
    # reference: one SVC fitted by hand on each gait's rows
    pred = clf.predict(Xg)
    for name in codes:
        m = np.array(gaits) == name
        ref = SVC(kernel="linear").fit(X[m], y[m])
        np.testing.assert_array_equal(pred[m], ref.predict(X[m]))
    assert clf.score(Xg, y) > 0.95
    pooled = SVC(kernel="linear").fit(X, y)
    assert pooled.score(X, y) < 0.75


def test_is_a_regular_estimator() -> None:
    X, y, gaits = _flipped()
    Xg, _ = with_gait(X, gaits)
    s = cross_val_score(GaitConditionedClassifier(), Xg, y, cv=5)
    assert s.mean() > 0.9
    gs = GridSearchCV(
        GaitConditionedClassifier(SVC(kernel="linear")), {"estimator__C": [0.01, 1.0]}, cv=3
    ).fit(Xg, y)
    assert gs.best_params_["estimator__C"] in (0.01, 1.0)
    pipe = make_pipeline(StandardScaler(), GaitConditionedClassifier(GaussianNB()))
    # the scaler also scales the gait column, but the codes stay distinct
    assert pipe.fit(Xg, y).score(Xg, y) > 0.9
    p = GaitConditionedClassifier(GaussianNB()).fit(Xg, y).predict_proba(Xg)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)


def test_gait_column_anywhere_and_errors() -> None:
    X, y, gaits = _flipped()
    Xg, _ = with_gait(X, gaits)
    first = np.hstack([Xg[:, 3:], Xg[:, :3]])
    a = GaitConditionedClassifier(SVC(kernel="linear"), gait_column=0).fit(first, y)
    b = GaitConditionedClassifier(SVC(kernel="linear")).fit(Xg, y)
    np.testing.assert_array_equal(a.predict(first), b.predict(Xg))
    bad = Xg.copy()
    bad[5, 3] = 7.0
    with pytest.raises(InputError, match=r"X\[5, -1\]: gait code 7.0"):
        b.predict(bad)
    with pytest.raises(InputError, match="gait_column"):
        GaitConditionedClassifier(gait_column=9).fit(Xg, y)
    with pytest.raises(InputError, match="unknown_gait"):
        GaitConditionedClassifier(unknown_gait="guess").fit(Xg, y)
    before = Xg.copy()
    b.predict(Xg)
    np.testing.assert_array_equal(Xg, before)  # nothing the user passed is modified


def test_exports_to_rust_and_round_trips(tmp_path: Path) -> None:
    X, y, gaits = _flipped()
    Xg, _ = with_gait(X, gaits)
    est = make_pipeline(StandardScaler(), SVC(kernel="linear"))
    clf = GaitConditionedClassifier(est).fit(Xg, y)
    models = clf.to_rust(["a", "b", "c"])
    assert set(models.models) == {0.0, 1.0}
    np.testing.assert_array_equal(models.predict(Xg), clf.predict(Xg))
    models.save(tmp_path / "gaits.json")
    back = GaitModels.load(tmp_path / "gaits.json")
    np.testing.assert_array_equal(back.predict(Xg), clf.predict(Xg))
    assert back.models[0.0].feature_names == ["a", "b", "c"]
    with pytest.raises(ModelError, match="DecisionTreeClassifier"):
        export_estimator(DecisionTreeClassifier().fit(X, y))


def _informative(n: int = 300, seed: int = 1) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Feature 7 tells class 0 from classes 1 and 2, feature 13 tells 1 from 2: both
    are needed, the rest is noise."""
    rng = np.random.default_rng(seed)
    y = np.repeat([0, 1, 2], n // 3)
    X = rng.normal(size=(n, 20))
    X[:, 7] += 5.0 * (y == 0)
    X[:, 13] += 4.0 * (y == 2)
    names = [f"{'knee' if j in (7, 13) else 'acc'}.c{j}.mean" for j in range(20)]
    return X, y, names


def test_forward_selection_finds_the_informative_features() -> None:
    X, y, names = _informative()
    res = forward_selection(X, y, names, runs=3, folds=5, seed=0)
    for run, scores in zip(res.chosen, res.scores, strict=True):
        assert sorted(run[:2]) == [7, 13]
        assert len(run) < 10  # stopped when the accuracy stopped improving
        assert all(b > a for a, b in itertools.pairwise(scores))
    assert res.feature_counts()["knee.c7.mean"] == 3
    assert res.modality_counts()["knee"] == 6
    assert res.to_json()["chosen"][0][0] in ("knee.c7.mean", "knee.c13.mean")


def test_fast_naive_bayes_selection_equals_refitting_gaussiannb() -> None:
    X, y, names = _informative(n=90, seed=3)
    X = X[:, :14]
    names = names[:14]
    fast = forward_selection(X, y, names, runs=2, folds=3, seed=4, max_features=4)
    slow = forward_selection(
        X, y, names, runs=2, folds=3, seed=4, max_features=4, estimator=GaussianNB()
    )
    assert fast.chosen == slow.chosen
    np.testing.assert_allclose(fast.scores[0], slow.scores[0])
    # the slow path's score is scikit-learn's cross-validated accuracy of the subset
    Xs = (X - X.mean(axis=0)) / X.std(axis=0)
    cv = StratifiedKFold(3, shuffle=True, random_state=4)
    ref = cross_val_score(GaussianNB(), Xs[:, slow.chosen[0]], y, cv=cv)
    assert slow.scores[0][-1] == pytest.approx(float(ref.mean()), abs=0.02)


def test_pca_components_against_numpy_svd() -> None:
    rng = np.random.default_rng(2)
    z = rng.normal(size=(200, 3))
    X = z @ rng.normal(size=(3, 12)) + 0.05 * rng.normal(size=(200, 12))
    Xs = (X - X.mean(axis=0)) / X.std(axis=0)
    s = np.linalg.svd(Xs, compute_uv=False) ** 2
    want = int(np.argmax(np.cumsum(s) / s.sum() >= 0.9)) + 1
    assert pca_components(X) == want <= 3
    with pytest.raises(InputError, match="share"):
        pca_components(X, 1.5)


def test_accuracy_table_on_small_data() -> None:
    X, y, gaits = _flipped(n=240)
    rng = np.random.default_rng(5)
    X = np.hstack([X[:, :1], rng.normal(size=(X.shape[0], 2))])  # a: informative, b: noise
    names = ["a.x.mean", "b.x.mean", "b.y.mean"]
    t = accuracy_table(X, y, gaits, names, runs=2, folds=3, seed=0)
    assert t.rows == ["pooled", "per-gait", "bound", "walk"]
    assert t.columns == ["all", "a", "b"]
    assert t.n_samples == {"pooled": 240, "per-gait": 240, "bound": 120, "walk": 120}
    # one classifier per gait beats one for both, and modality a carries the information
    assert t.svm["per-gait"]["a"] > t.svm["pooled"]["a"] + 0.2
    assert t.svm["walk"]["a"] > 0.9 and t.nb["bound"]["a"] > 0.9
    assert t.svm["walk"]["b"] < 0.75
    # the single-gait cell is the plain CV accuracy of the paper's SVM on that gait
    m = np.array(gaits) == "walk"
    from sklearn.model_selection import RepeatedStratifiedKFold

    cv = RepeatedStratifiedKFold(n_splits=3, n_repeats=2, random_state=0)
    svm = make_pipeline(StandardScaler(), SVC(C=1.0, gamma=1.0 / 1))
    ref = cross_val_score(svm, X[m][:, :1], y[m], cv=cv).mean()
    assert t.svm["walk"]["a"] == pytest.approx(ref)
    text = t.to_text()
    assert "per-gait" in text and "(" in text
    assert t.to_json()["svm"]["walk"]["a"] == t.svm["walk"]["a"]


def test_modality_of() -> None:
    assert modality_of("knee.FL.kurtosis") == "knee"
    est = GaitConditionedClassifier(GaussianNB())
    assert clone(est).get_params()["estimator"].__class__ is GaussianNB


def test_study_command_usage_and_missing_mujoco(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import sys

    from hexfeat.cli import main

    assert main(["study", "--runs", "0"]) == 2
    assert "--runs" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "mujoco", None)
    assert main(["study", "--cache", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hexfeat study: ")
    assert 'pip install "hexfeat[sim]"' in err[0]
    assert not any(tmp_path.iterdir())


def test_study_features_of_a_small_dataset(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    from hexfeat.cli.study import features
    from hexfeat.features.period import period_features
    from hexfeat.sim.puppy import read_puppy_dataset, simulate_puppy_dataset

    simulate_puppy_dataset(tmp_path, 1, seed=3, seconds=6.0, grounds=["foil", "rubber"], workers=1)
    X, names, grounds, gaits = features(tmp_path)
    # 3 epochs of 2 s per run, the second period of each kept
    assert X.shape == (6, 18 * 19) and grounds == ["foil"] * 3 + ["rubber"] * 3
    assert names[0] == "hip.FL.min" and names[-1] == "gyro.z.peak3_amp"
    rec = read_puppy_dataset(tmp_path)[0]
    assert gaits[:3] == rec.label_values
    # row 0 is the 19 features of every channel over samples 50..99 (t = 1 s to 2 s)
    x = np.column_stack([s.data[50:100] for s in rec.sensors])
    np.testing.assert_allclose(X[0], period_features(x, 50.0), rtol=1e-12)


def test_selection_table_is_the_papers_protocol_on_small_data() -> None:
    X, y, gaits = _flipped(n=240)
    rng = np.random.default_rng(5)
    X = np.hstack([X[:, :1], rng.normal(size=(X.shape[0], 2))])  # a: informative, b: noise
    names = ["a.x.mean", "b.x.mean", "b.y.mean"]
    t = selection_table(X, y, gaits, names, max_features=2, runs=2, folds=3, seed=0)
    assert t.rows == ["pooled", "per-gait", "bound", "walk"]
    assert t.columns == ["all", "a", "b"]
    assert t.n_samples == {"pooled": 240, "per-gait": 240, "bound": 120, "walk": 120}
    # per gait the selection finds a and beats the pooled classifier
    assert t.nb["per-gait"]["a"] > t.nb["pooled"]["a"] + 0.2
    assert t.n_features["walk"]["a"] == 1.0 and 1.0 <= t.n_features["walk"]["all"] <= 2.0
    # the per-gait row is the gait rows weighted by their samples
    assert t.nb["per-gait"]["all"] == pytest.approx(
        (t.nb["bound"]["all"] + t.nb["walk"]["all"]) / 2
    )
    # a one-feature cell is scikit-learn's CV accuracy of the scaler + GaussianNB fitted
    # inside each fold, averaged over the runs' shuffles
    m = np.array(gaits) == "walk"
    ref = np.mean(
        [
            cross_val_score(
                make_pipeline(StandardScaler(), GaussianNB()),
                X[m][:, [0]],
                y[m],
                cv=StratifiedKFold(3, shuffle=True, random_state=r),
            ).mean()
            for r in range(2)
        ]
    )
    assert t.nb["walk"]["a"] == pytest.approx(float(ref), abs=1e-9)
    assert "forward selection of <= 2" in t.to_text() and t.to_json()["max_features"] == 2
    with pytest.raises(InputError, match="gaits"):
        selection_table(X, y, gaits[:-1], names)
