"""``hexfeat evaluate``'s grouped figures and ``--train/--test`` on a small synthetic
servo dataset.

References: scikit-learn alone (``Pipeline(StandardScaler, SVC(kernel="linear"))`` per
``LeaveOneGroupOut`` fold, ``accuracy_score``, ``f1_score(average="macro")``); the
cross-fitted temperature and its ECE written here from their definitions (per-class
sums of the one-vs-one decisions, the log-loss minimised with SciPy, equal-width
confidence bins, right-closed); the unknown-terrain AUROC against
:func:`hexfeat.evaluation.novelty.leave_one_terrain_out` on the same windows.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.special import log_softmax, softmax
from sklearn.metrics import accuracy_score, f1_score
from sklearn.model_selection import LeaveOneGroupOut
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from hexfeat import cli
from hexfeat.evaluation.novelty import leave_one_terrain_out
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import Recording, read_dataset, write_dataset
from hexfeat.synthetic import terrain_like_logs


def _dataset(root: Path, n_per_class: int, seed: int, keep=lambda i: True) -> Path:
    logs, labels = terrain_like_logs(n_per_class=n_per_class, seconds=12.0, seed=seed)
    recs = [
        Recording(t, g, a, terrain=lab, location=f"{lab}-{i % n_per_class}", meta={})
        for i, ((t, g, a), lab) in enumerate(zip(logs, labels, strict=True))
        if keep(i % n_per_class)
    ]
    write_dataset(recs, root)
    return root


def _pairs_sums(c: int) -> np.ndarray:
    if c == 2:
        return np.array([[-1.0], [1.0]])
    pairs = [(i, j) for i in range(c) for j in range(i + 1, c)]
    M = np.zeros((c, len(pairs)))
    for p, (i, j) in enumerate(pairs):
        M[i, p], M[j, p] = 1.0, -1.0
    return M


def _ece(proba: np.ndarray, yi: np.ndarray, n_bins: int = 10) -> float:
    conf = proba.max(axis=1)
    right = proba.argmax(axis=1) == yi
    bins = np.clip(np.ceil(conf * n_bins).astype(int) - 1, 0, n_bins - 1)  # (b/B, (b+1)/B]
    return float(
        sum(
            abs(right[bins == b].mean() - conf[bins == b].mean()) * (bins == b).mean()
            for b in range(n_bins)
            if (bins == b).any()
        )
    )


def _temperature(d: np.ndarray, yi: np.ndarray, M: np.ndarray) -> float:
    U = d @ M.T
    r = minimize_scalar(
        lambda lt: -log_softmax(U / np.exp(lt), axis=1)[np.arange(len(yi)), yi].mean(),
        bounds=(-4.0, 4.0),
        method="bounded",
    )
    return float(np.exp(r.x))


def test_grouped_figures_equal_a_scikit_learn_reference(capsys, tmp_path):
    ds = _dataset(tmp_path / "ds", 2, seed=4)
    out = tmp_path / "eval"
    argv = ["evaluate", str(ds), "--out", str(out), "--folds", "2", "--unknown", "--json"]
    assert cli.main(argv) == 0
    got = json.loads(capsys.readouterr().out)["grouped"]
    assert json.loads((out / "grouped.json").read_text()) == got
    ws = extract_windows(read_dataset(ds))
    y = ws.y.astype(str)
    classes = np.unique(y)
    yi = np.searchsorted(classes, y)
    pred = np.empty(len(y), dtype=object)
    d = np.empty((len(y), 10))
    for tr, te in LeaveOneGroupOut().split(ws.X, y, ws.groups):
        m = make_pipeline(StandardScaler(), SVC(kernel="linear", C=1.0))
        m.set_params(svc__decision_function_shape="ovo").fit(ws.X[tr], y[tr])
        pred[te] = m.predict(ws.X[te])
        d[te] = m.decision_function(ws.X[te])
    assert got["accuracy"] == pytest.approx(accuracy_score(y, pred.astype(str)), abs=1e-12)
    assert got["macro_f1"] == pytest.approx(
        f1_score(y, pred.astype(str), average="macro"), abs=1e-12
    )
    M = _pairs_sums(len(classes))
    proba = np.empty((len(y), len(classes)))
    g = np.asarray(ws.groups)
    for grp in np.unique(g):
        h = g == grp
        proba[h] = softmax(d[h] @ M.T / _temperature(d[~h], yi[~h], M), axis=1)
    assert got["ece"] == pytest.approx(_ece(proba, yi), abs=1e-6)
    ref = leave_one_terrain_out(ws.X, y, ws.groups)
    assert got["unknown_terrain"]["mean_auroc"] == pytest.approx(ref.mean_auroc, abs=1e-12)


def test_train_on_one_folder_test_on_another(capsys, tmp_path):
    train = _dataset(tmp_path / "train", 3, seed=5, keep=lambda loc: loc < 2)
    test = _dataset(tmp_path / "test", 3, seed=5, keep=lambda loc: loc == 2)
    assert cli.main(["evaluate", "--train", str(train), "--test", str(test), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    wtr = extract_windows(read_dataset(train))
    wte = extract_windows(read_dataset(test))
    m = make_pipeline(StandardScaler(), SVC(kernel="linear", C=1.0))
    m.set_params(svc__decision_function_shape="ovo").fit(wtr.X, wtr.y.astype(str))
    pred = m.predict(wte.X)
    assert got["accuracy"] == pytest.approx(accuracy_score(wte.y.astype(str), pred), abs=1e-12)
    assert 0.0 <= got["ece"] <= 1.0 and got["temperature"] > 0
    # usage errors: one of the two, or a dataset beside them
    assert cli.main(["evaluate", "--train", str(train)]) == 2
    assert cli.main(["evaluate", str(train), "--train", str(train), "--test", str(test)]) == 2
    assert "--train and --test" in capsys.readouterr().err
