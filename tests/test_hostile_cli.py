"""Hostile inputs to the ``hexfeat`` command: binary sensor CSVs, output paths that are
files, a scheduler address that is none. Each ends in the one clean line
``hexfeat <command>: <problem>`` and status 1, without a traceback, and the paths
that cannot be written are refused before any work (no cluster, no simulation)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from hexfeat import cli
from hexfeat.evaluation.borealtc import borealtc_windows, export_shipped_model, read_borealtc
from hexfeat.io.recording import Recording, write_recording
from hexfeat.synthetic import servo_log

MINI = Path(__file__).parent / "data" / "borealtc-mini"
#: Bytes that are not UTF-8 (a sensor log saved as binary, or a wrong file).
BINARY = bytes(range(256)) * 40


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str], command: str) -> str:
    status = cli.main(argv)
    out, err = capsys.readouterr()
    assert status == 1, (status, out, err)
    assert "Traceback" not in err and "Traceback" not in out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"hexfeat {command}: "), lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def boreal_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shipped BorealTC model (a feature-set model) fitted on the ten-run fixture."""
    path = tmp_path_factory.mktemp("boreal") / "boreal.json"
    export_shipped_model(borealtc_windows(read_borealtc(MINI))).save(path)
    return path


def _run_files() -> tuple[Path, Path]:
    imu = next(MINI.rglob("imu_*.csv"))
    return imu, imu.with_name(imu.name.replace("imu_", "pro_"))


@pytest.mark.parametrize("which", ["imu", "pro"])
def test_classify_a_binary_sensor_csv(boreal_model, tmp_path, capsys, which):
    imu, pro = _run_files()
    files = {"imu": tmp_path / "imu.csv", "pro": tmp_path / "pro.csv"}
    shutil.copyfile(imu, files["imu"])
    shutil.copyfile(pro, files["pro"])
    files[which].write_bytes(BINARY)
    argv = ["classify", str(boreal_model), f"imu={files['imu']}", f"pro={files['pro']}"]
    line = _one_line(capsys, argv, "classify")
    assert str(files[which]) in line and "UTF-8" in line
    assert files[which].read_bytes() == BINARY  # nothing the user passed is modified


def test_classify_a_sensor_csv_with_a_huge_field(boreal_model, tmp_path, capsys):
    imu, _ = _run_files()
    bad = tmp_path / "pro.csv"
    bad.write_text("time,a\n" + "1" * 200_000 + ",2\n", encoding="utf-8")
    argv = ["classify", str(boreal_model), f"imu={imu}", f"pro={bad}"]
    assert str(bad) in _one_line(capsys, argv, "classify")


@pytest.mark.parametrize("suffix", [".csv", ".mcap", ".bag"])
def test_classify_a_binary_log_for_a_servo_model(tmp_path, capsys, suffix):
    """A binary recording, MCAP file or bag for a servo-feature model."""
    pytest.importorskip("rosbags")
    from sklearn.svm import SVC

    import hexfeat

    X, y = [[0.0] * 660, [1.0] * 660], ["a", "b"]
    model = tmp_path / "servo.json"
    hexfeat.LinearOvoSvm.from_sklearn(SVC(kernel="linear").fit(X, y)).save(model)
    log = tmp_path / f"walk{suffix}"
    log.write_bytes(b"\x89MCAP0\r\n" + BINARY if suffix == ".mcap" else BINARY)
    argv = ["classify", str(model), str(log), "--joints", "a,b", "--goal-topic", "/goal"]
    assert str(log) in _one_line(capsys, argv, "classify")


def test_evaluate_borealtc_with_a_binary_imu_csv(tmp_path, capsys):
    data = tmp_path / "borealtc"
    shutil.copytree(MINI, data)
    imu = next(data.rglob("imu_*.csv"))
    imu.write_bytes(BINARY)
    line = _one_line(capsys, ["evaluate-borealtc", str(data)], "evaluate-borealtc")
    assert str(imu) in line and "UTF-8" in line


# --- paths that cannot be folders: refused before any work --------------------------


