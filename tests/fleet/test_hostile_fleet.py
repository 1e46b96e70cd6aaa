"""One damaged log among good ones in :func:`hexfeat.fleet.dask.extract`: whatever its format
(recording CSV, ROS 1 bag, ROS 2 bag folder, ``.db3``, MCAP), it is skipped with its
reason and the other logs' rows are written, as for a corrupt CSV."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

import pandas as pd
from test_rosbag import NS, T0_NS, LogWriter

import hexfeat
import hexfeat.fleet.dask as hd
from hexfeat.io.recording import Recording, read_recording, write_recording
from hexfeat.io.rosbag import read_log
from hexfeat.synthetic import servo_log

NAMES = [f"s{i}" for i in range(6)]
OPTIONS = {"joints": NAMES, "goal_topic": "/goal", "terrain": "grass"}


def _write_bag(tmp: Path, fmt: str, seed: int) -> Path:
    """A 10-s walk of six servos at 20 Hz in ``fmt`` (a format of ``LogWriter``)."""
    t, goal, actual = servo_log(10.0, rate_hz=20.0, seed=seed)
    w = LogWriter(tmp, fmt)
    for i, x in enumerate(T0_NS + np.round(t * NS).astype(np.int64)):
        w.joint_state("/goal", int(x) - 1000, int(x) - 1000, NAMES, goal[i])
        w.joint_state("/joint_states", int(x), int(x), NAMES, actual[i])
    return w.close()


def _storage(log: Path) -> Path:
    return next(p for p in log.iterdir() if p.suffix in (".db3", ".mcap")) if log.is_dir() else log


def _damaged(good: Path, into: Path, damage: Any) -> Path:
    into.mkdir()
    dst = into / good.name
    (shutil.copytree if good.is_dir() else shutil.copyfile)(good, dst)
    f = _storage(dst)
    f.write_bytes(damage(f.read_bytes()))
    return dst


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    d = tmp_path_factory.mktemp("hostile-fleet")
    good: list[Path] = []
    for i, fmt in enumerate(["mcap", "ros1", "sqlite3", "mcap-bag"]):
        (d / f"good-{fmt}").mkdir()
        good.append(_write_bag(d / f"good-{fmt}", fmt, seed=i))
    t, g, a = servo_log(12.0, seed=7)
    csv = write_recording(Recording(t, g, a, "rocks", "site-7", {}), d / "robot7.csv")
    good.append(csv)
    mcap, ros1, sqlite, mcap_bag = good[:4]
    bad = {
        "mcap cut to its magic": _damaged(mcap, d / "b1", lambda b: b[:8]),
        "mcap with 0xff": _damaged(mcap, d / "b2", lambda b: b[:88] + b"\xff" * 16 + b[104:]),
        "mcap with bytes deleted": _damaged(mcap, d / "b3", lambda b: b[:30] + b[33:]),
        "mcap with bytes inserted": _damaged(mcap, d / "b4", lambda b: b[:30] + b"\xff" + b[30:]),
        "bag cut in half": _damaged(ros1, d / "b5", lambda b: b[: len(b) // 2]),
        "db3 bag cut": _damaged(sqlite, d / "b6", lambda b: b[: len(b) // 3]),
        "db3 file cut": _storage(_damaged(sqlite, d / "b7", lambda b: b[: len(b) // 3])),
        "bag folder of a cut mcap": _damaged(mcap_bag, d / "b8", lambda b: b[:100]),
    }
    deep = _damaged(sqlite, d / "b9", lambda b: b)
    (deep / "metadata.yaml").write_text("[" * 100_000 + "]" * 100_000, encoding="utf-8")
    bad["metadata.yaml nested deep"] = deep
    corrupt_csv = d / "corrupt.csv"
    lines = csv.read_text(encoding="utf-8").splitlines()
    lines[40] = lines[40][: len(lines[40]) // 2]
    corrupt_csv.write_text("\n".join(lines) + "\n", encoding="utf-8")
    bad["csv with a cut row"] = corrupt_csv
    return {"good": [str(p) for p in good], "bad": {k: str(p) for k, p in bad.items()}}


def test_each_damaged_log_is_skipped_with_its_reason(fleet, tmp_path):
    good, bad = fleet["good"], fleet["bad"]
    logs = [good[0], *bad.values(), *good[1:]]
    asked = list(logs)
    out = tmp_path / "out"
    summary = hd.extract(logs, out, rosbag_options=OPTIONS)  # Dask's local scheduler
    assert logs == asked
    reasons = dict(summary.skipped)
    assert sorted(reasons) == sorted(bad.values()), summary.to_text()
    for what, log in bad.items():
        want = "RowError" if log.endswith(".csv") else "LogFormatError"
        assert reasons[log].startswith(want), (what, reasons[log])
        assert log in reasons[log], (what, reasons[log])
    assert summary.n_logs == len(logs)
    assert len(summary.files) == len(good)
    assert not [p for p in out.rglob("*") if ".tmp-" in p.name]
    df = pd.read_parquet(out)
    assert sorted(set(df["log"])) == sorted(good)
    names = hexfeat.FeatureConfig().feature_names()
    for log in good:
        rec = (
            read_recording(log)
            if log.endswith(".csv")
            else read_log(log, joints=NAMES, goal_topic="/goal")
        )
        X, starts = hexfeat.recording_features(rec.t, rec.goal, rec.actual, on_phase_error="skip")
        rows = df[df["log"] == log].sort_values("window")
        assert len(rows) == len(starts) > 0, log
        np.testing.assert_array_equal(rows[names].to_numpy(), X)


def test_a_fleet_of_damaged_logs_only(fleet, tmp_path):
    """Every log damaged: nothing written, every log skipped, no exception."""
    bad = list(fleet["bad"].values())
    summary = hd.extract(bad, tmp_path / "out", rosbag_options=OPTIONS)
    assert summary.n_windows == 0 and len(summary.skipped) == len(bad)
    assert summary.files == []
