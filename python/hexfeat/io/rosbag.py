"""Robot logs without ROS: ROS 1 bags, ROS 2 bags (SQLite3, MCAP) and MCAP files.

:func:`read_log` reads present positions and commanded goals of the servos from a log
into a :class:`~hexfeat.io.recording.Recording` ready for
:func:`hexfeat.recording_features`. It uses the `rosbags` package (pure Python, no ROS
install): ``pip install "hexfeat[ros]"``. ::

    from hexfeat.io.rosbag import read_log
    rec = read_log("walk.bag", joints=["l1_coxa", "l1_femur", "l1_tibia",
                                       "r1_coxa", "r1_femur", "r1_tibia"],
                   goal_topic="/goal_joint_states")
    X, starts = hexfeat.recording_features(rec.t, rec.goal, rec.actual)

:func:`read_sensors` reads any sensor topics (``sensor_msgs/Imu``, chosen fields and
joints of ``sensor_msgs/JointState``, ``std_msgs`` arrays) into a
:class:`~hexfeat.features.channels.MultiChannelRecording` for feature sets and
:class:`hexfeat.MultiChannelStreamingClassifier`; its rules are in its docstring. ::

    rec = read_sensors("husky.mcap", {"imu": "/imu/data",
                                      "pro": {"topic": "/wheels", "joints": ["left", "right"],
                                              "fields": ["effort", "velocity"],
                                              "channels": ["curL", "curR", "velL", "velR"]}})

What is read (:func:`read_log`)
-------------------------------
- ``path``: a ROS 1 bag (``.bag``), a ROS 2 bag folder (``metadata.yaml`` with SQLite3
  ``.db3`` or ``.mcap`` storage), a single ``.db3`` file, or a single MCAP file of the
  ``ros2`` profile (what ROS 2 and Foxglove write for ROS 2 messages). The format is
  told from the first bytes of the file, not the name alone.
- Present positions: ``actual_topic`` of type ``sensor_msgs/msg/JointState``
  (``name`` and ``position``, same length).
- Goals: ``goal_topic`` of type ``sensor_msgs/msg/JointState`` (its ``position``),
  ``trajectory_msgs/msg/JointTrajectory`` (the positions of its *first* point, by
  ``joint_names``) or ``std_msgs/msg/Float64MultiArray`` (``data`` from
  ``layout.data_offset``, one entry per name of ``goal_joints``, or one per servo in
  servo order when ``goal_joints`` is None). The type is taken from the topic;
  ``goal_type``, when given, must agree with it.

Joint mapping
-------------
``joints`` is a list of ``S`` joint names in servo order (servo 0 first: the gait-phase
reference, the front-left coxa), or a dict ``{joint_name: servo_index}`` whose indices
are ``0..S-1`` each once. Messages that name their joints are looked up by name in
every message, so the order may change between messages. A message that does not name
a joint is skipped for that joint only (counted in ``meta["counts"]["missing"]``); a
joint named by no message of a topic is an error listing the joints that exist.

Time
----
``stamp="header"`` (default) uses each message's ``header.stamp``; ``stamp="log"``
the time the recorder received it. A ``Float64MultiArray`` has no header: its goals
always carry the log time. A ``JointTrajectory`` stamped zero means "start now" in
ROS, so it carries its log time too (``meta["counts"]["goal_zero_stamp"]``); its
``time_from_start`` is not added: a position-controlled servo is commanded the first
point's positions when the message arrives, and that command is the goal the servo
error is measured against.

Times are seconds relative to ``t0`` (default: the earliest stamp read from the two
topics); the absolute start is kept in ``meta["t0_unix_s"]`` (and exactly, in
integer nanoseconds, in ``meta["t0_ns"]``). Stamps are subtracted as integer
nanoseconds before the conversion to float64: near 1.7e9 s (a Unix time of 2023) the
spacing of float64 numbers is 2.4e-7 s, so absolute stamps would lose their
nanoseconds and every time difference of the pipeline would cancel ten leading
digits; relative to ``t0`` the spacing stays below 1e-11 s for a day-long log.

Goal and actual: the hold rule
------------------------------
Goals and present positions arrive at different times. For every servo, its present-
position messages give the sample times ``t[:, s]`` and ``actual[:, s]``, and
``goal[:, s]`` is the most recent goal of that joint stamped at or before that time
(zero-order hold: ``numpy.searchsorted(goal_t, t, side="right") - 1``). That is the
position the servo had been commanded when it reported its position, which is what
a real servo's error is made of; resampling both streams instead would invent goals
between commands. Present positions before the first goal of their joint are dropped
(``meta["counts"]["before_first_goal"]``).

When every servo keeps the same sample times, ``t`` is ``(n,)``; otherwise ``t`` is
``(n, S)`` and servos with more samples lose their last ones so all columns have the
length of the shortest (``meta["counts"]["tail_dropped"]``).

Errors
------
:class:`LogFormatError` (a :class:`~hexfeat.errors.InputError`) names the file and
what is wrong: not a bag or MCAP file, truncated or damaged, a missing topic (listing
the topics with their types), a wrong message type, an unknown joint (listing the
joints that exist), malformed messages. Stamps that are not strictly increasing after
the mapping are a :class:`~hexfeat.errors.TimestampError` naming the joint and the
sample; NaN or infinite positions a :class:`~hexfeat.errors.NonFiniteError`; bad
arguments an :class:`~hexfeat.errors.InputError`. A damaged log (cut, overwritten,
bytes inserted or deleted) is read or refused with one of these errors, never with an
exception of the parsers under rosbags (``tests/test_hostile_logs.py`` mutates logs of
every format). Without `rosbags` installed, :func:`read_log` raises ``ImportError``
with the install hint.
"""

