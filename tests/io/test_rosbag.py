"""hexfeat.io.rosbag: ROS 1 bags, ROS 2 bags (SQLite3, MCAP) and MCAP files written with
rosbags' own writers, read back and compared with the values the test wrote."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

import hexfeat
from hexfeat.errors import InputError, NonFiniteError, TimestampError
from hexfeat.io.rosbag import LogFormatError, read_log
from hexfeat.synthetic import servo_log

NS = 1_000_000_000
T0_NS = 1_700_000_000 * NS  # a Unix time of Nov 2023
FORMATS = ["ros1", "sqlite3", "mcap-bag", "mcap"]
SERVOS = ["lf_coxa", "lf_femur", "lf_tibia", "rf_coxa", "rf_femur", "rf_tibia"]
# An 18-joint hexapod publishes all its joints; hexfeat uses six of them.
ALL_JOINTS = [
    f"{leg}_{j}" for leg in ("lf", "lm", "lr", "rf", "rm", "rr") for j in ("coxa", "femur", "tibia")
]
TS1 = get_typestore(Stores.ROS1_NOETIC)
TS2 = get_typestore(Stores.ROS2_HUMBLE)
JS = "sensor_msgs/msg/JointState"
JT = "trajectory_msgs/msg/JointTrajectory"
FA = "std_msgs/msg/Float64MultiArray"


class LogWriter:
    """Writes one log in one of FORMATS with rosbags' writers; ``path`` is what to read."""

    def __init__(self, tmp: Path, fmt: str) -> None:
        self.fmt = fmt
        self.ts = TS1 if fmt == "ros1" else TS2
        self.conns: dict[str, Any] = {}
        if fmt == "ros1":
            self.path = tmp / "walk.bag"
            self.w: Any = Writer1(self.path)
        else:
            self.path = tmp / "walk"
            plugin = StoragePlugin.SQLITE3 if fmt == "sqlite3" else StoragePlugin.MCAP
            self.w = Writer2(self.path, version=9, storage_plugin=plugin)
        self.w.open()

    def _time(self, ns: int) -> Any:
        return self.ts.types["builtin_interfaces/msg/Time"](sec=ns // NS, nanosec=ns % NS)

    def _header(self, ns: int) -> Any:
        h = self.ts.types["std_msgs/msg/Header"]
        extra = {"seq": 0} if self.fmt == "ros1" else {}
        return h(stamp=self._time(ns), frame_id="base", **extra)

    def write(self, topic: str, msgtype: str, log_ns: int, msg: Any) -> None:
        if topic not in self.conns:
            self.conns[topic] = self.w.add_connection(topic, msgtype, typestore=self.ts)
        ser = self.ts.serialize_ros1 if self.fmt == "ros1" else self.ts.serialize_cdr
        self.w.write(self.conns[topic], log_ns, ser(msg, msgtype))

    def joint_state(self, topic: str, log_ns: int, stamp_ns: int, names: list[str], pos) -> None:
        T = self.ts.types
        empty = np.array([], dtype=np.float64)
        msg = T[JS](
            header=self._header(stamp_ns),
            name=list(names),
            position=np.asarray(pos, dtype=np.float64),
            velocity=empty,
            effort=empty,
        )
        self.write(topic, JS, log_ns, msg)

    def trajectory(self, topic: str, log_ns: int, stamp_ns: int, names: list[str], pos) -> None:
        T = self.ts.types
        empty = np.array([], dtype=np.float64)
        dur = T["builtin_interfaces/msg/Duration"](sec=0, nanosec=50_000_000)
        first = T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.asarray(pos, dtype=np.float64),
            velocities=empty,
            accelerations=empty,
            effort=empty,
            time_from_start=dur,
        )
        # A later point that must not be read as the goal.
        later = T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.asarray(pos, dtype=np.float64) + 1000.0,
            velocities=empty,
            accelerations=empty,
            effort=empty,
            time_from_start=T["builtin_interfaces/msg/Duration"](sec=1, nanosec=0),
        )
        msg = T[JT](header=self._header(stamp_ns), joint_names=list(names), points=[first, later])
        self.write(topic, JT, log_ns, msg)

    def float_array(self, topic: str, log_ns: int, data) -> None:
        T = self.ts.types
        layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        self.write(topic, FA, log_ns, T[FA](layout=layout, data=np.asarray(data, dtype=np.float64)))

    def string(self, topic: str, log_ns: int, text: str) -> None:
        self.write(
            topic, "std_msgs/msg/String", log_ns, self.ts.types["std_msgs/msg/String"](data=text)
        )

    def close(self) -> Path:
        self.w.close()
        if self.fmt == "mcap":
            # A ROS 2 bag's .mcap file on its own is a plain MCAP file.
            (mcap,) = self.path.glob("*.mcap")
            plain = self.path.parent / "plain.mcap"
            shutil.move(mcap, plain)
            shutil.rmtree(self.path)
            self.path = plain
        return self.path


