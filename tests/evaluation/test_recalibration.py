"""The calibrators of nested_calibration and the nested choice of the novelty score,
against hand-derived values, SciPy and scikit-learn references on small data."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import mahalanobis
from scipy.special import softmax
from scipy.stats import entropy
from sklearn.covariance import LedoitWolf
from sklearn.model_selection import LeaveOneGroupOut, cross_val_predict
from sklearn.naive_bayes import GaussianNB

from hexfeat.errors import ConfigError, InputError
from hexfeat.evaluation.calibration import (
    expected_calibration_error,
    fit_calibrator,
    log_odds_gap,
    mix,
    nested_calibration,
    temperature_scale,
    top_label,
)
from hexfeat.evaluation.novelty import make_score, nested_novelty


def test_maps_by_hand() -> None:
    p = np.array([[0.8, 0.2], [0.5, 0.5]])
    t = temperature_scale(p, 2.0)
    assert np.allclose(t[0], np.sqrt([0.8, 0.2]) / np.sqrt([0.8, 0.2]).sum(), atol=1e-15)
    assert np.allclose(t[1], [0.5, 0.5])
    m = mix(p, 0.25, [0.5, 0.5])
    assert np.allclose(m[0], [0.75 * 0.8 + 0.125, 0.75 * 0.2 + 0.125], atol=1e-15)
    q = np.array([[0.5, 0.3, 0.2], [1.0, 0.0, 0.0]])
    g = log_odds_gap(q)
    assert g[0] == pytest.approx(np.log(0.5 / 0.3), abs=1e-12)
    assert g[1] == pytest.approx(300 * np.log(10), rel=1e-12)  # log(1) - log(1e-300)
    tl = top_label(q, [0.6, 0.1])  # 0.1 < 1/3 is clipped just above 1/3
    assert np.allclose(tl[0], [0.6, 0.2, 0.2])
    assert np.allclose(tl.sum(axis=1), 1.0) and (tl.argmax(axis=1) == [0, 0]).all()
    assert tl[1, 0] > tl[1, 1] and tl[1, 0] == pytest.approx(1 / 3, abs=1e-8)
    assert q[1, 0] == 1.0  # the input is not modified


def test_temperature_recovers_the_overconfidence() -> None:
    # labels drawn from softmax(z); the model says softmax(3 z): T = 3 undoes it
    rng = np.random.default_rng(1)
    z = rng.normal(0, 1.5, (6000, 3))
    y = np.array([rng.choice(3, p=r) for r in softmax(z, axis=1)])
    cal = fit_calibrator("temperature", softmax(3 * z, axis=1), y)
    out = cal(softmax(3 * z[:5], axis=1), None)
    ref = softmax(z[:5], axis=1)
    assert np.abs(out - ref).max() < 0.05


def test_top_label_on_the_gap_calibrates_fresh_draws() -> None:
    # the argmax is right with probability sigmoid(log1p(gap) - 1.5): the fitted map
    # must give calibrated confidences on new draws of the same process
    rng = np.random.default_rng(2)

    def draw(n: int) -> tuple[np.ndarray, np.ndarray]:
        z = rng.normal(0, 2.0, (n, 4))
        p = softmax(z, axis=1)
        gap = log_odds_gap(p)
        ok = rng.random(n) < 1 / (1 + np.exp(-(np.log1p(gap) - 1.5)))
        top = p.argmax(axis=1)
        y = np.where(ok, top, (top + rng.integers(1, 4, n)) % 4)
        return p, y

    p, y = draw(8000)
    cal = fit_calibrator("toplabel_gap", p, y)
    p2, y2 = draw(8000)
    classes = np.arange(4)
    assert expected_calibration_error(cal(p2, None), y2, classes) < 0.03
    assert expected_calibration_error(p2, y2, classes) > 0.1


def _runs(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X, y, g = [], [], []
    for c in range(3):
        for r in range(3):
            off = rng.normal(0, 0.8, 4)  # a run's own offset: errors by run
            X.append(rng.normal(c + off, 1.0, (15, 4)))
            y += [f"t{c}"] * 15
            g += [f"t{c}/{r}"] * 15
    return np.vstack(X), np.array(y), np.array(g)


def test_nested_calibration_none_is_leave_one_run_out_of_scikit_learn() -> None:
    X, y, g = _runs()
    rows, probs = nested_calibration(
        GaussianNB(), X, y, g, kinds=("none", "mix_uniform", "sigmoid_ovr", "toplabel_gap_novelty")
    )
    ref = cross_val_predict(
        GaussianNB(), X, y, groups=g, cv=LeaveOneGroupOut(), method="predict_proba"
    )
    assert np.abs(probs["none"] - ref).max() < 1e-12
    assert rows["none"].ece == pytest.approx(
        expected_calibration_error(ref, y, np.unique(y)), abs=1e-12
    )
    assert rows["none"].accuracy == pytest.approx(np.mean(np.unique(y)[ref.argmax(1)] == y))
    # mixing with the uniform keeps every argmax
    assert (probs["mix_uniform"].argmax(1) == ref.argmax(1)).all()
    for kd in probs:
        assert np.allclose(probs[kd].sum(axis=1), 1.0)
        mid, lo, hi = rows[kd].ece_runs
        assert 0 <= lo <= mid <= hi <= 1
    assert X.shape == (135, 4)


def test_nested_calibration_errors() -> None:
    X, y, g = _runs()
    with pytest.raises(ConfigError, match="kinds"):
        nested_calibration(GaussianNB(), X, y, g, kinds=("platt",))
    with pytest.raises(ConfigError, match="inner"):
        nested_calibration(GaussianNB(), X, y, g, inner="kfold")
    with pytest.raises(InputError, match="three or more runs"):
        two = np.isin(g, ["t0/0", "t1/0"])
        nested_calibration(GaussianNB(), X[two], y[two], g[two])
    with pytest.raises(ConfigError, match="calibrator"):
        fit_calibrator("beta", np.full((3, 2), 0.5), [0, 1, 0])
    with pytest.raises(InputError, match="novelty"):
        fit_calibrator("toplabel_gap_novelty", np.array([[0.9, 0.1], [0.6, 0.4]]), [0, 1])


def test_scores_against_scipy() -> None:
    rng = np.random.default_rng(3)
    X = rng.normal(0, 1, (60, 3)) * [1, 2, 3]
    y = np.repeat(["a", "b"], 30)
    X[30:] += 2
    s = make_score("mahalanobis_class").fit(X, y)
    mu, sd = X.mean(0), X.std(0)
    Z = (X - mu) / sd
    x = rng.normal(0, 1, (4, 3))
    z = (x - mu) / sd
    ref = []
    for row in z:
        d = []
        for c in ("a", "b"):
            Zc = Z[y == c]
            VI = np.linalg.inv(LedoitWolf(assume_centered=True).fit(Zc - Zc.mean(0)).covariance_)
            d.append(mahalanobis(row, Zc.mean(0), VI))
        ref.append(min(d))
    assert np.allclose(s.score(x), ref, atol=1e-10)
    p = GaussianNB().fit(X, y).predict_proba(x)
    assert np.allclose(make_score("entropy").fit(X, y).score(x), entropy(p, axis=1), atol=1e-12)
    assert np.allclose(make_score("max_proba").fit(X, y).score(x), 1 - p.max(1))
    # on a block: the same score on those columns
    b = make_score("knn@b", {"b": [0, 2]}).fit(X, y).score(x)
    assert np.allclose(b, make_score("knn").fit(X[:, [0, 2]], y).score(x[:, [0, 2]]))
    with pytest.raises(InputError, match="block"):
        make_score("knn@b")
    with pytest.raises(InputError, match="unknown novelty score"):
        make_score("lof")


def test_nested_novelty_on_separated_terrains() -> None:
    rng = np.random.default_rng(4)
    X, y, g = [], [], []
    for c in range(4):
        for r in range(3):
            X.append(rng.normal(8.0 * c, 1.0, (12, 3)))
            y += [f"t{c}"] * 12
            g += [f"t{c}/{r}"] * 12
    Xa, ya, ga = np.vstack(X), np.array(y), np.array(g)
    r = nested_novelty(Xa, ya, ga, candidates=("loglik", "knn", "max_proba"))
    assert set(r.chosen) == {"t0", "t1", "t2", "t3"}
    for t, c in r.chosen.items():
        assert c == max(r.inner_auroc[t], key=lambda k: r.inner_auroc[t][k])
        assert r.auroc[t] > 0.95
        assert 0.0 <= r.lost[t] <= 0.3
    with pytest.raises(InputError, match="four or more"):
        keep = ya != "t3"
        nested_novelty(Xa[keep], ya[keep], ga[keep])
