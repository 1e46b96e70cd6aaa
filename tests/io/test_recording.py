"""Recording files: round trip and clear errors for bad files."""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

import hexfeat.errors
from hexfeat.errors import InputError, NonFiniteError, RecordingFormatError
from hexfeat.io import recording
from hexfeat.io.recording import (
    MAX_META_DEPTH,
    ColumnError,
    DatasetError,
    MetadataError,
    Recording,
    RowError,
    read_dataset,
    read_recording,
    write_dataset,
    write_recording,
)

SERVOS = ["FL_coxa", "FL_femur", "FL_tibia", "FR_coxa", "FR_femur", "FR_tibia"]


def _recording(
    n: int = 50, per_servo_t: bool = True, seed: int = 0, location: str = "grass-01"
) -> Recording:
    rng = np.random.default_rng(seed)
    base = np.arange(n) * 0.05 + rng.uniform(-0.002, 0.002, n)
    t = base[:, None] + np.arange(6) * 0.0007 if per_servo_t else base
    goal = rng.integers(0, 1024, (n, 6)).astype(np.float64)
    actual = np.clip(goal + rng.integers(-20, 21, (n, 6)), 0, 1023).astype(np.float64)
    meta = {
        "robot": "phantomx-ax-mk2-sim",
        "servos": SERVOS,
        "units": {"t": "s", "goal": "ax12_tick", "actual": "ax12_tick"},
        "seed": seed,
        "location_params": {"friction": 0.8, "solref": [0.05, 0.5]},
    }
    return Recording(t=t, goal=goal, actual=actual, terrain="grass", location=location, meta=meta)


@pytest.mark.parametrize("per_servo_t", [True, False])
def test_round_trip(tmp_path: Path, per_servo_t: bool) -> None:
    rec = _recording(per_servo_t=per_servo_t)
    p = write_recording(rec, tmp_path / "r.csv")
    back = read_recording(p)
    assert back.terrain == "grass" and back.location == "grass-01"
    assert back.t.shape == rec.t.shape
    np.testing.assert_array_equal(back.t, rec.t)  # bit for bit, not to the microsecond
    np.testing.assert_array_equal(back.goal, rec.goal)
    np.testing.assert_array_equal(back.actual, rec.actual)
    assert back.meta["robot"] == "phantomx-ax-mk2-sim"
    assert back.meta["servos"] == SERVOS
    assert back.meta["seed"] == 0
    assert back.meta["location_params"] == {"friction": 0.8, "solref": [0.05, 0.5]}
    assert back.servos == SERVOS


def test_dataset_round_trip(tmp_path: Path) -> None:
    recs = [_recording(seed=i, location=f"grass-0{i // 2}") for i in range(4)]
    paths = write_dataset(recs, tmp_path / "ds")
    assert len(set(paths)) == 4
    assert (tmp_path / "ds" / "index.json").is_file()
    back = read_dataset(tmp_path / "ds")
    assert sorted(r.meta["seed"] for r in back) == [0, 1, 2, 3]
    assert sorted(r.location for r in back) == ["grass-00", "grass-00", "grass-01", "grass-01"]


