"""Servo recordings on disk: one run per CSV file, a dataset is a folder of them.

Recording format (``hexfeat-recording`` version 1)
--------------------------------------------------
A UTF-8 text file. It opens with metadata lines ``# key: value`` where every value is
JSON, then one header line of column names, then one row per sample, comma separated::

    # hexfeat-recording: 1
    # terrain: "grass"
    # location: "grass-03"
    # robot: "phantomx-ax-mk2-sim"
    # servos: ["FL_coxa", "FL_femur", "FL_tibia", "FR_coxa", "FR_femur", "FR_tibia"]
    # units: {"t": "s", "goal": "ax12_tick", "actual": "ax12_tick"}
    # seed: 3
    t_FL_coxa,goal_FL_coxa,actual_FL_coxa,t_FL_femur,goal_FL_femur,actual_FL_femur,...
    0.000000,498,501,0.000712,611,618,...

Required metadata: ``hexfeat-recording`` (format version, 1), ``terrain`` (class label,
e.g. ``concrete``, ``grass``, ``mulch``, ``rocks``, ``free``, or ``course`` for a walk
over several patches), ``location`` (site identifier; windows are grouped by it in
leave-one-location-out validation), ``robot``, ``servos`` (names, in column order;
servo 0 is the gait-phase reference, the front-left coxa) and ``units`` (of ``t``,
``goal`` and ``actual``). Any other key (``seed``, simulator parameters, a course's
``patches``) is kept in :attr:`Recording.meta`.

Columns: per servo ``t_<name>``, ``goal_<name>``, ``actual_<name>`` when every servo
has its own read times (a serial bus reads servos one after another), or a single ``t``
column followed by ``goal_<name>``, ``actual_<name>`` per servo when the times are
shared. Times in seconds, strictly increasing per servo (the reader does not check the
order; the feature functions do); positions in the unit of ``units`` (AX-12 ticks
0..1023 over 300° for the simulator).

The exact rules, which the writer keeps and the reader enforces:

- Lines end with ``\n`` (a ``\r\n`` is accepted); a UTF-8 byte-order mark at the
  start of the file is skipped. Blank lines (spaces and tabs only) are skipped,
  in the metadata block and between rows.
- Metadata lines start with ``#``; ``# key: value`` with the key before the first
  ``:``. Keys are unique, non-empty, without ``:``, control or line-break characters
  and without surrounding whitespace. Values are JSON (the writer writes ASCII only,
  escaping everything else) with objects and arrays nested at most
  :data:`MAX_META_DEPTH` deep, integers of at most 64 bits (``|v| < 2**63``), finite
  numbers only (no ``NaN``/``Infinity``) and no repeated key in an object.
- ``hexfeat-recording`` is the integer literal ``1`` (not ``1.0``, not ``true``).
- Servo names are distinct, non-empty, and hold no ``,``, no control, format or
  line-break characters (``\n``, ``\r``, ``\x0c``, ``\x85``, ``\u2028``, ...) and no
  surrounding whitespace, so that every column name survives the comma-separated
  header.
- Every data value is a finite decimal number in ASCII: an optional sign, ASCII
  digits with an optional ``.`` fraction, an optional exponent (``1e-05``); spaces or
  tabs around it are allowed, nothing else (no ``1_000``, no non-ASCII digits, no
  no-break spaces, no ``nan``/``inf``). The writer writes integers as integers and
  every other value as the shortest decimal that reads back to the same float, so a
  written recording reads back bit for bit.

Errors are :class:`~hexfeat.errors.RecordingFormatError` subclasses
(:class:`~hexfeat.errors.MetadataError`, :class:`~hexfeat.errors.ColumnError`,
:class:`~hexfeat.errors.RowError`) naming the file and line; the writer refuses what it
cannot write with the same classes (and :class:`~hexfeat.errors.NonFiniteError` for
NaN or infinite data), before it creates the file.

Dataset layout
--------------
``DIR/<terrain>/<location>.csv`` (a second run at the same location gets
``<location>-2.csv``, and so on) plus ``DIR/index.json`` listing the files with their
terrain, location, sample count and duration. :func:`read_dataset` reads every ``*.csv``
below ``DIR`` in sorted path order; labels come from each file's own metadata, not from
the folder names.
"""