from __future__ import annotations

import errno
import importlib
import math
import sqlite3
import struct
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError, NonFiniteError, TimestampError
from hexfeat.features.channels import MultiChannelRecording, Sensor
from hexfeat.io.recording import Recording

__all__ = [
    "GOAL_TYPES",
    "IMU_CHANNELS",
    "JOINT_STATE",
    "SENSOR_TYPES",
    "LogFormatError",
    "SensorTopic",
    "read_log",
    "read_sensors",
    "sensor_topic",
]

JOINT_STATE = "sensor_msgs/msg/JointState"
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
#: Message types a goal topic may have.
GOAL_TYPES = (JOINT_STATE, JOINT_TRAJECTORY, FLOAT64_MULTI_ARRAY)

_ROS1_MAGIC = b"#ROSBAG V2.0"
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_SQLITE_MAGIC = b"SQLite format 3\x00"
_NS = 1_000_000_000

Array = npt.NDArray[np.float64]


class LogFormatError(InputError):
    """A log file is not a readable ROS bag or MCAP file, or does not hold what was
    asked for (topic, message type, joint); the message names the file."""


def _rosbags() -> Any:
    """The parts of `rosbags` this module uses, imported on first use."""
    try:
        from rosbags import rosbag1, rosbag2
        from rosbags.highlevel import AnyReader, AnyReaderError
        from rosbags.serde import SerdeError
        from rosbags.typesys import Stores, TypesysError, get_typestore
    except ImportError as exc:
        raise ImportError(
            'reading ROS bags and MCAP files needs the rosbags package: pip install "hexfeat[ros]"'
        ) from exc
    ns: dict[str, Any] = {
        "AnyReader": AnyReader,
        # What rosbags raises on a damaged log. Only the calls into rosbags are guarded
        # with these (:class:`_LogReader`), so an error of hexfeat's own code is never
        # taken for a damaged file.
        "errors": (
            AnyReaderError,
            rosbag1.ReaderError,
            rosbag2.ReaderError,
            SerdeError,
            TypesysError,
            AssertionError,  # rosbags asserts on some malformed type definitions
            KeyError,
            IndexError,
            EOFError,
            TypeError,  # ord() of the empty read past the end of a cut MCAP file
            UnicodeDecodeError,
            ValueError,
            OverflowError,  # a damaged length or offset too large for a seek
            MemoryError,  # a damaged length field asks for more bytes than exist
            RecursionError,  # YAML nested too deeply for the parser
            RuntimeError,  # lz4 on a damaged chunk
            struct.error,
            *_storage_errors(),
        ),
        "typestore": get_typestore(Stores.ROS2_HUMBLE),
    }
    return type("_Rosbags", (), ns)


def _storage_errors() -> tuple[type[BaseException], ...]:
    """The errors of the storage and decompression libraries under rosbags: SQLite
    (rosbags reads ``.db3`` files with apsw) and zstd."""
    out: list[type[BaseException]] = [sqlite3.Error]
    for module, name in (("apsw", "Error"), ("compression.zstd", "ZstdError")):
        try:
            out.append(getattr(importlib.import_module(module), name))
        except (ImportError, AttributeError):
            pass
    if len(out) == 2:  # Python < 3.14: the backport
        try:
            out.append(importlib.import_module("backports.zstd").ZstdError)
        except (ImportError, AttributeError):
            pass
    return tuple(out)


