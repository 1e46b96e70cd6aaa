"""The model file's calibration, measured by nested leave-one-run-out.

For every outer run, :func:`hexfeat.calibrate` fits the estimator and its calibration
map on the other runs only (the map on their out-of-run probabilities, ``GroupKFold``
with ``n_splits`` folds inside), exports both to Rust, and the exported model scores
the left-out run: its own probabilities (``raw``, for a model that has them) and the
file's calibrated ``predict_proba``. What is measured is therefore what a shipped
model file gives on a run it never saw (docs/any-sensor.md).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ShapeError
from hexfeat.evaluation.calibration import (
    CalibrationRow,
    _run_bootstrap,
    expected_calibration_error,
    log_loss,
)
from hexfeat.models.exported import GaussianNaiveBayes, GradientBoostedTrees, LogisticClassifier
from hexfeat.models.extras import calibrate, model_scores

__all__ = ["FileCalibration", "file_calibration_by_run", "shipped_calibration_report"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class FileCalibration:
    """The left-out runs' probabilities ``(n, K)`` (columns ``classes``): ``raw`` the
    model's own (None for an SVM), ``calibrated`` the model file's; ``rows`` their
    :class:`~hexfeat.evaluation.calibration.CalibrationRow` by ``"raw"`` /
    ``"calibrated"``; ``maps`` the calibration object fitted for each outer run."""

    classes: npt.NDArray[Any]
    raw: Array | None
    calibrated: Array
    rows: dict[str, CalibrationRow]
    maps: dict[str, dict[str, Any]] = field(default_factory=dict)


def _row(P: Array, y: npt.NDArray[Any], classes: npt.NDArray[Any], g: npt.NDArray[Any]) -> Any:
    return CalibrationRow(
        ece=expected_calibration_error(P, y, classes),
        log_loss=log_loss(P, np.searchsorted(classes, y)),
        accuracy=float(np.mean(classes[P.argmax(axis=1)] == y)),
        mean_confidence=float(P.max(axis=1).mean()),
        ece_runs=_run_bootstrap(P, y, classes, g),
    )


def file_calibration_by_run(
    estimator: Any,
    X: Any,
    y: Any,
    groups: Any,
    *,
    method: str | None = None,
    n_splits: int = 5,
) -> FileCalibration:
    """Nested leave-one-run-out of ``hexfeat.calibrate(estimator, ..., method=method,
    n_splits=n_splits)`` (module docstring); every outer fold's training runs must
    hold every class."""
    from sklearn.model_selection import LeaveOneGroupOut

    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if ya.shape != (len(Xa),) or ga.shape != (len(Xa),):
        raise ShapeError(f"y, groups: expected shape ({len(Xa)},) (one per row of X)")
    if len(np.unique(ga)) < 3:
        raise InputError("groups: nested leave-one-run-out needs three or more runs")
    classes = np.unique(ya)
    k = len(classes)
    raw: Array | None = np.zeros((len(ya), k))
    cal = np.zeros((len(ya), k))
    maps: dict[str, dict[str, Any]] = {}
    for tr, te in LeaveOneGroupOut().split(Xa, ya, ga):
        if len(np.unique(ya[tr])) != k:
            raise InputError("groups: an outer fold's training runs miss a class")
        m = calibrate(estimator, Xa[tr], ya[tr], ga[tr], method=method, n_splits=n_splits)
        cal[te] = m.predict_proba(Xa[te])
        own = isinstance(m, (GaussianNaiveBayes, LogisticClassifier, GradientBoostedTrees))
        if raw is not None and own:
            raw[te] = model_scores(m, Xa[te])
        else:
            raw = None
        maps[str(ga[te][0])] = json.loads(m.to_json())["model"]["calibration"]
    rows = {"calibrated": _row(cal, ya, classes, ga)}
    if raw is not None:
        rows["raw"] = _row(raw, ya, classes, ga)
    return FileCalibration(classes=classes, raw=raw, calibrated=cal, rows=rows, maps=maps)


def shipped_calibration_report(ws: Any) -> dict[str, Any] | None:
    """The shipped model's probabilities by nested leave-one-run-out of ``ws``
    (:class:`~hexfeat.evaluation.borealtc.BorealWindows`), raw and with the file's
    calibration (:data:`~hexfeat.evaluation.borealtc.SHIPPED_CALIBRATION`) as
    :func:`~hexfeat.evaluation.borealtc.export_shipped_model` fits it (inner
    leave-one-run-out over the training runs): ``{"method": ..., "raw": {...},
    "calibrated": {...}}``, each with ``ece``, ``log_loss``, ``accuracy``,
    ``mean_confidence``, ``ece_runs``. None when a terrain has fewer than three runs
    (an inner fold would miss it)."""
    from hexfeat.evaluation.borealtc import MODELS, SHIPPED_CALIBRATION, SHIPPED_MODEL

    y, g = np.asarray(ws.y), np.asarray(ws.groups)
    if min(len(np.unique(g[y == t])) for t in np.unique(y)) < 3:
        return None
    est = MODELS[SHIPPED_MODEL](ws.X.shape[1])
    n = len(np.unique(g))
    r = file_calibration_by_run(est, ws.X, y, g, method=SHIPPED_CALIBRATION, n_splits=n)
    out: dict[str, Any] = {"method": SHIPPED_CALIBRATION}
    out.update({k: vars(v) for k, v in r.rows.items()})
    return out
