"""The README's quick start runs as written, from files on disk.

Every ```python block of README.md runs, in order and in one namespace, in a temporary
folder holding what the blocks read: ``tests/data/borealtc-mini`` (the real runs that
ship with the repository) and ``walks/``, a folder of servo recording CSVs in the layout
``hexfeat simulate`` writes (here from hexfeat's synthetic servo signals, so the test
needs no MuJoCo).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

import hexfeat
from hexfeat.io.recording import Recording, write_dataset
from hexfeat.synthetic import terrain_like_logs

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BOREALTC_MINI = Path(__file__).resolve().parent / "data" / "borealtc-mini"


def _blocks() -> list[str]:
    text = README.read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def _walks(folder: Path) -> None:
    logs, labels = terrain_like_logs(n_per_class=2, seconds=30.0, seed=3)
    recs = []
    count: dict[str, int] = {}
    for (t, goal, actual), label in zip(logs, labels, strict=True):
        k = count.get(label, 0)
        count[label] = k + 1
        recs.append(Recording(t, goal, actual, terrain=label, location=f"{label}-{k:02d}"))
    write_dataset(recs, folder)


@pytest.mark.skipif(not README.exists(), reason="README.md is not beside the tests")
def test_the_quick_start_runs_from_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocks = _blocks()
    assert len(blocks) >= 3, "the README's quick start has lost its python blocks"
    (tmp_path / "tests" / "data").mkdir(parents=True)
    os.symlink(BOREALTC_MINI, tmp_path / "tests" / "data" / "borealtc-mini")
    _walks(tmp_path / "walks")
    assert (tmp_path / "walks" / "grass" / "grass-00.csv").exists()
    cwd = Path.cwd()
    os.chdir(tmp_path)
    try:
        ns: dict[str, object] = {}
        for code in blocks:
            exec(compile(code, str(README), "exec"), ns)
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    # the BorealTC model predicts a terrain of the folder for its training windows
    assert re.search(r"ASPHALT|FLOORING|ICE|SANDY_LOAM|SNOW", out)
    # the saved models load and are the ones the blocks trained
    model = hexfeat.load_model(tmp_path / "borealtc.json")
    w = ns["w"]
    np.testing.assert_array_equal(model.predict(w.X), ns["nb"].predict(w.X))  # type: ignore[attr-defined]
    np.testing.assert_allclose(  # type: ignore[attr-defined]
        model.predict_proba(w.X), ns["nb"].predict_proba(w.X), rtol=0, atol=1e-12
    )
    assert model.novelty_threshold is not None
    servo = hexfeat.load_model(tmp_path / "terrain.json")
    assert servo.config.n_features == 660
    # the stream printed one line per window of the recording, as the offline path
    printed = len(re.findall(r"^\s*-?\d+\.\d s  ", out, flags=re.M))
    assert printed + len(ns["last"]) == len(ns["X"])  # type: ignore[arg-type]
