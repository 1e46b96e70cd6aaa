"""The one-vector fast path of ``proba_and_novelty`` computes what the general path does.

For every model family that carries probabilities (naive Bayes and logistic regression
their own; the two SVMs and the boosted trees through a calibration map) and a novelty
score: a C-contiguous float64 vector, read in place in Rust, gives the same bits as the
general path (the vector as a ``(1, n)`` matrix) and as its row of a batch (the linear
SVM's batch rows to rounding only: its one-row decisions sum in another order, which
the general path shares); every other layout or dtype (a list, float32, int64,
big-endian, strided, read-only, ``(1, n)``, an ``ndarray`` subclass) gives the same bits
as the float64 values it holds, and no input is modified. The values themselves are
checked against scikit-learn in ``test_proba_novelty.py``; here the reference is the
general path's numbers.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB

import hexfeat
from hexfeat.errors import ModelError, ShapeError
from hexfeat.models.exported import export_sklearn, linear_svm, paper_svm
from tests.models.test_proba_novelty import data


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def same(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> bool:
    return all(
        x.shape == y.shape and np.array_equal(bits(x), bits(y)) for x, y in zip(a, b, strict=True)
    )


FAMILIES = {
    "naive Bayes": lambda X, y, g: export_sklearn(GaussianNB().fit(X, y)),
    "logistic": lambda X, y, g: export_sklearn(LogisticRegression(max_iter=3000).fit(X, y)),
    "kernel SVM": lambda X, y, g: hexfeat.calibrate(paper_svm(), X, y, g),
    "linear SVM": lambda X, y, g: hexfeat.calibrate(linear_svm(), X, y, g),
    "boosted trees": lambda X, y, g: hexfeat.calibrate(
        HistGradientBoostingClassifier(max_iter=15, max_leaf_nodes=6, random_state=0), X, y, g
    ),
}


@pytest.fixture(scope="module", params=list(FAMILIES))
def model(request):
    X, y, groups = data(3, seed=5)
    m = hexfeat.with_novelty(FAMILIES[request.param](X, y, groups), X, y, groups)
    assert m.has_proba and m.novelty_threshold is not None
    return m, X


def test_fast_path_is_the_general_path_bit_for_bit(model):
    m, X = model
    batch = m.proba_and_novelty(X)
    for i in range(0, len(X), 7):
        x = np.ascontiguousarray(X[i])
        assert m._native.proba_and_novelty_one(x) is not None  # the fast path is taken
        got = m.proba_and_novelty(x)
        assert got[0].shape == (1, len(m.classes_)) and got[1].shape == (1,)
        assert same(got, m._native.proba_and_novelty(x[None, :]))
        row = (batch[0][i : i + 1], batch[1][i : i + 1])
        if isinstance(m, hexfeat.LinearOvoSvm):
            # its one-row decisions sum in the documented order of test_fast_paths.py,
            # a batch's in blocks: a batch row agrees to rounding, not bit for bit
            # (as its predict); the one-row general path above is the bitwise reference
            for a, b in zip(got, row, strict=True):
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
        else:
            assert same(got, row)
        # and the two separate calls
        assert same(got, (m.predict_proba(x), m.novelty_score(x)))


class Sub(np.ndarray):
    pass


def layouts(x: np.ndarray):
    """``x`` in other layouts and dtypes, each with the float64 values it holds."""
    wide = np.repeat(x, 2)
    ro = x.copy()
    ro.flags.writeable = False
    yield "list", x.tolist(), x
    yield "float32", x.astype(np.float32), x.astype(np.float32).astype(np.float64)
    yield "int64", np.round(x).astype(np.int64), np.round(x)
    yield "big-endian", x.astype(">f8"), x
    yield "strided", wide[::2], x
    yield "reversed twice", x[::-1].copy()[::-1], x
    yield "read-only", ro, x
    yield "(1, n)", x[None, :].copy(), x
    yield "Fortran (1, n)", np.asfortranarray(x[None, :]), x
    yield "ndarray subclass", x.copy().view(Sub), x


def test_every_layout_gives_the_same_bits_and_is_left_alone(model):
    m, X = model
    x = np.ascontiguousarray(X[3])
    for name, arg, values in layouts(x):
        before = np.array(arg, copy=True)
        want = m._native.proba_and_novelty(np.ascontiguousarray(values)[None, :])
        assert same(m.proba_and_novelty(arg), want), name
        after = np.asarray(arg)
        assert after.dtype == before.dtype and np.array_equal(after, before), name
    assert same(m.proba_and_novelty(x), m._native.proba_and_novelty(x[None, :]))


def test_other_inputs_take_the_general_path_with_its_errors(model):
    m, X = model
    n = X.shape[1]
    native = m._native
    for arg in (X[0, :-1].copy(), X[0].astype(np.float32), X[:2], X[0].tolist(), X[0][::-1]):
        assert native.proba_and_novelty_one(arg) is None
    with pytest.raises(ModelError, match=f"X: the model expects {n} features per row, got {n + 1}"):
        m.proba_and_novelty(np.zeros(n + 1))
    with pytest.raises(ShapeError, match="X"):
        m.proba_and_novelty(np.zeros((2, 2, n)))


def test_without_a_novelty_score_the_fast_path_names_it():
    X, y, _ = data(3)
    m = export_sklearn(GaussianNB().fit(X, y))
    x = np.ascontiguousarray(X[0])
    p, s = m._native.proba_and_novelty_one(x)
    assert s is None and np.array_equal(bits(p), bits(m.predict_proba(x)))
    with pytest.raises(ModelError, match="novelty"):
        m.proba_and_novelty(x)
    svm = export_sklearn(paper_svm().fit(X, y))
    with pytest.raises(ModelError, match="calibration"):
        svm.proba_and_novelty(x)