from __future__ import annotations

import json
import math
import re
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import (
    ColumnError,
    DatasetError,
    MetadataError,
    NonFiniteError,
    RecordingFormatError,
    RowError,
    ShapeError,
)

__all__ = [
    "DEFAULT_UNITS",
    "FORMAT_VERSION",
    "MAX_META_DEPTH",
    "ColumnError",
    "DatasetError",
    "MetadataError",
    "Recording",
    "RecordingFormatError",
    "RowError",
    "read_dataset",
    "read_recording",
    "write_dataset",
    "write_recording",
]

FORMAT_VERSION = 1
#: Deepest nesting of JSON objects and arrays in a metadata value.
MAX_META_DEPTH = 32
_FORMAT_KEY = "hexfeat-recording"
_REQUIRED = ("terrain", "location", "robot", "servos", "units")
#: Units of a recording from AX-12 servos (the simulator's, and the writer's default).
DEFAULT_UNITS: dict[str, str] = {"t": "s", "goal": "ax12_tick", "actual": "ax12_tick"}
_INT_LIMIT = 2**63
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_JSON_INT = re.compile(r"-?[0-9]{1,19}", re.ASCII)
_BLANK = " \t"


@dataclass
class Recording:
    """One run: read times and goal/actual positions of ``S`` servos, with labels.

    ``t`` is (n,) seconds shared by all servos or (n, S) one column per servo;
    ``goal`` and ``actual`` are (n, S) positions (AX-12 ticks for the simulator);
    ``terrain`` is the class label, ``location`` the site; ``meta`` holds everything
    else (``robot``, ``servos``, ``units``, ``seed``, ...).
    """

    t: npt.NDArray[np.float64]
    goal: npt.NDArray[np.float64]
    actual: npt.NDArray[np.float64]
    terrain: str
    location: str
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # as_f64: text, objects or booleans are a ShapeError naming the field
        self.t = as_f64("t", self.t)
        self.goal = as_f64("goal", self.goal)
        self.actual = as_f64("actual", self.actual)
        if self.goal.ndim != 2 or self.goal.shape != self.actual.shape:
            raise ShapeError(
                f"goal and actual must both be (n, S); got goal {self.goal.shape}, "
                f"actual {self.actual.shape}"
            )
        if self.t.shape not in ((self.goal.shape[0],), self.goal.shape):
            raise ShapeError(
                f"t must be (n,) or (n, S) with (n, S) = {self.goal.shape}; got {self.t.shape}"
            )

    @property
    def n_samples(self) -> int:
        """Number of samples (rows)."""
        return int(self.goal.shape[0])

    @property
    def n_servos(self) -> int:
        """Number of servos (columns of ``goal``)."""
        return int(self.goal.shape[1])

    @property
    def servos(self) -> list[str]:
        """Servo names from ``meta["servos"]``, or ``s0``, ``s1``, ... when absent."""
        names = self.meta.get("servos")
        if isinstance(names, list) and len(names) == self.n_servos:
            return [str(n) for n in names]
        return [f"s{i}" for i in range(self.n_servos)]

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample, seconds."""
        if self.n_samples < 2:
            return 0.0
        t = self.t if self.t.ndim == 1 else self.t[:, 0]
        return float(t[-1] - t[0])


def _bad_char(s: str) -> str | None:
    """The first character of ``s`` that cannot stand in a header cell or key, if any."""
    for ch in s:
        if (
            ch == ","
            or unicodedata.category(ch)[0] == "C"
            or unicodedata.category(ch) in ("Zl", "Zp")
        ):
            return ch
    return None


def _check_name(name: object, what: str) -> str:
    """A servo name or metadata key the format can hold, else a clear error."""
    cls = ColumnError if what.startswith("servo") else MetadataError
    if not isinstance(name, str) or not name:
        raise cls(f"{what} must be a non-empty string, got {name!r}")
    bad = _bad_char(name)
    if bad is not None:
        raise cls(
            f"{what} {name!r} holds {bad!r}: the recording format cannot hold a comma, "
            "control, format or line-break character in a name"
        )
    if name != name.strip():
        raise cls(f"{what} {name!r} has surrounding whitespace, which the header loses")
    return name


def _check_json(value: Any, where: str, depth: int = 0) -> None:
    """Raise :class:`MetadataError` unless ``value`` reads back equal from its JSON."""
    if value is None or isinstance(value, (bool, str)):
        return
    if isinstance(value, int):
        if not -_INT_LIMIT < value < _INT_LIMIT:
            size = f"of {value.bit_length()} bits"
            raise MetadataError(f"{where}: integer {size} does not fit in 64 bits")
        return
    if isinstance(value, float):
        if not math.isfinite(value):
            raise MetadataError(f"{where}: {value!r} is not a finite number")
        return
    if isinstance(value, (list, dict)):
        if depth >= MAX_META_DEPTH:
            raise MetadataError(f"{where}: nested deeper than {MAX_META_DEPTH} levels")
        if isinstance(value, list):
            for i, v in enumerate(value):
                _check_json(v, f"{where}[{i}]", depth + 1)
        else:
            for k, v in value.items():
                if not isinstance(k, str):
                    raise MetadataError(f"{where}: object key {k!r} is not a string")
                _check_json(v, f"{where}[{k!r}]", depth + 1)
        return
    raise MetadataError(
        f"{where}: {type(value).__name__} {value!r} is not JSON "
        "(use None, bool, int, float, str, list or dict)"
    )


def _fmt_value(v: float) -> str:
    # Integers as integers (ticks), everything else as the shortest exact decimal;
    # -0.0 keeps its sign.
    if v.is_integer() and abs(v) < 2**53 and math.copysign(1.0, v) > 0:
        return str(int(v))
    return repr(v)


def _finite(a: npt.NDArray[np.float64], name: str, servos: list[str]) -> None:
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        row = int(bad[0][0])
        col = servos[int(bad[0][1])] if a.ndim == 2 else "t"
        raise NonFiniteError(
            f"recording.{name} holds {a[tuple(bad[0])]!r} at row {row}, servo {col!r}: "
            "the recording format holds finite numbers only"
        )


def _writable_meta(r: Recording) -> dict[str, Any]:
    """The metadata block of ``r``, checked to read back equal."""
    for k in ("terrain", "location"):
        v = getattr(r, k)
        if not isinstance(v, str) or not v:
            raise MetadataError(f"recording.{k} must be a non-empty string, got {v!r}")
    if r.n_samples == 0 or r.n_servos == 0:
        raise RowError(
            f"recording has {r.n_samples} samples of {r.n_servos} servos: the format needs "
            "at least one row and one servo"
        )
    if "servos" in r.meta:
        names = r.meta["servos"]
        if not isinstance(names, list) or len(names) != r.n_servos:
            raise ColumnError(
                f"recording.meta['servos'] must be a list of {r.n_servos} names, got {names!r}"
            )
    servos = r.servos
    for i, name in enumerate(servos):
        _check_name(name, f"servo name {i}")
    if len(set(servos)) != len(servos):
        raise ColumnError(f"servo names must be distinct, got {servos}")
    meta: dict[str, Any] = {
        _FORMAT_KEY: FORMAT_VERSION,
        "terrain": r.terrain,
        "location": r.location,
        "robot": r.meta.get("robot", "unknown"),
        "servos": list(servos),
        "units": r.meta.get("units", dict(DEFAULT_UNITS)),
    }
    if not isinstance(meta["robot"], str) or not meta["robot"]:
        raise MetadataError(
            f"recording.meta['robot'] must be a non-empty string, got {meta['robot']!r}"
        )
    if not isinstance(meta["units"], dict):
        raise MetadataError(f"recording.meta['units'] must be a dict, got {meta['units']!r}")
    for k, v in r.meta.items():
        if k in (_FORMAT_KEY, "terrain", "location"):
            raise MetadataError(
                f"recording.meta must not hold {k!r}: it is written from the recording itself"
            )
        _check_name(k, "metadata key")
        if ":" in k:
            raise MetadataError(f"metadata key {k!r} holds ':', which ends a key")
        if k not in meta:
            meta[k] = v
    for k, v in meta.items():
        _check_json(v, f"recording.meta[{k!r}]")
    return meta


def write_recording(recording: Recording, path: str | Path) -> Path:
    """Write ``recording`` to ``path`` in the hexfeat recording format; returns the path.

    Refuses (before touching the file) what the format cannot hold, see the module
    docstring; whatever it writes, :func:`read_recording` reads back equal.
    """
    r = recording
    meta = _writable_meta(r)
    servos: list[str] = meta["servos"]
    t = np.asarray(r.t, dtype=np.float64)
    goal = np.asarray(r.goal, dtype=np.float64)
    actual = np.asarray(r.actual, dtype=np.float64)
    for a, name in ((t, "t"), (goal, "goal"), (actual, "actual")):
        _finite(a, name, servos)
    lines = [
        f"# {k}: {json.dumps(v, separators=(', ', ': '), allow_nan=False)}" for k, v in meta.items()
    ]
    per_servo_t = t.ndim == 2
    cols: list[str] = [] if per_servo_t else ["t"]
    for s in servos:
        cols += ([f"t_{s}"] if per_servo_t else []) + [f"goal_{s}", f"actual_{s}"]
    lines.append(",".join(cols))
    if per_servo_t:
        table = np.stack([t, goal, actual], axis=2).reshape(r.n_samples, -1)
    else:
        table = np.concatenate(
            [t[:, None], np.stack([goal, actual], axis=2).reshape(r.n_samples, -1)], axis=1
        )
    for row in table.tolist():
        lines.append(",".join(_fmt_value(v) for v in row))
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


def _json_depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` in a JSON text, outside strings."""
    depth = deepest = 0
    in_str = esc = False
    for ch in text:
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def _parse_int(text: str) -> int:
    if not _JSON_INT.fullmatch(text) or not -_INT_LIMIT < int(text) < _INT_LIMIT:
        raise MetadataError(
            f"integer {text[:40]}{'...' if len(text) > 40 else ''} does not fit in 64 bits"
        )
    return int(text)