def _msgtype(name: str) -> str:
    """``pkg/Type`` (ROS 1 spelling) as ``pkg/msg/Type``; other names unchanged."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def _servo_map(joints: Any) -> list[str]:
    """Joint names in servo order, from a list of names or a ``{name: index}`` dict."""
    if isinstance(joints, Mapping):
        items = list(joints.items())
        n = len(items)
        by_index: dict[int, str] = {}
        for name, idx in items:
            if isinstance(idx, bool) or not isinstance(idx, (int, np.integer)):
                raise InputError(f"joints[{name!r}]: servo index must be an int, got {idx!r}")
            if not 0 <= int(idx) < n:
                raise InputError(
                    f"joints[{name!r}] = {idx}: servo indices must be 0..{n - 1} "
                    f"(one per joint, {n} joints)"
                )
            if int(idx) in by_index:
                raise InputError(
                    f"joints: servo index {idx} given to both {by_index[int(idx)]!r} and {name!r}"
                )
            by_index[int(idx)] = name
        names = [by_index[i] for i in range(n)]
    elif isinstance(joints, (str, bytes)) or not isinstance(joints, Sequence):
        raise InputError(
            f"joints: expected a list of joint names in servo order or a "
            f"{{name: servo_index}} dict, got {type(joints).__name__}"
        )
    else:
        names = list(joints)
    if not names:
        raise InputError("joints: at least one joint is needed")
    for name in names:
        if not isinstance(name, str) or not name:
            raise InputError(f"joints: joint names must be non-empty strings, got {name!r}")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"joints: joint names must be distinct, repeated: {dup}")
    return names


def _detect(path: Path) -> str:
    """The log format of ``path``: ros1, ros2-sqlite3 or ros2-mcap (folder), sqlite3 or mcap."""
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or directory")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise LogFormatError(
                f"{path}: a folder but not a ROS 2 bag (no metadata.yaml in it); "
                "pass a ROS 2 bag folder, a .bag, .db3 or .mcap file"
            )
        suffixes = {p.suffix for p in path.iterdir()}
        return "ros2-mcap" if ".mcap" in suffixes and ".db3" not in suffixes else "ros2-sqlite3"
    with path.open("rb") as fh:
        head = fh.read(16)
    if head.startswith(_ROS1_MAGIC):
        fmt, suffix = "ros1", ".bag"
    elif head.startswith(_MCAP_MAGIC):
        fmt, suffix = "mcap", ".mcap"
    elif head.startswith(_SQLITE_MAGIC):
        fmt, suffix = "sqlite3", ".db3"
    else:
        what = "is empty" if not head else f"starts with {head!r}"
        raise LogFormatError(
            f"{path}: not a ROS 1 bag, ROS 2 bag or MCAP file (it {what}; a ROS 1 bag "
            f"starts with {_ROS1_MAGIC!r}, an MCAP file with {_MCAP_MAGIC!r})"
        )
    if path.suffix != suffix:
        raise LogFormatError(
            f"{path}: the file is a {fmt} log but named {path.suffix or 'without suffix'!r}; "
            f"rosbags reads it only under a {suffix!r} name: rename or link it"
        )
    return fmt


def _topic_list(topics: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} ({v.msgtype})" for k, v in sorted(topics.items())) or "none"


def _t0_ns(t0: Any) -> int | None:
    """``t0`` seconds as integer nanoseconds (an int exactly); ``None`` stays ``None``."""
    if t0 is None:
        return None
    if isinstance(t0, bool) or not isinstance(t0, (int, float, np.integer, np.floating)):
        raise InputError(f"t0: expected a number of seconds, got {t0!r}")
    if not math.isfinite(t0):
        raise InputError(f"t0: expected a finite number of seconds, got {t0!r}")
    return int(t0) * _NS if isinstance(t0, (int, np.integer)) else round(float(t0) * _NS)


def _unreadable(path: Path, fmt: str, exc: BaseException) -> LogFormatError:
    """The error for a log rosbags cannot read, with the likely cause."""
    why = str(exc) or type(exc).__name__
    if "profile" in why.lower():
        hint = "rosbags reads MCAP files of the ros2 profile only"
    elif isinstance(exc, MemoryError):
        hint = "a length field asks for more bytes than exist: truncated or damaged?"
    elif isinstance(exc, RecursionError):
        hint = "nested too deeply: damaged?"
    else:
        hint = "truncated or damaged?"
    if type(exc).__module__ == "builtins" and why != type(exc).__name__:
        why = f"{type(exc).__name__}: {why}"
    return LogFormatError(f"{path}: cannot read the {fmt} log ({hint}): {why}")


class _LogReader:
    """``rosbags.highlevel.AnyReader`` with every call into it guarded: what it raises
    on a damaged log (``rb.errors``, and the ``OSError`` of bz2 on a damaged chunk or
    of a seek to a damaged offset) leaves as a :class:`LogFormatError` naming the
    file; the code that uses what it read is not guarded, so its errors stay its own."""

    def __init__(self, rb: Any, path: Path, fmt: str) -> None:
        self.rb, self.path, self.fmt = rb, path, fmt
        self.caught: tuple[type[BaseException], ...] = (*rb.errors, OSError)
        self.reader: Any = None
        if fmt in ("ros2-mcap", "ros2-sqlite3"):
            _check_metadata(path / "metadata.yaml")

    def _error(self, exc: BaseException) -> LogFormatError:
        """The error for ``exc`` raised in rosbags. An ``OSError`` is the data's when it
        has no errno (bz2) or is ``EINVAL`` (a seek to a damaged, negative offset);
        any other (a read that failed, a permission) is raised again as it is."""
        if isinstance(exc, OSError) and exc.errno not in (None, errno.EINVAL):
            raise exc
        return _unreadable(self.path, self.fmt, exc)

    def __enter__(self) -> _LogReader:
        try:
            reader = self.rb.AnyReader([self.path], default_typestore=self.rb.typestore)
            self.reader = reader.__enter__()  # AnyReader closes what it opened on failure
        except self.caught as exc:
            raise self._error(exc) from exc
        return self

    def __exit__(self, *exc_info: Any) -> None:
        reader, self.reader = self.reader, None
        try:
            reader.__exit__(*exc_info)
        except self.caught as exc:
            if exc_info[0] is None:  # else the error being raised is the one to report
                raise self._error(exc) from exc

    @property
    def topics(self) -> Mapping[str, Any]:
        return self.reader.topics  # type: ignore[no-any-return]

    def messages(self, connections: list[Any]) -> Iterator[tuple[Any, int, Any]]:
        """``(connection, log time ns, deserialized message)`` in log-time order."""
        try:
            it = iter(self.reader.messages(connections=connections))
        except self.caught as exc:
            raise self._error(exc) from exc
        while True:
            try:
                item = next(it, None)
                if item is None:
                    return
                conn, log_ns, raw = item
                msg = self.reader.deserialize(raw, conn.msgtype)
            except self.caught as exc:
                raise self._error(exc) from exc
            yield conn, int(log_ns), msg


#: Most ``[`` / ``{`` open at once in a ``metadata.yaml`` (rosbag2 writes two or three).
_MAX_FLOW_DEPTH = 100
#: Largest ``metadata.yaml`` read (rosbag2 writes a few kB, plus ~100 B a storage file).
_MAX_METADATA_BYTES = 64 << 20


def _check_metadata(path: Path) -> None:
    """Refuse a ``metadata.yaml`` the YAML parser would spend seconds on before failing
    (flow collections nested thousands deep cost it quadratic time) or that is far
    larger than rosbag2 writes; the rest is rosbags' to check."""
    try:
        size = path.stat().st_size
        if size > _MAX_METADATA_BYTES:
            raise LogFormatError(
                f"{path}: {size} bytes, more than a rosbag2 metadata.yaml holds "
                f"(limit {_MAX_METADATA_BYTES}): not a bag's metadata?"
            )
        data = np.frombuffer(path.read_bytes(), dtype=np.uint8)
    except OSError as exc:
        raise LogFormatError(f"{path}: cannot read the bag's metadata: {exc}") from exc
    step = np.isin(data, (0x5B, 0x7B)).astype(np.int64) - np.isin(data, (0x5D, 0x7D))
    depth = int(np.cumsum(step).max()) if data.size else 0
    if depth > _MAX_FLOW_DEPTH:
        raise LogFormatError(
            f"{path}: brackets nested {depth} deep (a rosbag2 metadata.yaml nests a few): "
            "damaged or not a bag's metadata?"
        )


