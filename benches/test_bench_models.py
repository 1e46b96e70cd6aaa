"""RBF SVM and Gaussian naive Bayes prediction: hexfeat (Rust) against scikit-learn.

A BorealTC-sized problem: 190 features (19 period features x 10 channels), 5 classes,
1 500 training rows; ``Pipeline(StandardScaler(), SVC(kernel="rbf", C=1,
gamma="auto"))`` (the paper's settings, :func:`hexfeat.models.exported.paper_svm`) and
``GaussianNB()``. Cases, each hexfeat vs scikit-learn's ``predict`` of the same fitted
estimator (the baseline), the ratio in the report:

1. RBF, one vector (the robot's case: one window, one label).
2. RBF, 10 000 vectors in one call.
3. naive Bayes, one vector.
4. naive Bayes, 10 000 vectors.

Target: faster than scikit-learn in every case (ratio > 1).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bench_meta import tag
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.models.exported import paper_svm

N_FEATURES, N_CLASSES, N_TRAIN, N_BATCH, N_CYCLED = 190, 5, 1_500, 10_000, 32


def _rows(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = rng.integers(0, N_CLASSES, size=n)
    centers = np.random.default_rng(0).normal(size=(N_CLASSES, N_FEATURES))
    X = centers[y] * 0.6 + rng.normal(size=(n, N_FEATURES)) * 2.0 + 5.0
    return np.ascontiguousarray(X), np.asarray(["asphalt", "grass", "gravel", "sand", "snow"])[y]


@pytest.fixture(scope="module")
def fitted():
    X, y = _rows(N_TRAIN, 1)
    svc = paper_svm().fit(X, y)
    nb = GaussianNB().fit(X, y)
    Xt, _ = _rows(N_BATCH, 2)
    return {
        "svm": (svc, hexfeat.KernelOvoSvm.from_sklearn(svc)),
        "nb": (nb, hexfeat.GaussianNaiveBayes.from_sklearn(nb)),
        "X": Xt,
        "one": [np.ascontiguousarray(r) for r in Xt[:N_CYCLED]],
    }


CASES = {
    ("svm", 1): "RBF SVM predict: one vector of 190 features, 5 classes",
    ("svm", N_BATCH): "RBF SVM predict: 10 000 vectors of 190 features, 5 classes",
    ("nb", 1): "naive Bayes predict: one vector of 190 features, 5 classes",
    ("nb", N_BATCH): "naive Bayes predict: 10 000 vectors of 190 features, 5 classes",
}


def _tag(benchmark, kind: str, n: int, impl: str, label: str) -> None:
    tag(
        benchmark,
        CASES[(kind, n)],
        impl,
        items=n,
        unit="vector",
        target="faster than scikit-learn (ratio > 1)",
        label=label,
    )


@pytest.mark.parametrize("kind", ["svm", "nb"])
@pytest.mark.benchmark(group="models 1 one vector", min_time=0.0002, warmup=True)
def test_one_vector_hexfeat(benchmark, fitted, kind):
    est, model = fitted[kind]
    for x in fitted["one"][:8]:
        assert model.predict(x)[0] == est.predict(x[None])[0]
    _tag(benchmark, kind, 1, "hexfeat", f"{type(model).__name__}.predict(x)")
    it = itertools.cycle(fitted["one"])
    out = benchmark(lambda: model.predict(next(it)))
    assert out.shape == (1,)


@pytest.mark.parametrize("kind", ["svm", "nb"])
@pytest.mark.benchmark(group="models 1 one vector", warmup=True)
def test_one_vector_sklearn(benchmark, fitted, kind):
    est, _ = fitted[kind]
    _tag(benchmark, kind, 1, "baseline", f"scikit-learn {type(est).__name__}.predict(x[None])")
    rows = [x[None] for x in fitted["one"]]
    it = itertools.cycle(rows)
    out = benchmark(lambda: est.predict(next(it)))
    assert out.shape == (1,)


@pytest.mark.parametrize("kind", ["svm", "nb"])
@pytest.mark.benchmark(group="models 2 10 000 vectors", min_rounds=5, warmup=True)
def test_batch_hexfeat(benchmark, fitted, kind):
    est, model = fitted[kind]
    X = fitted["X"]
    np.testing.assert_array_equal(model.predict(X[:500]), est.predict(X[:500]))
    _tag(benchmark, kind, N_BATCH, "hexfeat", f"{type(model).__name__}.predict(X)")
    out = benchmark(model.predict, X)
    assert out.shape == (N_BATCH,)


@pytest.mark.parametrize("kind", ["svm", "nb"])
@pytest.mark.benchmark(group="models 2 10 000 vectors", min_rounds=3)
def test_batch_sklearn(benchmark, fitted, kind):
    est, _ = fitted[kind]
    _tag(benchmark, kind, N_BATCH, "baseline", f"scikit-learn {type(est).__name__}.predict(X)")
    out = benchmark(est.predict, fitted["X"])
    assert out.shape == (N_BATCH,)
