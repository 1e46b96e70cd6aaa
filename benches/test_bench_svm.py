"""Linear one-vs-one SVM prediction (docs/math.md §2): hexfeat against a NumPy baseline.

A 5-class ``SVC(kernel="linear")`` on ``StandardScaler``-ed 660-feature windows, exported
with ``hexfeat.LinearOvoSvm.from_sklearn``. Baseline: ``numpy_baseline.NumpyOvoSvm``
(z-score, ``Z @ coef.T + intercept``, votes by bincount, argmax). scikit-learn itself
(``scaler.transform`` then ``svc.predict``) is timed too, for context.

Cases:

3a. one vector (660,). Target: median <= 2 us.
3b. 10 000 vectors (10 000, 660). Target: >= 5 M vectors/s, and within 1.5x of a bare
    ``X.sum()`` of the same array (timed beside it).
"""

from __future__ import annotations

import numpy as np
import pytest
from bench_meta import tag
from numpy_baseline import NumpyOvoSvm

ONE_CASE = "LinearOvoSvm.predict: 1 vector (660 features, 5 classes)"
BATCH_CASE = "LinearOvoSvm.predict: 10 000 vectors (660 features, 5 classes)"
SKLEARN_LABEL = "scikit-learn: scaler.transform + SVC.predict"


@pytest.fixture(scope="module")
def baseline(svm_setup):
    """The NumPy baseline, checked once (outside any timing) to equal scikit-learn."""
    base = NumpyOvoSvm.from_sklearn(svm_setup.svc, svm_setup.scaler)
    X = svm_setup.X
    want = svm_setup.svc.predict(svm_setup.scaler.transform(X))
    np.testing.assert_array_equal(base.predict(X), want)
    np.testing.assert_allclose(
        base.decision_function(X),
        svm_setup.svc.decision_function(svm_setup.scaler.transform(X)),
        rtol=1e-9,
        atol=1e-9,
    )
    assert len(set(want.tolist())) > 1, "degenerate test set: one class only"
    # and hexfeat agrees with both
    np.testing.assert_array_equal(svm_setup.model.predict(X), want)
    np.testing.assert_array_equal(svm_setup.model.predict(svm_setup.x1), want[:1])
    np.testing.assert_array_equal(base.predict(svm_setup.x1), want[:1])
    return base


def _tag_one(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        ONE_CASE,
        impl,
        items=1,
        unit="vector",
        target="median ≤ 2 µs",
        target_max_median_s=2e-6,
        label=label,
    )


def _tag_batch(benchmark, impl: str, label: str, n: int) -> None:
    tag(
        benchmark,
        BATCH_CASE,
        impl,
        items=n,
        unit="vector",
        target="≥ 5 M vectors/s",
        target_min_rate=5e6,
        label=label,
    )


# --- 3a: one vector -----------------------------------------------------------------------

ONE = dict(group="3a svm_predict_1", min_time=0.0002, warmup=True)


@pytest.mark.benchmark(**ONE)
def test_predict_one_hexfeat(benchmark, svm_setup, baseline):
    _tag_one(benchmark, "hexfeat", "hexfeat.LinearOvoSvm.predict")
    out = benchmark(svm_setup.model.predict, svm_setup.x1)
    assert out.shape == (1,)


@pytest.mark.benchmark(**ONE)
def test_predict_one_baseline(benchmark, svm_setup, baseline):
    _tag_one(benchmark, "baseline", "numpy_baseline.NumpyOvoSvm.predict")
    out = benchmark(baseline.predict, svm_setup.x1)
    assert out.shape == (1,)


@pytest.mark.benchmark(**ONE)
def test_predict_one_sklearn(benchmark, svm_setup, baseline):
    _tag_one(benchmark, "sklearn", SKLEARN_LABEL)
    svc, scaler = svm_setup.svc, svm_setup.scaler
    x = svm_setup.x1.reshape(1, -1)
    out = benchmark(lambda: svc.predict(scaler.transform(x)))
    assert out.shape == (1,)


# --- 3b: 10 000 vectors -------------------------------------------------------------------

BATCH = dict(group="3b svm_predict_10k", warmup=True)


@pytest.mark.benchmark(**BATCH)
def test_predict_batch_hexfeat(benchmark, svm_setup, baseline):
    X = svm_setup.X
    _tag_batch(benchmark, "hexfeat", "hexfeat.LinearOvoSvm.predict", len(X))
    out = benchmark(svm_setup.model.predict, X)
    assert out.shape == (len(X),)


@pytest.mark.benchmark(**BATCH)
def test_predict_batch_baseline(benchmark, svm_setup, baseline):
    X = svm_setup.X
    _tag_batch(benchmark, "baseline", "numpy_baseline.NumpyOvoSvm.predict", len(X))
    out = benchmark(baseline.predict, X)
    assert out.shape == (len(X),)


@pytest.mark.benchmark(**BATCH)
def test_predict_batch_sklearn(benchmark, svm_setup, baseline):
    X = svm_setup.X
    _tag_batch(benchmark, "sklearn", SKLEARN_LABEL, len(X))
    svc, scaler = svm_setup.svc, svm_setup.scaler
    out = benchmark(lambda: svc.predict(scaler.transform(X)))
    assert out.shape == (len(X),)


@pytest.mark.benchmark(**BATCH)
def test_predict_batch_floor(benchmark, svm_setup, baseline):
    # The yardstick: a bare X.sum() reads the same array once; batch prediction
    # should stay within 1.5x of it (the report lists only hexfeat/baseline/sklearn).
    X = svm_setup.X
    _tag_batch(benchmark, "floor", "X.sum() of the same array", len(X))
    out = benchmark(X.sum)
    assert np.isfinite(out)
