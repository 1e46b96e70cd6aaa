"""The BorealTC reader and evaluation on the ten-run fixture, and the CLI command."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from hexfeat.cli import main
from hexfeat.errors import DatasetError, RowError
from hexfeat.evaluation.borealtc import (
    MODELS,
    BorealWindows,
    borealtc_windows,
    evaluate_borealtc,
    read_borealtc,
)

MINI = Path(__file__).resolve().parents[1] / "data" / "borealtc-mini"
TERRAINS = ["ASPHALT", "FLOORING", "ICE", "SANDY_LOAM", "SNOW"]


def _windows_by_hand(imu: Path, pro: Path) -> int:
    """1.7-s windows (170 samples at 100 Hz), hop 170, in the span both files cover."""
    a = np.loadtxt(imu, delimiter=",", skiprows=1)[:, 0]
    b = np.loadtxt(pro, delimiter=",", skiprows=1)[:, 0]
    n_grid = math.floor((min(a[-1], b[-1]) - max(a[0], b[0])) * 100 + 1e-9) + 1
    return (n_grid - 170) // 170 + 1 if n_grid >= 170 else 0


@pytest.fixture(scope="session")
def mini_windows() -> BorealWindows:
    return borealtc_windows(read_borealtc(MINI))


def test_reader_finds_ten_runs_with_ten_channels() -> None:
    runs = read_borealtc(MINI)
    assert [r.group for r in runs][:3] == ["ASPHALT/02", "ASPHALT/06", "FLOORING/01"]
    assert len(runs) == 10 and sorted({r.terrain for r in runs}) == TERRAINS
    rec = runs[0].recording
    assert rec.channels == [
        *(f"imu.{c}" for c in ("wx", "wy", "wz", "ax", "ay", "az")),
        *(f"pro.{c}" for c in ("curL", "curR", "velL", "velR")),
    ]
    rates = [s.median_rate_hz for s in rec.sensors]
    assert rates == [pytest.approx(100.0, rel=1e-6), pytest.approx(6.5, rel=1e-6)]


def test_windows_have_the_right_counts_and_layout(mini_windows: BorealWindows) -> None:
    ws = mini_windows
    want = {
        f"{t}/{p.stem[4:]}": _windows_by_hand(p, p.with_name("pro" + p.name[3:]))
        for t in TERRAINS
        for p in sorted((MINI / t).glob("imu_*.csv"))
    }
    groups, counts = np.unique(ws.groups, return_counts=True)
    assert dict(zip(groups.tolist(), counts.tolist(), strict=True)) == want
    assert ws.X.shape == (sum(want.values()), 190)
    assert ws.names[0] == "imu.wx.min" and ws.names[-1] == "pro.velR.peak3_amp"
    assert np.isfinite(ws.X).all()
    assert ws.n_dropped == 0
    assert ws.feature_us_per_window > 0


def test_evaluation_end_to_end(mini_windows: BorealWindows) -> None:
    res = evaluate_borealtc(mini_windows)
    assert list(res) == list(MODELS)
    n = len(mini_windows.y)
    for tables in res.values():
        assert set(tables) == {"kfold", "by_run"}
        for t in tables.values():
            assert 0.0 <= t.accuracy <= 1.0
            assert int(t.matrix.sum()) == n
            assert t.classes == TERRAINS
            # each actual terrain's column holds that terrain's windows
            np.testing.assert_array_equal(
                t.matrix.sum(axis=0), [int((mini_windows.y == c).sum()) for c in TERRAINS]
            )


def test_evaluation_refuses_bad_arguments(mini_windows: BorealWindows) -> None:
    with pytest.raises(ValueError, match="unknown model 'cnn'"):
        evaluate_borealtc(mini_windows, models=["cnn"])
    with pytest.raises(ValueError, match="at least 30 windows per terrain"):
        evaluate_borealtc(mini_windows, models=["gnb"], k=30)


def test_reader_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="not a folder"):
        read_borealtc(tmp_path / "missing")
    with pytest.raises(DatasetError, match="no run"):
        read_borealtc(tmp_path)
    (tmp_path / "ICE").mkdir()
    shutil.copy(MINI / "ICE" / "imu_04.csv", tmp_path / "ICE" / "imu_04.csv")
    with pytest.raises(DatasetError, match=r"imu_04\.csv: run 04 has no pro_04\.csv"):
        read_borealtc(tmp_path)
    (tmp_path / "ICE" / "pro_04.csv").write_text("time,curL\n0.0,1.0\n0.15,oops\n")
    with pytest.raises(RowError, match=r"pro_04\.csv: line 3"):
        read_borealtc(tmp_path)


def test_cli_prints_accuracies_and_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate-borealtc", str(MINI), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # the default features are the shipped model's, transfer: 190 period + the IMU block
    assert d["runs"] == 10 and d["n_features"] == 304 and d["window_s"] == 1.7
    assert d["shipped_model"] == "gnb"
    for m in MODELS:
        assert 0.0 <= d["models"][m]["kfold_accuracy"] <= 1.0
        assert 0.0 <= d["models"][m]["by_run_accuracy"] <= 1.0
    assert d["feature_us_per_window"] > 0 and d["predict_us_per_window"] > 0
    assert main(["evaluate-borealtc", str(MINI)]) == 0
    out = capsys.readouterr().out
    assert "leave-one-run-out" in out and "µs per window" in out and "by run" in out
    assert "GaussianNaiveBayes" in out


def test_cli_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate-borealtc", str(tmp_path / "nope")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("hexfeat evaluate-borealtc:") and "\n" not in err
    assert main(["evaluate-borealtc"]) == 2
    assert main(["evaluate-borealtc", str(MINI), "--bogus"]) == 2