def _write_bad(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.csv"
    p.write_text(text, encoding="utf-8")
    return p


def _good_text(tmp_path: Path) -> list[str]:
    p = write_recording(_recording(n=5), tmp_path / "good.csv")
    return p.read_text(encoding="utf-8").splitlines()


def test_missing_metadata(tmp_path: Path) -> None:
    lines = [ln for ln in _good_text(tmp_path) if not ln.startswith("# location:")]
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(MetadataError, match=r"bad\.csv.*missing metadata 'location'"):
        read_recording(p)


def test_not_a_recording(tmp_path: Path) -> None:
    p = _write_bad(tmp_path, "a,b,c\n1,2,3\n")
    with pytest.raises(MetadataError, match="not a hexfeat recording"):
        read_recording(p)


def test_bad_json_metadata(tmp_path: Path) -> None:
    lines = _good_text(tmp_path)
    i = next(k for k, ln in enumerate(lines) if ln.startswith("# terrain:"))
    lines[i] = "# terrain: grass"
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(MetadataError, match=rf"bad\.csv:{i + 1}: .*'terrain'.*not valid JSON"):
        read_recording(p)


def test_missing_column(tmp_path: Path) -> None:
    lines = _good_text(tmp_path)
    i = next(k for k, ln in enumerate(lines) if not ln.startswith("#"))
    lines[i] = lines[i].replace(",actual_FR_tibia", "")
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(ColumnError, match=rf"bad\.csv:{i + 1}: .*missing actual_FR_tibia"):
        read_recording(p)


def test_truncated_row(tmp_path: Path) -> None:
    lines = _good_text(tmp_path)
    lines[-1] = ",".join(lines[-1].split(",")[:7])
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(
        RowError, match=rf"bad\.csv:{len(lines)}: row truncated: 7 values, expected 18"
    ):
        read_recording(p)


@pytest.mark.parametrize("value", ["abc", "nan", "inf", ""])
def test_non_numeric(tmp_path: Path, value: str) -> None:
    lines = _good_text(tmp_path)
    cells = lines[-2].split(",")
    cells[4] = value
    lines[-2] = ",".join(cells)
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(RowError, match=rf"bad\.csv:{len(lines) - 1}: column 'goal_FL_femur'"):
        read_recording(p)


def test_no_rows(tmp_path: Path) -> None:
    lines = [ln for ln in _good_text(tmp_path) if ln.startswith("#") or ln.startswith("t_")]
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(RowError, match="no data rows"):
        read_recording(p)


def test_errors_are_input_errors(tmp_path: Path) -> None:
    for cls in (MetadataError, ColumnError, RowError, DatasetError):
        assert issubclass(cls, InputError) and issubclass(cls, ValueError)
    with pytest.raises(DatasetError, match="does not exist"):
        read_dataset(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="holds no"):
        read_dataset(tmp_path / "empty")


def test_recording_shape_checks() -> None:
    with pytest.raises(InputError):
        Recording(
            t=np.zeros(3), goal=np.zeros((4, 6)), actual=np.zeros((4, 6)), terrain="x", location="y"
        )
    with pytest.raises(InputError):
        Recording(
            t=np.zeros(4), goal=np.zeros((4, 6)), actual=np.zeros((4, 5)), terrain="x", location="y"
        )


# --- Hostile input: the writer writes only what the reader reads back -----------------


def test_error_classes_live_in_hexfeat_errors() -> None:
    for name in ("RecordingFormatError", "MetadataError", "ColumnError", "RowError"):
        cls = getattr(hexfeat.errors, name)
        assert getattr(recording, name) is cls
        assert issubclass(cls, RecordingFormatError) and issubclass(cls, InputError)
    assert recording.DatasetError is hexfeat.errors.DatasetError


@pytest.mark.parametrize(
    "name",
    [
        "FL,coxa",
        "FL\ncoxa",
        "FL\rcoxa",
        "FL\x0ccoxa",
        "FL\x85coxa",
        "FL\u2028coxa",
        "FL\u2029coxa",
        "FL\tcoxa",
        "FL\x00",
        "\ud800",
        " FL",
        "FL\xa0",
        "",
    ],
)
def test_writer_refuses_unwritable_servo_names(tmp_path: Path, name: str) -> None:
    rec = _recording(n=3)
    rec.meta["servos"] = [name, *SERVOS[1:]]
    with pytest.raises(ColumnError, match="servo name 0"):
        write_recording(rec, tmp_path / "r.csv")
    assert not (tmp_path / "r.csv").exists()


def test_writer_refuses_duplicate_or_miscounted_servo_names(tmp_path: Path) -> None:
    rec = _recording(n=3)
    rec.meta["servos"] = ["a", "a", "b", "c", "d", "e"]
    with pytest.raises(ColumnError, match="distinct"):
        write_recording(rec, tmp_path / "r.csv")
    rec.meta["servos"] = ["a", "b"]
    with pytest.raises(ColumnError, match="list of 6 names"):
        write_recording(rec, tmp_path / "r.csv")


@pytest.mark.parametrize("field", ["t", "goal", "actual"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_writer_refuses_non_finite_data(tmp_path: Path, field: str, bad: float) -> None:
    rec = _recording(n=4)
    arr = getattr(rec, field).copy()
    arr[2, 1] = bad
    setattr(rec, field, arr)
    before = arr.copy()
    with pytest.raises(NonFiniteError, match=rf"recording\.{field} .* row 2, servo 'FL_femur'"):
        write_recording(rec, tmp_path / "r.csv")
    assert not (tmp_path / "r.csv").exists()
    np.testing.assert_array_equal(getattr(rec, field), before)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (float("nan"), "not a finite number"),
        ({"a": [1, float("inf")]}, "not a finite number"),
        (10**5000, "64 bits"),
        (2**63, "64 bits"),
        ((1, 2), "tuple"),
        (np.int64(3), "int64"),
        ({1: "x"}, "not a string"),
    ],
    ids=["nan", "nested-inf", "5000-digits", "2**63", "tuple", "np.int64", "int-key"],
)
def test_writer_refuses_unreadable_metadata(tmp_path: Path, value: Any, match: str) -> None:
    rec = _recording(n=3)
    rec.meta["extra"] = value
    with pytest.raises(MetadataError, match=match):
        write_recording(rec, tmp_path / "r.csv")
    assert not (tmp_path / "r.csv").exists()


def test_writer_refuses_deep_metadata_and_bad_keys(tmp_path: Path) -> None:
    rec = _recording(n=3)
    deep: Any = 1
    for _ in range(MAX_META_DEPTH + 1):
        deep = [deep]
    rec.meta["deep"] = deep
    with pytest.raises(MetadataError, match="nested deeper"):
        write_recording(rec, tmp_path / "r.csv")
    loop: list[Any] = []
    loop.append(loop)
    rec.meta["deep"] = loop
    with pytest.raises(MetadataError, match="nested deeper"):
        write_recording(rec, tmp_path / "r.csv")
    del rec.meta["deep"]
    for key, match in (("a:b", "':'"), ("a\nb", "line-break"), (" a", "whitespace")):
        bad = _recording(n=3)
        bad.meta[key] = 1
        with pytest.raises(MetadataError, match=match):
            write_recording(bad, tmp_path / "r.csv")
    for key in ("terrain", "location", "hexfeat-recording"):
        bad = _recording(n=3)
        bad.meta[key] = "x"
        with pytest.raises(MetadataError, match="written from the recording"):
            write_recording(bad, tmp_path / "r.csv")
    assert not (tmp_path / "r.csv").exists()


def test_negative_zero_and_awkward_floats_round_trip(tmp_path: Path) -> None:
    rec = _recording(n=4)
    rec.goal[0, 0] = -0.0
    rec.goal[1, 0] = 5e-324
    rec.actual[0, 0] = 1e300
    rec.actual[1, 0] = 0.1 + 0.2
    rec.t[2, 0] = 2.0**53 + 2
    back = read_recording(write_recording(rec, tmp_path / "r.csv"))
    for a, b in ((back.t, rec.t), (back.goal, rec.goal), (back.actual, rec.actual)):
        np.testing.assert_array_equal(a.view(np.uint64), b.view(np.uint64))


def _edit(tmp_path: Path, fn: Any) -> Path:
    lines = _good_text(tmp_path)
    return _write_bad(tmp_path, "\n".join(fn(lines)) + "\n")


def _meta_line(lines: list[str], key: str) -> int:
    return next(k for k, ln in enumerate(lines) if ln.startswith(f"# {key}:"))


def test_deeply_nested_metadata_is_a_metadata_error(tmp_path: Path) -> None:
    def edit(lines: list[str]) -> list[str]:
        return [*lines[:1], "# deep: " + "[" * 100_000 + "]" * 100_000, *lines[1:]]

    with pytest.raises(MetadataError, match=r"bad\.csv:2: .*'deep' is nested deeper than 32"):
        read_recording(_edit(tmp_path, edit))

    def ok(lines: list[str]) -> list[str]:
        text = "[" * MAX_META_DEPTH + "]" * MAX_META_DEPTH
        return [
            *lines[:1],
            '# deep: {"s": "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[["}',
            f"# ok: {text}",
            *lines[1:],
        ]

    back = read_recording(_edit(tmp_path, ok))
    assert back.meta["deep"] == {"s": "[" * 34}


@pytest.mark.parametrize(
    "number",
    ["1" * 5000, "-9223372036854775808", "9223372036854775808"],
    ids=["5000-digits", "-2**63", "2**63"],
)
def test_huge_integer_metadata_is_a_metadata_error(tmp_path: Path, number: str) -> None:
    def edit(lines: list[str]) -> list[str]:
        return [*lines[:1], f"# big: {number}", *lines[1:]]

    with pytest.raises(MetadataError, match=r"bad\.csv:2: .*'big'.*64 bits"):
        read_recording(_edit(tmp_path, edit))


@pytest.mark.parametrize("value", ["NaN", "Infinity", "-Infinity", "1e999", "[1, NaN]"])
def test_non_finite_metadata_is_refused(tmp_path: Path, value: str) -> None:
    def edit(lines: list[str]) -> list[str]:
        return [*lines[:1], f"# x: {value}", *lines[1:]]

    with pytest.raises(MetadataError, match=r"bad\.csv:2: .*'x'.*finite"):
        read_recording(_edit(tmp_path, edit))


def test_repeated_metadata_keys_are_refused(tmp_path: Path) -> None:
    def twice(lines: list[str]) -> list[str]:
        i = _meta_line(lines, "terrain")
        return [*lines[: i + 1], '# terrain: "rocks"', *lines[i + 1 :]]

    with pytest.raises(MetadataError, match="'terrain' repeated"):
        read_recording(_edit(tmp_path, twice))

    def twice_in_object(lines: list[str]) -> list[str]:
        return [*lines[:1], '# x: {"a": 1, "a": 2}', *lines[1:]]

    with pytest.raises(MetadataError, match="'a' repeated"):
        read_recording(_edit(tmp_path, twice_in_object))


@pytest.mark.parametrize("where", ["after the version", "before the header", "between rows"])
def test_blank_lines_are_skipped(tmp_path: Path, where: str) -> None:
    def edit(lines: list[str]) -> list[str]:
        header = next(k for k, ln in enumerate(lines) if not ln.startswith("#"))
        at = {"after the version": 1, "before the header": header, "between rows": header + 2}
        return [*lines[: at[where]], "", " \t", *lines[at[where] :]]

    back = read_recording(_edit(tmp_path, edit))
    ref = read_recording(tmp_path / "good.csv")
    assert back.meta == ref.meta and back.location == ref.location
    np.testing.assert_array_equal(back.actual, ref.actual)


def test_utf8_bom_is_skipped(tmp_path: Path) -> None:
    text = (write_recording(_recording(n=5), tmp_path / "good.csv")).read_bytes()
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbf" + text)
    back = read_recording(p)
    assert back.terrain == "grass" and back.n_samples == 5
    # CRLF line ends read the same.
    p.write_bytes(text.replace(b"\n", b"\r\n"))
    assert read_recording(p).n_samples == 5


@pytest.mark.parametrize(
    "cell",
    [
        "1_000",
        "\u0661\u0662\u0663",  # Arabic-Indic digits
        "\uff11\uff12\uff13",  # full-width digits
        "\xa0123",  # NBSP padding
        "123\u2003",  # em space
        "0x10",
        "1e",
        ".",
        "+-1",
        "Infinity",
        "1.5\x0c",
    ],
)
def test_rows_take_ascii_numbers_only(tmp_path: Path, cell: str) -> None:
    def edit(lines: list[str]) -> list[str]:
        cells = lines[-2].split(",")
        cells[4] = cell
        return [*lines[:-2], ",".join(cells), lines[-1]]

    with pytest.raises(RowError, match=r"bad\.csv:\d+: column 'goal_FL_femur': not a"):
        read_recording(_edit(tmp_path, edit))


@pytest.mark.parametrize("cell", [" 12", "12\t", "+12", "12.", ".5", "1E+02", "-0"])
def test_rows_accept_the_documented_numbers(tmp_path: Path, cell: str) -> None:
    def edit(lines: list[str]) -> list[str]:
        cells = lines[-2].split(",")
        cells[4] = cell
        return [*lines[:-2], ",".join(cells), lines[-1]]

    back = read_recording(_edit(tmp_path, edit))
    assert back.goal[-2, 1] == float(cell.strip())


@pytest.mark.parametrize(
    ("version", "match"),
    [
        ("1.0", "must be the integer 1"),
        ("true", "must be the integer 1"),
        ('"1"', "must be the integer 1"),
        ("01x", "must be the integer 1"),
        ("01", "must be the integer 1"),
        ("\uff11", "must be the integer 1"),
        ("2", "unsupported hexfeat-recording version 2"),
    ],
)
def test_format_version_is_the_integer_literal(tmp_path: Path, version: str, match: str) -> None:
    def edit(lines: list[str]) -> list[str]:
        return [f"# hexfeat-recording: {version}", *lines[1:]]

    with pytest.raises(MetadataError, match=rf"bad\.csv:1: .*{match}"):
        read_recording(_edit(tmp_path, edit))


def test_servo_names_in_a_file_are_checked(tmp_path: Path) -> None:
    def edit(lines: list[str]) -> list[str]:
        i = _meta_line(lines, "servos")
        lines[i] = "# servos: " + json.dumps(["a,b", "c"])
        return lines

    with pytest.raises(MetadataError, match=r"metadata 'servos': servo name 0 'a,b' holds ','"):
        read_recording(_edit(tmp_path, edit))


# --- Property: anything the writer accepts reads back equal ---------------------------

_json_scalars = (
    st.none()
    | st.booleans()
    | st.integers(-(2**63) + 1, 2**63 - 1)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=6)
)
_json = st.recursive(
    _json_scalars,
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=4), c, max_size=3),
    max_leaves=8,
)
_finite = st.floats(allow_nan=False, allow_infinity=False)
# Names of any script, without the characters the writer refuses (those have their own
# tests above), so that few drawn recordings are rejected.
_name_chars = st.characters(
    blacklist_categories=("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"), blacklist_characters=","
)
_names = st.text(_name_chars, min_size=1, max_size=6).filter(lambda x: x == x.strip())


