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
shared. Times in seconds (written to the microsecond), strictly increasing per servo;
positions in the unit of ``units`` (AX-12 ticks 0..1023 over 300° for the simulator).
Every value must be a finite number.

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
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError, ShapeError

__all__ = [
    "FORMAT_VERSION",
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
_FORMAT_KEY = "hexfeat-recording"
_REQUIRED = ("terrain", "location", "robot", "servos", "units")


class RecordingFormatError(InputError):
    """A recording file is not in the hexfeat recording format."""


class MetadataError(RecordingFormatError):
    """A required metadata line is missing, or a metadata value is not valid JSON."""


class ColumnError(RecordingFormatError):
    """The column header does not match the servos named in the metadata."""


class RowError(RecordingFormatError):
    """A data row is truncated, too long, or holds a non-numeric or non-finite value."""


class DatasetError(InputError):
    """A dataset folder does not exist or holds no recording."""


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
        self.t = np.asarray(self.t, dtype=np.float64)
        self.goal = np.asarray(self.goal, dtype=np.float64)
        self.actual = np.asarray(self.actual, dtype=np.float64)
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


def _fmt_time(v: float) -> str:
    return f"{v:.6f}"


def _fmt_pos(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 2**53 else repr(float(v))


def write_recording(recording: Recording, path: str | Path) -> Path:
    """Write ``recording`` to ``path`` in the hexfeat recording format; returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    r = recording
    servos = r.servos
    meta: dict[str, Any] = {
        _FORMAT_KEY: FORMAT_VERSION,
        "terrain": r.terrain,
        "location": r.location,
        "robot": r.meta.get("robot", "unknown"),
        "servos": servos,
        "units": r.meta.get("units", {"t": "s", "goal": "ax12_tick", "actual": "ax12_tick"}),
    }
    for k, v in r.meta.items():
        if k not in meta:
            meta[k] = v
    lines = [f"# {k}: {json.dumps(v, separators=(', ', ': '))}" for k, v in meta.items()]
    per_servo_t = r.t.ndim == 2
    cols: list[str] = [] if per_servo_t else ["t"]
    for s in servos:
        cols += ([f"t_{s}"] if per_servo_t else []) + [f"goal_{s}", f"actual_{s}"]
    lines.append(",".join(cols))
    for i in range(r.n_samples):
        row: list[str] = [] if per_servo_t else [_fmt_time(float(r.t[i]))]
        for si in range(r.n_servos):
            if per_servo_t:
                row.append(_fmt_time(float(r.t[i, si])))
            row.append(_fmt_pos(float(r.goal[i, si])))
            row.append(_fmt_pos(float(r.actual[i, si])))
        lines.append(",".join(row))
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


def _parse_meta(path: Path, lines: list[str]) -> tuple[dict[str, Any], int]:
    meta: dict[str, Any] = {}
    i = 0
    while i < len(lines) and lines[i].startswith("#"):
        body = lines[i][1:].strip()
        if body:
            key, sep, value = body.partition(":")
            if not sep:
                raise MetadataError(
                    f"{path}:{i + 1}: metadata line must be '# key: value', got {lines[i]!r}"
                )
            try:
                meta[key.strip()] = json.loads(value)
            except json.JSONDecodeError as exc:
                raise MetadataError(
                    f"{path}:{i + 1}: metadata value of {key.strip()!r} is not valid JSON: "
                    f"{value.strip()!r} ({exc.msg})"
                ) from None
        i += 1
    if _FORMAT_KEY not in meta:
        raise MetadataError(
            f"{path}: not a hexfeat recording: no '# {_FORMAT_KEY}: 1' metadata line"
        )
    if meta[_FORMAT_KEY] != FORMAT_VERSION:
        raise MetadataError(
            f"{path}: unsupported {_FORMAT_KEY} version {meta[_FORMAT_KEY]!r} "
            f"(this reader knows {FORMAT_VERSION})"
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
    if not isinstance(meta["units"], dict):
        raise MetadataError(f"{path}: metadata 'units' must be an object, got {meta['units']!r}")
    return meta, i


def read_recording(path: str | Path) -> Recording:
    """Read one recording file; bad files raise a :class:`RecordingFormatError` subclass
    naming the file and line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RecordingFormatError(f"{p}: cannot read recording: {exc}") from None
    lines = text.splitlines()
    meta, i = _parse_meta(p, lines)
    servos: list[str] = meta["servos"]
    if i >= len(lines):
        raise ColumnError(f"{p}: no column header after the metadata")
    header = [c.strip() for c in lines[i].split(",")]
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
    rows: list[list[float]] = []
    for j in range(i + 1, len(lines)):
        line = lines[j]
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != width:
            kind = "truncated" if len(cells) < width else "too long"
            raise RowError(f"{p}:{j + 1}: row {kind}: {len(cells)} values, expected {width}")
        row: list[float] = []
        for c, name in zip(cells, header, strict=True):
            try:
                v = float(c)
            except ValueError:
                raise RowError(
                    f"{p}:{j + 1}: column {name!r}: not a number: {c.strip()!r}"
                ) from None
            if not math.isfinite(v):
                raise RowError(f"{p}:{j + 1}: column {name!r}: not a finite number: {c.strip()!r}")
            row.append(v)
        rows.append(row)
    if not rows:
        raise RowError(f"{p}: no data rows after the column header (line {i + 1})")
    a = np.array(rows, dtype=np.float64)
    s_count = len(servos)
    if per_servo_t:
        t = a[:, 0::3]
        goal = a[:, 1::3]
        actual = a[:, 2::3]
    else:
        t = a[:, 0]
        goal = a[:, 1::2]
        actual = a[:, 2::2]
    assert goal.shape[1] == s_count
    extra_meta = {k: v for k, v in meta.items() if k not in (_FORMAT_KEY, "terrain", "location")}
    return Recording(
        t=np.ascontiguousarray(t),
        goal=np.ascontiguousarray(goal),
        actual=np.ascontiguousarray(actual),
        terrain=meta["terrain"],
        location=meta["location"],
        meta=extra_meta,
    )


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


def labels_and_groups(recordings: Sequence[Recording]) -> tuple[list[str], list[str]]:
    """Terrain labels and location groups of ``recordings``, in order."""
    return [r.terrain for r in recordings], [r.location for r in recordings]
