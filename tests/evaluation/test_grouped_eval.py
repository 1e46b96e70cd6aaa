"""Fusion, calibration, novelty and nested grouped selection against NumPy/scikit-learn
references and hand-derived values, and the grouped options of evaluate-borealtc."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from sklearn.covariance import ledoit_wolf
from sklearn.metrics import f1_score
from sklearn.naive_bayes import GaussianNB

from hexfeat.cli import main
from hexfeat.errors import ConfigError, InputError, ShapeError
from hexfeat.evaluation.calibration import expected_calibration_error, reliability
from hexfeat.evaluation.confusion import confusion_table
from hexfeat.evaluation.fusion import bayes_filter
from hexfeat.evaluation.grouped import nested_by_run
from hexfeat.evaluation.novelty import NoveltyScore, leave_one_terrain_out

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


def _ref_forward(p: np.ndarray, s: float, temp: float) -> np.ndarray:
    """The HMM forward pass in matrix form: alpha_t ∝ (alpha_{t-1} A) * p_t^(1/T)."""
    k = p.shape[1]
    A = (1 - s) * np.eye(k) + s / k * np.ones((k, k))
    alpha = np.full(k, 1.0 / k)
    out = []
    for row in p:
        alpha = (alpha @ A) * np.maximum(row, 1e-12) ** (1.0 / temp)
        alpha = alpha / alpha.sum()
        out.append(alpha)
    return np.array(out)


def test_bayes_filter_is_the_hmm_forward_pass_per_run_in_time_order() -> None:
    rng = np.random.default_rng(0)
    p = rng.dirichlet(np.ones(3), size=12)
    groups = np.array(["a"] * 5 + ["b"] * 7)
    order = np.r_[np.arange(5)[::-1], np.arange(7)].astype(float)  # run a is reversed
    got = bayes_filter(p, groups, order, 0.1, 2.0)
    np.testing.assert_allclose(got[4::-1], _ref_forward(p[4::-1], 0.1, 2.0), rtol=1e-12)
    np.testing.assert_allclose(got[5:], _ref_forward(p[5:], 0.1, 2.0), rtol=1e-12)
    # switch_prob 1: no memory, the (tempered) probabilities themselves
    q = p**0.5 / (p**0.5).sum(axis=1, keepdims=True)
    np.testing.assert_allclose(bayes_filter(p, groups, order, 1.0, 2.0), q, rtol=1e-12)
    p0 = p.copy()
    bayes_filter(p, groups, order, 0.3)
    np.testing.assert_array_equal(p, p0)


def test_bayes_filter_refuses_bad_arguments() -> None:
    p = np.full((3, 2), 0.5)
    with pytest.raises(ConfigError, match="switch_prob"):
        bayes_filter(p, ["a"] * 3, [0, 1, 2], 1.5)
    with pytest.raises(ConfigError, match="temperature"):
        bayes_filter(p, ["a"] * 3, [0, 1, 2], 0.1, temperature=0.0)
    with pytest.raises(ShapeError, match="groups, order"):
        bayes_filter(p, ["a"] * 2, [0, 1, 2], 0.1)
    with pytest.raises(ShapeError, match="proba"):
        bayes_filter(-p, ["a"] * 3, [0, 1, 2], 0.1)


def test_ece_by_hand() -> None:
    # confidences 0.9, 0.9 (one right), 0.6 (right), 0.55 (wrong); 10 bins:
    # bin (0.8, 0.9]: conf 0.9, acc 0.5; bin (0.5, 0.6]: conf 0.575, acc 0.5
    proba = np.array([[0.9, 0.1], [0.1, 0.9], [0.6, 0.4], [0.45, 0.55]])
    y = np.array(["a", "a", "a", "a"])
    want = 0.5 * abs(0.5 - 0.9) + 0.5 * abs(0.5 - 0.575)
    assert expected_calibration_error(proba, y, ["a", "b"]) == pytest.approx(want, abs=1e-15)
    r = reliability(proba, y, ["a", "b"], n_bins=10)
    assert r.count.tolist() == [0, 0, 0, 0, 0, 2, 0, 0, 2, 0]
    assert np.isnan(r.accuracy[0]) and r.accuracy[8] == 0.5
    with pytest.raises(ShapeError, match="classes"):
        reliability(proba, y, ["a"])
    with pytest.raises(ConfigError, match="n_bins"):
        reliability(proba, y, ["a", "b"], n_bins=0)


def test_macro_f1_equals_scikit_learn() -> None:
    rng = np.random.default_rng(3)
    y = rng.choice(["a", "b", "c"], 60)
    p = np.where(rng.random(60) < 0.6, y, rng.choice(["a", "b", "c"], 60))
    t = confusion_table(y, p)
    assert t.macro_f1 == pytest.approx(f1_score(y, p, average="macro"), abs=1e-12)


def _blobs(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    centres = {"a": [0, 0, 0, 0], "b": [4, 0, 0, 0], "c": [0, 4, 0, 0], "d": [0, 0, 4, 0]}
    X, y, g = [], [], []
    for c, m in centres.items():
        for run in range(3):
            X.append(rng.normal(m, 1.0, size=(12, 4)) + rng.normal(0, 0.2, 4))
            y += [c] * 12
            g += [f"{c}/{run}"] * 12
    return np.vstack(X), np.array(y), np.array(g)


def test_novelty_scores_match_their_formulas() -> None:
    X, y, _ = _blobs()
    Xq = X[::7] + 0.3
    Z = (X - X.mean(0)) / X.std(0)
    Zq = (Xq - X.mean(0)) / X.std(0)
    classes = np.unique(y)
    mu = np.stack([Z[y == c].mean(0) for c in classes])
    cov = ledoit_wolf(Z - mu[np.searchsorted(classes, y)], assume_centered=True)[0]
    P = np.linalg.inv(cov)
    d = np.array([[np.sqrt((z - m) @ P @ (z - m)) for m in mu] for z in Zq]).min(axis=1)
    np.testing.assert_allclose(NoveltyScore("mahalanobis").fit(X, y).score(Xq), d, rtol=1e-9)
    jll = GaussianNB(var_smoothing=1e-3).fit(Z, y).predict_joint_log_proba(Zq)
    np.testing.assert_allclose(NoveltyScore("loglik").fit(X, y).score(Xq), -jll.max(1), rtol=1e-12)
    dist = np.sqrt(((Zq[:, None, :] - Z[None, :, :]) ** 2).sum(-1))
    knn = np.sort(dist, axis=1)[:, :5].mean(1)
    np.testing.assert_allclose(NoveltyScore("knn").fit(X, y).score(Xq), knn, rtol=1e-9)
    with pytest.raises(ConfigError, match="method"):
        NoveltyScore("nope")


def test_leave_one_terrain_out_separates_a_distant_terrain() -> None:
    X, y, g = _blobs()
    X[y == "d"] += 20.0  # a terrain far from the others
    r = leave_one_terrain_out(X, y, g, method="mahalanobis")
    assert r.auroc["d"] > 0.99
    assert set(r.auroc) == {"a", "b", "c", "d"} and 0.0 <= r.mean_lost <= 0.5
    with pytest.raises(InputError, match="three or more terrains"):
        two = (y == "a") | (y == "b")
        leave_one_terrain_out(X[two], y[two], g[two])


def test_nested_by_run_chooses_inside_and_predicts_every_window() -> None:
    X, y, g = _blobs()
    order = np.concatenate([np.arange(12)] * 12).astype(float)
    r = nested_by_run(X, y, g, order, "gnb")
    assert set(r.chosen) == set(g.tolist())
    assert np.mean(r.pred == y) > 0.9 and r.pred_fused is not None
    assert r.proba is not None and np.allclose(r.proba.sum(1), 1.0)
    assert all(0.0 <= c["switch_prob"] <= 1.0 for c in r.chosen.values())
    with pytest.raises(InputError, match="unknown model family"):
        nested_by_run(X, y, g, order, "cnn")
    with pytest.raises(ShapeError, match="one per window"):
        nested_by_run(X, y, g[:-1], order, "gnb")


def test_cli_nested_unknown_and_train_test(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["evaluate-borealtc", str(MINI), "--nested", "--models", "gnb", "--unknown", "--json"]
    assert main([*args, "--features", "transfer"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["features"] == "transfer" and out["n_features"] == 190 + 6 * 19
    e = out["nested_by_run"]["gnb"]
    assert 0.0 <= e["by_run"]["accuracy"] <= 1.0 and 0.0 <= e["ece"]["raw"] <= 1.0
    assert set(out["unknown_terrain"]["auroc"]) == {
        "ASPHALT",
        "FLOORING",
        "ICE",
        "SANDY_LOAM",
        "SNOW",
    }
    m = out["models"]["gnb"]
    assert m["by_run_macro_f1"] == m["by_run"]["macro_f1"]
    tt = ["evaluate-borealtc", "--train", str(MINI), "--test", str(MINI), "--models", "gnb"]
    assert main([*tt, "--json"]) == 0
    res = json.loads(capsys.readouterr().out)["models"]["gnb"]
    assert res["test"]["accuracy"] > 0.8  # tested on its own training windows
    assert main(["evaluate-borealtc", "--train", str(MINI)]) == 2
    assert "--train and --test" in capsys.readouterr().err
    assert main(["evaluate-borealtc", str(MINI), "--nested", "--models", "cnn"]) == 1
    assert "unknown model family" in capsys.readouterr().err


def test_nested_by_run_chooses_the_feature_set_inside() -> None:
    X, y, g = _blobs()
    noise = np.random.default_rng(5).normal(size=X.shape)  # a feature set with no signal
    order = np.concatenate([np.arange(12)] * 12).astype(float)
    r = nested_by_run({"noise": noise, "signal": X}, y, g, order, "gnb")
    assert {c["features"] for c in r.chosen.values()} == {"signal"}
    plain = nested_by_run(X, y, g, order, "gnb")
    np.testing.assert_array_equal(r.pred, plain.pred)
    with pytest.raises(ShapeError, match="different row counts"):
        nested_by_run({"a": X, "b": X[:-1]}, y, g, order, "gnb")


def test_reliability_diagram_is_written(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from hexfeat.evaluation.plots import plot_reliability

    rng = np.random.default_rng(0)
    proba = rng.dirichlet(np.ones(3), size=50)
    y = rng.choice(["a", "b", "c"], 50)
    r = reliability(proba, y, ["a", "b", "c"])
    out = plot_reliability({"random": r}, tmp_path / "rel.png", title="t")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
