"""The ``hexfeat simulate`` / ``evaluate`` / ``demo`` commands on tiny settings."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("mujoco")

from sklearn.metrics import confusion_matrix

import hexfeat
from hexfeat import cli
from hexfeat.cli import demo
from hexfeat.evaluation.confusion import ConfusionTable
from hexfeat.evaluation.cross_validation import cross_validate
from hexfeat.features.windows import extract_windows
from hexfeat.io.recording import read_dataset
from hexfeat.sim.dataset import MAX_REDRAWS, MIN_SPEED_SHARE

if not hasattr(hexfeat, "TerrainClassifier"):
    pytest.skip("hexfeat native module not built", allow_module_level=True)

TERRAINS = ["concrete", "grass", "mulch", "rocks", "free"]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "ds"
    status = cli.main(
        ["simulate", "--locations", "2", "--seconds", "10", "--out", str(out), "--seed", "3"]
    )
    assert status == 0
    return out


def test_simulate_writes_a_dataset(dataset: Path) -> None:
    files = sorted(p.relative_to(dataset).as_posix() for p in dataset.rglob("*.csv"))
    assert files == [f"{t}/{t}-{i:02d}.csv" for t in sorted(TERRAINS) for i in range(2)]
    index = json.loads((dataset / "index.json").read_text(encoding="utf-8"))
    assert index  # the index lists the recordings
    recs = read_dataset(dataset)
    assert sorted({r.terrain for r in recs}) == sorted(TERRAINS)
    for r in recs:
        assert r.duration_s == pytest.approx(10.0, abs=0.2)
        assert r.meta["robot"] == "phantomx-ax-mk2-sim"
        if r.terrain != "free":  # the stall policy: a run covered ground or used its re-draws
            speed = r.meta["distance_m"] / r.duration_s
            if speed < MIN_SPEED_SHARE * 0.25:
                assert r.meta["redraws"] == MAX_REDRAWS
            else:
                assert r.meta.get("redraws", 0) <= MAX_REDRAWS


def test_evaluate_json_matches_sklearn(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "eval"
    status = cli.main(["evaluate", str(dataset), "--out", str(out), "--folds", "3"])
    assert status == 0
    for scheme in ("kfold", "lolo"):
        assert (out / f"confusion_{scheme}.png").stat().st_size > 1000
        table = json.loads((out / f"confusion_{scheme}.json").read_text(encoding="utf-8"))
        assert table["layout"] == "matrix[predicted][actual]"
        assert table["classes"] == TERRAINS  # the paper's order
        # The same predictions again, counted by scikit-learn (rows actual there).
        ws = extract_windows(read_dataset(dataset))
        pred, _ = cross_validate(ws, scheme, k=3)
        ref = confusion_matrix(ws.y, pred, labels=table["classes"]).T
        np.testing.assert_array_equal(np.array(table["matrix"]), ref)
        assert int(np.sum(ref)) == len(ws)
        assert table["accuracy"] == pytest.approx(float(np.mean(pred == ws.y)))

    merged = tmp_path / "merged"
    status = cli.main(
        ["evaluate", str(dataset), "--out", str(merged), "--folds", "3", "--merge", "rocks+mulch"]
    )
    assert status == 0
    table = json.loads((merged / "confusion_lolo_merged.json").read_text(encoding="utf-8"))
    assert table["classes"] == ["concrete", "grass", "rocks+mulch", "free"]


def test_demo_tiny(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(demo, "DEMO_LOCATIONS", 2)
    monkeypatch.setattr(demo, "DEMO_RUNS", 1)
    monkeypatch.setattr(demo, "DEMO_SECONDS", 14.0)
    monkeypatch.setattr(demo, "DEMO_PATCH_M", 1.2)
    cache, out = tmp_path / "cache", tmp_path / "out"
    assert cli.main(["demo", "--cache", str(cache), "--out", str(out)]) == 0
    text = capsys.readouterr()
    first = text.out.splitlines()[0]
    assert first.startswith("hexfeat demo: simulating 10 runs into the cache "), first
    assert str(cache / demo.DEMO_VERSION / "dataset") in first and str(out) in first
    assert "mujoco " in first and "scikit-learn " in first
    assert "stratified 10-fold" in text.out and "leave-one-location-out" in text.out
    assert "demo finished" in text.out
    # Off a terminal (as under pytest), one line per stage on stderr.
    stages = [ln.split("] ", 1)[1] for ln in text.err.splitlines() if ln.startswith("[")]
    assert stages[0] == "simulating 10 runs of 14 s", stages
    assert "drawing the figures" in stages and len(stages) >= 6
    # The model that walked the course, for hexfeat classify.
    model = hexfeat.load_model(out / "model.json")
    assert sorted(str(c) for c in model.classes_) == sorted(TERRAINS)
    (stdout := tmp_path / "stdout.txt").write_text(text.out, encoding="utf-8")
    for name in (
        "fig3_goal_actual.png",
        "fig4_gait_phase.png",
        "fig6_course_timeline.png",
        "confusion_kfold.png",
        "confusion_lolo.png",
        "confusion_kfold_merged.png",
        "confusion_lolo_merged.png",
    ):
        assert (out / name).stat().st_size > 1000, name
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert set(summary) >= {"kfold", "lolo", "kfold_merged", "lolo_merged", "course"}
    course = summary["course"]
    assert len(course["predicted"]) == len(course["actual"]) > 0
    # figures.json: each docs/ figure's SHA-256 and the digest of the printed results,
    # computed as the CI check computes it from the printed output.
    manifest = json.loads((out / "figures.json").read_text(encoding="utf-8"))
    assert sorted(manifest["figures"]) == sorted(demo.DOC_FIGURES)
    for name, sha in manifest["figures"].items():
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == sha
    check = _check_script()
    if check is not None:
        found = check.results(stdout.read_text(encoding="utf-8"))
        assert len(found["tables"]) == 4 and len(found["summary"]) == 6
        assert found["course"] == [ln for ln in text.out.splitlines() if ln.startswith("course:")]
        assert check.digest(found) == manifest["results_sha256"]
        assert check.results(check.render(found)) == found
    # A second run uses the cached dataset.
    assert cli.main(["demo", "--cache", str(cache), "--out", str(out)]) == 0
    again = capsys.readouterr()
    assert "using the cached demo dataset" in again.err
    assert again.out.startswith("hexfeat demo: reusing the dataset cached in ")


def _check_script() -> Any:
    """``.ci/check_demo_tables.py`` of the repository, or ``None`` when the tests run
    from a copy outside it (against an installed wheel)."""
    repo = os.environ.get("HEXFEAT_REPO") or Path(__file__).resolve().parents[1]
    path = Path(repo) / ".ci" / "check_demo_tables.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("check_demo_tables", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_summary_table_layout() -> None:
    def table(classes: list[str], diag: list[int]) -> ConfusionTable:
        m = np.diag(diag).astype(np.int64)
        m[0, 1] = 1  # one grass window predicted as concrete
        return ConfusionTable(classes, m)

    plain = table(TERRAINS, [10, 9, 8, 7, 6])
    merged = table(["concrete", "grass", "rocks+mulch", "free"], [10, 9, 15, 6])
    tables = {"kfold": plain, "lolo": plain, "kfold_merged": merged, "lolo_merged": merged}
    lines = demo.summary_table(tables)
    assert lines[0] == (
        f"| seed {demo.DEMO_SEED} (the demo's) | concrete | grass | mulch | rocks | free "
        "| accuracy |"
    )
    assert lines[1] == "|---|---|---|---|---|---|---|"
    assert lines[2] == (
        "| stratified 10-fold (paper Table 1) | 90.9 / 100 | 100 / 90.0 | 100 / 100 "
        "| 100 / 100 | 100 / 100 | 97.6 % |"
    )
    assert lines[4] == (
        "| 10-fold, rocks+mulch merged (Table 3) | 90.9 / 100 | 100 / 90.0 "
        "| 100 / 100 (merged) | | 100 / 100 | 97.6 % |"
    )
    assert len(lines) == 6