@st.composite
def _recordings(draw: st.DrawFn) -> Recording:
    n = draw(st.integers(1, 6))
    s = draw(st.integers(1, 3))
    per_servo_t = draw(st.booleans())
    shape = (n, s) if per_servo_t else (n,)

    def arr(sh: tuple[int, ...]) -> np.ndarray[Any, np.dtype[np.float64]]:
        return np.array(
            draw(st.lists(_finite, min_size=int(np.prod(sh)), max_size=int(np.prod(sh)))),
            dtype=np.float64,
        ).reshape(sh)

    meta: dict[str, Any] = draw(
        st.dictionaries(_names.filter(lambda k: ":" not in k), _json, max_size=3)
    )
    if draw(st.booleans()):
        meta["servos"] = draw(st.lists(_names, min_size=s, max_size=s, unique=True))
    if draw(st.booleans()):
        meta["robot"] = draw(st.text(min_size=1, max_size=6))
    return Recording(
        t=arr(shape),
        goal=arr((n, s)),
        actual=arr((n, s)),
        terrain=draw(st.text(min_size=1, max_size=8)),
        location=draw(st.text(min_size=1, max_size=8)),
        meta=meta,
    )


def _bits(a: np.ndarray[Any, np.dtype[np.float64]]) -> np.ndarray[Any, np.dtype[np.uint64]]:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(rec=_recordings())
def test_round_trip_property(rec: Recording) -> None:
    before = copy.deepcopy(rec.meta)
    with tempfile.TemporaryDirectory() as d:
        try:
            path = write_recording(rec, Path(d) / "r.csv")
        except RecordingFormatError:
            assert not (Path(d) / "r.csv").exists()
            reject()
        back = read_recording(path)
    assert rec.meta == before, "the writer leaves the recording alone"
    assert back.terrain == rec.terrain and back.location == rec.location
    assert back.t.shape == rec.t.shape
    for a, b in ((back.t, rec.t), (back.goal, rec.goal), (back.actual, rec.actual)):
        np.testing.assert_array_equal(_bits(a), _bits(b))
    expected = {
        "robot": "unknown",
        "servos": [f"s{i}" for i in range(rec.n_servos)],
        "units": {"t": "s", "goal": "ax12_tick", "actual": "ax12_tick"},
        **rec.meta,
    }
    assert back.meta == expected
    assert back.servos == rec.servos


