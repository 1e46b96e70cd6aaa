"""Damaged ROS bags and MCAP files: whatever the bytes, :func:`hexfeat.io.rosbag.read_log`
and :func:`hexfeat.io.rosbag.read_sensors` give a recording or a :class:`HexfeatError`
(for a damaged file a :class:`LogFormatError` naming it), in bounded time, and leave
the file as it was.

Good logs are written with rosbags' writers as in ``test_rosbag.py`` (plain, and
compressed with bz2, lz4 and zstd), then cut, flipped, overwritten with 0xff, or given
bytes inserted or deleted: a sweep of fixed offsets, and a hypothesis campaign over
random mutations (60 cases by default, 400 under ``HYPOTHESIS_PROFILE=fuzz``).
"""

from __future__ import annotations

import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags")

from hypothesis import given
from hypothesis import strategies as st
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from test_rosbag import FORMATS, SERVOS, T0_NS, TS1, TS2, LogWriter, _write_walk

from hexfeat.errors import HexfeatError
from hexfeat.io.rosbag import LogFormatError, read_log, read_sensors

#: Longest a read of a damaged log may take (they take milliseconds).
LIMIT_S = 10.0
COMPRESSED = ["ros1-bz2", "ros1-lz4", "sqlite3-zstd", "mcap-zstd"]
KINDS = [*FORMATS, *COMPRESSED]


class _CompressedWriter(LogWriter):
    """:class:`LogWriter` with compression set before the writer opens."""

    def __init__(self, tmp: Path, kind: str) -> None:
        self.conns = {}
        if kind.startswith("ros1"):
            self.fmt, self.ts = "ros1", TS1
            self.path = tmp / "walk.bag"
            self.w = Writer1(self.path)
            lz4 = kind.endswith("lz4")
            self.w.set_compression(
                Writer1.CompressionFormat.LZ4 if lz4 else Writer1.CompressionFormat.BZ2
            )
        else:
            self.fmt, self.ts = "ros2", TS2
            self.path = tmp / "walk"
            sqlite = kind.startswith("sqlite3")
            plugin = StoragePlugin.SQLITE3 if sqlite else StoragePlugin.MCAP
            self.w = Writer2(self.path, version=9, storage_plugin=plugin)
            mode = CompressionMode.MESSAGE if sqlite else CompressionMode.FILE
            self.w.set_compression(mode, CompressionFormat.ZSTD)
        self.w.open()


def _write_compressed(tmp: Path, kind: str) -> Path:
    """A 2-s log of the six servos: goals and present positions at 20 Hz."""
    w = _CompressedWriter(tmp, kind)
    for i in range(40):
        ns = T0_NS + i * 50_000_000
        w.joint_state("/goal", ns, ns, SERVOS, np.sin(i + np.arange(6)))
        w.joint_state("/joint_states", ns + 1000, ns + 1000, SERVOS, np.cos(i + np.arange(6)))
    w.w.close()
    return w.path