def _stamp_ns(msg: Any) -> int:
    st = msg.header.stamp
    return int(st.sec) * _NS + int(st.nanosec)


class _Stream:
    """Per-joint samples (integer ns, position) of one topic, with the names it saw."""

    def __init__(self, names: list[str]) -> None:
        self.t: dict[str, list[int]] = {n: [] for n in names}
        self.x: dict[str, list[float]] = {n: [] for n in names}
        self.missing: dict[str, int] = dict.fromkeys(names, 0)
        self.seen: set[str] = set()
        self.n_msgs = 0

    def add(self, where: str, t_ns: int, names: Sequence[str], pos: Sequence[float]) -> None:
        if len(names) != len(pos):
            raise LogFormatError(f"{where}: {len(names)} joint names but {len(pos)} positions")
        lookup: dict[str, float] = {}
        for name, p in zip(names, pos, strict=True):
            if name in lookup:
                raise LogFormatError(f"{where}: joint {name!r} is named twice")
            lookup[name] = float(p)
        self.seen.update(lookup)
        for joint in self.t:
            if joint not in lookup:
                self.missing[joint] += 1
                continue
            p = lookup[joint]
            if not math.isfinite(p):
                raise NonFiniteError(f"{where}: position of joint {joint!r} is {p!r}")
            self.t[joint].append(t_ns)
            self.x[joint].append(p)


