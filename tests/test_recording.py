"""Recording files: round trip and clear errors for bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hexfeat.errors import InputError
from hexfeat.recording import (
    ColumnError,
    DatasetError,
    MetadataError,
    Recording,
    RowError,
    read_dataset,
    read_recording,
    write_dataset,
    write_recording,
)

SERVOS = ["FL_coxa", "FL_femur", "FL_tibia", "FR_coxa", "FR_femur", "FR_tibia"]


def _recording(
    n: int = 50, per_servo_t: bool = True, seed: int = 0, location: str = "grass-01"
) -> Recording:
    rng = np.random.default_rng(seed)
    base = np.arange(n) * 0.05 + rng.uniform(-0.002, 0.002, n)
    t = base[:, None] + np.arange(6) * 0.0007 if per_servo_t else base
    goal = rng.integers(0, 1024, (n, 6)).astype(np.float64)
    actual = np.clip(goal + rng.integers(-20, 21, (n, 6)), 0, 1023).astype(np.float64)
    meta = {
        "robot": "phantomx-ax-mk2-sim",
        "servos": SERVOS,
        "units": {"t": "s", "goal": "ax12_tick", "actual": "ax12_tick"},
        "seed": seed,
        "location_params": {"friction": 0.8, "solref": [0.05, 0.5]},
    }
    return Recording(t=t, goal=goal, actual=actual, terrain="grass", location=location, meta=meta)


@pytest.mark.parametrize("per_servo_t", [True, False])
def test_round_trip(tmp_path: Path, per_servo_t: bool) -> None:
    rec = _recording(per_servo_t=per_servo_t)
    p = write_recording(rec, tmp_path / "r.csv")
    back = read_recording(p)
    assert back.terrain == "grass" and back.location == "grass-01"
    assert back.t.shape == rec.t.shape
    np.testing.assert_allclose(back.t, rec.t, rtol=0, atol=5e-7)
    np.testing.assert_array_equal(back.goal, rec.goal)
    np.testing.assert_array_equal(back.actual, rec.actual)
    assert back.meta["robot"] == "phantomx-ax-mk2-sim"
    assert back.meta["servos"] == SERVOS
    assert back.meta["seed"] == 0
    assert back.meta["location_params"] == {"friction": 0.8, "solref": [0.05, 0.5]}
    assert back.servos == SERVOS


def test_dataset_round_trip(tmp_path: Path) -> None:
    recs = [_recording(seed=i, location=f"grass-0{i // 2}") for i in range(4)]
    paths = write_dataset(recs, tmp_path / "ds")
    assert len(set(paths)) == 4
    assert (tmp_path / "ds" / "index.json").is_file()
    back = read_dataset(tmp_path / "ds")
    assert sorted(r.meta["seed"] for r in back) == [0, 1, 2, 3]
    assert sorted(r.location for r in back) == ["grass-00", "grass-00", "grass-01", "grass-01"]


def _write_bad(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.csv"
    p.write_text(text, encoding="utf-8")
    return p


def _good_text(tmp_path: Path) -> list[str]:
    p = write_recording(_recording(n=5), tmp_path / "good.csv")
    return p.read_text(encoding="utf-8").splitlines()


def test_missing_metadata(tmp_path: Path) -> None:
    lines = [ln for ln in _good_text(tmp_path) if not ln.startswith("# location:")]
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(MetadataError, match=r"bad\.csv.*missing metadata 'location'"):
        read_recording(p)


def test_not_a_recording(tmp_path: Path) -> None:
    p = _write_bad(tmp_path, "a,b,c\n1,2,3\n")
    with pytest.raises(MetadataError, match="not a hexfeat recording"):
        read_recording(p)


def test_bad_json_metadata(tmp_path: Path) -> None:
    lines = _good_text(tmp_path)
    i = next(k for k, ln in enumerate(lines) if ln.startswith("# terrain:"))
    lines[i] = "# terrain: grass"
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(MetadataError, match=rf"bad\.csv:{i + 1}: .*'terrain'.*not valid JSON"):
        read_recording(p)


def test_missing_column(tmp_path: Path) -> None:
    lines = _good_text(tmp_path)
    i = next(k for k, ln in enumerate(lines) if not ln.startswith("#"))
    lines[i] = lines[i].replace(",actual_FR_tibia", "")
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(ColumnError, match=rf"bad\.csv:{i + 1}: .*missing actual_FR_tibia"):
        read_recording(p)


def test_truncated_row(tmp_path: Path) -> None:
    lines = _good_text(tmp_path)
    lines[-1] = ",".join(lines[-1].split(",")[:7])
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(
        RowError, match=rf"bad\.csv:{len(lines)}: row truncated: 7 values, expected 18"
    ):
        read_recording(p)


@pytest.mark.parametrize("value", ["abc", "nan", "inf", ""])
def test_non_numeric(tmp_path: Path, value: str) -> None:
    lines = _good_text(tmp_path)
    cells = lines[-2].split(",")
    cells[4] = value
    lines[-2] = ",".join(cells)
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(RowError, match=rf"bad\.csv:{len(lines) - 1}: column 'goal_FL_femur'"):
        read_recording(p)


def test_no_rows(tmp_path: Path) -> None:
    lines = [ln for ln in _good_text(tmp_path) if ln.startswith("#") or ln.startswith("t_")]
    p = _write_bad(tmp_path, "\n".join(lines))
    with pytest.raises(RowError, match="no data rows"):
        read_recording(p)


def test_errors_are_input_errors(tmp_path: Path) -> None:
    for cls in (MetadataError, ColumnError, RowError, DatasetError):
        assert issubclass(cls, InputError) and issubclass(cls, ValueError)
    with pytest.raises(DatasetError, match="does not exist"):
        read_dataset(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="holds no"):
        read_dataset(tmp_path / "empty")


def test_recording_shape_checks() -> None:
    with pytest.raises(InputError):
        Recording(
            t=np.zeros(3), goal=np.zeros((4, 6)), actual=np.zeros((4, 6)), terrain="x", location="y"
        )
    with pytest.raises(InputError):
        Recording(
            t=np.zeros(4), goal=np.zeros((4, 6)), actual=np.zeros((4, 5)), terrain="x", location="y"
        )
