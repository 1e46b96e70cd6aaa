"""Gradient-boosted trees in Rust against scikit-learn's ``HistGradientBoostingClassifier``.

References: scikit-learn's own ``predict``, ``decision_function`` and ``predict_proba``
(raw values to 1e-12, probabilities to 1e-12, labels exactly) on small data with
missing values (NaN through each split's missing side, and splits of the missing values
from the rest, whose thresholds are infinite), two and several classes, integer and
string labels, with and without a ``StandardScaler``, and on BorealTC-mini's transfer
features; model files round-trip and hostile tree fields are refused naming the field.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

import hexfeat
from hexfeat.errors import ModelError, ModelFormatError
from hexfeat.models.exported import export_sklearn, model_from_json
from tests.models.test_model_file import compact, fnv1a64


def data(n_classes: int, seed: int = 0, missing: bool = True):
    rng = np.random.default_rng(seed)
    n = 400
    y = np.array(list("abcdefg"[:n_classes]))[rng.integers(0, n_classes, n)]
    X = rng.normal(size=(n, 6)) * np.array([1, 5, 0.1, 2, 1, 30.0])
    X += np.searchsorted(np.unique(y), y)[:, None] * np.array([1, 2, 0, 0.5, 0, 9])
    if missing:
        X[rng.random(n) < 0.15, 1] = np.nan
        # feature 4 is missing exactly for class 0: a split of the NaNs from the rest
        X[y == "a", 4] = np.nan
    return X, y


def check_equal(m, est, X):
    np.testing.assert_allclose(
        m.decision_function(X), est.decision_function(X), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(m.predict_proba(X), est.predict_proba(X), rtol=0, atol=1e-12)
    assert (m.predict(X) == est.predict(X)).all()


@pytest.mark.parametrize("n_classes", [2, 3, 5])
@pytest.mark.parametrize("scaled", [False, True])
def test_equals_sklearn_with_missing_values(n_classes, scaled, tmp_path):
    X, y = data(n_classes)
    hgb = HistGradientBoostingClassifier(max_iter=30, max_leaf_nodes=7, random_state=0)
    est = make_pipeline(StandardScaler(), hgb) if scaled else hgb
    est.fit(X, y)
    m = export_sklearn(est)
    assert isinstance(m, hexfeat.GradientBoostedTrees)
    assert m.n_iter_ == hgb.n_iter_ and m.n_trees_per_iteration_ == hgb.n_trees_per_iteration_
    thresholds = [p.nodes["num_threshold"] for it in hgb._predictors for p in it]
    if not scaled:  # the NaN-only split is there (an infinite threshold)
        assert any(np.isinf(t).any() for t in thresholds)
    Xt, _ = data(n_classes, seed=1)
    Xt[:5] = np.nan  # rows all missing
    if not scaled:  # StandardScaler refuses infinities; the trees take them
        Xt[5, 0] = np.inf
        Xt[6, 3] = -np.inf
    check_equal(m, est, Xt)
    assert m.predict(Xt[0]).tolist() == est.predict(Xt[:1]).tolist()
    m.save(tmp_path / "hgb.json")
    back = hexfeat.load_model(tmp_path / "hgb.json")
    assert isinstance(back, hexfeat.GradientBoostedTrees) and back == m
    check_equal(back, est, Xt)
    assert json.loads(m.to_json())["format"] == "hexfeat-gradient-boosting"


def test_integer_labels_and_ties_at_thresholds():
    X, y = data(3, missing=False)
    yi = np.searchsorted(np.unique(y), y) * 10 - 5
    est = HistGradientBoostingClassifier(max_iter=10, random_state=0).fit(X, yi)
    m = hexfeat.GradientBoostedTrees.from_sklearn(est)
    thr = np.concatenate([p.nodes["num_threshold"] for it in est._predictors for p in it])
    feat = np.concatenate([p.nodes["feature_idx"] for it in est._predictors for p in it])
    # rows sitting exactly on thresholds go left (x <= t), as scikit-learn
    Xt = np.repeat(X[:1], len(thr), axis=0)
    Xt[np.arange(len(thr)), feat] = thr
    check_equal(m, est, np.vstack([X, Xt[np.isfinite(thr)]]))
    assert m.classes_.tolist() == [-5, 5, 15]


def test_borealtc_mini_transfer_features():
    from hexfeat.evaluation.borealtc import borealtc_windows, transfer_feature_set

    runs = hexfeat.read_borealtc("tests/data/borealtc-mini")
    w = borealtc_windows(runs, transfer_feature_set())
    est = HistGradientBoostingClassifier(max_iter=40, learning_rate=0.1, random_state=0)
    est.fit(w.X, w.y)
    m = hexfeat.GradientBoostedTrees.from_sklearn(
        est,
        feature_set=hexfeat.FeatureSet.from_dict(w.feature_set),
        metadata={"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)},
    )
    check_equal(m, est, w.X)
    assert m.feature_names == list(w.names)
    # the multi-channel stream runs the trees as offline, window by window
    from hexfeat.features.channels import cut_windows

    rec = runs[0].recording
    stream = hexfeat.StreamingClassifier(m, sensors={s.name: list(s.channels) for s in rec.sensors})
    msgs = [
        (float(s.t[min(i + 50, s.t.size) - 1]), s.name, s.t[i : i + 50], s.data[i : i + 50])
        for s in rec.sensors
        for i in range(0, s.t.size, 50)
    ]
    res = []
    for _, name, t, d in sorted(msgs, key=lambda msg: msg[0]):
        res += stream.push(name, t, d)
    got = [r for r in res + stream.finish() if not r.skipped]
    Xr = m.features(cut_windows(rec, w.window_s, w.hop_s, m.feature_set.rate_hz))
    assert len(got) == len(Xr) > 3
    assert [r.label for r in got] == est.predict(Xr).tolist()
    np.testing.assert_allclose([r.proba for r in got], est.predict_proba(Xr), rtol=0, atol=1e-12)
    cal = hexfeat.calibrate(
        HistGradientBoostingClassifier(max_iter=3, random_state=0), w.X, w.y, w.groups
    )
    p = cal.predict_proba(w.X)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-12)


def test_refusals_name_the_argument():
    X, y = data(2, missing=False)
    with pytest.raises(ModelError, match="hgb: the HistGradientBoostingClassifier is not fitted"):
        hexfeat.GradientBoostedTrees.from_sklearn(HistGradientBoostingClassifier())
    with pytest.raises(ModelError, match=r"hgb: expected a fitted sklearn\.ensemble"):
        hexfeat.GradientBoostedTrees.from_sklearn(StandardScaler().fit(X))
    Xc = X.copy()
    Xc[:, 0] = np.arange(len(X)) % 3
    est = HistGradientBoostingClassifier(max_iter=5, categorical_features=[0]).fit(Xc, y)
    with pytest.raises(ModelError, match="categorical"):
        export_sklearn(est)
    m = export_sklearn(HistGradientBoostingClassifier(max_iter=5).fit(X, y))
    with pytest.raises(ModelError, match="X: the model expects 6 features"):
        m.predict(X[:, :3])


def test_hostile_tree_fields_are_refused_naming_the_field():
    X, y = data(3)
    m = export_sklearn(HistGradientBoostingClassifier(max_iter=4, random_state=0).fit(X, y))
    doc = json.loads(m.to_json())

    def rounded(v):  # floats Python and the Rust writer print alike (see compact)
        if isinstance(v, float):
            return round(v, 3)
        if isinstance(v, list):
            return [rounded(u) for u in v]
        if isinstance(v, dict):
            return {k: rounded(u) for k, u in v.items()}
        return v

    doc["model"] = rounded(doc["model"])
    doc["checksum"] = fnv1a64(compact(doc["model"]))
    assert model_from_json(json.dumps(doc)).n_iter_ == 4  # the rounded file reads

    def edited(change):
        d = json.loads(json.dumps(doc))
        change(d["model"])
        d["checksum"] = fnv1a64(compact(d["model"]))
        return json.dumps(d)

    cases = {
        "trees[0].left": lambda mm: mm["trees"][0]["left"].__setitem__(0, 0),
        "trees[1].feature": lambda mm: mm["trees"][1]["feature"].__setitem__(0, 99),
        "trees[2].value": lambda mm: mm["trees"][2]["value"].pop(),
        "threshold": lambda mm: mm["trees"][0]["threshold"].__setitem__(0, "big"),
        "baseline": lambda mm: mm["baseline"].pop(),
        "trees": lambda mm: mm["trees"].pop(),
    }
    for field, change in cases.items():
        with pytest.raises(ModelFormatError, match=field.replace("[", r"\[").replace("]", r"\]")):
            model_from_json(edited(change))


def test_a_stream_runs_the_trees_as_offline():
    from hexfeat import synthetic

    logs, labels = synthetic.terrain_like_logs(n_per_class=2, seconds=20.0, seed=3)
    X, y, _ = hexfeat.windows_dataset(logs, labels)
    est = HistGradientBoostingClassifier(max_iter=8, random_state=0).fit(X, y)
    m = hexfeat.GradientBoostedTrees.from_sklearn(est, feature_set=hexfeat.FeatureConfig())
    t, goal, actual = synthetic.servo_log(30.0, seed=11, lag_s=0.04, load_ticks=6.0)
    stream = hexfeat.StreamingClassifier(m, hop=0.9)
    got = [r for r in stream.push(t, goal, actual) + stream.finish() if not r.skipped]
    Xs, _ = hexfeat.recording_features(t, goal, actual, m.config, 0.9, on_phase_error="skip")
    assert len(got) == len(Xs) > 5
    assert [r.label for r in got] == est.predict(Xs).tolist()
    np.testing.assert_allclose([r.proba for r in got], est.predict_proba(Xs), rtol=0, atol=1e-12)
