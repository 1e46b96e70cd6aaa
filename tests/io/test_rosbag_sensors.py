"""hexfeat.io.rosbag.read_sensors: IMU, joint-state and array topics of bags and MCAP files
(written with rosbags' writers) into a MultiChannelRecording; a real BorealTC-mini run
written as a bag reads back to its CSV values and streams through `hexfeat classify`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from test_rosbag import JS, NS, T0_NS, LogWriter

from hexfeat import cli
from hexfeat.errors import InputError, NonFiniteError, TimestampError
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.features.channels import cut_windows
from hexfeat.io.rosbag import LogFormatError, read_sensors, sensor_topic

IMU = "sensor_msgs/msg/Imu"
MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"
WHEELS = {
    "topic": "/wheels",
    "joints": ["left", "right"],
    "fields": ["effort", "velocity"],
    "channels": ["curL", "curR", "velL", "velR"],
}


def imu_msg(w: LogWriter, stamp_ns: int, row) -> object:
    T = w.ts.types
    v3 = T["geometry_msgs/msg/Vector3"]
    cov = np.zeros(9)
    return T[IMU](
        header=w._header(stamp_ns),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=cov,
        angular_velocity=v3(x=row[0], y=row[1], z=row[2]),
        angular_velocity_covariance=cov,
        linear_acceleration=v3(x=row[3], y=row[4], z=row[5]),
        linear_acceleration_covariance=cov,
    )


def wheel_msg(w: LogWriter, stamp_ns: int, row, names=("left", "right", "caster")) -> object:
    """effort (currents) and velocity of the two wheels, plus a joint not read."""
    T = w.ts.types
    return T[JS](
        header=w._header(stamp_ns),
        name=list(names),
        position=np.zeros(len(names)),
        velocity=np.array([row[2], row[3], 9.0][: len(names)]),
        effort=np.array([row[0], row[1], -9.0][: len(names)]),
    )


def write_run(tmp: Path, fmt: str, rec) -> tuple[Path, dict[str, np.ndarray]]:
    """The run's IMU and wheel rows as Imu and JointState messages stamped T0 + t."""
    w = LogWriter(tmp, fmt)
    msgs = []
    stamps = {}
    for s in rec.sensors:
        ns = T0_NS + np.round(s.t * NS).astype(np.int64)
        stamps[s.name] = ns
        for k in range(s.t.size):
            msgs.append((int(ns[k]), s.name, s.data[k]))
    msgs.sort(key=lambda m: m[0])
    for ns, name, row in msgs:
        if name == "imu":
            w.write("/imu/data", IMU, ns + 1000, imu_msg(w, ns, row))
        else:
            w.write("/wheels", JS, ns + 1000, wheel_msg(w, ns, row))
    w.string("/rosout", T0_NS, "unrelated")
    return w.close(), stamps


@pytest.fixture(scope="module")
def boreal():
    runs = read_borealtc(MINI)
    return runs, export_shipped_model(borealtc_windows(runs))


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
def test_a_real_run_written_as_a_bag_reads_back(tmp_path, fmt, boreal):
    runs, _ = boreal
    rec = next(r for r in runs if r.terrain == "ICE").recording
    path, stamps = write_run(tmp_path, fmt, rec)
    back = read_sensors(path, {"imu": "/imu/data", "pro": WHEELS})
    assert back.channels == rec.channels
    t0 = min(int(v[0]) for v in stamps.values())
    start = min(float(s.t[0]) for s in rec.sensors)
    for a, b in zip(back.sensors, rec.sensors, strict=True):
        np.testing.assert_array_equal(a.data, b.data)  # float64 values travel exactly
        np.testing.assert_array_equal(a.t, (stamps[b.name] - t0) / NS)
        np.testing.assert_allclose(a.t, b.t - start, rtol=0, atol=1e-9)
    assert back.meta["t0_ns"] == t0
    assert back.meta["counts"]["pro"] == {
        "messages": rec.sensors[1].t.size,
        "rows": rec.sensors[1].t.size,
        "incomplete": 0,
    }


def test_classify_streams_a_bag_through_a_feature_set_model(tmp_path, boreal, capsys):
    runs, model = boreal
    rec = runs[3].recording
    path, _ = write_run(tmp_path, "mcap", rec)
    mpath = tmp_path / "bor.json"
    model.save(mpath)
    spec = tmp_path / "sensors.json"
    spec.write_text(json.dumps({"imu": "/imu/data", "pro": WHEELS}))
    out = tmp_path / "r.json"
    argv = [
        "classify",
        str(mpath),
        str(path),
        "--sensors",
        str(spec),
        "--chunk",
        "5",
        "--out",
        str(out),
    ]
    assert cli.main(argv) == 0
    capsys.readouterr()
    got = [w["window_label"] for w in json.loads(out.read_text())["windows"]]
    back = read_sensors(path, {"imu": "/imu/data", "pro": WHEELS})
    want = model.predict_features(cut_windows(back, 1.7, 1.7, 100.0))
    assert got == list(want) and len(got) > 3
    # a bag for a feature-set model needs --sensors
    assert cli.main(["classify", str(mpath), str(path)]) == 1
    assert "--sensors" in capsys.readouterr().err


