"""Per-gait prediction: hexfeat's ``PerGaitModel`` (Rust routing) against scikit-learn's
``GaitConditionedClassifier`` (the same fitted per-gait estimators, the baseline).

A BorealTC-sized problem with gaits: 190 features and a gait column, 3 gaits, 5
classes, 1 500 training rows; per gait the paper's naive Bayes (``GaussianNB()``).
Cases, the ratio in the report:

1. one vector (one window of a robot walking in one gait);
2. 10 000 vectors of mixed gaits in one call.

Target: faster than scikit-learn in every case (ratio > 1).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bench_meta import tag
from sklearn.naive_bayes import GaussianNB

from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait

N_FEATURES, N_CLASSES, N_GAITS, N_TRAIN, N_BATCH, N_CYCLED = 190, 5, 3, 1_500, 10_000, 32
CASES = {
    1: "per-gait naive Bayes predict: one vector of 190 features and its gait",
    N_BATCH: "per-gait naive Bayes predict: 10 000 vectors of 190 features, 3 gaits",
}


def _rows(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = rng.integers(0, N_CLASSES, size=n)
    gait = rng.integers(0, N_GAITS, size=n)
    centers = np.random.default_rng(0).normal(size=(N_GAITS, N_CLASSES, N_FEATURES))
    X = centers[gait, y] * 0.6 + rng.normal(size=(n, N_FEATURES)) * 2.0 + 5.0
    Xg, _ = with_gait(X, gait.tolist())
    return np.ascontiguousarray(Xg), np.asarray(["asphalt", "grass", "gravel", "sand", "snow"])[y]


@pytest.fixture(scope="module")
def fitted():
    X, y = _rows(N_TRAIN, 1)
    clf = GaitConditionedClassifier(GaussianNB()).fit(X, y)
    Xt, _ = _rows(N_BATCH, 2)
    return {
        "clf": clf,
        "model": clf.to_rust(),
        "X": Xt,
        "one": [np.ascontiguousarray(r) for r in Xt[:N_CYCLED]],
    }


def _tag(benchmark, n: int, impl: str, label: str) -> None:
    tag(
        benchmark,
        CASES[n],
        impl,
        items=n,
        unit="vector",
        target="faster than scikit-learn (ratio > 1)",
        label=label,
    )


@pytest.mark.benchmark(group="per-gait 1 one vector", min_time=0.0002, warmup=True)
def test_one_vector_hexfeat(benchmark, fitted):
    clf, model = fitted["clf"], fitted["model"]
    for x in fitted["one"][:8]:
        assert model.predict(x)[0] == clf.predict(x[None])[0]
    _tag(benchmark, 1, "hexfeat", "PerGaitModel.predict(x)")
    it = itertools.cycle(fitted["one"])
    assert benchmark(lambda: model.predict(next(it))).shape == (1,)


@pytest.mark.benchmark(group="per-gait 1 one vector", warmup=True)
def test_one_vector_sklearn(benchmark, fitted):
    clf = fitted["clf"]
    _tag(benchmark, 1, "baseline", "scikit-learn GaitConditionedClassifier.predict(x[None])")
    it = itertools.cycle([x[None] for x in fitted["one"]])
    assert benchmark(lambda: clf.predict(next(it))).shape == (1,)


@pytest.mark.benchmark(group="per-gait 2 10 000 vectors", min_rounds=5, warmup=True)
def test_batch_hexfeat(benchmark, fitted):
    clf, model, X = fitted["clf"], fitted["model"], fitted["X"]
    np.testing.assert_array_equal(model.predict(X[:500]), clf.predict(X[:500]))
    _tag(benchmark, N_BATCH, "hexfeat", "PerGaitModel.predict(X)")
    assert benchmark(model.predict, X).shape == (N_BATCH,)


@pytest.mark.benchmark(group="per-gait 2 10 000 vectors", min_rounds=3)
def test_batch_sklearn(benchmark, fitted):
    clf = fitted["clf"]
    _tag(benchmark, N_BATCH, "baseline", "scikit-learn GaitConditionedClassifier.predict(X)")
    assert benchmark(clf.predict, fitted["X"]).shape == (N_BATCH,)