def _no_cluster(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if ``hexfeat extract`` starts a cluster or connects a client."""
    distributed = pytest.importorskip("distributed")

    def started(*_: Any, **__: Any) -> Any:
        raise AssertionError("a cluster or client was started before the path was checked")

    monkeypatch.setattr(distributed, "LocalCluster", started)
    monkeypatch.setattr(distributed, "Client", started)


@pytest.fixture(scope="module")
def a_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    t, g, a = servo_log(6.0, seed=1)
    path = tmp_path_factory.mktemp("extract") / "robot.csv"
    return write_recording(Recording(t, g, a, "grass", "site", {}), path)


@pytest.mark.parametrize("sub", ["", "sub", "sub/deeper"])
def test_extract_out_is_a_file_or_under_one(a_log, tmp_path, capsys, monkeypatch, sub):
    pytest.importorskip("pyarrow")
    _no_cluster(monkeypatch)
    f = tmp_path / "taken.txt"
    f.write_text("the user's file\n", encoding="utf-8")
    out = f / sub if sub else f
    line = _one_line(capsys, ["extract", str(a_log), "--out", str(out)], "extract")
    assert "--out" in line or "out:" in line
    assert str(out) in line and "a file" in line
    assert f.read_text(encoding="utf-8") == "the user's file\n"


@pytest.mark.parametrize(
    "address", ["notaurl::::", "tcp://", "foo://host:1", "tcp://[bad", "host-without-port"]
)
def test_extract_scheduler_that_is_no_address(a_log, tmp_path, capsys, monkeypatch, address):
    pytest.importorskip("pyarrow")
    _no_cluster(monkeypatch)
    argv = ["extract", str(a_log), "--out", str(tmp_path / "out"), "--scheduler", address]
    line = _one_line(capsys, argv, "extract")
    assert "--scheduler" in line
    assert not (tmp_path / "out").exists()


def test_extract_bad_scheduler_in_a_fresh_process(a_log, tmp_path):
    """No traceback at all, also none a half-made client prints at exit."""
    pytest.importorskip("distributed")
    pytest.importorskip("pyarrow")
    env = dict(os.environ)
    src = str(Path(cli.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")])
    argv = ["extract", str(a_log), "--out", str(tmp_path / "o"), "--scheduler", "notaurl::::"]
    res = subprocess.run(
        [sys.executable, "-m", "hexfeat", *argv],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
        env=env,
    )
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr and "Exception ignored" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexfeat extract: --scheduler"), res.stderr


def _no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    from hexfeat.cli import demo, study

    def simulated(*_: Any, **__: Any) -> Any:
        raise AssertionError("the simulation started before the path was checked")

    monkeypatch.setattr(demo, "_ensure_demo_dataset", simulated)
    monkeypatch.setattr(study, "_dataset", simulated)


@pytest.mark.parametrize("command", ["demo", "study"])
@pytest.mark.parametrize("option", ["--cache", "--out"])
@pytest.mark.parametrize("sub", ["", "sub"])
def test_demo_and_study_refuse_a_file_up_front(tmp_path, capsys, monkeypatch, command, option, sub):
    _no_simulation(monkeypatch)
    monkeypatch.setenv("HEXFEAT_CACHE", str(tmp_path / "cache"))
    f = tmp_path / "taken"
    f.write_bytes(b"the user's file")
    target = f / sub if sub else f
    line = _one_line(capsys, [command, option, str(target)], command)
    assert option in line and str(target) in line and "a file" in line
    assert f.read_bytes() == b"the user's file"
    assert not (tmp_path / "cache").exists()


@pytest.mark.parametrize("command", ["demo", "study"])
def test_demo_and_study_refuse_a_cache_variable_that_is_a_file(
    tmp_path, capsys, monkeypatch, command
):
    _no_simulation(monkeypatch)
    f = tmp_path / "cache-file"
    f.write_bytes(b"x")
    monkeypatch.setenv("HEXFEAT_CACHE", str(f))
    line = _one_line(capsys, [command], command)
    assert "cache folder" in line and str(f) in line


@pytest.mark.parametrize(
    ("setup", "runs"),
    [([], 5), (["--setup", "sim"], 25), (["--setup", "sim", "--sim-runs", "3"], 3)],
)
def test_study_simulates_the_setup_asked(tmp_path, capsys, monkeypatch, setup, runs):
    pytest.importorskip("mujoco")
    from hexfeat.cli import study

    seen: list[tuple[Any, ...]] = []

    def recorded(root: Any, seed: int, sim_runs: int, name: str) -> Any:
        seen.append((seed, sim_runs, name))
        raise SystemExit(0)

    monkeypatch.setattr(study, "_dataset", recorded)
    from hexfeat.cli.app import main

    with pytest.raises(SystemExit):
        main(["study", "--cache", str(tmp_path), "--seed", "8", *setup])
    assert seen == [(8, runs, "sim" if setup else "real")]
    # an unknown setup is a usage error
    assert main(["study", "--setup", "lab"]) == 2
    assert "--setup" in capsys.readouterr().err