def test_arrays_joint_defaults_and_log_times(tmp_path):
    w = LogWriter(tmp_path, "sqlite3")
    for k in range(5):
        w.float_array("/pressure", T0_NS + k * 50_000_000, [k, 2.0 * k])
        w.joint_state(
            "/joints", T0_NS + k * 40_000_000 + 7, T0_NS + k * 40_000_000, ["a", "b"], [k, -k]
        )
    path = w.close()
    rec = read_sensors(path, {"p": "/pressure", "j": "/joints"}, stamp="log")
    p, j = rec.sensors
    assert p.channels == ("ch0", "ch1") and j.channels == ("a", "b")
    np.testing.assert_array_equal(p.data, [[k, 2.0 * k] for k in range(5)])
    np.testing.assert_array_equal(p.t, np.arange(5) * 50_000_000 / NS)
    np.testing.assert_array_equal(j.t, (np.arange(5) * 40_000_000 + 7) / NS)
    np.testing.assert_array_equal(j.data, [[k, -k] for k in range(5)])


def test_messages_without_a_joint_are_skipped_and_counted(tmp_path):
    w = LogWriter(tmp_path, "ros1")
    for k in range(6):
        names = ["a", "b"] if k != 2 else ["a"]
        w.joint_state("/j", T0_NS + k * NS // 10, T0_NS + k * NS // 10, names, [k, k][: len(names)])
    rec = read_sensors(w.close(), {"j": {"topic": "/j", "joints": ["b", "a"]}})
    assert rec.meta["counts"]["j"] == {"messages": 6, "rows": 5, "incomplete": 1}
    assert rec.sensors[0].channels == ("b", "a")


def test_errors_name_the_sensor_and_what_exists(tmp_path):
    w = LogWriter(tmp_path, "mcap")
    for k in range(4):
        ns = T0_NS + k * NS // 10
        w.write("/imu", IMU, ns, imu_msg(w, ns if k != 2 else T0_NS, [1.0 * k] * 6))
        w.float_array("/arr", ns, [1.0] * (3 if k != 3 else 2))
    w.string("/text", T0_NS, "x")
    path = w.close()
    with pytest.raises(
        LogFormatError, match=r"no topic '/nope' \(sensor 'imu'\); the log has: /arr"
    ):
        read_sensors(path, {"imu": "/nope"})
    with pytest.raises(
        LogFormatError, match=r"'/text' \(sensor 's'\) has type std_msgs/msg/String"
    ):
        read_sensors(path, {"s": "/text"})
    with pytest.raises(TimestampError, match=r"sensor 'imu' are not strictly increasing: row 2"):
        read_sensors(path, {"imu": "/imu"})
    with pytest.raises(LogFormatError, match="data holds 2 values after data_offset 0"):
        read_sensors(path, {"a": "/arr"})
    with pytest.raises(InputError, match=r"sensors\['imu'\]: joints and fields are for a"):
        read_sensors(path, {"imu": {"topic": "/imu", "fields": ["velocity"]}})
    with pytest.raises(InputError, match=r"unknown keys \['topics'\]"):
        sensor_topic("x", {"topics": "/a"})
    with pytest.raises(InputError, match=r"fields: \['speed'\] not in"):
        sensor_topic("x", {"topic": "/a", "fields": ["speed"]})
    with pytest.raises(InputError, match="sensors: expected a mapping"):
        read_sensors(path, ["/imu"])
    with pytest.raises(InputError, match=r"channels: 2 names for 6 values"):
        read_sensors(path, {"imu": {"topic": "/imu", "channels": ["a", "b"]}}, stamp="log")


def test_nan_and_bad_channel_names(tmp_path):
    paths = []
    for bad in (True, False):
        (tmp_path / str(bad)).mkdir()
        w = LogWriter(tmp_path / str(bad), "ros1")
        for k in range(3):
            ns = T0_NS + k * NS // 10
            w.joint_state(
                "/j", ns, ns, ["wheel/left", "b"], [np.nan if bad and k == 1 else 0.0, 1.0]
            )
        paths.append(w.close())
    with pytest.raises(NonFiniteError, match=r"/j message 1: value 0 of the row is nan"):
        read_sensors(paths[0], {"j": "/j"})
    with pytest.raises(InputError, match="name the channels with 'channels'"):
        read_sensors(paths[1], {"j": "/j"})
    rec = read_sensors(paths[1], {"j": {"topic": "/j", "channels": ["left", "b"]}})
    assert rec.channels == ["j.left", "j.b"]