def read_log(
    path: str | Path,
    *,
    joints: Sequence[str] | Mapping[str, int],
    goal_topic: str,
    actual_topic: str = "/joint_states",
    goal_type: str | None = None,
    goal_joints: Sequence[str] | None = None,
    stamp: str = "header",
    t0: float | None = None,
    terrain: str = "unknown",
    location: str | None = None,
    robot: str = "unknown",
) -> Recording:
    """Read a ROS 1/ROS 2 bag or MCAP file into a :class:`~hexfeat.io.recording.Recording`.

    ``joints``: ``S`` joint names in servo order, or ``{joint_name: servo_index}``.
    ``goal_topic``: the commanded positions (``JointState``, ``JointTrajectory`` or
    ``Float64MultiArray``); ``actual_topic``: the present positions (``JointState``).
    ``goal_type``: the expected goal message type (default: the topic's own).
    ``goal_joints``: for a ``Float64MultiArray`` goal, the joint name of each ``data``
    entry (default: one per servo in servo order). ``stamp``: ``"header"`` or
    ``"log"``. ``t0``: the time zero in seconds on the stamp clock (default: the
    earliest stamp read). ``terrain``, ``location`` (default: the file name without
    suffix) and ``robot`` label the recording.

    Returns a recording with ``t`` ``(n,)`` or ``(n, S)`` seconds from ``t0``,
    ``goal`` and ``actual`` ``(n, S)`` in the log's unit (radians for revolute joints in
    ROS), and ``meta`` holding ``servos``, ``units``, ``t0_unix_s``, ``t0_ns``,
    ``source`` and ``counts``. The mapping, time and hold rules are in the module
    docstring.
    """
    rb = _rosbags()
    path = Path(path)
    names = _servo_map(joints)
    n_servos = len(names)
    if stamp not in ("header", "log"):
        raise InputError(f"stamp: expected 'header' or 'log', got {stamp!r}")
    for arg, topic in (("actual_topic", actual_topic), ("goal_topic", goal_topic)):
        if not isinstance(topic, str) or not topic:
            raise InputError(f"{arg}: expected a topic name, got {topic!r}")
    if goal_type is not None:
        if not isinstance(goal_type, str) or _msgtype(goal_type) not in GOAL_TYPES:
            raise InputError(f"goal_type: expected one of {list(GOAL_TYPES)}, got {goal_type!r}")
        goal_type = _msgtype(goal_type)
    t0_ns = _t0_ns(t0)
    if goal_joints is not None:
        if isinstance(goal_joints, str) or not all(isinstance(g, str) for g in goal_joints):
            raise InputError(f"goal_joints: expected a list of joint names, got {goal_joints!r}")
        goal_joints = list(goal_joints)
        dup = sorted({g for g in goal_joints if goal_joints.count(g) > 1})
        if dup:
            raise InputError(f"goal_joints: joint names must be distinct, repeated: {dup}")
        absent = [n for n in names if n not in goal_joints]
        if absent:
            raise InputError(
                f"goal_joints: joints {absent} of `joints` are not in goal_joints {goal_joints}"
            )
    fmt = _detect(path)

    with _LogReader(rb, path, fmt) as reader:
        topics = reader.topics
        actual_info = topics.get(actual_topic)
        goal_info = topics.get(goal_topic)
        for arg, topic, info in (
            ("actual_topic", actual_topic, actual_info),
            ("goal_topic", goal_topic, goal_info),
        ):
            if info is None:
                raise LogFormatError(
                    f"{path}: no topic {topic!r} ({arg}); the log has: {_topic_list(topics)}"
                )
        if actual_info is None or goal_info is None:  # reported just above
            raise AssertionError
        if actual_info.msgtype != JOINT_STATE:
            raise LogFormatError(
                f"{path}: actual_topic {actual_topic!r} has type {actual_info.msgtype}, "
                f"expected {JOINT_STATE}"
            )
        gtype = goal_info.msgtype
        if gtype not in GOAL_TYPES or (goal_type is not None and gtype != goal_type):
            want = goal_type if goal_type is not None else " or ".join(GOAL_TYPES)
            raise LogFormatError(
                f"{path}: goal_topic {goal_topic!r} has type {gtype}, expected {want}"
            )
        array_names = goal_joints if goal_joints is not None else names
        if gtype != FLOAT64_MULTI_ARRAY and goal_joints is not None:
            raise InputError(
                f"goal_joints: only for a {FLOAT64_MULTI_ARRAY} goal topic; "
                f"{goal_topic!r} is a {gtype}, whose messages name their joints"
            )
        actual = _Stream(names)
        goal = _Stream(names)
        zero_stamp = 0
        no_point = 0
        conns = [*actual_info.connections]
        if goal_topic != actual_topic:
            conns += goal_info.connections
        for conn, log_ns, msg in reader.messages(conns):
            if conn.topic == actual_topic:
                where = f"{path}: {actual_topic} message {actual.n_msgs}"
                t_ns = _stamp_ns(msg) if stamp == "header" else log_ns
                actual.add(where, t_ns, list(msg.name), list(msg.position))
                actual.n_msgs += 1
            if conn.topic != goal_topic:
                continue
            where = f"{path}: {goal_topic} message {goal.n_msgs}"
            goal.n_msgs += 1
            if gtype == JOINT_STATE:
                t_ns = _stamp_ns(msg) if stamp == "header" else log_ns
                goal.add(where, t_ns, list(msg.name), list(msg.position))
            elif gtype == JOINT_TRAJECTORY:
                t_ns = _stamp_ns(msg) if stamp == "header" else log_ns
                if stamp == "header" and t_ns == 0:
                    t_ns = log_ns
                    zero_stamp += 1
                if not msg.points:
                    no_point += 1
                    continue
                goal.add(where, t_ns, list(msg.joint_names), list(msg.points[0].positions))
            else:
                off = int(msg.layout.data_offset)
                data = list(msg.data)[off:]
                if len(data) != len(array_names):
                    raise LogFormatError(
                        f"{where}: data holds {len(data)} values after data_offset {off}, "
                        f"expected {len(array_names)} (one per name of "
                        f"{'goal_joints' if goal_joints is not None else 'joints'})"
                    )
                goal.add(where, log_ns, array_names, data)

    for topic, stream in ((actual_topic, actual), (goal_topic, goal)):
        if stream.n_msgs == 0:
            raise LogFormatError(f"{path}: topic {topic!r} holds no message")
        unknown = [n for n in names if not stream.t[n]]
        if unknown:
            have = sorted(stream.seen)
            raise LogFormatError(
                f"{path}: joints {unknown} are in no message of {topic!r}; "
                f"its joints are: {have if have else 'none'}"
            )

    all_t = [t for s in (actual, goal) for n in names for t in s.t[n]]
    if t0_ns is None:
        t0_ns = min(all_t)

    t_cols: list[npt.NDArray[np.int64]] = []
    g_cols: list[Array] = []
    a_cols: list[Array] = []
    before: dict[str, int] = {}
    for s, name in enumerate(names):
        ta = np.asarray(actual.t[name], dtype=np.int64)
        tg = np.asarray(goal.t[name], dtype=np.int64)
        _increasing(path, actual_topic, name, s, ta, t0_ns, strict=True, stamp=stamp)
        _increasing(path, goal_topic, name, s, tg, t0_ns, strict=False, stamp=stamp)
        k = np.searchsorted(tg, ta, side="right") - 1
        keep = k >= 0
        before[name] = int(np.count_nonzero(~keep))
        t_cols.append(ta[keep])
        a_cols.append(np.asarray(actual.x[name], dtype=np.float64)[keep])
        g_cols.append(np.asarray(goal.x[name], dtype=np.float64)[k[keep]])

    n = min(len(c) for c in t_cols)
    if n < 2:
        short = names[int(np.argmin([len(c) for c in t_cols]))]
        raise TimestampError(
            f"{path}: joint {short!r} has {n} present-position sample(s) at or after its "
            f"first goal on {goal_topic!r}; at least two are needed"
        )
    tail = {name: len(c) - n for name, c in zip(names, t_cols, strict=True)}
    cols_ns = np.column_stack([c[:n] for c in t_cols])
    rel = (cols_ns - np.int64(t0_ns)).astype(np.float64) / _NS
    shared = all(np.array_equal(cols_ns[:, 0], cols_ns[:, s]) for s in range(n_servos))
    t = rel[:, 0].copy() if shared else rel
    meta: dict[str, Any] = {
        "robot": robot,
        "servos": names,
        "units": {"t": "s", "goal": "rad", "actual": "rad"},
        "t0_unix_s": t0_ns / _NS,
        "t0_ns": int(t0_ns),
        "source": {
            "file": str(path),
            "format": fmt,
            "actual_topic": actual_topic,
            "goal_topic": goal_topic,
            "goal_type": gtype,
            "stamp": stamp,
            "goal_stamp": "log" if gtype == FLOAT64_MULTI_ARRAY else stamp,
            "hold": "zero-order",
        },
        "counts": {
            "actual_messages": actual.n_msgs,
            "goal_messages": goal.n_msgs,
            "missing": {"actual": actual.missing, "goal": goal.missing},
            "before_first_goal": before,
            "tail_dropped": tail,
            "goal_zero_stamp": zero_stamp,
            "goal_no_point": no_point,
        },
    }
    return Recording(
        t=t,
        goal=np.column_stack([c[:n] for c in g_cols]),
        actual=np.column_stack([c[:n] for c in a_cols]),
        terrain=terrain,
        location=location if location is not None else path.stem,
        meta=meta,
    )


