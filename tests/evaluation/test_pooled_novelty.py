"""The temporal pooling of the novelty score (hexfeat.evaluation.score_pooling) and its nested
leave-one-terrain-out (hexfeat.evaluation.novelty.nested_pooled_novelty), against NumPy
references written here, scikit-learn's GaussianNB and roc_auc_score."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score
from sklearn.model_selection import GroupKFold
from sklearn.naive_bayes import GaussianNB

from hexfeat.errors import ConfigError, InputError, ShapeError
from hexfeat.evaluation.novelty import nested_pooled_novelty
from hexfeat.evaluation.score_pooling import Pooling, pool_scores


def _ref_run(kind: str, s: np.ndarray, arg: float) -> np.ndarray:
    """NumPy reference of one run's pooled scores."""
    n = s.size
    if kind == "mean":
        k = int(arg)
        c = np.concatenate([[0.0], np.cumsum(s)])
        lo = np.maximum(np.arange(1, n + 1) - k, 0)
        return (c[1:] - c[lo]) / (np.arange(1, n + 1) - lo)
    if kind == "ewma":
        # p_t = sum_j w_j s_j, w = alpha (1 - alpha)^(t - j), and (1 - alpha)^t on s_0
        out = np.empty(n)
        for t in range(n):
            w = arg * (1 - arg) ** (t - np.arange(t + 1))
            w[0] = (1 - arg) ** t
            out[t] = w @ s[: t + 1]
        return out
    # cusum: c_t = max(0, c_{t-1} + s_t - r) = S_t - min(0, min_{j<=t} S_j), S cumsum
    S = np.cumsum(s - arg)
    return S - np.minimum(0.0, np.minimum.accumulate(S))


@pytest.mark.parametrize(("kind", "arg"), [("mean", 1), ("mean", 3), ("ewma", 0.3), ("cusum", 0.2)])
def test_pool_scores_against_numpy(kind: str, arg: float) -> None:
    rng = np.random.default_rng(1)
    s = rng.normal(size=40)
    runs = np.repeat(["b", "a", "c"], [15, 20, 5])
    order = np.concatenate([rng.permutation(15), np.arange(20), np.arange(5) * 1.7])
    rule = {
        "mean": lambda: Pooling("mean", windows=int(arg)),
        "ewma": lambda: Pooling("ewma", alpha=arg),
        "cusum": lambda: Pooling("cusum", reference=arg),
    }[kind]()
    got = pool_scores(s, runs, order, rule)
    for r in ("a", "b", "c"):
        idx = np.flatnonzero(runs == r)
        idx = idx[np.argsort(order[idx])]
        assert np.allclose(got[idx], _ref_run(kind, s[idx], arg), rtol=1e-12, atol=1e-12)
    assert np.array_equal(pool_scores(s, runs, order, None), s)


def test_pooling_rules_are_checked() -> None:
    with pytest.raises(ConfigError, match=r"pooling\.kind"):
        Pooling("median")
    with pytest.raises(ConfigError, match=r"pooling\.windows"):
        Pooling("mean", windows=0)
    with pytest.raises(ConfigError, match=r"pooling\.alpha"):
        Pooling("ewma", alpha=1.5)
    for bad in (True, "0.5", float("nan")):
        with pytest.raises(ConfigError, match=r"pooling\.alpha"):
            Pooling("ewma", alpha=bad)
        with pytest.raises(ConfigError, match=r"pooling\.reference"):
            Pooling("cusum", reference=bad)
    with pytest.raises(ConfigError, match="cannot read"):
        Pooling.parse("mean:x")
    with pytest.raises(ShapeError, match="groups, order"):
        pool_scores(np.zeros(3), ["a"] * 2, [0, 1], Pooling("mean", windows=2))
    # the reference of a CUSUM: the quantile of the training scores (NumPy's default rule)
    assert Pooling.parse("cusum:0.8").fitted(np.arange(11.0)).reference == pytest.approx(8.0)
    assert Pooling.parse("mean:3").fitted(np.arange(11.0)) == Pooling("mean", windows=3)


def _noisy_terrains() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # four terrains, three runs each; the windows are noisy around a terrain mean, so
    # one window says little and the mean of a few says more
    rng = np.random.default_rng(7)
    X, y, g = [], [], []
    for c in range(4):
        for r in range(3):
            X.append(rng.normal(1.2 * c, 2.0, (16, 2)))
            y += [f"t{c}"] * 16
            g += [f"t{c}/{r}"] * 16
    return np.vstack(X), np.array(y), np.array(g)


def _ref_flat_mean_auroc(X: np.ndarray, y: np.ndarray, g: np.ndarray, k: int) -> float:
    """The not-nested mean AUROC of the loglik score pooled by a k-window mean, by hand."""

    def score(Xtr: np.ndarray, ytr: np.ndarray, Xte: np.ndarray) -> np.ndarray:
        mu, sd = Xtr.mean(0), Xtr.std(0)
        nb = GaussianNB(var_smoothing=1e-3).fit((Xtr - mu) / sd, ytr)
        jll: np.ndarray = nb.predict_joint_log_proba((Xte - mu) / sd)
        return -jll.max(1)

    def pooled(s: np.ndarray, runs: np.ndarray) -> np.ndarray:
        out = np.empty_like(s)
        for r in np.unique(runs):
            i = np.flatnonzero(runs == r)
            out[i] = _ref_run("mean", s[i], k)
        return out

    au = []
    for t in np.unique(y):
        kn = y != t
        pos = pooled(score(X[kn], y[kn], X[~kn]), g[~kn])
        Xk, yk, gk = X[kn], y[kn], g[kn]
        neg = np.empty(len(Xk))
        for tr, te in GroupKFold(n_splits=5).split(Xk, yk, gk):
            neg[te] = pooled(score(Xk[tr], yk[tr], Xk[te]), gk[te])
        au.append(roc_auc_score(np.r_[np.ones(pos.size), np.zeros(neg.size)], np.r_[pos, neg]))
    return float(np.mean(au))


def test_nested_pooled_novelty_against_a_reference() -> None:
    X, y, g = _noisy_terrains()
    r = nested_pooled_novelty(X, y, g, poolings=("none", "mean:5"))
    assert r.flat_auroc["mean:5"] == pytest.approx(_ref_flat_mean_auroc(X, y, g, 5), abs=1e-12)
    assert r.flat_auroc["none"] == pytest.approx(_ref_flat_mean_auroc(X, y, g, 1), abs=1e-12)
    # noisy windows of persistent ground: the pooled score separates better
    assert r.flat_auroc["mean:5"] > r.flat_auroc["none"]
    for t, c in r.chosen.items():
        assert c == max(r.inner_auroc[t], key=lambda k: r.inner_auroc[t][k])
        assert 0.0 <= r.lost[t] <= 0.3
        assert 0.0 <= r.flagged[t] <= 1.0
        assert set(r.delay[t]) == {f"{t}/{i}" for i in range(3)}
        assert all(d is None or 1 <= d <= 16 for d in r.delay[t].values())
    with pytest.raises(InputError, match="four or more"):
        keep = y != "t3"
        nested_pooled_novelty(X[keep], y[keep], g[keep])
    with pytest.raises(ConfigError, match="pooling"):
        nested_pooled_novelty(X, y, g, poolings=("mean:two",))
