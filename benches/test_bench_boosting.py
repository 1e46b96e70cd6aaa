"""Gradient-boosted trees in Rust against scikit-learn, and the cost of probabilities
with the novelty score against ``predict`` (issue 18: at most 2x).

A BorealTC-sized problem of the shipped feature set's width: 304 features (the
``transfer`` set: 19 period features of 10 channels and of 6 gravity-aligned ones),
5 classes, 1 500 training rows in 10 groups. Models:
``HistGradientBoostingClassifier(max_iter=50, learning_rate=0.1, max_leaf_nodes=8,
l2_regularization=1, early_stopping=False)`` (the grouped evaluation's ``hgb`` family,
exported as :class:`hexfeat.GradientBoostedTrees`) and ``GaussianNB()`` (the shipped
family), each carrying the ``loglik`` novelty score (:func:`hexfeat.with_novelty`).
Cases (the report's ratio is baseline / hexfeat):

1. trees ``predict``, one vector and 10 000 vectors: hexfeat against scikit-learn's
   ``predict`` of the same fitted model (the baseline; target: faster, ratio > 1);
2. ``proba_and_novelty`` (one call into Rust: probabilities and novelty score) against
   the same model's Rust ``predict`` (the baseline here; target ≤ 2x predict, ratio
   ≥ 0.5), for the trees and naive Bayes, one vector, 100 and 10 000 (naive Bayes
   computes both joint log likelihoods in one pass over the rows); scikit-learn's
   ``predict_proba`` alone beside it for context.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bench_meta import tag
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.naive_bayes import GaussianNB

import hexfeat

N_FEATURES, N_CLASSES, N_TRAIN, N_BATCH, N_CYCLED = 304, 5, 1_500, 10_000, 32
N_SMALL = 100  # a small batch: below the parallel pass's chunk of 256 rows
LABELS = np.asarray(["asphalt", "flooring", "ice", "sandy_loam", "snow"])


def _rows(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = rng.integers(0, N_CLASSES, size=n)
    centers = np.random.default_rng(0).normal(size=(N_CLASSES, N_FEATURES))
    X = centers[y] * 0.6 + rng.normal(size=(n, N_FEATURES)) * 2.0 + 5.0
    return np.ascontiguousarray(X), LABELS[y]


@pytest.fixture(scope="module")
def fitted():
    X, y = _rows(N_TRAIN, 1)
    groups = np.arange(N_TRAIN) % 10
    hgb = HistGradientBoostingClassifier(
        max_iter=50,
        learning_rate=0.1,
        max_leaf_nodes=8,
        l2_regularization=1.0,
        early_stopping=False,
        random_state=0,
    ).fit(X, y)
    nb = GaussianNB().fit(X, y)
    names = [f"x{i}" for i in range(N_FEATURES)]
    models = {}
    for kind, est in (("trees", hgb), ("nb", nb)):
        m = hexfeat.models.exported.export_sklearn(est, names)
        models[kind] = (est, hexfeat.with_novelty(m, X, y, groups))
    Xt, _ = _rows(N_BATCH, 2)
    return {"models": models, "X": Xt, "one": [np.ascontiguousarray(r) for r in Xt[:N_CYCLED]]}


NAME = {"trees": "boosted trees", "nb": "naive Bayes"}
SHAPE = f"{N_FEATURES} features, {N_CLASSES} classes"


def _case(kind: str, what: str, n: int) -> str:
    rows = "one vector" if n == 1 else f"{n:,} vectors".replace(",", " ")
    return f"{NAME[kind]} {what}: {rows} of {SHAPE}"


def _calls(fitted, n: int):
    if n == 1:
        it = itertools.cycle(fitted["one"])
        return lambda f: lambda: f(next(it))
    X = fitted["X"] if n == N_BATCH else np.ascontiguousarray(fitted["X"][:n])
    return lambda f: lambda: f(X)


@pytest.mark.parametrize("n", [1, N_BATCH])
@pytest.mark.benchmark(group="boosted trees predict", min_time=0.0002, warmup=True)
def test_trees_predict_hexfeat(benchmark, fitted, n):
    _, model = fitted["models"]["trees"]
    case = _case("trees", "predict", n)
    target = "faster than scikit-learn (ratio > 1)"
    label = "GradientBoostedTrees.predict(x)" if n == 1 else "GradientBoostedTrees.predict(X)"
    tag(benchmark, case, "hexfeat", items=n, unit="vector", target=target, label=label)
    benchmark.extra_info["target_min_ratio"] = 1.0
    out = benchmark(_calls(fitted, n)(model.predict))
    assert out.shape == (n,)


@pytest.mark.parametrize("n", [1, N_BATCH])
@pytest.mark.benchmark(group="boosted trees predict", min_time=0.0002, warmup=True)
def test_trees_predict_sklearn(benchmark, fitted, n):
    est, _ = fitted["models"]["trees"]
    label = "scikit-learn HistGradientBoostingClassifier.predict"
    tag(benchmark, _case("trees", "predict", n), "baseline", items=n, unit="vector", label=label)
    f = (lambda x: est.predict(x[None])) if n == 1 else est.predict
    out = benchmark(_calls(fitted, n)(f))
    assert out.shape == (n,)


@pytest.mark.parametrize("kind", ["trees", "nb"])
@pytest.mark.parametrize("n", [1, N_SMALL, N_BATCH])
@pytest.mark.benchmark(group="proba and novelty against predict", min_time=0.0002, warmup=True)
def test_proba_novelty(benchmark, fitted, kind, n):
    _, model = fitted["models"][kind]
    case = _case(kind, "proba_and_novelty against predict", n)
    tag(
        benchmark,
        case,
        "hexfeat",
        items=n,
        unit="vector",
        target="≤ 2× predict (ratio ≥ 0.5)",
        label=f"{type(model).__name__}.proba_and_novelty",
    )
    benchmark.extra_info["target_min_ratio"] = 0.5
    p, s = benchmark(_calls(fitted, n)(model.proba_and_novelty))
    assert p.shape == (n, N_CLASSES) and s.shape == (n,)


@pytest.mark.parametrize("kind", ["trees", "nb"])
@pytest.mark.parametrize("n", [1, N_SMALL, N_BATCH])
@pytest.mark.benchmark(group="proba and novelty against predict", min_time=0.0002, warmup=True)
def test_predict_reference(benchmark, fitted, kind, n):
    _, model = fitted["models"][kind]
    case = _case(kind, "proba_and_novelty against predict", n)
    label = f"{type(model).__name__}.predict (the budget's reference)"
    tag(benchmark, case, "baseline", items=n, unit="vector", label=label)
    out = benchmark(_calls(fitted, n)(model.predict))
    assert out.shape == (n,)


@pytest.mark.parametrize("kind", ["trees", "nb"])
@pytest.mark.parametrize("n", [1, N_SMALL, N_BATCH])
@pytest.mark.benchmark(group="proba and novelty against predict", min_time=0.0002, warmup=True)
def test_proba_sklearn(benchmark, fitted, kind, n):
    est, _ = fitted["models"][kind]
    case = _case(kind, "proba_and_novelty against predict", n)
    label = f"scikit-learn {type(est).__name__}.predict_proba"
    tag(benchmark, case, "sklearn", items=n, unit="vector", label=label)
    f = (lambda x: est.predict_proba(x[None])) if n == 1 else est.predict_proba
    out = benchmark(_calls(fitted, n)(f))
    assert out.shape == (n, N_CLASSES)
