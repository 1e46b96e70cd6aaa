"""Hostile :class:`hexfeat.evaluation.study.GaitModels` files (and model paths): every file
:meth:`GaitModels.load` cannot use is a :class:`ModelFormatError` naming the file and
the field, never a raw ``TypeError``/``OverflowError``/``RecursionError``, and never a
model that loads but cannot predict (NaN gait codes, no gait, a gait column outside
the columns, a model of another feature count, a gait given twice)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from sklearn.naive_bayes import GaussianNB
from sklearn.svm import SVC

import hexfeat
from hexfeat.errors import HexfeatError, InputError, ModelFormatError
from hexfeat.evaluation.study import (
    GaitConditionedClassifier,
    GaitModels,
    export_estimator,
    with_gait,
)


def _fitted() -> tuple[GaitConditionedClassifier, np.ndarray]:
    """Three gaits on 3 features: two with a naive Bayes each, one of a single class."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(180, 3))
    gaits = ["walk", "trot", "bound"] * 60
    y = np.where(X[:, 0] > 0, "rubber", "foil").astype(object)
    y[2::3] = "foil"  # bound: one class, answered by a constant
    Xg, _ = with_gait(X, gaits)
    return GaitConditionedClassifier(GaussianNB()).fit(Xg, y.astype(str)), Xg


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    clf, Xg = _fitted()
    models = clf.to_rust(["a", "b", "c"])
    path = tmp_path_factory.mktemp("gait-models") / "gaits.json"
    models.save(path)
    text = path.read_text(encoding="utf-8")
    return {"clf": clf, "X": Xg, "text": text, "doc": json.loads(text)}


def _write(tmp: Path, doc_or_text: Any, name: str = "gaits.json") -> Path:
    p = tmp / name
    text = doc_or_text if isinstance(doc_or_text, str) else json.dumps(doc_or_text)
    p.write_text(text, encoding="utf-8")
    return p


def _refused(path: Path, *fields: str) -> ModelFormatError:
    before = path.read_bytes() if path.is_file() else None
    with pytest.raises(ModelFormatError) as exc:
        GaitModels.load(path)
    msg = str(exc.value)
    assert str(path) in msg, msg
    for f in fields:
        assert f in msg, (f, msg)
    if before is not None:
        assert path.read_bytes() == before  # the file is not touched
    return exc.value


def test_a_good_file_loads_and_predicts_as_the_classifier(good, tmp_path):
    back = GaitModels.load(_write(tmp_path, good["text"]))
    np.testing.assert_array_equal(back.predict(good["X"]), good["clf"].predict(good["X"]))
    assert back.gait_column == 3 and back.n_features_in == 4
    assert sorted(back.models) == [0.0, 1.0, 2.0]


def _edit(doc: dict[str, Any], **fields: Any) -> dict[str, Any]:
    out = json.loads(json.dumps(doc))
    out.update(fields)
    return out


@pytest.mark.parametrize(
    ("fields", "where"),
    [
        ({"gait_column": "x"}, "gait_column"),
        ({"gait_column": 1000}, "gait_column"),
        ({"gait_column": -1000}, "gait_column"),
        ({"gait_column": 1.5}, "gait_column"),
        ({"gait_column": True}, "gait_column"),
        ({"gait_column": None}, "gait_column"),
        ({"n_features_in": -3}, "n_features_in"),
        ({"n_features_in": 0}, "n_features_in"),
        ({"n_features_in": 1}, "n_features_in"),
        ({"n_features_in": 10**12}, "n_features_in"),
        ({"n_features_in": "4"}, "n_features_in"),
        ({"n_features_in": 9, "gait_column": 8}, "a model of 3 features"),
        ({"gaits": []}, "gaits"),
        ({"gaits": {}}, "gaits"),
        ({"gaits": None}, "gaits"),
        ({"gaits": [1, 2]}, "gaits[0]"),
        ({"version": True}, "version"),
        ({"version": 2}, "version"),
        ({"version": "1"}, "version"),
        ({"extra": 1}, "extra"),
    ],
)
def test_fields_it_cannot_use(good, tmp_path, fields, where):
    _refused(_write(tmp_path, _edit(good["doc"], **fields)), where)


def _entry(good: dict[str, Any], i: int, **fields: Any) -> dict[str, Any]:
    doc = json.loads(good["text"])
    doc["gaits"][i].update(fields)
    return doc


@pytest.mark.parametrize("gait", [math.nan, math.inf, -math.inf, "walk", None, True, [0], {"g": 0}])
def test_a_gait_code_that_is_not_a_finite_number(good, tmp_path, gait):
    # json.dumps writes NaN and Infinity, as Python's json module reads them
    _refused(_write(tmp_path, _entry(good, 1, gait=gait)), "gaits[1].gait")


@pytest.mark.parametrize("literal", ["1e400", "-1e400", "NaN", "Infinity", "-Infinity", "1" * 5000])
@pytest.mark.parametrize("field", ["gait_column", "n_features_in", "gait"])
def test_numbers_json_cannot_hold(good, tmp_path, literal, field):
    """Overflowing and non-finite literals (``int(1e400)`` was an OverflowError)."""
    if field == "gait":
        text = good["text"].replace('"gait": 1.0', f'"gait": {literal}', 1)
    else:
        text = good["text"].replace(f'"{field}": {good["doc"][field]}', f'"{field}": {literal}')
    assert text != good["text"]
    _refused(_write(tmp_path, text))


