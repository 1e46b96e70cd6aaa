"""The grouped evaluation of a set of windows: nested leave-one-run-out, train on one
folder and test on another, calibration and unknown terrain.

Each function takes :class:`~hexfeat.evaluation.borealtc.BorealWindows` (any windows
with terrain ``y`` and run ``groups``, in time order within a run) and returns plain,
JSON-ready dicts: accuracy and macro-F1 of each family's predictions, and for the
families with probabilities the fused figures (Bayes filter) and the expected
calibration error (docs/math.md §6-§8).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError
from hexfeat.evaluation.borealtc import BorealWindows
from hexfeat.evaluation.calibration import Reliability, expected_calibration_error, reliability
from hexfeat.evaluation.confusion import confusion_table
from hexfeat.evaluation.folds import cv_splits
from hexfeat.evaluation.fusion import bayes_filter
from hexfeat.evaluation.grouped import (
    FAMILIES,
    FUSION_GRID,
    RUST_PREDICTOR,
    TEMPERATURES,
    NestedResult,
    _inner,
    _log_loss,
    nested_by_run,
    temper,
)
from hexfeat.evaluation.novelty import leave_one_terrain_out

__all__ = [
    "DEFAULT_FAMILIES",
    "nested_report",
    "run_order",
    "train_test_report",
    "unknown_report",
]

#: The families of the grouped evaluation by default (logistic regression is slower:
#: ask for it by name).
DEFAULT_FAMILIES: tuple[str, ...] = ("gnb", "svm_rbf", "svm_linear")


def run_order(groups: Any) -> npt.NDArray[np.float64]:
    """The index of each window within its run (the windows of a run in time order)."""
    g = np.asarray(groups)
    out = np.empty(g.size)
    for run in dict.fromkeys(g.tolist()):
        idx = np.flatnonzero(g == run)
        out[idx] = np.arange(idx.size)
    return out


def _scores(y: Any, pred: Any, title: str) -> dict[str, Any]:
    t = confusion_table(np.asarray(y), np.asarray(pred), title=title)
    return {"accuracy": t.accuracy, "macro_f1": t.macro_f1, "table": t.to_json()}


def _check(families: Sequence[str]) -> list[str]:
    fams = list(families)
    for f in fams:
        if f not in FAMILIES:
            raise InputError(f"models: unknown model family {f!r} (known: {', '.join(FAMILIES)})")
    return fams


def nested_report(
    ws: BorealWindows, families: Sequence[str] = DEFAULT_FAMILIES, calibrate: bool = False
) -> tuple[dict[str, Any], dict[str, NestedResult]]:
    """Nested leave-one-run-out of each family (:func:`nested_by_run`): the report
    ``{family: {"by_run": ..., "by_run_fused": ..., "ece": {...}, "chosen": ...}}``
    and the raw results."""
    fams = _check(families)
    order = run_order(ws.groups)
    report: dict[str, Any] = {}
    raw: dict[str, NestedResult] = {}
    for f in fams:
        r = nested_by_run(ws.X, ws.y, ws.groups, order, f, calibrate=calibrate)
        raw[f] = r
        entry: dict[str, Any] = {
            "rust_predictor": RUST_PREDICTOR[f],
            "by_run": _scores(ws.y, r.pred, f"{f}: nested leave-one-run-out"),
            "chosen": r.chosen,
        }
        if r.proba is not None and r.pred_fused is not None:
            entry["by_run_fused"] = _scores(
                ws.y, r.pred_fused, f"{f}: nested leave-one-run-out, Bayes filter"
            )
            ece = {
                "raw": expected_calibration_error(r.proba, ws.y, r.classes),
                "temperature": expected_calibration_error(r.proba_tempered, ws.y, r.classes),
                "fused": expected_calibration_error(r.proba_fused, ws.y, r.classes),
            }
            if r.proba_calibrated is not None:
                ece["sigmoid_grouped"] = expected_calibration_error(
                    r.proba_calibrated, ws.y, r.classes
                )
            entry["ece"] = ece
        report[f] = entry
    return report, raw


def train_test_report(
    train: BorealWindows, test: BorealWindows, families: Sequence[str] = DEFAULT_FAMILIES
) -> dict[str, Any]:
    """Each family trained on every window of ``train`` (hyper-parameters, temperature
    and filter chosen by grouped k-fold over ``train``'s runs) and tested on ``test``:
    ``{family: {"test": ..., "test_fused": ..., "ece": ...}}``."""
    fams = _check(families)
    if train.names != test.names:
        raise InputError("test: its features differ from the training folder's")
    order_tr, order_te = run_order(train.groups), run_order(test.groups)
    classes = np.unique(train.y)
    k = min(5, len(np.unique(train.groups)))
    if k < 2:
        raise InputError("train: choosing settings by grouped CV needs two or more runs")
    splits = cv_splits(train.y, scheme="group", groups=train.groups, k=k)
    out: dict[str, Any] = {}
    for f in fams:
        fam = FAMILIES[f]
        inner = [_inner(fam, p, train.X, train.y, splits, classes) for p in fam.grid]
        j = int(np.argmax([np.mean(p == train.y) for p, _ in inner]))
        est = fam.make(fam.grid[j], train.X.shape[1]).fit(train.X, train.y)
        entry: dict[str, Any] = {
            "rust_predictor": RUST_PREDICTOR[f],
            "params": fam.grid[j],
            "test": _scores(
                test.y, est.predict(test.X), f"{f}: trained on one folder, tested on another"
            ),
        }
        pin = inner[j][1]
        if pin is not None:
            pt = np.zeros((len(test.y), len(classes)))
            pt[:, np.searchsorted(classes, est.classes_)] = est.predict_proba(test.X)
            yi = np.searchsorted(classes, train.y)
            temp = min(TEMPERATURES, key=lambda T: _log_loss(temper(pin, T), yi))

            fused_acc = {
                c: float(
                    np.mean(
                        classes[bayes_filter(pin, train.groups, order_tr, *c).argmax(axis=1)]
                        == train.y
                    )
                )
                for c in FUSION_GRID
            }
            s, T = max(FUSION_GRID, key=lambda c: fused_acc[c])
            fused = bayes_filter(pt, test.groups, order_te, s, T)
            entry["test_fused"] = _scores(
                test.y,
                classes[fused.argmax(axis=1)],
                f"{f}: tested on another folder, Bayes filter",
            )
            entry["fusion"] = {"switch_prob": s, "temperature": T}
            entry["ece"] = {
                "raw": expected_calibration_error(pt, test.y, classes),
                "temperature": expected_calibration_error(temper(pt, temp), test.y, classes),
                "fused": expected_calibration_error(fused, test.y, classes),
            }
        out[f] = entry
    return out


def unknown_report(ws: BorealWindows, method: str = "loglik") -> dict[str, Any]:
    """Leave-one-terrain-out of the novelty score (:func:`leave_one_terrain_out`)."""
    r = leave_one_terrain_out(ws.X, ws.y, ws.groups, method=method)
    return {
        "method": method,
        "auroc": r.auroc,
        "known_lost": r.lost,
        "mean_auroc": r.mean_auroc,
        "mean_known_lost": r.mean_lost,
    }


def fused_reliability(r: NestedResult, y: Any) -> Reliability:
    """The reliability table of a nested result's fused probabilities."""
    if r.proba_fused is None:
        raise InputError(f"{r.family}: gives no probabilities")
    return reliability(r.proba_fused, y, r.classes)
