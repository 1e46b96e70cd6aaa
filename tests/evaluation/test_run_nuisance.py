"""The run nuisance (hexfeat.evaluation.run_nuisance): the scatter ratio against a value
derived by hand, the offsets against pandas group means, the directions against SciPy's
eigendecomposition of the offsets' scatter, the held-out capture against a reference
written here with scikit-learn's scaler, known subspaces, and the errors."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.linalg import eigh
from sklearn.preprocessing import StandardScaler

from hexfeat import InputError, ShapeError
from hexfeat.evaluation.run_nuisance import held_out_capture, run_scatter


def runs_problem(seed=0, f=6, runs=3, terrains=3, per_run=7, run_sd=1.0):
    rng = np.random.default_rng(seed)
    centers = rng.normal(scale=3.0, size=(terrains, f))
    X, y, g = [], [], []
    for t in range(terrains):
        for r in range(runs):
            off = rng.normal(scale=run_sd, size=f)
            X.append(centers[t] + off + rng.normal(scale=0.5, size=(per_run, f)))
            y += [f"T{t}"] * per_run
            g += [f"T{t}/{r}"] * per_run
    return np.vstack(X), np.array(y), np.array(g)


def test_ratio_by_hand():
    # one feature: terrain A runs at 0 and 2, terrain B runs at 10 and 12 (two windows
    # each, symmetric about the run mean): run offsets ±1, terrain offsets ±5 from 6,
    # so the traces are 4 and 100 in raw units; the ratio is free of the z-scoring
    x = np.array([-1, 1, 1, 3, 9, 11, 11, 13], dtype=float)
    y = np.array(["A"] * 4 + ["B"] * 4)
    g = np.array(["A/0", "A/0", "A/1", "A/1", "B/0", "B/0", "B/1", "B/1"])
    for scale, shift in ((1.0, 0.0), (0.01, 7.0)):
        sc = run_scatter((x * scale + shift)[:, None], y, g)
        assert sc.ratio == pytest.approx(4.0 / 100.0, rel=1e-12)
    sd = x.std()
    assert sc.run_trace == pytest.approx(4.0 / sd**2, rel=1e-12)
    assert sc.terrain_trace == pytest.approx(100.0 / sd**2, rel=1e-12)
    assert list(sc.runs) == ["A/0", "A/1", "B/0", "B/1"]
    assert list(sc.terrain) == ["A", "A", "B", "B"]


def test_offsets_against_pandas():
    X, y, g = runs_problem(seed=1)
    Z = StandardScaler().fit_transform(X)
    df = pd.DataFrame(Z)
    df["run"], df["terrain"] = g, y
    run_means = df.groupby("run").mean(numeric_only=True)
    terrain_of = df.groupby("run")["terrain"].first()
    rm = run_means.join(terrain_of)
    terrain_means = rm.groupby("terrain").mean(numeric_only=True)
    ref_off = run_means.values - terrain_means.loc[terrain_of.values].values
    ref_ter = terrain_means.loc[terrain_of.values].values - run_means.values.mean(axis=0)
    sc = run_scatter(X, y, g)
    assert list(sc.runs) == list(run_means.index)
    np.testing.assert_allclose(sc.offsets, ref_off, atol=1e-12)
    np.testing.assert_allclose(sc.terrain_offsets, ref_ter, atol=1e-12)
    assert sc.ratio == pytest.approx((ref_off**2).sum() / (ref_ter**2).sum(), rel=1e-12)


def test_directions_against_scipy_eigh():
    X, y, g = runs_problem(seed=2, f=8, runs=4)
    sc = run_scatter(X, y, g)
    _, U = eigh(sc.offsets.T @ sc.offsets)
    for k in (1, 3, 5):
        V = sc.directions(k)
        ref = U[:, ::-1][:, :k]
        np.testing.assert_allclose(V @ V.T, np.eye(k), atol=1e-10)
        np.testing.assert_allclose(V.T @ V, ref @ ref.T, atol=1e-8)
    # 3 terrains x 4 runs: the offsets have rank 12 - 3 = 9 (8 features: full)
    with pytest.raises(InputError, match="k"):
        sc.directions(9)
    with pytest.raises(InputError, match="k"):
        sc.directions(0)


def test_directions_rank_is_runs_minus_terrains():
    X, y, g = runs_problem(seed=3, f=10, runs=2, terrains=3)
    sc = run_scatter(X, y, g)
    sc.directions(3)
    with pytest.raises(InputError, match="rank 3"):
        sc.directions(4)


def reference_capture(X, y, g, run, k):
    """One held-out run, written out with scikit-learn's scaler and SciPy's eigh."""
    test = g == run
    sc = StandardScaler().fit(X[~test])
    Z = sc.transform(X)
    runs = np.unique(g[~test])
    means = {r: Z[g == r].mean(axis=0) for r in runs}
    terr = {r: y[g == r][0] for r in runs}
    tmean = {
        t: np.mean([means[r] for r in runs if terr[r] == t], axis=0) for t in set(terr.values())
    }
    off = np.stack([means[r] - tmean[terr[r]] for r in runs])
    grand = np.mean([means[r] for r in runs], axis=0)
    toff = np.stack([tmean[terr[r]] - grand for r in runs])
    _, U = eigh(off.T @ off)
    V = U[:, ::-1][:, :k].T
    o = Z[test].mean(axis=0) - tmean[y[test][0]]
    Zt = Z[~test] - Z[~test].mean(axis=0)
    _, U2 = eigh(Zt.T @ Zt)
    A = U2[:, ::-1][:, :k].T
    ts = sorted(tmean)
    dist = np.mean(
        [np.linalg.norm(tmean[a] - tmean[b]) for i, a in enumerate(ts) for b in ts[i + 1 :]]
    )
    return (
        np.sum((V @ o) ** 2) / (o @ o),
        np.sum((A @ o) ** 2) / (o @ o),
        np.sum((toff @ V.T) ** 2) / np.sum(toff**2),
        np.linalg.norm(o) / dist,
    )


def test_held_out_capture_against_reference():
    X, y, g = runs_problem(seed=4, f=7, runs=3, terrains=3)
    h = held_out_capture(X, y, g, ks=(1, 2, 4))
    assert list(h.runs) == sorted(set(g.tolist()))
    assert h.ks == (1, 2, 4)
    for i, run in enumerate(h.runs):
        for j, k in enumerate(h.ks):
            c, p, r, q = reference_capture(X, y, g, run, k)
            assert h.captured[i, j] == pytest.approx(c, abs=1e-8)
            assert h.window_axes[i, j] == pytest.approx(p, abs=1e-8)
            assert h.terrain_removed[i, j] == pytest.approx(r, abs=1e-8)
            assert h.offset_ratio[i] == pytest.approx(q, rel=1e-10)


def test_held_out_capture_known_subspaces():
    # run offsets only along features 0 and 1, terrains only along features 2-4: the
    # run directions of the other runs capture a new run's offset and hold no terrain
    rng = np.random.default_rng(5)
    f, X, y, g = 8, [], [], []
    centers = np.zeros((3, f))
    centers[:, 2:5] = rng.normal(scale=5.0, size=(3, 3))
    for t in range(3):
        offs = np.zeros((4, f))
        offs[:, :2] = rng.normal(scale=3.0, size=(4, 2))
        offs -= offs.mean(axis=0)  # the terrain's mean has no part in the run subspace
        for r, off in enumerate(offs):
            # unit noise, 400 windows: a run mean's noise is 0.05 against offsets of 3
            X.append(centers[t] + off + rng.normal(size=(400, f)))
            y += [f"T{t}"] * 400
            g += [f"T{t}/{r}"] * 400
    h = held_out_capture(np.vstack(X), np.array(y), np.array(g), ks=(2,))
    assert h.captured.min() > 0.97
    # (without the held-out run its terrain's other offsets no longer sum to zero: a
    # third of its offset moves into that terrain's mean)
    assert h.terrain_removed.max() < 0.05


def test_runs_alone_skipped_and_errors():
    X, y, g = runs_problem(seed=6, runs=2)
    # a terrain with one run: its run is skipped (nothing of its terrain to learn from)
    keep = g != "T0/1"
    h = held_out_capture(X[keep], y[keep], g[keep], ks=(1,))
    assert "T0/0" not in h.runs and len(h.runs) == 4
    X0 = X.copy()
    with pytest.raises(ShapeError, match="y, groups"):
        run_scatter(X, y[:-1], g)
    with pytest.raises(InputError, match="two or more terrains"):
        run_scatter(X, np.full(len(y), "T0"), g)
    bad = g.copy()
    bad[0] = "T1/0"
    with pytest.raises(InputError, match="run T1/0 holds windows of 2 terrains"):
        held_out_capture(X, y, bad)
    with pytest.raises(InputError, match="ks"):
        held_out_capture(X, y, g, ks=())
    with pytest.raises(InputError, match="ks"):
        held_out_capture(X, y, g, ks=(0,))
    with pytest.raises(InputError, match="ks: without run T0/0, the run offsets have rank 2"):
        held_out_capture(X, y, g, ks=(1, 3))
    single = np.array([f"T{i}/0" for i in range(3) for _ in range(2)])
    with pytest.raises(InputError, match="no terrain has two or more runs"):
        held_out_capture(X[:6], np.array(["T0"] * 2 + ["T1"] * 2 + ["T2"] * 2), single)
    np.testing.assert_array_equal(X, X0)
