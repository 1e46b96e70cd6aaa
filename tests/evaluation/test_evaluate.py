"""Evaluation: confusion tables and cross-validation against scikit-learn's own."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import confusion_matrix, precision_score, recall_score
from sklearn.model_selection import LeaveOneGroupOut, StratifiedKFold, cross_val_predict
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from hexfeat.errors import InputError
from hexfeat.evaluation.confusion import (
    ConfusionTable,
    class_order,
    confusion_table,
    merge_labels,
    save_tables,
)
from hexfeat.evaluation.cross_validation import check_labels, cross_validate
from hexfeat.features.windows import WindowSet

CLASSES = ["concrete", "grass", "mulch", "rocks", "free"]


def _labels(seed: int = 0, n: int = 300) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = rng.choice(CLASSES, n)
    pred = np.where(rng.random(n) < 0.7, y, rng.choice(CLASSES, n))
    return y, pred


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_confusion_table_matches_sklearn(seed: int) -> None:
    y, pred = _labels(seed)
    table = confusion_table(y, pred, classes=CLASSES)
    # The paper's layout is sklearn's transposed: rows predicted, columns actual.
    np.testing.assert_array_equal(table.matrix, confusion_matrix(y, pred, labels=CLASSES).T)
    np.testing.assert_allclose(
        table.precision, precision_score(y, pred, labels=CLASSES, average=None, zero_division=0)
    )
    np.testing.assert_allclose(
        table.recall, recall_score(y, pred, labels=CLASSES, average=None, zero_division=0)
    )
    assert table.accuracy == pytest.approx(float(np.mean(y == pred)))


def test_empty_class_margins_are_zero() -> None:
    y = np.array(["grass", "grass", "rocks"])
    pred = np.array(["grass", "rocks", "rocks"])
    table = confusion_table(y, pred, classes=["grass", "rocks", "free"])
    np.testing.assert_allclose(
        table.precision,
        precision_score(y, pred, labels=["grass", "rocks", "free"], average=None, zero_division=0),
    )
    assert table.recall[2] == 0.0 and table.precision[2] == 0.0


def test_text_and_json_layout(tmp_path: Path) -> None:
    y, pred = _labels(3)
    table = confusion_table(y, pred, title="test")
    assert table.classes == CLASSES  # the paper's order
    text = table.to_text()
    lines = text.splitlines()
    assert lines[0] == "test" and "actual" in lines[1]
    assert lines[2].split()[0] == "predicted" and lines[2].split()[1:6] == CLASSES
    assert lines[2].endswith("precision")
    row = lines[3].split()
    assert row[0] == "concrete" and [int(v) for v in row[1:6]] == table.matrix[0].tolist()
    assert float(row[6]) == pytest.approx(100 * table.precision[0], abs=0.05)
    assert lines[-2].startswith("recall")
    d = json.loads(json.dumps(table.to_json()))
    back = ConfusionTable.from_json(d)
    np.testing.assert_array_equal(back.matrix, table.matrix)
    assert d["layout"] == "matrix[predicted][actual]"
    written = save_tables({"kfold": table}, tmp_path, suffix="_merged")
    assert written == [tmp_path / "confusion_kfold_merged.json"]
    saved = ConfusionTable.from_json(json.loads(written[0].read_text(encoding="utf-8")))
    assert saved.classes == table.classes and saved.title == table.title
    np.testing.assert_array_equal(saved.matrix, confusion_matrix(y, pred, labels=CLASSES).T)


def test_confusion_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from hexfeat.evaluation.plots import plot_confusions

    y, pred = _labels(4)
    written = plot_confusions({"lolo": confusion_table(y, pred)}, tmp_path)
    assert written == [tmp_path / "confusion_lolo.png"]
    assert written[0].stat().st_size > 1000


def test_merge_labels() -> None:
    y = np.array(["rocks", "mulch", "grass", "rocks"])
    np.testing.assert_array_equal(
        merge_labels(y, ["rocks+mulch"]), ["rocks+mulch", "rocks+mulch", "grass", "rocks+mulch"]
    )
    np.testing.assert_array_equal(merge_labels(y, []), y)
    with pytest.raises(InputError):
        merge_labels(y, ["rocks"])
    with pytest.raises(InputError):
        merge_labels(y, ["rocks+mulch", "mulch+grass"])
    with pytest.raises(InputError, match=r"unknown class 'nothing' \(known: grass, mulch, rocks\)"):
        merge_labels(y, ["rocks+nothing"])
    assert class_order(["rocks+mulch", "free", "grass", "concrete"]) == [
        "concrete",
        "grass",
        "rocks+mulch",
        "free",
    ]


def _windows(seed: int = 0, dim: int = 8) -> WindowSet:
    rng = np.random.default_rng(seed)
    X, y, g = [], [], []
    for ci, c in enumerate(CLASSES[:4]):
        for loc in range(3):
            centre = rng.normal(0, 1, dim) + 1.5 * ci + rng.normal(0, 0.7, dim)
            X.append(centre + rng.normal(0, 1.0, (25, dim)))
            y += [c] * 25
            g += [f"{c}-{loc:02d}"] * 25
    n = len(y)
    return WindowSet(
        X=np.vstack(X),
        y=np.array(y),
        groups=np.array(g),
        recording=np.zeros(n, dtype=np.int64),
        start_s=np.zeros(n),
    )


def test_cross_validate_matches_sklearn() -> None:
    ws = _windows()
    est = make_pipeline(StandardScaler(), SVC(kernel="linear", C=1.0))
    pred, table = cross_validate(ws, "kfold", k=10, seed=4, estimator=est)
    ref = cross_val_predict(est, ws.X, ws.y, cv=StratifiedKFold(10, shuffle=True, random_state=4))
    np.testing.assert_array_equal(pred, ref)
    np.testing.assert_array_equal(table.matrix, confusion_matrix(ws.y, ref, labels=table.classes).T)

    pred_l, table_l = cross_validate(ws, "lolo", estimator=est)
    ref_l = cross_val_predict(est, ws.X, ws.y, cv=LeaveOneGroupOut(), groups=ws.groups)
    np.testing.assert_array_equal(pred_l, ref_l)
    np.testing.assert_allclose(
        table_l.recall,
        recall_score(ws.y, ref_l, labels=table_l.classes, average=None, zero_division=0),
    )

    _, table_m = cross_validate(ws, "lolo", merges=["rocks+mulch"], estimator=est)
    assert table_m.classes == ["concrete", "grass", "rocks+mulch"]
    assert "merged" in table_m.title
    with pytest.raises(InputError):
        cross_validate(ws, "bogus", estimator=est)


@pytest.mark.parametrize(
    ("kwargs", "arg"),
    [({"k": 0}, "k"), ({"k": 1}, "k"), ({"k": 2.5}, "k"), ({"C": 0.0}, "C"), ({"C": np.nan}, "C")],
)
def test_cross_validate_rejects_bad_arguments(kwargs: dict[str, float], arg: str) -> None:
    with pytest.raises(InputError, match=rf"^{arg}: "):
        cross_validate(_windows(), "kfold", **kwargs)  # type: ignore[arg-type]


def test_single_class_is_an_error() -> None:
    ws = _windows()
    one = WindowSet(ws.X, np.full(len(ws), "grass"), ws.groups, ws.recording, ws.start_s)
    with pytest.raises(InputError, match="one class only"):
        cross_validate(one, "lolo")
    with pytest.raises(InputError, match="one class only"):
        check_labels(["rocks", "mulch"], ["rocks+mulch"])
    np.testing.assert_array_equal(check_labels(["rocks", "grass"]), ["rocks", "grass"])


def test_with_terrain_classifier() -> None:
    hexfeat = pytest.importorskip("hexfeat")
    if not hasattr(hexfeat, "TerrainClassifier"):
        pytest.skip("hexfeat native module not built")
    ws = _windows(1, dim=660)
    pred, _ = cross_validate(ws, "kfold", k=5, estimator=hexfeat.TerrainClassifier(C=1.0))
    ref = cross_val_predict(
        make_pipeline(StandardScaler(), SVC(kernel="linear", C=1.0)),
        ws.X,
        ws.y,
        cv=StratifiedKFold(5, shuffle=True, random_state=0),
    )
    np.testing.assert_array_equal(pred, ref)


def test_windows_dataset_stacks_recording_features() -> None:
    from hexfeat.features.servo import recording_features
    from hexfeat.features.windows import extract_windows, windows_dataset
    from hexfeat.synthetic import terrain_like_logs

    logs, labels = terrain_like_logs(n_per_class=1, seconds=12.0, seed=2)
    X, y, g = windows_dataset(logs, labels, show_progress=False)
    parts = [recording_features(*log) for log in logs]
    np.testing.assert_array_equal(X, np.vstack([p[0] for p in parts]))
    counts = [len(p[1]) for p in parts]
    np.testing.assert_array_equal(y, np.repeat(labels, counts))
    np.testing.assert_array_equal(g, np.repeat(np.arange(len(logs)), counts))  # default groups
    ws = extract_windows(logs, labels, groups=[f"site{i}" for i in range(len(logs))])
    np.testing.assert_array_equal(ws.X, X)
    np.testing.assert_array_equal(ws.recording, np.repeat(np.arange(len(logs)), counts))
    np.testing.assert_array_equal(ws.start_s, np.concatenate([p[1] for p in parts]))
    assert ws.groups[0] == "site0"


def test_windows_errors_name_the_recording() -> None:
    from hexfeat.errors import TimestampError, WindowError
    from hexfeat.features.servo import FeatureConfig
    from hexfeat.features.windows import windows_dataset
    from hexfeat.synthetic import servo_log

    t, goal, actual = servo_log(10.0, seed=1)
    with pytest.raises(InputError, match="no recording"):
        windows_dataset([], [])
    with pytest.raises(InputError, match="labels: 1 labels for 2 recordings"):
        windows_dataset([(t, goal, actual)] * 2, ["grass"])
    with pytest.raises(InputError, match="labels: expected a sequence"):
        windows_dataset([(t, goal, actual)], FeatureConfig())  # type: ignore[arg-type]
    with pytest.raises(InputError, match="groups: 2 groups for 1 recordings"):
        windows_dataset([(t, goal, actual)], ["a"], ["x", "y"])
    with pytest.raises(InputError, match=r"recordings\[0\].*no \.terrain"):
        windows_dataset([(t, goal, actual)])
    bad_t = t.copy()
    bad_t[5] = bad_t[4]
    with pytest.raises(TimestampError, match=r"^recordings\[1\]: "):
        windows_dataset([(t, goal, actual), (bad_t, goal, actual)], ["a", "b"])
    short = (t[:30], goal[:30], actual[:30])  # 1.5 s: shorter than one window
    with pytest.raises(WindowError, match="recordings"):
        windows_dataset([short], ["a"])