def _parse_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise MetadataError(f"number {text[:40]} is not finite")
    return v


def _parse_constant(text: str) -> float:
    raise MetadataError(f"{text} is not a finite number")


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise MetadataError(f"object key {k!r} repeated")
        out[k] = v
    return out


def _parse_value(path: Path, line_no: int, key: str, value: str) -> Any:
    where = f"{path}:{line_no}: metadata value of {key!r}"
    if _json_depth(value) > MAX_META_DEPTH:
        raise MetadataError(f"{where} is nested deeper than {MAX_META_DEPTH} levels")
    try:
        return json.loads(
            value,
            parse_int=_parse_int,
            parse_float=_parse_float,
            parse_constant=_parse_constant,
            object_pairs_hook=_unique_pairs,
        )
    except MetadataError as exc:
        raise MetadataError(f"{where}: {exc}") from None
    except json.JSONDecodeError as exc:
        shown = value.strip()
        shown = shown if len(shown) <= 80 else shown[:80] + "..."
        raise MetadataError(f"{where} is not valid JSON: {shown!r} ({exc.msg})") from None
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise MetadataError(f"{where} is nested too deeply") from None


def _parse_meta(path: Path, lines: list[str]) -> tuple[dict[str, Any], int]:
    meta: dict[str, Any] = {}
    i = 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip(_BLANK)):
        body = lines[i][1:].strip(_BLANK)
        if body:
            key, sep, value = body.partition(":")
            key = key.strip(_BLANK)
            if not sep or not key:
                raise MetadataError(
                    f"{path}:{i + 1}: metadata line must be '# key: value', got {lines[i]!r}"
                )
            if key in meta:
                raise MetadataError(f"{path}:{i + 1}: metadata key {key!r} repeated")
            if key == _FORMAT_KEY:
                v = value.strip(_BLANK)
                if not re.fullmatch(r"0|[1-9][0-9]*", v, re.ASCII):
                    raise MetadataError(
                        f"{path}:{i + 1}: {_FORMAT_KEY} must be the integer {FORMAT_VERSION}, "
                        f"got {v!r}"
                    )
                if int(v) != FORMAT_VERSION:
                    raise MetadataError(
                        f"{path}:{i + 1}: unsupported {_FORMAT_KEY} version {v} "
                        f"(this reader knows {FORMAT_VERSION})"
                    )
            meta[key] = _parse_value(path, i + 1, key, value)
        i += 1
    if _FORMAT_KEY not in meta:
        raise MetadataError(
            f"{path}: not a hexfeat recording: no '# {_FORMAT_KEY}: 1' metadata line"
        )
    missing = [k for k in _REQUIRED if k not in meta]
    if missing:
        raise MetadataError(f"{path}: missing metadata {', '.join(repr(k) for k in missing)}")
    for k in ("terrain", "location", "robot"):
        if not isinstance(meta[k], str) or not meta[k]:
            raise MetadataError(
                f"{path}: metadata {k!r} must be a non-empty string, got {meta[k]!r}"
            )
    servos = meta["servos"]
    if not isinstance(servos, list) or not servos or not all(isinstance(s, str) for s in servos):
        raise MetadataError(
            f"{path}: metadata 'servos' must be a non-empty list of names, got {servos!r}"
        )
    try:
        for idx, name in enumerate(servos):
            _check_name(name, f"servo name {idx}")
    except ColumnError as exc:
        raise MetadataError(f"{path}: metadata 'servos': {exc}") from None
    if len(set(servos)) != len(servos):
        raise MetadataError(f"{path}: metadata 'servos' must be distinct names, got {servos}")
    if not isinstance(meta["units"], dict):
        raise MetadataError(f"{path}: metadata 'units' must be an object, got {meta['units']!r}")
    return meta, i


