"""The fast paths of the per-window budget compute what the plain ones do.

- One-vector SVM decisions (AVX2 where the CPU has it, else plain code) equal, bit for
  bit, a NumPy re-computation in the documented summation order: eight partial sums
  over the feature index modulo 8, folded ``((0+1)+(2+3))+((4+5)+(6+7))``, the last
  ``n % 8`` products added in turn.
- Streaming results carry every field of :class:`hexfeat.StreamResult`.
- ``t_start`` as a Python float, a NumPy float or an int gives the same features.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import synthetic


def dot8(w: np.ndarray, x: np.ndarray) -> float:
    """``w . x`` in the core's order, every step an IEEE double operation."""
    n = len(x)
    whole = n - n % 8
    p = w[:whole] * x[:whole]
    acc = np.zeros(8)
    for row in p.reshape(-1, 8):  # one chunk after another, lane by lane
        acc = acc + row
    a = [float(v) for v in acc]
    s = ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
    for wi, xi in zip(w[whole:], x[whole:], strict=True):
        s += float(wi) * float(xi)
    return s


@pytest.mark.parametrize("n_features", [660, 8, 13, 3])
@pytest.mark.parametrize("n_classes", [2, 3, 5])
def test_one_vector_decisions_in_the_documented_order(n_features, n_classes):
    rng = np.random.default_rng(n_features * 10 + n_classes)
    X = rng.normal(size=(40 * n_classes, n_features)) * rng.uniform(0.5, 50.0, n_features)
    y = np.repeat(np.arange(n_classes), 40)
    X += y[:, None] * rng.normal(size=n_features)
    scaler = StandardScaler().fit(X)
    svc = SVC(kernel="linear", decision_function_shape="ovo").fit(scaler.transform(X), y)
    names = [f"f{i}" for i in range(n_features)]
    model = hexfeat.LinearOvoSvm.from_sklearn(svc, scaler, feature_names=names)
    # the scaler folded into the weights as the core folds it
    fc = svc.coef_ / scaler.scale_
    fi = [float(b) - dot8(w, scaler.mean_) for w, b in zip(fc, svc.intercept_, strict=True)]
    for x in X[:: max(1, len(X) // 25)]:
        want = np.array([dot8(w, x) + b for w, b in zip(fc, fi, strict=True)])
        got = model.decision_function(x)[0]
        assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
        # and against scikit-learn, to its documented tolerance
        ref = svc.decision_function(scaler.transform(x[None, :]))[0]
        np.testing.assert_allclose(got if n_classes > 2 else got[:1], np.atleast_1d(ref), 1e-9)


def test_stream_results_have_every_field():
    logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=12.0, seed=4)
    model = hexfeat.train(logs, labels)
    t, goal, actual = synthetic.servo_log(12.0, seed=9)
    stream = hexfeat.StreamingClassifier(model, keep_features=True)
    results = stream.push(t, goal, actual) + stream.finish()
    assert results
    names = {f.name for f in dataclasses.fields(hexfeat.StreamResult)}
    for r in results:
        assert set(vars(r)) == names
        rebuilt = hexfeat.StreamResult(**vars(r))
        assert repr(rebuilt) == repr(r)
        with pytest.raises(dataclasses.FrozenInstanceError):
            r.label = "x"  # type: ignore[misc]


def test_t_start_of_any_real_type_gives_the_same_features():
    t, goal, actual = synthetic.servo_log(8.0, seed=2)
    want = hexfeat.window_features(t, goal, actual, 3.0)
    for t_start in (3, np.float64(3.0), np.float32(3.0), np.int64(3), 3.0):
        got = hexfeat.window_features(t, goal, actual, t_start)
        assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
    for bad in (True, "3", 3j, [3.0]):
        with pytest.raises(hexfeat.errors.ShapeError, match="t_start"):
            hexfeat.window_features(t, goal, actual, bad)
