"""Hostile per-gait model files (``"hexfeat-per-gait"``, :class:`hexfeat.PerGaitModel`)
and model paths: every file the core cannot use is a :class:`ModelFormatError` naming
the file (and the field, where the file still parses), never a raw
``TypeError``/``OverflowError``/``RecursionError`` or a panic, and never a model that
loads but cannot predict. The field-by-field edits with a recomputed checksum are the
core's tests (``crates/hexfeat-core/src/model/any_model/tests.rs``); here the files are
damaged as a user's disk or editor would damage them."""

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

import hexfeat
from hexfeat.errors import HexfeatError, InputError, ModelFormatError
from hexfeat.evaluation.study import GaitConditionedClassifier, GaitModels, with_gait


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
    for load in (GaitModels.load, hexfeat.load_model):
        with pytest.raises(ModelFormatError) as exc:
            load(path)
        msg = str(exc.value)
        assert str(path) in msg, msg
        assert len(msg.splitlines()) == 1, msg
        for f in fields:
            assert f in msg, (f, msg)
    if before is not None:
        assert path.read_bytes() == before  # the file is not touched
    return exc.value


def test_a_good_file_loads_and_predicts_as_the_classifier(good, tmp_path):
    back = GaitModels.load(_write(tmp_path, good["text"]))
    assert isinstance(back, hexfeat.PerGaitModel)
    np.testing.assert_array_equal(back.predict(good["X"]), good["clf"].predict(good["X"]))
    assert back.gait_column == 3 and back.n_features_in == 4
    assert sorted(back.models) == [0.0, 1.0, 2.0]
    assert back.constant == {0.0: "foil"}
    # re-indenting is fine: the checksum is over the content
    again = json.dumps(good["doc"], indent=4)
    np.testing.assert_array_equal(
        hexfeat.load_model(_write(tmp_path, again)).predict(good["X"]),
        good["clf"].predict(good["X"]),
    )


def _edit(doc: dict[str, Any], **fields: Any) -> dict[str, Any]:
    out = json.loads(json.dumps(doc))
    out["model"].update(fields)
    return out


@pytest.mark.parametrize(
    "fields",
    [
        {"gait_column": "x"},
        {"gait_column": 1000},
        {"gait_column": -1},
        {"gait_column": 1.5},
        {"gait_column": True},
        {"gaits": []},
        {"gaits": {}},
        {"gaits": None},
        {"gaits": [1, 2]},
        {"extra": 1},
        {"classes": ["foil"]},
    ],
)
def test_edited_fields_are_refused(good, tmp_path, fields):
    """An edited field: the checksum (or the payload's parse) refuses it."""
    _refused(_write(tmp_path, _edit(good["doc"], **fields)))


@pytest.mark.parametrize(
    ("key", "value", "where"),
    [
        ("version", 2, "version 2"),
        ("version", "1", "version"),
        ("format", "hexfeat-gait-models", "hexfeat-gait-models"),
        ("checksum", "fnv1a64:0000000000000000", "checksum"),
    ],
)
def test_envelope_fields(good, tmp_path, key, value, where):
    doc = json.loads(good["text"])
    doc[key] = value
    _refused(_write(tmp_path, doc), where)


@pytest.mark.parametrize("gait", [math.nan, math.inf, -math.inf, "walk", None, True, [0]])
def test_a_gait_code_that_is_not_a_finite_number(good, tmp_path, gait):
    doc = json.loads(good["text"])
    doc["model"]["gaits"][1]["gait"] = gait
    _refused(_write(tmp_path, doc))


@pytest.mark.parametrize("literal", ["1e400", "-1e400", "NaN", "Infinity", "-Infinity", "1" * 5000])
@pytest.mark.parametrize("field", ["gait_column", "gait"])
def test_numbers_json_cannot_hold(good, tmp_path, literal, field):
    """Overflowing and non-finite literals."""
    if field == "gait":
        text = good["text"].replace('"gait": 1.0', f'"gait": {literal}', 1)
    else:
        text = good["text"].replace('"gait_column": 3', f'"gait_column": {literal}')
    assert text != good["text"]
    _refused(_write(tmp_path, text))


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"\xff\xfe\x00",
        b"[]",
        b"null",
        b"[" * 100_000 + b"]" * 100_000,
        b'{"a": ' * 100_000 + b"1" + b"}" * 100_000,
        b'{"format": "hexfeat-per-gait", "version": 1, "model": {"gaits": ' + b"[" * 100_000,
    ],
    ids=["empty", "binary", "list", "null", "deep-lists", "deep-objects", "deep-gaits"],
)
def test_files_that_are_not_per_gait_models(tmp_path, content):
    p = tmp_path / "gaits.json"
    p.write_bytes(content)
    _refused(p)


def test_a_deeply_nested_gait_model(good, tmp_path):
    """A gait's model nested past the parser's depth: refused, no stack overflow."""
    deep = "[" * 100_000 + "]" * 100_000
    text = good["text"].replace('"constant": "foil"', f'"model": {deep}', 1)
    assert text != good["text"]
    _refused(_write(tmp_path, text))


def test_a_directory(tmp_path):
    _refused(tmp_path, "directory")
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
        models = hexfeat.load_model(path)
    except ModelFormatError as exc:
        assert str(path) in str(exc)
        return
    # what loads can predict rows of its own width (or names the unknown gait code)
    assert isinstance(models, hexfeat.PerGaitModel)
    rows = np.zeros((2, models.n_features_in_))
    rows[:, models.gait_column] = models.gaits[0]
    assert models.predict(rows).shape == (2,)
    if X.shape[1] == models.n_features_in_:
        try:
            assert models.predict(X).shape == (X.shape[0],)
        except InputError as exc:  # a gait code of X the edited file no longer has
            assert "gait code" in str(exc)


@given(
    where=st.sampled_from(
        ["gait_column", "feature_names", "gaits", "classes", "g.gait", "g.model", "g.constant"]
    ),
    value=JSON,
    entry=st.integers(0, 2),
)
def test_campaign_any_value_in_any_field(good, tmp_path_factory, where, value, entry):
    doc = json.loads(good["text"])
    if where.startswith("g."):
        doc["model"]["gaits"][entry][where[2:]] = value
    else:
        doc["model"][where] = value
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