def _split_lines(text: str) -> list[str]:
    # Lines end at "\n" only (with an optional "\r"): other Unicode line breaks are
    # characters inside a line, as in every CSV reader.
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return [ln[:-1] if ln.endswith("\r") else ln for ln in lines]


def read_recording(path: str | Path) -> Recording:
    """Read one recording file; bad files raise a :class:`RecordingFormatError` subclass
    naming the file and line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RecordingFormatError(f"{p}: cannot read recording: {exc}") from None
    text = text.removeprefix("\ufeff")
    lines = _split_lines(text)
    meta, i = _parse_meta(p, lines)
    servos: list[str] = meta["servos"]
    if i >= len(lines):
        raise ColumnError(f"{p}: no column header after the metadata")
    header = [c.strip(_BLANK) for c in lines[i].split(",")]
    shared = ["t"] + [c for s in servos for c in (f"goal_{s}", f"actual_{s}")]
    own = [c for s in servos for c in (f"t_{s}", f"goal_{s}", f"actual_{s}")]
    if header == own:
        per_servo_t = True
    elif header == shared:
        per_servo_t = False
    else:
        expected = set(own) | {"t"}
        missing = [c for c in own if c not in header and not (c.startswith("t_") and "t" in header)]
        extra = [c for c in header if c not in expected]
        detail = []
        if missing:
            detail.append(f"missing {', '.join(missing)}")
        if extra:
            detail.append(f"unexpected {', '.join(extra)}")
        if not detail:
            detail.append("columns out of order")
        raise ColumnError(
            f"{p}:{i + 1}: column header does not match servos {servos}: {'; '.join(detail)} "
            f"(expected {','.join(own)} or {','.join(shared)})"
        )
    width = len(header)
    fast = _fast_rows(lines, i + 1, width)
    a = fast if fast is not None else _slow_rows(p, lines, i, header)
    if per_servo_t:
        t = a[:, 0::3]
        goal = a[:, 1::3]
        actual = a[:, 2::3]
    else:
        t = a[:, 0]
        goal = a[:, 1::2]
        actual = a[:, 2::2]
    extra_meta = {k: v for k, v in meta.items() if k not in (_FORMAT_KEY, "terrain", "location")}
    return Recording(
        t=np.ascontiguousarray(t),
        goal=np.ascontiguousarray(goal),
        actual=np.ascontiguousarray(actual),
        terrain=meta["terrain"],
        location=meta["location"],
        meta=extra_meta,
    )


#: What a data row may hold besides the numbers' characters: after deleting these, a
#: well-formed body is empty.
_ROW_CHARS = str.maketrans("", "", "0123456789+-.eE,\n" + _BLANK)


def _fast_rows(lines: list[str], start: int, width: int) -> npt.NDArray[np.float64] | None:
    """The data rows when every one is well formed and finite; ``None`` sends the file
    to the line-by-line reader, which names the first bad line.

    Within the characters of :data:`_NUMBER` (ASCII digits, sign, point, exponent) and
    blanks, ``float`` accepts a cell exactly when :data:`_NUMBER` matches it (``inf``,
    ``nan``, ``1_0`` and non-ASCII digits need other characters), so the check is one
    pass over the text and ``float`` of each cell."""
    body = [ln for ln in lines[start:] if ln.strip(_BLANK)]
    if not body:
        return None
    text = "\n".join(body)
    if text.translate(_ROW_CHARS):
        return None
    if any(ln.count(",") != width - 1 for ln in body):
        return None
    try:
        values = [float(c) for c in text.replace("\n", ",").split(",")]
    except ValueError:
        return None
    a = np.array(values, dtype=np.float64)
    if not np.isfinite(a).all():
        return None
    return a.reshape(-1, width)


def _slow_rows(p: Path, lines: list[str], i: int, header: list[str]) -> npt.NDArray[np.float64]:
    """The data rows, line by line: the first bad line raises :class:`RowError`."""
    width = len(header)
    rows: list[list[float]] = []
    for j in range(i + 1, len(lines)):
        line = lines[j]
        if not line.strip(_BLANK):
            continue
        cells = line.split(",")
        if len(cells) != width:
            kind = "truncated" if len(cells) < width else "too long"
            raise RowError(f"{p}:{j + 1}: row {kind}: {len(cells)} values, expected {width}")
        row: list[float] = []
        for c, name in zip(cells, header, strict=True):
            cell = c.strip(_BLANK)
            if not _NUMBER.fullmatch(cell):
                shown = cell if len(cell) <= 40 else cell[:40] + "..."
                raise RowError(
                    f"{p}:{j + 1}: column {name!r}: not a number in the recording format "
                    f"(ASCII digits, optional sign, fraction and exponent): {shown!r}"
                )
            v = float(cell)
            if not math.isfinite(v):
                raise RowError(f"{p}:{j + 1}: column {name!r}: not a finite number: {cell!r}")
            row.append(v)
        rows.append(row)
    if not rows:
        raise RowError(f"{p}: no data rows after the column header (line {i + 1})")
    return np.array(rows, dtype=np.float64)


def _safe_name(s: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in s) or "unnamed"


def write_dataset(recordings: Iterable[Recording], directory: str | Path) -> list[Path]:
    """Write recordings as ``DIR/<terrain>/<location>.csv`` plus ``DIR/index.json``."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    index: list[dict[str, Any]] = []
    used: set[Path] = set()
    for r in recordings:
        base = d / _safe_name(r.terrain) / _safe_name(r.location)
        p = base.with_suffix(".csv")
        k = 2
        while p in used:
            p = base.parent / f"{base.name}-{k}.csv"
            k += 1
        used.add(p)
        write_recording(r, p)
        paths.append(p)
        index.append(
            {
                "file": p.relative_to(d).as_posix(),
                "terrain": r.terrain,
                "location": r.location,
                "n_samples": r.n_samples,
                "duration_s": round(r.duration_s, 6),
            }
        )
    (d / "index.json").write_text(
        json.dumps({_FORMAT_KEY: FORMAT_VERSION, "recordings": index}, indent=1) + "\n",
        encoding="utf-8",
    )
    return paths


def dataset_files(directory: str | Path) -> list[Path]:
    """The recording files of a dataset folder, in sorted path order."""
    d = Path(directory)
    if not d.is_dir():
        raise DatasetError(f"dataset folder {str(d)!r} does not exist or is not a folder")
    files = sorted(d.rglob("*.csv"))
    if not files:
        raise DatasetError(f"dataset folder {str(d)!r} holds no *.csv recording")
    return files


def read_dataset(directory: str | Path) -> list[Recording]:
    """Read every recording below ``directory`` (see the module docstring)."""
    return [read_recording(p) for p in dataset_files(directory)]