def _increasing(
    path: Path,
    topic: str,
    joint: str,
    servo: int,
    t_ns: npt.NDArray[np.int64],
    t0_ns: int,
    *,
    strict: bool,
    stamp: str,
) -> None:
    """Raise :class:`TimestampError` where ``t_ns`` does not increase (strictly)."""
    d = np.diff(t_ns)
    bad = np.flatnonzero(d <= 0 if strict else d < 0)
    if bad.size == 0:
        return
    i = int(bad[0]) + 1
    a, b = ((t_ns[i - 1 : i + 1] - t0_ns) / _NS).tolist()
    order = "strictly increasing" if strict else "non-decreasing"
    hint = " (try stamp='log' to use the receive times)" if stamp == "header" else ""
    raise TimestampError(
        f"{path}: {topic} stamps of joint {joint!r} (servo {servo}) are not {order}: "
        f"sample {i} at {b!r} s follows {a!r} s (relative to t0){hint}"
    )


# -- any sensor: IMU, joint states and arrays into a MultiChannelRecording -------------

IMU = "sensor_msgs/msg/Imu"
FLOAT32_MULTI_ARRAY = "std_msgs/msg/Float32MultiArray"
#: Message types a sensor topic of :func:`read_sensors` may have.
SENSOR_TYPES = (IMU, JOINT_STATE, FLOAT64_MULTI_ARRAY, FLOAT32_MULTI_ARRAY)
#: The channels of an ``Imu`` message: angular velocity, then linear acceleration.
IMU_CHANNELS = ("wx", "wy", "wz", "ax", "ay", "az")
#: The ``JointState`` fields a sensor may read.
JOINT_FIELDS = ("position", "velocity", "effort")
_SPEC_KEYS = ("topic", "joints", "fields", "channels")


@dataclass(frozen=True)
class SensorTopic:
    """What one sensor of :func:`read_sensors` reads: its ``topic``; for a
    ``JointState``, the ``joints`` (default: those of the topic's first message, in its
    order) and ``fields`` (default ``("position",)``), channels laid out field after
    field, joint after joint; ``channels``: the channel names (default ``IMU_CHANNELS``
    for an IMU, the joint names for one field, ``FIELD_JOINT`` for several, ``ch0``...
    for an array)."""

    topic: str
    joints: tuple[str, ...] | None = None
    fields: tuple[str, ...] = ("position",)
    channels: tuple[str, ...] | None = None


def _names(arg: str, v: Any) -> tuple[str, ...]:
    if isinstance(v, str) or not isinstance(v, Sequence) or not v:
        raise InputError(f"{arg}: expected a non-empty list of names, got {v!r}")
    out = tuple(v)
    if not all(isinstance(n, str) and n for n in out):
        raise InputError(f"{arg}: expected non-empty strings, got {list(out)!r}")
    dup = sorted({n for n in out if out.count(n) > 1})
    if dup:
        raise InputError(f"{arg}: names must be distinct, repeated: {dup}")
    return out