def _stream(n: int, period_ns: int, start_ns: int, rng) -> np.ndarray:
    """``n`` strictly increasing integer-ns stamps with jitter below a quarter period."""
    jitter = rng.integers(-period_ns // 4, period_ns // 4, n)
    return start_ns + np.arange(n, dtype=np.int64) * period_ns + jitter


def _write_walk(tmp: Path, fmt: str, goal_kind: str, seed: int = 0):
    """A 3 s log: present positions at 20 Hz, goals at 10 Hz on another clock offset.

    Returns the path and the written values: actual header/log stamps (ns) and
    positions (n, 18) in ALL_JOINTS order, goal header/log stamps and positions.
    """
    rng = np.random.default_rng(seed)
    w = LogWriter(tmp, fmt)
    na, ng = 60, 31
    a_hdr = _stream(na, 50_000_000, T0_NS + 20_000_000, rng)
    a_log = a_hdr + rng.integers(1_000_000, 4_000_000, na)  # the recorder gets it later
    a_pos = np.sin(np.arange(na)[:, None] * 0.3 + np.arange(18)[None, :])
    g_hdr = _stream(ng, 100_000_000, T0_NS, rng)
    g_log = g_hdr + rng.integers(1_000_000, 4_000_000, ng)
    g_pos = np.cos(np.arange(ng)[:, None] * 0.2 + np.arange(18)[None, :])
    # Interleave the two topics in log-time order, as a recorder would.
    events = sorted(
        [(int(t), "a", i) for i, t in enumerate(a_log)]
        + [(int(t), "g", i) for i, t in enumerate(g_log)]
    )
    for log_ns, kind, i in events:
        order = rng.permutation(18)  # the joint order changes from message to message
        names = [ALL_JOINTS[j] for j in order]
        if kind == "a":
            w.joint_state("/joint_states", log_ns, int(a_hdr[i]), names, a_pos[i, order])
        elif goal_kind == "JointState":
            w.joint_state("/goal", log_ns, int(g_hdr[i]), names, g_pos[i, order])
        elif goal_kind == "JointTrajectory":
            w.trajectory("/goal", log_ns, int(g_hdr[i]), names, g_pos[i, order])
        else:
            w.float_array("/goal", log_ns, g_pos[i])  # in the controller's (ALL_JOINTS) order
        w.string("/chatter", log_ns + 1, "not a joint topic")
    return w.close(), (a_hdr, a_log, a_pos, g_hdr, g_log, g_pos)


def _expected(written, stamp: str, goal_kind: str, servo_cols: list[int]):
    """t, goal, actual the hold rule gives, computed from the written values."""
    a_hdr, a_log, a_pos, g_hdr, g_log, g_pos = written
    ta = a_hdr if stamp == "header" else a_log
    tg = g_log if (stamp == "log" or goal_kind == "Float64MultiArray") else g_hdr
    t0 = min(int(ta.min()), int(tg.min()))
    k = np.searchsorted(tg, ta, side="right") - 1
    keep = k >= 0
    t = np.array([(int(x) - t0) / NS for x in ta[keep]])
    return t, g_pos[k[keep]][:, servo_cols], a_pos[keep][:, servo_cols], t0


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("goal_kind", ["JointState", "JointTrajectory", "Float64MultiArray"])
@pytest.mark.parametrize("stamp", ["header", "log"])
def test_read_log_gives_the_written_values(tmp_path, fmt, goal_kind, stamp):
    path, written = _write_walk(tmp_path, fmt, goal_kind)
    extra = {"goal_joints": ALL_JOINTS} if goal_kind == "Float64MultiArray" else {}
    rec = read_log(path, joints=SERVOS, goal_topic="/goal", stamp=stamp, terrain="grass", **extra)
    cols = [ALL_JOINTS.index(n) for n in SERVOS]
    t, goal, actual, t0 = _expected(written, stamp, goal_kind, cols)
    assert rec.t.shape == t.shape  # one JointState stamps all joints: t is shared
    np.testing.assert_array_equal(rec.t, t)
    np.testing.assert_array_equal(rec.goal, goal)
    np.testing.assert_array_equal(rec.actual, actual)
    assert rec.meta["t0_ns"] == t0
    assert rec.meta["t0_unix_s"] == pytest.approx(t0 / NS, abs=1e-6)
    assert rec.meta["servos"] == SERVOS
    assert rec.terrain == "grass" and rec.location == path.stem
    assert rec.meta["counts"]["before_first_goal"]["lf_coxa"] == len(written[0]) - len(t)
    assert rec.t[0] < 10.0  # relative seconds, not 1.7e9
    want = {"ros1": "ros1", "sqlite3": "ros2-sqlite3", "mcap-bag": "ros2-mcap", "mcap": "mcap"}
    assert rec.meta["source"]["format"] == want[fmt]


def test_goal_is_the_last_command_at_or_before_the_sample(tmp_path):
    # Hand-made: goals at 0.0, 0.1, 0.2 s; samples at 0.05, 0.1, 0.15, 0.25 s.
    w = LogWriter(tmp_path, "mcap-bag")
    for i, g in enumerate([1.0, 2.0, 3.0]):
        w.joint_state("/goal", T0_NS + i * 100_000_000, T0_NS + i * 100_000_000, ["j"], [g])
    for i, (ms, a) in enumerate([(50, 0.5), (100, 1.5), (150, 2.5), (250, 3.5)]):
        stamp = T0_NS + ms * 1_000_000
        w.joint_state("/joint_states", stamp + 1 + i, stamp, ["j"], [a])
    rec = read_log(w.close(), joints=["j"], goal_topic="/goal")
    np.testing.assert_array_equal(rec.t, [0.05, 0.1, 0.15, 0.25])
    np.testing.assert_array_equal(rec.goal[:, 0], [1.0, 2.0, 2.0, 3.0])
    np.testing.assert_array_equal(rec.actual[:, 0], [0.5, 1.5, 2.5, 3.5])


def test_dict_joints_and_t0(tmp_path):
    path, written = _write_walk(tmp_path, "ros1", "JointState")
    joints = {"rf_coxa": 1, "lf_coxa": 0, "rf_tibia": 2}
    rec = read_log(path, joints=joints, goal_topic="/goal", t0=1_700_000_000.5)
    cols = [ALL_JOINTS.index(n) for n in ("lf_coxa", "rf_coxa", "rf_tibia")]
    t, goal, actual, _ = _expected(written, "header", "JointState", cols)
    assert rec.meta["servos"] == ["lf_coxa", "rf_coxa", "rf_tibia"]
    a_hdr = written[0][-len(t) :]
    np.testing.assert_array_equal(rec.t, [(int(x) - T0_NS - NS // 2) / NS for x in a_hdr])
    np.testing.assert_array_equal(rec.goal, goal)
    np.testing.assert_array_equal(rec.actual, actual)
    assert rec.meta["t0_ns"] == T0_NS + NS // 2


def test_servos_read_at_their_own_times(tmp_path):
    # A serial bus: every servo published in its own message, 0.7 ms apart; one read of
    # servo b is lost, so b is one sample short and a loses its last one.
    w = LogWriter(tmp_path, "sqlite3")
    w.joint_state("/goal", T0_NS, T0_NS, ["a", "b"], [10.0, 20.0])
    for i in range(5):
        base = T0_NS + 1_000_000 + i * 50_000_000
        w.joint_state("/joint_states", base, base, ["a"], [float(i)])
        if i != 2:
            w.joint_state("/joint_states", base + 700_000, base + 700_000, ["b"], [float(-i)])
    rec = read_log(w.close(), joints=["a", "b"], goal_topic="/goal")
    assert rec.t.shape == (4, 2)
    np.testing.assert_array_equal(
        rec.t[:, 0], [(1_000_000 + i * 50_000_000) / NS for i in range(4)]
    )
    np.testing.assert_array_equal(
        rec.t[:, 1], [(1_700_000 + i * 50_000_000) / NS for i in (0, 1, 3, 4)]
    )
    np.testing.assert_array_equal(rec.actual, [[0, 0], [1, -1], [2, -3], [3, -4]])
    np.testing.assert_array_equal(rec.goal, [[10, 20]] * 4)
    counts = rec.meta["counts"]
    assert counts["missing"]["actual"] == {"a": 4, "b": 5}
    assert counts["tail_dropped"] == {"a": 1, "b": 0}


def test_features_of_a_bag_equal_the_features_of_the_written_arrays(tmp_path):
    t, goal, actual = servo_log(10.0, rate_hz=20.0, seed=3)
    ta_ns = T0_NS + np.round(t * NS).astype(np.int64)
    tg_ns = ta_ns - 12_000_000  # commanded 12 ms before the read, one goal per read
    tg_ns[1::2] += 30_000_000  # ... and half of them arrive only after the next read
    w = LogWriter(tmp_path, "mcap")
    names = [f"s{i}" for i in range(6)]
    events = sorted(
        [(int(x), "a", i) for i, x in enumerate(ta_ns)]
        + [(int(x), "g", i) for i, x in enumerate(tg_ns)]
    )
    for log_ns, kind, i in events:
        if kind == "a":
            w.joint_state("/joint_states", log_ns, log_ns, names, actual[i])
        else:
            w.joint_state("/goal", log_ns, log_ns, names, goal[i])
    rec = read_log(w.close(), joints=names, goal_topic="/goal")
    # The reference: the hold rule applied to the written arrays with NumPy.
    order = np.argsort(tg_ns, kind="stable")
    k = np.searchsorted(tg_ns[order], ta_ns, side="right") - 1
    keep = k >= 0
    t0 = int(tg_ns.min())
    t_ref = (ta_ns[keep] - t0) / NS
    g_ref = goal[order][k[keep]]
    np.testing.assert_array_equal(rec.t, t_ref)
    np.testing.assert_array_equal(rec.goal, g_ref)
    np.testing.assert_array_equal(rec.actual, actual[keep])
    X, starts = hexfeat.recording_features(rec.t, rec.goal, rec.actual)
    X_ref, starts_ref = hexfeat.recording_features(t_ref, g_ref, actual[keep])
    assert X.shape[0] >= 2 and X.shape[1] == 660
    np.testing.assert_array_equal(X, X_ref)
    np.testing.assert_array_equal(starts, starts_ref)


# --- bad files and bad arguments ---------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_truncated_log(tmp_path, fmt):
    path, _ = _write_walk(tmp_path, fmt, "JointState")
    target = (
        path if path.is_file() else next(p for p in path.iterdir() if p.suffix in (".db3", ".mcap"))
    )
    data = target.read_bytes()
    target.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogFormatError, match="truncated or damaged") as exc:
        read_log(path, joints=SERVOS, goal_topic="/goal")
    assert str(path) in str(exc.value)
    assert isinstance(exc.value, InputError)


def test_not_a_log(tmp_path):
    for name, data in (("notes.bag", b"hello"), ("x.mcap", b""), ("x.db3", b"\x00" * 20)):
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(LogFormatError, match="not a ROS 1 bag, ROS 2 bag or MCAP") as exc:
            read_log(p, joints=SERVOS, goal_topic="/goal")
        assert name in str(exc.value)
    folder = tmp_path / "empty"
    folder.mkdir()
    with pytest.raises(LogFormatError, match=r"no metadata\.yaml"):
        read_log(folder, joints=SERVOS, goal_topic="/goal")
    with pytest.raises(FileNotFoundError, match="nothere"):
        read_log(tmp_path / "nothere.bag", joints=SERVOS, goal_topic="/goal")


def test_ros1_bag_with_another_suffix(tmp_path):
    path, _ = _write_walk(tmp_path, "ros1", "JointState")
    renamed = path.rename(path.with_suffix(".log"))
    with pytest.raises(LogFormatError, match=r"ros1 log .*'\.bag'"):
        read_log(renamed, joints=SERVOS, goal_topic="/goal")


def test_missing_topic_lists_the_topics(tmp_path):
    path, _ = _write_walk(tmp_path, "sqlite3", "JointState")
    with pytest.raises(LogFormatError, match="no topic '/cmd'") as exc:
        read_log(path, joints=SERVOS, goal_topic="/cmd")
    msg = str(exc.value)
    assert "/goal (sensor_msgs/msg/JointState)" in msg and "/chatter (std_msgs/msg/String)" in msg
    with pytest.raises(LogFormatError, match="no topic '/js'"):
        read_log(path, joints=SERVOS, goal_topic="/goal", actual_topic="/js")


def test_wrong_message_types(tmp_path):
    path, _ = _write_walk(tmp_path, "ros1", "JointTrajectory")
    with pytest.raises(
        LogFormatError, match="actual_topic '/chatter' has type std_msgs/msg/String"
    ):
        read_log(path, joints=SERVOS, goal_topic="/goal", actual_topic="/chatter")
    with pytest.raises(LogFormatError, match="goal_topic '/chatter' has type std_msgs/msg/String"):
        read_log(path, joints=SERVOS, goal_topic="/chatter")
    with pytest.raises(LogFormatError, match="expected sensor_msgs/msg/JointState"):
        read_log(path, joints=SERVOS, goal_topic="/goal", goal_type="sensor_msgs/JointState")
    with pytest.raises(InputError, match="goal_type"):
        read_log(path, joints=SERVOS, goal_topic="/goal", goal_type="std_msgs/msg/String")
    with pytest.raises(InputError, match="goal_joints: only for"):
        read_log(path, joints=SERVOS, goal_topic="/goal", goal_joints=ALL_JOINTS)


def test_unknown_joint_lists_the_joints(tmp_path):
    path, _ = _write_walk(tmp_path, "mcap", "JointState")
    with pytest.raises(LogFormatError, match=r"joints \['LF_coxa'\] are in no message") as exc:
        read_log(path, joints=["LF_coxa", *SERVOS[1:]], goal_topic="/goal")
    assert "'lf_coxa'" in str(exc.value) and "'rr_tibia'" in str(exc.value)


def test_float_array_of_the_wrong_length(tmp_path):
    path, _ = _write_walk(tmp_path, "mcap-bag", "Float64MultiArray")
    with pytest.raises(LogFormatError, match=r"data holds 18 values .* expected 6"):
        read_log(path, joints=SERVOS, goal_topic="/goal")
    with pytest.raises(InputError, match="not in goal_joints"):
        read_log(path, joints=SERVOS, goal_topic="/goal", goal_joints=ALL_JOINTS[:3])
    with pytest.raises(InputError, match="goal_joints: joint names must be distinct"):
        read_log(path, joints=SERVOS, goal_topic="/goal", goal_joints=[*ALL_JOINTS, "lf_coxa"])


def test_stamps_that_do_not_increase(tmp_path):
    w = LogWriter(tmp_path, "ros1")
    w.joint_state("/goal", T0_NS, T0_NS, ["a"], [0.0])
    for i, ms in enumerate([10, 60, 60, 110]):  # the driver stamped two reads alike
        w.joint_state(
            "/joint_states", T0_NS + (i + 1) * 50_000_000, T0_NS + ms * 1_000_000, ["a"], [0.0]
        )
    path = w.close()
    with pytest.raises(
        TimestampError, match=r"joint 'a' .*sample 2 at 0\.06 s follows 0\.06 s"
    ) as exc:
        read_log(path, joints=["a"], goal_topic="/goal")
    assert "stamp='log'" in str(exc.value)
    rec = read_log(path, joints=["a"], goal_topic="/goal", stamp="log")  # receive times increase
    np.testing.assert_array_equal(rec.t, [0.05, 0.1, 0.15, 0.2])


def test_nan_position(tmp_path):
    w = LogWriter(tmp_path, "sqlite3")
    w.joint_state("/goal", T0_NS, T0_NS, ["a", "b"], [0.0, 0.0])
    w.joint_state("/joint_states", T0_NS + 1, T0_NS + 1, ["a", "b"], [0.0, 1.0])
    w.joint_state("/joint_states", T0_NS + 2, T0_NS + 2, ["b", "a"], [np.nan, 1.0])
    with pytest.raises(
        NonFiniteError, match=r"/joint_states message 1: position of joint 'b' is nan"
    ):
        read_log(w.close(), joints=["a", "b"], goal_topic="/goal")


def test_empty_topic_and_too_few_samples(tmp_path):
    w = LogWriter(tmp_path, "mcap-bag")
    w.joint_state("/goal", T0_NS + 10, T0_NS + 10, ["a"], [0.0])
    w.joint_state("/joint_states", T0_NS, T0_NS, ["a"], [0.0])  # before the first goal
    w.joint_state("/joint_states", T0_NS + 20, T0_NS + 20, ["a"], [0.0])
    with pytest.raises(TimestampError, match="joint 'a' has 1 present-position sample"):
        read_log(w.close(), joints=["a"], goal_topic="/goal")


def test_bad_arguments(tmp_path):
    path, _ = _write_walk(tmp_path, "ros1", "JointState")
    for joints, match in (
        ("lf_coxa", "joints: expected a list"),
        ([], "at least one joint"),
        (["a", "a"], "distinct"),
        ({"a": 0, "b": 0}, "index 0 given to both"),
        ({"a": 0, "b": 2}, "0..1"),
        ([""], "non-empty"),
    ):
        with pytest.raises(InputError, match=match):
            read_log(path, joints=joints, goal_topic="/goal")
    with pytest.raises(InputError, match="stamp: expected 'header' or 'log'"):
        read_log(path, joints=SERVOS, goal_topic="/goal", stamp="receive")
    with pytest.raises(InputError, match="t0"):
        read_log(path, joints=SERVOS, goal_topic="/goal", t0=float("nan"))
    with pytest.raises(InputError, match="t0: expected a number"):
        read_log(path, joints=SERVOS, goal_topic="/goal", t0="0")


def test_without_rosbags(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(ImportError, match=r'pip install "hexfeat\[ros\]"'):
        read_log(tmp_path / "x.bag", joints=SERVOS, goal_topic="/goal")


def test_nothing_passed_is_modified(tmp_path):
    path, _ = _write_walk(tmp_path, "ros1", "Float64MultiArray")
    joints = {"lf_coxa": 0, "rf_coxa": 1}
    goal_joints = list(ALL_JOINTS)
    read_log(path, joints=joints, goal_topic="/goal", goal_joints=goal_joints)
    assert joints == {"lf_coxa": 0, "rf_coxa": 1} and goal_joints == ALL_JOINTS


@pytest.mark.parametrize("fmt", ["sqlite3", "mcap-bag"])
def test_the_storage_file_of_a_ros2_bag_on_its_own(tmp_path, fmt):
    path, written = _write_walk(tmp_path, fmt, "JointState")
    (storage,) = [p for p in path.iterdir() if p.suffix in (".db3", ".mcap")]
    rec = read_log(storage, joints=SERVOS, goal_topic="/goal")
    cols = [ALL_JOINTS.index(n) for n in SERVOS]
    t, goal, actual, _ = _expected(written, "header", "JointState", cols)
    np.testing.assert_array_equal(rec.t, t)
    np.testing.assert_array_equal(rec.goal, goal)
    np.testing.assert_array_equal(rec.actual, actual)
    assert rec.meta["source"]["format"] == ("sqlite3" if fmt == "sqlite3" else "mcap")


def test_topic_without_messages(tmp_path):
    w = LogWriter(tmp_path, "ros1")
    w.conns["/goal"] = w.w.add_connection("/goal", JS, typestore=w.ts)
    w.joint_state("/joint_states", T0_NS, T0_NS, ["a"], [0.0])
    with pytest.raises(LogFormatError, match="topic '/goal' holds no message"):
        read_log(w.close(), joints=["a"], goal_topic="/goal")
