"""Nested leave-one-location-out with the Bayes filter (``hexfeat evaluate --fusion``).

References written here from their definitions, independent of hexfeat: the folds are
scikit-learn's ``LeaveOneGroupOut`` (outer) and ``GroupKFold`` (inner, over the training
locations), the classifier ``Pipeline(StandardScaler, SVC(kernel="linear",
decision_function_shape="ovo"))``, the temperature of ``softmax(v / T)`` (``v`` the
one-vs-one votes counted here) or ``softmax(M d / T)`` minimised with SciPy, the filter
a NumPy forward recursion over each recording in time order,
macro-F1 by ``sklearn.metrics.f1_score`` and the ECE from equal-width bins.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.special import log_softmax, softmax
from sklearn.metrics import accuracy_score, f1_score
from sklearn.model_selection import GroupKFold, LeaveOneGroupOut
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from hexfeat import InputError, cli
from hexfeat.evaluation.grouped import FUSION_GRID
from hexfeat.evaluation.servo_fusion import fused_summary, nested_fused_lolo
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import Recording, read_dataset, write_dataset
from hexfeat.synthetic import terrain_like_logs

#: The candidate (switch_prob, temperature) fixed before any figure was looked at.
GRID = [(s, t) for s in (1.0, 0.3, 0.1, 0.03, 0.01) for t in (1.0, 3.0, 10.0)]


def _svm():
    return make_pipeline(StandardScaler(), SVC(kernel="linear", decision_function_shape="ovo"))


def _pair_sums(c: int) -> np.ndarray:
    pairs = [(i, j) for i in range(c) for j in range(i + 1, c)]
    M = np.zeros((c, len(pairs)))
    for p, (i, j) in enumerate(pairs):
        M[i, p], M[j, p] = 1.0, -1.0
    return M


def _votes(d: np.ndarray, c: int) -> np.ndarray:
    v = np.zeros((len(d), c))
    pairs = [(i, j) for i in range(c) for j in range(i + 1, c)]
    for p, (i, j) in enumerate(pairs):
        v[np.arange(len(d)), np.where(d[:, p] > 0, i, j)] += 1
    return v


def _temperature(U, yi) -> float:
    r = minimize_scalar(
        lambda lt: -log_softmax(U / np.exp(lt), axis=1)[np.arange(len(yi)), yi].mean(),
        bounds=(-4.0, 4.0),
        method="bounded",
    )
    return float(np.exp(r.x))


def _filter(p, rec, order, s, T) -> np.ndarray:
    """NumPy forward recursion of the switching-prior filter, per recording."""
    K = p.shape[1]
    lik = np.maximum(p, 1e-12) ** (1.0 / T)
    out = np.empty_like(p)
    for r in np.unique(rec):
        idx = np.flatnonzero(rec == r)
        idx = idx[np.argsort(order[idx], kind="stable")]
        post = np.full(K, 1.0 / K)
        for i in idx:
            w = ((1.0 - s) * post + s / K) * lik[i]
            post = w / w.sum()
            out[i] = post
    return out


def _ece(proba, yi, n_bins=10) -> float:
    conf = proba.max(axis=1)
    right = proba.argmax(axis=1) == yi
    b = np.clip(np.ceil(conf * n_bins).astype(int) - 1, 0, n_bins - 1)
    return float(
        sum(
            abs(right[b == k].mean() - conf[b == k].mean()) * (b == k).mean()
            for k in range(n_bins)
            if (b == k).any()
        )
    )


def _reference(X, y, groups, rec, order, evidence="votes"):
    """The nested fused leave-one-location-out, from scikit-learn and NumPy."""
    classes = np.unique(y)
    yi = np.searchsorted(classes, y)
    M = _pair_sums(len(classes))

    def ev(d):
        return _votes(d, len(classes)) if evidence == "votes" else d @ M.T

    fused = np.zeros((len(y), len(classes)))
    proba = np.zeros((len(y), len(classes)))
    pred = np.empty(len(y), dtype=object)
    chosen = {}
    for tr, te in LeaveOneGroupOut().split(X, y, groups):
        d_in = np.zeros((tr.size, M.shape[1]))
        k = min(5, len(np.unique(groups[tr])))
        for a, b in GroupKFold(n_splits=k).split(X[tr], y[tr], groups[tr]):
            d_in[b] = _svm().fit(X[tr][a], y[tr][a]).decision_function(X[tr][b])
        T = _temperature(ev(d_in), yi[tr])
        p_in = softmax(ev(d_in) / T, axis=1)
        accs = [
            np.mean(_filter(p_in, rec[tr], order[tr], s, t).argmax(axis=1) == yi[tr])
            for s, t in GRID
        ]
        s, t = GRID[int(np.argmax(accs))]  # the first of equal accuracies
        m = _svm().fit(X[tr], y[tr])
        pred[te] = m.predict(X[te])
        proba[te] = softmax(ev(m.decision_function(X[te])) / T, axis=1)
        fused[te] = _filter(proba[te], rec[te], order[te], s, t)
        chosen[str(groups[te][0])] = (T, s, t)
    return classes, fused, chosen, proba, pred.astype(str)


def _features(seed: int = 0):
    """3 terrains x 4 locations x 2 recordings x 20 windows: a location offset and
    window noise large enough that single windows are often wrong; rows shuffled."""
    rng = np.random.default_rng(seed)
    mu = rng.normal(0.0, 1.0, (3, 5))
    X, y, g, rec, order = [], [], [], [], []
    r = 0
    for c, name in enumerate(["grass", "mulch", "rocks"]):
        for loc in range(4):
            off = rng.normal(0.0, 0.6, 5)
            for _ in range(2):
                drift = np.cumsum(rng.normal(0.0, 0.3, (20, 5)), axis=0)
                X.append(mu[c] + off + 0.5 * drift + rng.normal(0.0, 1.2, (20, 5)))
                y += [name] * 20
                g += [f"{name}-{loc}"] * 20
                rec += [r] * 20
                order.append(0.9 * np.arange(20))
                r += 1
    perm = rng.permutation(len(y))
    return (
        np.vstack(X)[perm],
        np.asarray(y)[perm],
        np.asarray(g)[perm],
        np.asarray(rec)[perm],
        np.concatenate(order)[perm],
    )


def test_the_grid_is_the_fixed_one():
    assert list(FUSION_GRID) == GRID


@pytest.mark.parametrize("evidence", ["votes", "sums"])
def test_nested_fused_lolo_equals_a_scikit_learn_numpy_reference(evidence):
    X, y, g, rec, order = _features()
    got = nested_fused_lolo(_svm(), X, y, g, rec, order, evidence=evidence)
    classes, fused, chosen, proba, pred_svm = _reference(X, y, g, rec, order, evidence)
    assert list(got.classes) == list(classes)
    assert set(got.chosen) == set(chosen)
    for loc, (T, s, t) in chosen.items():
        c = got.chosen[loc]
        assert (c["switch_prob"], c["fusion_temperature"]) == (s, t), loc
        assert c["temperature"] == pytest.approx(T, rel=1e-9)
    np.testing.assert_allclose(got.proba, proba, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got.fused, fused, rtol=1e-9, atol=1e-12)
    if evidence == "votes":  # the map's argmax is the SVM's own prediction
        np.testing.assert_array_equal(classes[got.proba.argmax(axis=1)], pred_svm)
    # the filter is chosen, and it is not "no fusion" everywhere on this data
    assert any(c["switch_prob"] < 1.0 for c in got.chosen.values())
    s = fused_summary(got)
    yi = np.searchsorted(classes, y)
    pred = classes[fused.argmax(axis=1)]
    assert s["accuracy"] == pytest.approx(accuracy_score(y, pred), abs=1e-12)
    assert s["macro_f1"] == pytest.approx(f1_score(y, pred, average="macro"), abs=1e-12)
    assert s["ece"] == pytest.approx(_ece(fused, yi), abs=1e-9)
    assert s["accuracy"] > s["unfused_accuracy"]  # the windows of a walk agree


def test_the_held_out_location_never_enters_its_choice():
    X, y, g, rec, order = _features(seed=1)
    base = nested_fused_lolo(_svm(), X, y, g, rec, order)
    loc = "mulch-2"
    held = g == loc
    y2 = y.copy()
    y2[held] = np.where(np.arange(held.sum()) % 2 == 0, "grass", "rocks")  # wrong labels
    pert = nested_fused_lolo(_svm(), X, y2, g, rec, order)
    assert pert.chosen[loc] == base.chosen[loc]
    np.testing.assert_array_equal(pert.fused[held], base.fused[held])
    # the perturbation did reach the other folds' training data
    assert any(pert.chosen[k] != base.chosen[k] for k in base.chosen if k != loc)


def test_an_outer_record_gives_the_same_result():
    from hexfeat.evaluation.folds import cross_validate_predictions

    X, y, g, rec, order = _features(seed=2)
    outer = cross_validate_predictions(_svm(), X, y, scheme="logo", groups=g, scores=True)
    a = nested_fused_lolo(_svm(), X, y, g, rec, order, outer=outer)
    b = nested_fused_lolo(_svm(), X, y, g, rec, order)
    np.testing.assert_array_equal(a.fused, b.fused)
    assert a.chosen == b.chosen


def test_bad_input_is_named():
    X, y, g, rec, order = _features()
    with pytest.raises(InputError, match="recording"):
        nested_fused_lolo(_svm(), X, y, g, rec[:-1], order)
    two = np.where(np.isin(g, ["grass-0", "mulch-0"]))[0]
    with pytest.raises(InputError, match="three or more locations"):
        nested_fused_lolo(_svm(), X[two], y[two], g[two], rec[two], order[two])
    with pytest.raises(InputError, match="grid"):
        nested_fused_lolo(_svm(), X, y, g, rec, order, grid=())
    with pytest.raises(InputError, match="evidence"):
        nested_fused_lolo(_svm(), X, y, g, rec, order, evidence="mean")


def _dataset(root: Path) -> Path:
    logs, labels = terrain_like_logs(n_per_class=3, seconds=12.0, seed=7)
    recs = [
        Recording(t, gl, a, terrain=lab, location=f"{lab}-{i % 3}", meta={})
        for i, ((t, gl, a), lab) in enumerate(zip(logs, labels, strict=True))
    ]
    write_dataset(recs, root)
    return root


def test_cli_fusion_against_the_reference(capsys, tmp_path):
    ds = _dataset(tmp_path / "ds")
    out = tmp_path / "eval"
    argv = ["evaluate", str(ds), "--out", str(out), "--folds", "2"]
    assert cli.main(argv) == 0
    plain = capsys.readouterr().out.splitlines()
    assert cli.main([*argv, "--fusion"]) == 0
    text = capsys.readouterr().out.splitlines()
    # today's lines are unchanged and in place; the fused table and line come after them
    i = next(j for j, s in enumerate(text) if s.startswith("grouped (leave-one-location-out)"))
    assert text[: i + 1] == plain[: i + 1] and text[-1] == plain[-1]
    assert any(s.startswith("leave-one-location-out + Bayes filter (nested") for s in text[i:])
    assert (out / "confusion_lolo_fused.json").is_file()
    assert cli.main([*argv, "--fusion", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)["grouped"]["lolo_fused"]
    assert json.loads((out / "grouped.json").read_text())["lolo_fused"] == got
    ws = extract_windows(read_dataset(ds))
    y = ws.y.astype(str)
    classes, fused, chosen, _, _ = _reference(
        ws.X, y, np.asarray(ws.groups), ws.recording, ws.start_s
    )
    pred = classes[fused.argmax(axis=1)]
    assert got["accuracy"] == pytest.approx(accuracy_score(y, pred), abs=1e-12)
    assert got["macro_f1"] == pytest.approx(f1_score(y, pred, average="macro"), abs=1e-12)
    assert got["ece"] == pytest.approx(_ece(fused, np.searchsorted(classes, y)), abs=1e-6)
    for loc, (T, s, t) in chosen.items():
        assert (got["chosen"][loc]["switch_prob"], got["chosen"][loc]["fusion_temperature"]) == (
            s,
            t,
        )
        assert got["chosen"][loc]["temperature"] == pytest.approx(T, rel=1e-6)
    # --fusion belongs to leave-one-location-out of one folder
    assert cli.main(["evaluate", "--train", str(ds), "--test", str(ds), "--fusion"]) == 2
    assert "--fusion" in capsys.readouterr().err


def test_the_svm_top_label_evidence_keeps_the_vote_and_fits_as_sklearn():
    """``evidence="svm_top_label"``: per held-out location the map's coefficients are
    scikit-learn's ``LogisticRegression`` of "the inner vote is right" on the margin and
    ``sign(duel) log1p(|duel|)`` of the inner decisions, the probabilities the NumPy
    formula of tests/models/test_calibration_svm_top_label.py, the argmax the SVM's."""
    from sklearn.linear_model import LogisticRegression

    from tests.models.test_calibration_svm_top_label import reference_proba, tl, vote_rows

    X, y, g, rec, order = _features(seed=2)
    got = nested_fused_lolo(_svm(), X, y, g, rec, order, evidence="svm_top_label")
    classes = np.unique(y)
    yi, k = np.searchsorted(classes, y), len(classes)
    for tr, te in LeaveOneGroupOut().split(X, y, g):
        d_in = np.zeros((tr.size, k * (k - 1) // 2))
        n = min(5, len(np.unique(g[tr])))
        for a, b in GroupKFold(n_splits=n).split(X[tr], y[tr], g[tr]):
            d_in[b] = _svm().fit(X[tr][a], y[tr][a]).decision_function(X[tr][b])
        _, F = vote_rows(d_in, k)
        lr = LogisticRegression(max_iter=5000).fit(
            np.column_stack([F[:, 2], tl(F[:, 3])]), (F[:, 0] == yi[tr]).astype(float)
        )
        c = got.chosen[str(g[te][0])]
        np.testing.assert_allclose(
            [c["margin_coef"], c["duel_coef"], c["intercept"]],
            [*lr.coef_[0], lr.intercept_[0]],
            rtol=1e-6,
            atol=1e-8,
        )
        m = _svm().fit(X[tr], y[tr])
        want = reference_proba(
            m.decision_function(X[te]), k, lr.coef_[0], lr.intercept_[0], c["temperature"]
        )
        np.testing.assert_allclose(got.proba[te], want, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(classes[got.proba[te].argmax(axis=1)], m.predict(X[te]))
        post = _filter(got.proba[te], rec[te], order[te], c["switch_prob"], c["fusion_temperature"])
        np.testing.assert_allclose(got.fused[te], post, rtol=1e-9, atol=1e-12)
