"""hexfeat.PerGaitModel: one exported model per gait, read by load_model and the Rust core,
predicting as scikit-learn's per-gait estimators (each fitted here by hand on its gait's
rows, the independent reference)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat.errors import ConfigError, InputError, ModelError, ModelFormatError, NonFiniteError
from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait
from hexfeat.models.per_gait import check_gait


def _data(n: int = 240, seed: int = 0, labels: str = "str"):
    """Three gaits whose class depends on the features differently; gait "stand" has
    one class only (answered by a constant)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    gaits = np.array(["walk", "trot", "stand"] * (n // 3))
    y = np.where(X[:, 0] > 0, 1, 0)
    y = np.where(gaits == "trot", np.where(X[:, 1] + X[:, 2] > 0, 2, 1), y)
    y = np.where(gaits == "stand", 0, y)
    if labels == "str":
        y = np.array(["foil", "grass", "rubber"])[y]
    return X, y, list(gaits)


FAMILIES = {
    "naive Bayes": GaussianNB(),
    "linear SVM": make_pipeline(StandardScaler(), SVC(kernel="linear", C=0.5)),
    "RBF SVM": make_pipeline(StandardScaler(), SVC(kernel="rbf", gamma="auto")),
    "logistic": make_pipeline(StandardScaler(), LogisticRegression(max_iter=500)),
    "trees": HistGradientBoostingClassifier(max_iter=15, random_state=0),
}


@pytest.mark.parametrize("family", list(FAMILIES))
@pytest.mark.parametrize("labels", ["str", "int"])
def test_predicts_as_the_per_gait_sklearn_estimators(family, labels, tmp_path: Path) -> None:
    X, y, gaits = _data(labels=labels)
    Xg, codes = with_gait(X, gaits)
    clf = GaitConditionedClassifier(FAMILIES[family]).fit(Xg, y)
    model = clf.to_rust(["a", "b", "c"])
    path = tmp_path / "per_gait.json"
    model.save(path)
    back = hexfeat.load_model(path)
    assert isinstance(back, hexfeat.PerGaitModel) and back == model
    # test rows: new samples of every gait
    Xt, _, gt = _data(seed=1, labels=labels)
    Xtg = np.column_stack([Xt, [codes.index(g) for g in gt]])
    got = back.predict(Xtg)
    # the reference: one estimator fitted by scikit-learn on each gait's rows
    from sklearn.base import clone

    for code, name in enumerate(codes):
        m, mt = np.array(gaits) == name, np.array(gt) == name
        if np.unique(y[m]).size == 1:
            np.testing.assert_array_equal(got[mt], np.full(mt.sum(), y[m][0]))
            continue
        ref = clone(FAMILIES[family]).fit(X[m], y[m])
        np.testing.assert_array_equal(got[mt], ref.predict(Xt[mt]), err_msg=name)
        assert back.models[float(code)] is not None
    np.testing.assert_array_equal(got, clf.predict(Xtg))
    assert got.dtype.kind == np.asarray(y).dtype.kind
    # one row (the fast path) as the batch
    assert back.predict(Xtg[5])[0] == got[5]
    if hasattr(FAMILIES[family], "predict_proba") and family != "RBF SVM":
        np.testing.assert_allclose(
            back.predict_proba(Xtg), clf.predict_proba(Xtg), rtol=1e-9, atol=1e-12
        )
    else:
        with pytest.raises(ModelError, match="has no probabilities"):
            back.predict_proba(Xtg)


def test_gait_column_first_pooled_and_the_description(tmp_path: Path) -> None:
    X, y, gaits = _data()
    Xg, codes = with_gait(X, gaits)
    first = np.column_stack([Xg[:, 3], X])
    clf = GaitConditionedClassifier(GaussianNB(), gait_column=0, unknown_gait="pooled")
    clf.fit(first, y)
    fs = hexfeat.FeatureSet([hexfeat.PeriodStats(["imu.*"])], rate_hz=50.0)
    model = clf.to_rust(["a", "b", "c"], metadata={"window_s": "1.7"})
    assert model.gait_column == 0 and model.n_features_in_ == 4
    assert model.feature_names == ["a", "b", "c"]
    assert model.metadata["window_s"] == "1.7"
    assert "GaitConditionedClassifier" in model.metadata["exported_from"]
    assert isinstance(model.pooled, hexfeat.GaussianNaiveBayes)
    assert model.constant == {float(codes.index("stand")): "foil"}
    # an unknown gait code goes to the pooled classifier, as in scikit-learn
    odd = first[:10].copy()
    odd[:, 0] = 7.0
    np.testing.assert_array_equal(model.predict(odd), clf.predict(odd))
    np.testing.assert_allclose(model.predict_proba(odd), clf.predict_proba(odd), rtol=1e-9)
    # with_gait and predict_features-style use: the gait inserted at the column
    np.testing.assert_array_equal(model.with_gait(X[:3], 2.0)[:, 0], [2.0] * 3)
    with pytest.raises(InputError, match="features besides the gait column"):
        model.with_gait(Xg, 1.0)
    # a feature set carried by every gait's model and the per-gait model
    fs_model = GaitConditionedClassifier(GaussianNB()).fit(Xg, y).to_rust(feature_set=fs)
    assert fs_model.feature_set is not None
    assert fs_model.feature_set.to_dict() == fs.to_dict()
    for m in fs_model.models.values():
        assert m is None or m.feature_set.to_dict() == fs.to_dict()


def test_bad_input_is_a_clear_error(tmp_path: Path) -> None:
    X, y, gaits = _data()
    Xg, _ = with_gait(X, gaits)
    model = GaitConditionedClassifier(GaussianNB()).fit(Xg, y).to_rust()
    bad = Xg[:6].copy()
    bad[4, 3] = 9.0
    before = bad.copy()
    with pytest.raises(InputError, match=r"X\[4, 3\]: gait code 9 is not one of .*\(0, 1, 2\)"):
        model.predict(bad)
    np.testing.assert_array_equal(bad, before)
    with pytest.raises(ModelError, match="expects 4 features per row, got 3"):
        model.predict(X[:2])
    bad[4, 3] = np.nan  # refused as in every model, before the routing
    with pytest.raises(NonFiniteError, match="X: non-finite value NaN"):
        model.predict(bad)
    with pytest.raises(ModelError, match="novelty: a per-gait model carries no"):
        hexfeat.with_novelty(model, Xg, y, np.arange(len(y)) % 4)
    with pytest.raises(ModelError, match="clf: expected a fitted GaitConditionedClassifier"):
        hexfeat.PerGaitModel.from_sklearn(GaussianNB())
    # the native constructor: every gait checked, errors naming the field
    nb = hexfeat.GaussianNaiveBayes.from_sklearn(GaussianNB().fit(X, y))
    native = hexfeat._native.PerGaitModel
    with pytest.raises(ModelError, match=r"gaits\[1\].gait: gait code 0 is given twice"):
        native(3, [(0.0, nb._native, None), (0.0, nb._native, None)])
    with pytest.raises(ModelError, match=r"gaits\[0\]: give a model or a constant"):
        native(3, [(0.0, nb._native, "foil")])
    with pytest.raises(ModelError, match="gait_column"):
        native(4, [(0.0, nb._native, None)])
    with pytest.raises(ModelError, match="all integers or all strings"):
        native(3, [(0.0, nb._native, None), (1.0, None, 3)])
    with pytest.raises(ModelError, match="feature_names: needed"):
        native(0, [(0.0, None, "a"), (1.0, None, "b")])
    wide = hexfeat.GaussianNaiveBayes.from_sklearn(GaussianNB().fit(np.hstack([X, X]), y))
    with pytest.raises(ModelError, match=r"gaits\[1\].model.feature_names"):
        native(3, [(0.0, nb._native, None), (1.0, wide._native, None)])
    with pytest.raises(ModelError, match=r"gaits\[0\].model: expected a native hexfeat model"):
        native(3, [(0.0, model._native, None)])
    # a damaged file: one line naming the file
    path = tmp_path / "g.json"
    model.save(path)
    text = path.read_text()
    path.write_text(text.replace('"gait": 1.0', '"gait": 2.0', 1))
    with pytest.raises(ModelFormatError, match=f"{path}.*checksum"):
        hexfeat.load_model(path)
    with pytest.raises(ModelFormatError, match="hexfeat-per-gait"):
        hexfeat.GaussianNaiveBayes.from_json(text)


def test_the_gait_rule_is_stated_once() -> None:
    """``check_gait``, the gait rule of the streams, the fleet and the CLI (the core's
    ``PerGait::check_gait`` / ``check_no_gait``): each case's error, named ``gait`` or,
    on the command line, ``--gait`` with the same message."""
    X, y, gaits = _data()
    Xg, _ = with_gait(X, gaits)
    model = GaitConditionedClassifier(GaussianNB()).fit(Xg, y).to_rust()
    pooled = GaitConditionedClassifier(GaussianNB(), unknown_gait="pooled").fit(Xg, y).to_rust()
    nb = hexfeat.GaussianNaiveBayes.from_sklearn(GaussianNB().fit(X, y))
    assert check_gait(model, 1) == 1.0 and isinstance(check_gait(model, np.int64(2)), float)
    assert check_gait(model._native, 0.0) == 0.0  # the native model as well
    assert check_gait(pooled, 7.5) == 7.5  # a code no gait has: the pooled model answers
    assert check_gait(nb, None) is None and check_gait(None, None) is None
    cases = [
        (model, None, ConfigError, r"gait: a per-gait model needs .*: pass gait=CODE .*0, 1, 2"),
        (model, 9, ModelError, r"gait: 9 is not one of the model's gait codes \(0, 1, 2\)"),
        (model, float("nan"), ConfigError, "gait: expected the gait code .* finite number"),
        (model, "walk", ConfigError, "gait: expected the gait code .*'walk'"),
        (model, True, ConfigError, "gait: expected the gait code .*True"),
        (nb, 1, ConfigError, "gait: only a per-gait model takes a gait code; this model is a "),
        (None, 1, ConfigError, "gait: only a per-gait model takes a gait code; no model"),
    ]
    for m, gait, error, message in cases:
        with pytest.raises(error, match=f"^{message}") as plain:
            check_gait(m, gait)
        with pytest.raises(error) as option:
            check_gait(m, gait, "--gait")
        want = "--" + str(plain.value).replace("pass gait=CODE", "pass --gait CODE")
        assert str(option.value) == want