def sensor_topic(name: str, spec: Any) -> SensorTopic:
    """A :class:`SensorTopic` from a topic name or a dict with the keys ``topic``,
    ``joints``, ``fields``, ``channels`` (e.g. from JSON); :class:`InputError` naming
    the sensor for anything else."""
    if isinstance(spec, SensorTopic):
        return spec
    if isinstance(spec, str):
        spec = {"topic": spec}
    if not isinstance(spec, Mapping):
        raise InputError(
            f"sensors[{name!r}]: expected a topic name or a dict with keys {list(_SPEC_KEYS)}, "
            f"got {spec!r}"
        )
    extra = sorted(set(spec) - set(_SPEC_KEYS))
    if extra:
        raise InputError(f"sensors[{name!r}]: unknown keys {extra} (known: {list(_SPEC_KEYS)})")
    topic = spec.get("topic")
    if not isinstance(topic, str) or not topic:
        raise InputError(f"sensors[{name!r}]: 'topic' must be a topic name, got {topic!r}")
    joints = spec.get("joints")
    fields = _names(f"sensors[{name!r}].fields", spec.get("fields", ["position"]))
    bad = [f for f in fields if f not in JOINT_FIELDS]
    if bad:
        raise InputError(f"sensors[{name!r}].fields: {bad} not in {list(JOINT_FIELDS)}")
    channels = spec.get("channels")
    return SensorTopic(
        topic,
        None if joints is None else _names(f"sensors[{name!r}].joints", joints),
        fields,
        None if channels is None else _names(f"sensors[{name!r}].channels", channels),
    )


class _SensorRows:
    """Rows (integer ns, values) of one sensor topic."""

    def __init__(self, name: str, spec: SensorTopic, msgtype: str) -> None:
        self.name, self.spec, self.msgtype = name, spec, msgtype
        self.t: list[int] = []
        self.x: list[list[float]] = []
        self.joints = spec.joints
        self.width: int | None = None
        self.incomplete = 0
        self.n_msgs = 0

    def add(self, where: str, msg: Any, log_ns: int, stamp: str) -> None:
        self.n_msgs += 1
        if self.msgtype == IMU:
            w, a = msg.angular_velocity, msg.linear_acceleration
            row = [float(w.x), float(w.y), float(w.z), float(a.x), float(a.y), float(a.z)]
            t = _stamp_ns(msg) if stamp == "header" else log_ns
        elif self.msgtype == JOINT_STATE:
            names = list(msg.name)
            if self.joints is None:
                self.joints = tuple(names)
            lookup = {n: i for i, n in enumerate(names)}
            if len(lookup) != len(names):
                raise LogFormatError(f"{where}: a joint is named twice in {names}")
            if any(j not in lookup for j in self.joints):
                self.incomplete += 1  # a row needs every channel: the message is skipped
                return
            row = []
            for f in self.spec.fields:
                values = list(getattr(msg, f))
                if len(values) != len(names):
                    raise LogFormatError(
                        f"{where}: {f} holds {len(values)} values for {len(names)} joint names"
                    )
                row += [float(values[lookup[j]]) for j in self.joints]
            t = _stamp_ns(msg) if stamp == "header" else log_ns
        else:
            off = int(msg.layout.data_offset)
            row = [float(v) for v in list(msg.data)[off:]]
            if self.width is None:
                self.width = len(row)
            if len(row) != self.width:
                raise LogFormatError(
                    f"{where}: data holds {len(row)} values after data_offset {off}, the "
                    f"topic's first message {self.width}"
                )
            t = log_ns  # arrays have no header
        bad = [i for i, v in enumerate(row) if not math.isfinite(v)]
        if bad:
            raise NonFiniteError(f"{where}: value {bad[0]} of the row is {row[bad[0]]!r}")
        self.t.append(t)
        self.x.append(row)

    def channel_names(self) -> tuple[str, ...]:
        if self.msgtype == IMU:
            default: tuple[str, ...] = IMU_CHANNELS
        elif self.msgtype == JOINT_STATE:
            joints = self.joints or ()
            fields = self.spec.fields
            default = (
                joints if len(fields) == 1 else tuple(f"{f}_{j}" for f in fields for j in joints)
            )
        else:
            default = tuple(f"ch{k}" for k in range(self.width or 0))
        names = self.spec.channels if self.spec.channels is not None else default
        width = len(self.x[0]) if self.x else len(default)
        if len(names) != width:
            raise InputError(
                f"sensors[{self.name!r}].channels: {len(names)} names for {width} values a row"
            )
        return names


