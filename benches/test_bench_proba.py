"""Probabilities, the novelty score and the fused stream, against plain prediction.

Issue 18's budgets: prediction with probabilities and the novelty score in Rust costs
at most 2x today's ``predict`` for the same model; the fused stream (probabilities,
novelty, unknown rule, Bayes filter) at most 1.1x today's stream.

Data: the BorealTC-mini windows (190 period features, 5 terrains). Models, each exported
to Rust with a calibration map (SVMs) and the ``loglik`` novelty score
(``hexfeat.calibrate``, ``hexfeat.with_novelty``): the shipped RBF SVM, Gaussian naive
Bayes, logistic regression. Cases:

- ``predict``: ``model.predict`` of one window (a robot's call) and of all windows;
- ``proba+novelty``: ``model.proba_and_novelty`` of the same (one call into Rust);
- ``sklearn``: scikit-learn's ``predict_proba`` (naive Bayes, logistic regression) of
  the same rows, the reference implementation;
- the multi-channel stream of run ASPHALT/06 in 10-row messages, plain vs fused
  (``fusion=(0.05, 1.0)``, unknown on).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bench_meta import tag
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

import hexfeat
from hexfeat.evaluation.borealtc import borealtc_windows, read_borealtc
from hexfeat.models.exported import paper_svm

MINI = Path(__file__).resolve().parent.parent / "tests" / "data" / "borealtc-mini"
KINDS = ["rbf", "gnb", "logreg"]


def _estimator(kind: str):
    if kind == "rbf":
        return paper_svm()
    if kind == "gnb":
        return GaussianNB()
    return make_pipeline(StandardScaler(), LogisticRegression(C=0.1, max_iter=5000))


@pytest.fixture(scope="module")
def setup():
    runs = read_borealtc(MINI)
    w = borealtc_windows(runs)
    fs = hexfeat.FeatureSet.from_dict(w.feature_set)
    meta = {"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)}
    models, plain, ests = {}, {}, {}
    for kind in KINDS:
        est = _estimator(kind).fit(w.X, w.y)
        ests[kind] = est
        plain[kind] = hexfeat.models.exported.export_sklearn(est, w.names, fs, metadata=meta)
        m = plain[kind]
        if kind == "rbf":
            m = hexfeat.calibrate(
                _estimator(kind),
                w.X,
                w.y,
                w.groups,
                feature_names=w.names,
                feature_set=fs,
                metadata=meta,
            )
        models[kind] = hexfeat.with_novelty(m, w.X, w.y, w.groups)
    rec = next(r for r in runs if r.group == "ASPHALT/06").recording
    msgs = []
    for s in rec.sensors:
        for i in range(0, s.t.size, 10):
            msgs.append(
                (float(s.t[min(i + 10, s.t.size) - 1]), s.name, s.t[i : i + 10], s.data[i : i + 10])
            )
    msgs.sort(key=lambda m: m[0])
    return w, models, plain, ests, rec, msgs


@pytest.mark.parametrize("kind", KINDS)
def test_one_window_predict(benchmark, setup, kind):
    w, models, *_ = setup
    x = np.ascontiguousarray(w.X[0])
    tag(benchmark, f"one window, {kind}", "hexfeat", label="predict")
    benchmark(models[kind].predict, x)


@pytest.mark.parametrize("kind", KINDS)
def test_one_window_proba_novelty(benchmark, setup, kind):
    w, models, *_ = setup
    m = models[kind]
    x = np.ascontiguousarray(w.X[0])
    tag(benchmark, f"one window, {kind}", "hexfeat", label="proba+novelty", target="<= 2x predict")
    benchmark(m.proba_and_novelty, x)


@pytest.mark.parametrize("kind", KINDS)
def test_batch_predict(benchmark, setup, kind):
    w, models, *_ = setup
    tag(
        benchmark, f"all windows, {kind}", "hexfeat", items=len(w.X), unit="window", label="predict"
    )
    benchmark(models[kind].predict, w.X)


@pytest.mark.parametrize("kind", KINDS)
def test_batch_proba_novelty(benchmark, setup, kind):
    w, models, *_ = setup
    m = models[kind]
    tag(
        benchmark,
        f"all windows, {kind}",
        "hexfeat",
        items=len(w.X),
        unit="window",
        label="proba+novelty",
        target="<= 2x predict",
    )
    benchmark(m.proba_and_novelty, w.X)


@pytest.mark.parametrize("kind", ["gnb", "logreg"])
def test_batch_proba_sklearn(benchmark, setup, kind):
    w, _, _, ests, *_ = setup
    tag(
        benchmark,
        f"all windows, {kind}",
        "sklearn",
        items=len(w.X),
        unit="window",
        label="sklearn predict_proba",
    )
    benchmark(ests[kind].predict_proba, w.X)


def _stream(model, rec, msgs, **kw) -> list:
    stream = hexfeat.StreamingClassifier(
        model, sensors={s.name: list(s.channels) for s in rec.sensors}, **kw
    )
    out = []
    for _, name, t, d in msgs:
        out += stream.push(name, t, d)
    return out + stream.finish()


@pytest.mark.parametrize("kind", KINDS)
def test_stream_plain(benchmark, setup, kind):
    _, _, plain, _, rec, msgs = setup
    tag(benchmark, f"multi-channel stream, {kind}", "hexfeat", label="plain stream")
    benchmark(_stream, plain[kind], rec, msgs)


@pytest.mark.parametrize("kind", KINDS)
def test_stream_fused(benchmark, setup, kind):
    _, models, _, _, rec, msgs = setup
    tag(
        benchmark,
        f"multi-channel stream, {kind}",
        "hexfeat",
        label="fused stream (proba, novelty, unknown, filter)",
        target="<= 1.1x plain",
    )
    out = benchmark(_stream, models[kind], rec, msgs, fusion=(0.05, 1.0))
    assert all(r.proba is not None for r in out if not r.skipped)
