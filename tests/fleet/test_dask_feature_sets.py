"""hexfeat.fleet.dask with any feature set: BorealTC runs (an IMU at ~100 Hz and wheel
odometry at ~6.5 Hz) through a feature-set model, row for row equal to ``cut_windows`` +
``FeatureSet.transform`` + the model in one process."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from borealtc_fixtures import borealtc_reader

pytest.importorskip("dask")
pytest.importorskip("pyarrow")

import hexfeat
import hexfeat.fleet.dask as hd
from hexfeat.evaluation.borealtc import (
    borealtc_windows,
    export_shipped_model,
    read_borealtc,
)
from hexfeat.features.channels import (
    cut_windows,
)

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"


@pytest.fixture(scope="module")
def shipped() -> tuple[hexfeat.GaussianNaiveBayes, list[str]]:
    runs = read_borealtc(MINI)
    model = export_shipped_model(borealtc_windows(runs))
    logs = sorted(str(p) for p in MINI.glob("*/imu_*.csv"))
    return model, logs


def test_rows_equal_the_feature_set_and_the_model(
    shipped: tuple[hexfeat.GaussianNaiveBayes, list[str]], tmp_path: Path
) -> None:
    model, logs = shipped
    bad = str(tmp_path / "imu_99.csv")
    Path(bad).write_text("time,wx\n0,1\n", encoding="utf-8")
    summary = hd.extract(
        [*logs, bad], tmp_path / "out", model=model, reader=borealtc_reader, with_features=True
    )
    assert [b for b, _ in summary.skipped] == [bad]
    df = hd.read_windows(tmp_path / "out")
    fs = model.feature_set
    assert fs is not None
    window_s, hop_s = float(model.metadata["window_s"]), float(model.metadata["hop_s"])
    for log in logs:
        rec = borealtc_reader(log)
        seg = cut_windows(rec, window_s, hop_s, fs.rate_hz)
        X, names = fs.transform(seg)
        rows = df[df["log"] == log].sort_values("window")
        assert len(rows) == len(seg) > 0
        np.testing.assert_array_equal(rows["start_s"].to_numpy(), seg.start_times)
        np.testing.assert_array_equal(rows[names].to_numpy(), X)
        np.testing.assert_array_equal(rows["prediction"].to_numpy(dtype=str), model.predict(X))
        # the shipped model is naive Bayes: no decision_function, so its probabilities
        assert not hasattr(model, "decision_function")
        proba = model.predict_proba(X)
        np.testing.assert_array_equal(
            rows[[f"proba_{k}" for k in range(proba.shape[1])]].to_numpy(), proba
        )
        assert set(rows["terrain"]) == {Path(log).parent.name}


def test_a_feature_set_training_set(shipped: tuple[hexfeat.GaussianNaiveBayes, list[str]]) -> None:
    model, logs = shipped
    fs = model.feature_set
    assert fs is not None
    X, y, groups = hd.training_set(logs[:4], fs, reader=borealtc_reader, window_s=1.7, hop=1.7)
    ref = [fs.transform(cut_windows(borealtc_reader(p), 1.7, 1.7, fs.rate_hz))[0] for p in logs[:4]]
    np.testing.assert_array_equal(X, np.vstack(ref))
    assert len(y) == len(groups) == len(X)


def test_feature_set_jobs_refuse_what_they_cannot_read(
    shipped: tuple[hexfeat.GaussianNaiveBayes, list[str]], tmp_path: Path
) -> None:
    model, logs = shipped
    fs = model.feature_set
    assert fs is not None
    with pytest.raises(hexfeat.ConfigError, match="window_s"):
        hd.windows_frame(logs[:1], fs, reader=borealtc_reader)  # no window length
    with pytest.raises(hexfeat.ConfigError, match="window_s"):
        hd.windows_frame(logs[:1], hexfeat.FeatureConfig(), window_s=1.7)
    # a feature-set job with no reader skips a CSV log with its reason
    summary = hd.extract(logs[:1], tmp_path / "o", model=model)
    assert summary.skipped and "reader=" in summary.skipped[0][1]


def test_cli_extract_of_bags_through_a_feature_set_model(
    shipped: tuple[hexfeat.GaussianNaiveBayes, list[str]],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("rosbags")
    from test_rosbag_sensors import WHEELS, write_run

    from hexfeat import cli
    from hexfeat.io.rosbag import read_sensors

    model, _ = shipped
    mpath = tmp_path / "bor.json"
    model.save(mpath)
    runs = read_borealtc(MINI)
    bags = []
    for k, run in enumerate(runs[:2]):
        folder = tmp_path / f"bag{k}"
        folder.mkdir()
        path, _ = write_run(folder, "mcap", run.recording)
        bags.append(str(path))
    sensors = json.dumps({"imu": "/imu/data", "pro": WHEELS})
    argv = [
        "extract",
        *bags,
        "--out",
        str(tmp_path / "out"),
        "--model",
        str(mpath),
        "--sensors",
        sensors,
        "--workers",
        "1",
        "--threads",
    ]
    assert cli.main(argv) == 0, capsys.readouterr().err
    df = hd.read_windows(tmp_path / "out")
    for bag in bags:
        back = read_sensors(bag, {"imu": "/imu/data", "pro": WHEELS})
        want = model.predict_features(cut_windows(back, 1.7, 1.7, 100.0))
        got = df[df["log"] == bag].sort_values("window")["prediction"].to_numpy(dtype=str)
        np.testing.assert_array_equal(got, want)
        assert len(got) > 3
    # --sensors and --joints together are refused before any work
    assert cli.main([*argv, "--joints", "a,b", "--goal-topic", "/g"]) == 1
    assert "--sensors" in capsys.readouterr().err


def test_a_servo_error_feature_set_over_servo_csvs_is_the_servo_job(tmp_path: Path) -> None:
    """A feature set of one ServoError block reads servo recording CSVs (a servo log as
    goal/actual channels) and gives the servo job's rows, bit for bit."""
    from hexfeat.features.channels import servo_recording
    from hexfeat.features.featureset import FeatureSet, ServoError
    from hexfeat.io import Recording, write_recording
    from hexfeat.synthetic import servo_log

    logs = []
    for i in range(2):
        t, g, a = servo_log(20.0, rate_hz=50.0, seed=10 + i)
        rec = Recording(t, g, a, terrain=f"T{i}", location=f"L{i}")
        logs.append(str(write_recording(rec, tmp_path / f"log{i}.csv")))
    cfg = hexfeat.FeatureConfig()
    fs = FeatureSet([ServoError()], rate_hz=cfg.fs)
    first = hexfeat.read_recording(logs[0])
    fs.transform_recording(servo_recording(first.t, first.goal, first.actual), hop_s=0.45)
    hd.extract(logs, tmp_path / "servo", cfg, hop=0.45, with_features=True)
    hd.extract(logs, tmp_path / "set", fs, hop=0.45, with_features=True)
    a = hd.read_windows(tmp_path / "servo").sort_values(["log", "window"])
    b = hd.read_windows(tmp_path / "set").sort_values(["log", "window"])
    assert len(a) == len(b) > 0
    np.testing.assert_array_equal(a["start_s"].to_numpy(), b["start_s"].to_numpy())
    assert fs.names is not None
    np.testing.assert_array_equal(a[cfg.feature_names()].to_numpy(), b[fs.names].to_numpy())
    assert list(b["terrain"].unique()) == ["T0", "T1"]
