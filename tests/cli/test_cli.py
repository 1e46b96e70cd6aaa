"""Error paths of the ``hexfeat`` command: one line on stderr, the right exit status.

Usage errors (caught by the parser, before any work) exit with 2, failures during the
run with 1, an interrupt with 130; the line is ``hexfeat <command>: <problem>`` and no
traceback is shown. Everything runs in-process through :func:`hexfeat.cli.main`.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hexfeat
from hexfeat import cli
from hexfeat.cli import bench
from hexfeat.evaluation.confusion import merge_labels
from hexfeat.features.servo import FeatureConfig
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import Recording, read_dataset, write_dataset
from hexfeat.models.estimators import TerrainClassifier
from hexfeat.synthetic import terrain_like_logs


def _run(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    status = cli.main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def _one_line(err: str, command: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"hexfeat {command}: "), lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Five synthetic 'terrains' at two locations each (no simulator needed)."""
    logs, labels = terrain_like_logs(n_per_class=2, seconds=15.0, seed=4)
    recs = [
        Recording(t, goal, actual, terrain=lab, location=f"{lab}-{i % 2}", meta={"robot": "syn"})
        for i, ((t, goal, actual), lab) in enumerate(zip(logs, labels, strict=True))
    ]
    out = tmp_path_factory.mktemp("cli") / "ds"
    write_dataset(recs, out)
    return out


SIM = ["simulate", "--locations", "1", "--seconds", "5", "--out", "unused"]


@pytest.mark.parametrize(
    ("argv", "arg"),
    [
        (["bench", "--windows", "0"], "--windows"),
        (["bench", "--windows", "many"], "--windows"),
        (["bench", "--seconds", "0"], "--seconds"),
        (["bench", "--seconds", "2"], "--seconds"),
        (["bench", "--seconds", "nan"], "--seconds"),
        (["bench", "--seconds", "inf"], "--seconds"),
        (["bench", "--seconds", "1e12"], "--seconds"),
        (["bench", "--seed", "-1"], "--seed"),
        ([*SIM[:2], "0", *SIM[3:]], "--locations"),
        ([*SIM[:4], "nan", *SIM[5:]], "--seconds"),
        ([*SIM[:4], "0", *SIM[5:]], "--seconds"),
        ([*SIM, "--runs", "0"], "--runs"),
        ([*SIM, "--workers", "0"], "--workers"),
        ([*SIM, "--seed", "-1"], "--seed"),
        (["simulate", "--locations", "1"], "--seconds"),
        (["evaluate", "ds", "--folds", "0"], "--folds"),
        (["evaluate", "ds", "--folds", "1"], "--folds"),
        (["evaluate", "ds", "-C", "0"], "-C"),
        (["evaluate", "ds", "-C", "nan"], "-C"),
        (["evaluate", "ds", "-C", "-1"], "-C"),
        (["evaluate", "ds", "--merge", "rocks"], "--merge"),
        (["evaluate", "ds", "--merge", "rocks+"], "--merge"),
    ],
)
def test_usage_errors_are_one_line_and_status_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], arg: str
) -> None:
    status, out, err = _run(capsys, argv)
    assert status == 2
    line = _one_line(err, argv[0])
    assert f"argument {arg}" in line or arg in line
    assert out == ""


def test_unknown_command_and_help(capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = _run(capsys, ["frobnicate"])
    assert status == 2 and "Traceback" not in err and "invalid choice" in err
    assert len(err.strip().splitlines()) == 1
    assert _run(capsys, ["evaluate", "--help"])[0] == 0
    status, out, _ = _run(capsys, [])
    assert status == 0 and "bench" in out


@pytest.mark.parametrize("kind", ["missing", "empty", "malformed", "single-class"])
def test_evaluate_bad_dataset_fails_with_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, dataset: Path, kind: str
) -> None:
    ds = tmp_path / "ds"
    if kind == "empty":
        ds.mkdir()
    elif kind == "malformed":
        ds.mkdir()
        (ds / "x.csv").write_text("# hexfeat-recording: 1\nnot a recording\n", encoding="utf-8")
    elif kind == "single-class":
        (ds / "grass").mkdir(parents=True)
        for p in (dataset / "grass").glob("*.csv"):
            (ds / "grass" / p.name).write_text(p.read_text(encoding="utf-8"), encoding="utf-8")
    status, _, err = _run(capsys, ["evaluate", str(ds)])
    assert status == 1
    line = _one_line(err, "evaluate")
    expected = {
        "missing": "does not exist",
        "empty": "holds no *.csv",
        "malformed": "x.csv",
        "single-class": "one class only ('grass')",
    }[kind]
    assert expected in line


def test_evaluate_unknown_merge_names_the_classes(
    capsys: pytest.CaptureFixture[str], dataset: Path
) -> None:
    status, _, err = _run(capsys, ["evaluate", str(dataset), "--merge", "rocks+nothing"])
    assert status == 1
    line = _one_line(err, "evaluate")
    assert "'nothing'" in line and "concrete, free, grass, mulch, rocks" in line