_FORMATS = ("{!r}", "{:.6e}", "{:.3f}", "{:g}", " {:+.4E}\t", "{:.0f}.", "{:.17g}")


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    values=st.lists(
        st.floats(allow_nan=False, allow_infinity=False, min_value=-1e300, max_value=1e300),
        min_size=4,
        max_size=4,
    ),
    fmt=st.sampled_from(_FORMATS),
)
def test_rows_parse_as_python_float(tmp_path: Path, values: list[float], fmt: str) -> None:
    """Every cell reads as Python's ``float`` of its text (the reference), whatever path
    (the whole-file fast path or the line-by-line reader) the file takes."""
    cells = [fmt.format(v) for v in values]
    if any(not recording._NUMBER.fullmatch(c.strip(" \t")) for c in cells):
        reject()

    def edit(lines: list[str]) -> list[str]:
        row = lines[-2].split(",")
        row[4], row[5], row[7], row[8] = cells
        return [*lines[:-2], ",".join(row), lines[-1]]

    back = read_recording(_edit(tmp_path, edit))
    got = [back.goal[-2, 1], back.actual[-2, 1], back.goal[-2, 2], back.actual[-2, 2]]
    assert got == [float(c) for c in cells]


def test_rows_with_cells_moved_between_lines_are_refused(tmp_path: Path) -> None:
    """One line a cell short and the next a cell long: the counts add up over the file,
    but the first bad line is named."""

    def edit(lines: list[str]) -> list[str]:
        a, b = lines[-3].split(","), lines[-2].split(",")
        b.append(a.pop())
        return [*lines[:-3], ",".join(a), ",".join(b), lines[-1]]

    with pytest.raises(RowError, match=r"bad\.csv:\d+: row truncated"):
        read_recording(_edit(tmp_path, edit))


def test_rows_overflowing_to_infinity_are_refused(tmp_path: Path) -> None:
    def edit(lines: list[str]) -> list[str]:
        row = lines[-2].split(",")
        row[4] = "1e999"
        return [*lines[:-2], ",".join(row), lines[-1]]

    with pytest.raises(RowError, match="not a finite number: '1e999'"):
        read_recording(_edit(tmp_path, edit))