@pytest.fixture(scope="module")
def good_logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One readable log of every kind, written once; tests damage copies of them."""
    root = tmp_path_factory.mktemp("good-logs")
    out: dict[str, Path] = {}
    for kind in KINDS:
        d = root / kind
        d.mkdir()
        if kind in COMPRESSED:
            out[kind] = _write_compressed(d, kind)
        else:
            out[kind], _ = _write_walk(d, kind, "JointState")
        read_log(out[kind], joints=SERVOS, goal_topic="/goal")  # it is good
    return out


def _copy(log: Path, into: Path) -> tuple[Path, Path]:
    """A copy of ``log`` under ``into``: the path to read and the file that holds the
    data (the log itself, or a ROS 2 bag's storage file)."""
    dst = into / log.name
    if log.is_dir():
        shutil.copytree(log, dst)
        data = next(p for p in dst.iterdir() if p.name != "metadata.yaml")
        return dst, data
    shutil.copyfile(log, dst)
    return dst, dst


def _read_log(path: Path) -> Any:
    return read_log(path, joints=SERVOS, goal_topic="/goal")


def _read_sensors(path: Path) -> Any:
    return read_sensors(path, {"pos": "/joint_states", "goal": "/goal"})


READERS: dict[str, Callable[[Path], Any]] = {"read_log": _read_log, "read_sensors": _read_sensors}


def _check(path: Path, data_file: Path, reader: Callable[[Path], Any]) -> HexfeatError | None:
    """Read the damaged log: a result or a HexfeatError naming the file, in bounded
    time, the file unchanged. Returns the error (``None`` when it was read)."""
    before = data_file.read_bytes()
    t0 = time.perf_counter()
    err: HexfeatError | None = None
    try:
        reader(path)
    except HexfeatError as exc:
        err = exc
    took = time.perf_counter() - t0
    assert took < LIMIT_S, f"{took:.1f} s to read a damaged {path}"
    assert data_file.read_bytes() == before
    if isinstance(err, LogFormatError):
        assert str(path) in str(err)
    return err


# --- mutations -----------------------------------------------------------------------


def _truncate(data: bytes, at: int) -> bytes:
    return data[:at]


def _ff_run(data: bytes, at: int, n: int = 12) -> bytes:
    return data[:at] + b"\xff" * n + data[at + n :]


def _delete(data: bytes, at: int, n: int = 3) -> bytes:
    return data[:at] + data[at + n :]


def _insert(data: bytes, at: int, what: bytes = b"\x07\x00\xff") -> bytes:
    return data[:at] + what + data[at:]


def _offsets(n: int, count: int = 24) -> list[int]:
    """``count`` offsets spread over a file of ``n`` bytes, the first bytes included."""
    return sorted({*range(0, min(n, 40), 5), *np.linspace(0, n - 1, count).astype(int).tolist()})


# --- the failures the second hostile-input campaign found ----------------------------


@pytest.mark.parametrize("size", [1, 7, 8, 9, 12, 16, 30, 60])
def test_an_mcap_file_cut_to_a_few_bytes(good_logs, tmp_path, size):
    path, data_file = _copy(good_logs["mcap"], tmp_path)
    data_file.write_bytes(data_file.read_bytes()[:size])  # 8 bytes: the magic only
    with pytest.raises(LogFormatError, match=r"truncated or damaged|not a ROS 1 bag") as exc:
        _read_log(path)
    assert str(path) in str(exc.value)


@pytest.mark.parametrize("kind", ["mcap", "mcap-bag"])
def test_mcap_with_bytes_deleted_inserted_or_overwritten(good_logs, tmp_path, kind):
    """A shifted or overwritten length field: a seek too far (OverflowError) or a read
    of more bytes than exist (MemoryError) in rosbags."""
    path, data_file = _copy(good_logs[kind], tmp_path)
    data = data_file.read_bytes()
    errors = []
    for at in range(9, 200, 7):
        for mutate in (_delete, _insert, _ff_run):
            data_file.write_bytes(mutate(data, at))
            errors.append(_check(path, data_file, _read_log))
    kinds = {type(e).__name__ for e in errors}
    assert kinds <= {"NoneType", "LogFormatError"} and "LogFormatError" in kinds, kinds


def test_mcap_chunk_index_overwritten(good_logs, tmp_path):
    """0xff over a chunk index's offset near the end: a seek to a negative offset
    (``OSError`` EINVAL in rosbags), not a failure of the system."""
    path, data_file = _copy(good_logs["mcap-bag"], tmp_path)
    data = data_file.read_bytes()
    data_file.write_bytes(_ff_run(data, len(data) - 369, 9))
    with pytest.raises(LogFormatError, match="OSError"):
        _read_log(path)


def test_a_db3_file_cut_or_overwritten(good_logs, tmp_path):
    """SQLite reports a damaged database file as ``apsw.CorruptError``."""
    path, data_file = _copy(good_logs["sqlite3"], tmp_path)
    data = data_file.read_bytes()
    for at in _offsets(len(data)):
        for damaged in (_truncate(data, at), _ff_run(data, at, 64)):
            data_file.write_bytes(damaged)
            _check(path, data_file, _read_log)
            _check(data_file, data_file, _read_log)  # the .db3 file on its own


@pytest.mark.parametrize(
    "text",
    [
        "[" * 100_000 + "]" * 100_000,
        "{a: " * 100_000 + "}" * 100_000,
        "- " * 100_000 + "x\n",
        "".join(" " * i + "a:\n" for i in range(2_000)),
    ],
    ids=["flow-lists", "flow-maps", "block-lists", "block-maps"],
)
def test_a_metadata_yaml_nested_deep(good_logs, tmp_path, text):
    path, _ = _copy(good_logs["sqlite3"], tmp_path)
    (path / "metadata.yaml").write_text(text, encoding="utf-8")
    for reader in READERS.values():
        t0 = time.perf_counter()
        with pytest.raises(LogFormatError, match=r"metadata|nested") as exc:
            reader(path)
        assert time.perf_counter() - t0 < 2.0
        assert str(path) in str(exc.value)


@pytest.mark.parametrize(
    "data",
    [b"", b"\xff\xfe\x00\x01", b"rosbag2_bagfile_information: 7\n", b"[1, 2\n", b"\x00" * 100],
    ids=["empty", "binary", "not-a-mapping", "unclosed", "nul"],
)
def test_a_metadata_yaml_that_is_not_a_bags(good_logs, tmp_path, data):
    path, _ = _copy(good_logs["mcap-bag"], tmp_path)
    (path / "metadata.yaml").write_bytes(data)
    with pytest.raises(LogFormatError) as exc:
        _read_log(path)
    assert str(path) in str(exc.value)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_cut_and_overwritten_at_many_offsets(good_logs, tmp_path, kind):
    """A sweep: cut at 24+ offsets, 12 bytes of 0xff there, 3 bytes deleted or inserted;
    each read once by each reader."""
    path, data_file = _copy(good_logs[kind], tmp_path)
    data = data_file.read_bytes()
    found: set[str] = set()
    for i, at in enumerate(_offsets(len(data))):
        for mutate in (_truncate, _ff_run, _delete, _insert):
            data_file.write_bytes(mutate(data, at))
            reader = list(READERS.values())[i % 2]
            err = _check(path, data_file, reader)
            found.add("read" if err is None else type(err).__name__)
    assert "LogFormatError" in found


def test_a_bad_log_leaves_no_trace_in_the_error_of_the_next(good_logs, tmp_path):
    """After a damaged log, the same reader reads a good one (no state left behind)."""
    path, data_file = _copy(good_logs["mcap"], tmp_path)
    data_file.write_bytes(data_file.read_bytes()[:8])
    with pytest.raises(LogFormatError):
        _read_log(path)
    assert _read_log(good_logs["mcap"]).goal.shape[1] == len(SERVOS)


# --- the campaign --------------------------------------------------------------------


@st.composite
def mutations(draw: st.DrawFn) -> tuple[str, Callable[[bytes], bytes]]:
    """A name and a function that damages the bytes of a file."""
    kind = draw(st.sampled_from(["truncate", "flip", "ff", "insert", "delete", "splice"]))
    where = draw(st.floats(0.0, 1.0, exclude_max=True))
    n = draw(st.integers(1, 64))
    junk = draw(st.binary(min_size=1, max_size=32))
    bits = draw(st.lists(st.integers(0, 7), min_size=1, max_size=8))

    def mutate(data: bytes) -> bytes:
        if not data:
            return junk if kind in ("insert", "splice") else data
        at = int(where * len(data))
        if kind == "truncate":
            return data[:at]
        if kind == "flip":
            b = bytearray(data)
            for k, bit in enumerate(bits):
                b[(at + 17 * k) % len(b)] ^= 1 << bit
            return bytes(b)
        if kind == "ff":
            return _ff_run(data, at, n)
        if kind == "insert":
            return _insert(data, at, junk)
        if kind == "delete":
            return _delete(data, at, n)
        return data[:at] + junk + data[at + len(junk) :]  # splice: overwrite with junk

    return f"{kind}@{where:.4f}/{n}", mutate


@given(
    kind=st.sampled_from(KINDS),
    damage=st.lists(mutations(), min_size=1, max_size=3),
    reader=st.sampled_from(sorted(READERS)),
)
def test_campaign_damaged_logs(good_logs, kind, damage, reader):
    with tempfile.TemporaryDirectory(prefix="hexfeat-hostile-") as tmp:
        path, data_file = _copy(good_logs[kind], Path(tmp))
        data = data_file.read_bytes()
        for _, mutate in damage:
            data = mutate(data)
        data_file.write_bytes(data)
        _check(path, data_file, READERS[reader])


def test_the_good_logs_read_back(good_logs):
    """The campaign starts from logs that read (else every case would be an error)."""
    for kind, log in good_logs.items():
        rec = _read_log(log)
        assert rec.goal.shape == (40, len(SERVOS)) or rec.goal.shape[0] > 40, kind
        assert rec.meta["t0_ns"] >= T0_NS and float(np.max(rec.t)) < 10.0, kind