def test_a_gait_given_twice(good, tmp_path):
    doc = json.loads(good["text"])
    doc["gaits"].append(dict(doc["gaits"][0]))  # the second used to win silently
    err = _refused(_write(tmp_path, doc), "gaits[3].gait", "twice")
    assert "0.0" in str(err)
    doc["gaits"][3]["gait"] = 0  # the same code written as an integer
    _refused(_write(tmp_path, doc), "gaits[3].gait", "twice")


def test_a_model_of_another_feature_count(good, tmp_path):
    """A 660-feature model inside a 9-column GaitModels (8 features besides the gait)."""
    rng = np.random.default_rng(1)
    X = rng.normal(size=(40, 660))
    y = np.where(X[:, 0] > 0, "a", "b")
    big = hexfeat.GaussianNaiveBayes.from_sklearn(GaussianNB().fit(X, y))
    doc = _edit(good["doc"], n_features_in=9, gait_column=8)
    doc["gaits"] = [{"gait": 0.0, "model": big.to_json(), "constant": None}]
    err = _refused(_write(tmp_path, doc), "gaits[0].model", "660")
    assert "8" in str(err)
    # and an SVM of 3 features among naive Bayes models of 3: fine
    svm = export_estimator(SVC(kernel="linear").fit(X[:, :3], y), ["a", "b", "c"])
    doc = json.loads(good["text"])
    doc["gaits"][0]["model"] = svm.to_json()
    assert GaitModels.load(_write(tmp_path, doc)).models[0.0].n_features_in_ == 3


@pytest.mark.parametrize(
    ("model", "constant", "what"),
    [
        (None, None, "constant"),  # no model and no class to answer with
        (None, [1], "constant"),
        (7, None, "model"),
        ({"format": "hexfeat-gaussian-nb"}, None, "model"),
        ("not json", None, "model"),
        ('{"format": "other"}', None, "model"),
        ("[" * 100_000 + "]" * 100_000, None, "model"),
        ('{"format": "hexfeat-linear-ovo-svm", "version": 1}', None, "model"),
    ],
)
def test_entries_it_cannot_use(good, tmp_path, model, constant, what):
    _refused(_write(tmp_path, _entry(good, 0, model=model, constant=constant)), f"gaits[0].{what}")


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"\xff\xfe\x00",
        b"[]",
        b"null",
        b"[" * 100_000 + b"]" * 100_000,
        b'{"a": ' * 100_000 + b"1" + b"}" * 100_000,
        b'{"format": "hexfeat-gait-models", "version": 1, "gaits": ' + b"[" * 100_000,
    ],
    ids=["empty", "binary", "list", "null", "deep-lists", "deep-objects", "deep-gaits"],
)
def test_files_that_are_not_gait_models(tmp_path, content):
    p = tmp_path / "gaits.json"
    p.write_bytes(content)
    _refused(p)


def test_a_directory(tmp_path):
    _refused(tmp_path, "directory")
    with pytest.raises(ModelFormatError, match="directory"):
        hexfeat.load_model(tmp_path)
    with pytest.raises(ModelFormatError, match="directory"):
        hexfeat.GaussianNaiveBayes.load(tmp_path)


# --- the campaign: any JSON value in any field, and damaged bytes -------------------

JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.just(10**400)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)


def _loads_or_refuses(path: Path, X: np.ndarray) -> None:
    try:
        models = GaitModels.load(path)
    except ModelFormatError as exc:
        assert str(path) in str(exc)
        return
    # what loads can predict rows of its own width (or names the unknown gait code)
    rows = np.zeros((2, models.n_features_in))
    rows[:, models.gait_column] = next(iter(models.models))
    assert models.predict(rows).shape == (2,)
    if X.shape[1] == models.n_features_in:
        try:
            assert models.predict(X).shape == (X.shape[0],)
        except InputError as exc:  # a gait code of X the edited file no longer has
            assert "unknown gait code" in str(exc)


@given(
    where=st.sampled_from(
        ["gait_column", "n_features_in", "gaits", "version", "g.gait", "g.model", "g.constant"]
    ),
    value=JSON,
    entry=st.integers(0, 2),
)
def test_campaign_any_value_in_any_field(good, tmp_path_factory, where, value, entry):
    doc = json.loads(good["text"])
    if where.startswith("g."):
        doc["gaits"][entry][where[2:]] = value
    else:
        doc[where] = value
    path = _write(tmp_path_factory.mktemp("campaign"), doc)
    _loads_or_refuses(path, good["X"])


@given(
    at=st.floats(0.0, 1.0, exclude_max=True),
    cut=st.booleans(),
    junk=st.binary(min_size=1, max_size=16),
)
def test_campaign_damaged_bytes(good, tmp_path_factory, at, cut, junk):
    data = good["text"].encode()
    i = int(at * len(data))
    damaged = data[:i] if cut else data[:i] + junk + data[i + len(junk) :]
    path = tmp_path_factory.mktemp("campaign") / "gaits.json"
    path.write_bytes(damaged)
    try:
        _loads_or_refuses(path, good["X"])
    except HexfeatError as exc:  # pragma: no cover - a failure to report
        raise AssertionError(f"{type(exc).__name__} after loading: {exc}") from exc
