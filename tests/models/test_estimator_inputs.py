"""TerrainClassifier.fit refuses what predict refuses, with hexfeat errors (issue 7.9)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import hexfeat

CFG = hexfeat.FeatureConfig()


@pytest.fixture(scope="module")
def X() -> np.ndarray:
    return np.random.default_rng(0).normal(size=(12, CFG.n_features))


def _gen(n: int) -> Iterator[int]:
    return (i % 2 for i in range(n))


def test_generator_labels_are_read(X: np.ndarray) -> None:
    clf = hexfeat.TerrainClassifier().fit(X, _gen(len(X)))
    assert clf.classes_.tolist() == [0, 1]


@pytest.mark.parametrize(
    ("y", "error", "match"),
    [
        (None, hexfeat.InputError, "y: expected one label per row"),
        ("ab", hexfeat.InputError, "y: expected one label per row"),
        ([0, 1] * 3, hexfeat.InputError, "y: expected 12 labels"),
        ([1, "a"] * 6, hexfeat.ModelError, "1 strings and 1 integers"),
        ([True, False] * 6, hexfeat.ModelError, "y: labels must be all integers or all strings"),
        ([0.5, 1.5] * 6, hexfeat.ModelError, "y: labels must be all integers or all strings"),
        ([3] * 12, hexfeat.InputError, "at least two classes"),
    ],
)
def test_bad_labels_are_named(X: np.ndarray, y: Any, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        hexfeat.TerrainClassifier().fit(X, y)


def test_complex_X_is_refused_in_fit_as_in_predict(X: np.ndarray) -> None:
    y = [0, 1] * 6
    with pytest.raises(hexfeat.ShapeError, match="X: expected real numbers"):
        hexfeat.TerrainClassifier().fit(X + 0j, y)
    clf = hexfeat.TerrainClassifier().fit(X, y)
    with pytest.raises(hexfeat.ShapeError):
        clf.predict(X + 0j)


def test_non_finite_X_names_row_and_feature(X: np.ndarray) -> None:
    bad = X.copy()
    bad[4, 7] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match=r"row 4, feature 7"):
        hexfeat.TerrainClassifier().fit(bad, [0, 1] * 6)


def test_inputs_are_not_modified(X: np.ndarray) -> None:
    y = np.array(["a", "b"] * 6)
    X0, y0 = X.copy(), y.copy()
    hexfeat.TerrainClassifier().fit(X, y)
    np.testing.assert_array_equal(X, X0)
    np.testing.assert_array_equal(y, y0)