def test_evaluate_too_many_folds_is_one_line(
    capsys: pytest.CaptureFixture[str], dataset: Path, tmp_path: Path
) -> None:
    status, _, err = _run(capsys, ["evaluate", str(dataset), "--folds", "10000"])
    assert status == 1
    assert "needs at least 10000 windows per class" in _one_line(err, "evaluate")


def test_evaluate_without_matplotlib_prints_tables_and_writes_json(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    dataset: Path,
    tmp_path: Path,
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    out = tmp_path / "eval"
    status, stdout, err = _run(
        capsys, ["evaluate", str(dataset), "--out", str(out), "--folds", "2"]
    )
    assert status == 0
    assert "stratified 2-fold" in stdout and "leave-one-location-out" in stdout
    line = _one_line(err, "evaluate")
    assert "warning" in line and 'pip install "hexfeat[plots]"' in line
    for scheme in ("kfold", "lolo"):
        table = json.loads((out / f"confusion_{scheme}.json").read_text(encoding="utf-8"))
        assert table["classes"] == ["concrete", "grass", "mulch", "rocks", "free"]
    assert not list(out.glob("*.png"))


def test_evaluate_failure_after_a_table_keeps_the_table(
    capsys: pytest.CaptureFixture[str], dataset: Path, tmp_path: Path
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("", encoding="utf-8")  # --out is a file: writing the JSON fails
    status, stdout, err = _run(
        capsys, ["evaluate", str(dataset), "--out", str(blocker), "--folds", "2"]
    )
    assert status == 1
    assert "stratified 2-fold" in stdout  # computed before the failure, so printed
    assert str(blocker) in _one_line(err, "evaluate")


@pytest.mark.parametrize("merge", [None, "rocks+mulch"])
def test_evaluate_export_writes_a_model_that_classify_streams(
    capsys: pytest.CaptureFixture[str], dataset: Path, tmp_path: Path, merge: str | None
) -> None:
    model = tmp_path / "model.json"
    argv = ["evaluate", str(dataset), "--out", str(tmp_path / "eval"), "--folds", "2"]
    argv += ["--merge", merge] if merge else []
    status, stdout, err = _run(capsys, [*argv, "--export", str(model)])
    assert status == 0, err
    assert f"saved to {model}" in stdout
    # The file loads and classifies as the same classifier fitted in Python.
    ws = extract_windows(read_dataset(dataset))
    y = merge_labels(ws.y, [merge] if merge else [])
    ref = TerrainClassifier(C=1.0).fit(ws.X, y)
    loaded = hexfeat.load_model(model)
    assert isinstance(loaded, hexfeat.LinearOvoSvm)
    assert [str(c) for c in loaded.classes_] == [str(c) for c in ref.classes_]
    assert loaded.config == FeatureConfig()
    np.testing.assert_array_equal(loaded.predict(ws.X), ref.predict(ws.X))
    np.testing.assert_allclose(
        loaded.decision_function(ws.X), ref.decision_function(ws.X), rtol=1e-12, atol=1e-12
    )
    # ... and hexfeat classify streams a recording through it, no Python code needed.
    log = sorted(dataset.rglob("*.csv"))[0]
    status, stdout, err = _run(capsys, ["classify", str(model), str(log), "--quiet"])
    assert status == 0, err
    assert stdout.strip()


@pytest.mark.parametrize("where", ["dir", "no-parent"])
def test_evaluate_export_to_a_bad_path_is_refused_before_work(
    capsys: pytest.CaptureFixture[str], dataset: Path, tmp_path: Path, where: str
) -> None:
    target = tmp_path if where == "dir" else tmp_path / "missing" / "model.json"
    status, stdout, err = _run(capsys, ["evaluate", str(dataset), "--export", str(target)])
    assert status == 1 and stdout == ""
    assert "--export" in _one_line(err, "evaluate")


@pytest.mark.parametrize("argv", [SIM, ["demo"]])
def test_without_mujoco_a_one_line_hint(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    argv: list[str],
) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    monkeypatch.chdir(tmp_path)
    status, _, err = _run(
        capsys, [*argv, *(["--cache", str(tmp_path)] if argv == ["demo"] else [])]
    )
    assert status == 1
    line = _one_line(err, argv[0])
    assert 'pip install "hexfeat[sim]"' in line
    assert not (tmp_path / "unused").exists()


def test_interrupt_is_status_130(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(bench, "run", interrupted)
    status, _, err = _run(capsys, ["bench"])
    assert status == 130
    assert _one_line(err, "bench") == "hexfeat bench: interrupted"


def test_a_bug_keeps_its_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(args: object) -> int:
        raise RuntimeError("a bug")

    monkeypatch.setattr(bench, "run", broken)
    with pytest.raises(RuntimeError, match="a bug"):
        cli.main(["bench"])


def test_python_dash_m_hexfeat() -> None:
    res = subprocess.run(
        [sys.executable, "-m", "hexfeat", "bench", "--windows", "0"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 2
    assert res.stderr.strip().startswith("hexfeat bench: argument --windows")
    assert "Traceback" not in res.stderr