def read_sensors(
    path: str | Path,
    sensors: Mapping[str, str | Mapping[str, Any] | SensorTopic],
    *,
    stamp: str = "header",
    t0: float | None = None,
    meta: Mapping[str, Any] | None = None,
) -> MultiChannelRecording:
    """Read sensor topics of a ROS 1/ROS 2 bag or MCAP file into a
    :class:`~hexfeat.features.channels.MultiChannelRecording`, one
    :class:`~hexfeat.features.channels.Sensor`
    per entry of ``sensors`` (in its order), for :func:`hexfeat.cut_windows`, a
    :class:`hexfeat.FeatureSet` or :class:`hexfeat.MultiChannelStreamingClassifier`.

    ``sensors`` maps a sensor name to a topic name or a :class:`SensorTopic` (or its
    dict). Topic types: ``sensor_msgs/msg/Imu`` (channels ``wx wy wz ax ay az``: angular
    velocity, linear acceleration), ``sensor_msgs/msg/JointState`` (the chosen fields of
    the chosen joints, looked up by name in every message; a message without one of
    them is skipped and counted) and ``std_msgs/msg/Float64MultiArray`` /
    ``Float32MultiArray`` (``data`` from ``layout.data_offset``; log times, as they have
    no header). ``stamp``: ``"header"`` or ``"log"``. Times are seconds from ``t0``
    (default: the earliest time read), subtracted as integer nanoseconds (module
    docstring, "Time"); ``meta`` of the recording holds ``t0_ns``, ``t0_unix_s``,
    ``source`` and ``counts`` besides what is passed.

    Errors as :func:`read_log`: :class:`LogFormatError` for a missing topic (listing
    the topics), a wrong type, a joint in no message, malformed messages;
    :class:`~hexfeat.errors.TimestampError` for times that do not increase strictly;
    :class:`~hexfeat.errors.NonFiniteError` for NaN or infinite values.
    """
    rb = _rosbags()
    path = Path(path)
    if stamp not in ("header", "log"):
        raise InputError(f"stamp: expected 'header' or 'log', got {stamp!r}")
    if not isinstance(sensors, Mapping) or not sensors:
        raise InputError(
            f"sensors: expected a mapping of sensor name to topic, e.g. {{'imu': '/imu/data'}}, "
            f"got {sensors!r}"
        )
    specs = {str(k): sensor_topic(str(k), v) for k, v in sensors.items()}
    t0_ns = _t0_ns(t0)
    fmt = _detect(path)
    with _LogReader(rb, path, fmt) as reader:
        topics = reader.topics
        rows: dict[str, _SensorRows] = {}
        by_topic: dict[str, list[_SensorRows]] = {}
        conns = []
        for name, spec in specs.items():
            info = topics.get(spec.topic)
            if info is None:
                raise LogFormatError(
                    f"{path}: no topic {spec.topic!r} (sensor {name!r}); the log has: "
                    f"{_topic_list(topics)}"
                )
            if info.msgtype not in SENSOR_TYPES:
                raise LogFormatError(
                    f"{path}: topic {spec.topic!r} (sensor {name!r}) has type "
                    f"{info.msgtype}, expected one of {', '.join(SENSOR_TYPES)}"
                )
            if info.msgtype != JOINT_STATE and (
                spec.joints is not None or spec.fields != ("position",)
            ):
                raise InputError(
                    f"sensors[{name!r}]: joints and fields are for a {JOINT_STATE} topic; "
                    f"{spec.topic!r} is a {info.msgtype}"
                )
            rows[name] = _SensorRows(name, spec, info.msgtype)
            if spec.topic not in by_topic:
                conns += info.connections
            by_topic.setdefault(spec.topic, []).append(rows[name])
        for conn, log_ns, msg in reader.messages(conns):
            for r in by_topic[conn.topic]:
                r.add(f"{path}: {conn.topic} message {r.n_msgs}", msg, log_ns, stamp)

    for r in rows.values():
        if r.n_msgs == 0:
            raise LogFormatError(
                f"{path}: topic {r.spec.topic!r} (sensor {r.name!r}) holds no message"
            )
        if not r.x:
            raise LogFormatError(
                f"{path}: no message of {r.spec.topic!r} names every joint of sensor "
                f"{r.name!r}: {list(r.joints or ())}"
            )
    if t0_ns is None:
        t0_ns = min(r.t[0] for r in rows.values())
    out: list[Sensor] = []
    for r in rows.values():
        t_ns = np.asarray(r.t, dtype=np.int64)
        d = np.diff(t_ns)
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            a, b = ((t_ns[i - 1 : i + 1] - t0_ns) / _NS).tolist()
            hint = " (try stamp='log' to use the receive times)" if stamp == "header" else ""
            raise TimestampError(
                f"{path}: {r.spec.topic} times of sensor {r.name!r} are not strictly "
                f"increasing: row {i} at {b!r} s follows {a!r} s (relative to t0){hint}"
            )
        rel = (t_ns - np.int64(t0_ns)).astype(np.float64) / _NS
        try:
            out.append(Sensor(r.name, rel, np.asarray(r.x, dtype=np.float64), r.channel_names()))
        except InputError as exc:
            raise type(exc)(
                f"{path}: sensor {r.name!r}: {exc} (name the channels with 'channels')"
            ) from None
    info_meta: dict[str, Any] = {
        **dict(meta or {}),
        "t0_unix_s": t0_ns / _NS,
        "t0_ns": int(t0_ns),
        "source": {
            "file": str(path),
            "format": fmt,
            "stamp": stamp,
            "topics": {n: {"topic": r.spec.topic, "type": r.msgtype} for n, r in rows.items()},
        },
        "counts": {
            n: {"messages": r.n_msgs, "rows": len(r.x), "incomplete": r.incomplete}
            for n, r in rows.items()
        },
    }
    return MultiChannelRecording(out, meta=info_meta)
