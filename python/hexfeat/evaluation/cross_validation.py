"""Evaluation as in Best et al. (2013): 10-fold and leave-one-location-out validation.

Windows are cut from every recording of a dataset by
:func:`~hexfeat.features.windows.extract_windows`
(one feature vector per ``FeatureConfig().window_s`` window, every gait period) and carry
their recording's terrain label and location. Two schemes are run on them:

- **stratified k-fold** (k = 10, shuffled): windows of one location fall in the
  training and the test folds alike, so the classifier can recognise the *site*
  (the paper's Table 1);
- **leave-one-location-out**: every location is held out in turn and predicted by a
  model trained on all other locations, which asks whether the *class* generalises
  to a new site (Table 2).

Class merges such as ``"rocks+mulch"`` relabel those classes as one before training
(Table 3). The tables are :class:`hexfeat.evaluation.confusion.ConfusionTable`. This module
computes only: it neither prints nor plots (see :mod:`hexfeat.evaluation.plots` and the
``hexfeat evaluate`` command for that).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, clone

from hexfeat.errors import InputError
from hexfeat.evaluation.confusion import (
    CLASS_ORDER,
    ConfusionTable,
    class_order,
    confusion_table,
    merge_labels,
    save_tables,
)
from hexfeat.evaluation.folds import CVPredictions, cross_validate_predictions
from hexfeat.features.servo import FeatureConfig
from hexfeat.features.windows import WindowSet, extract_windows
from hexfeat.models.estimators import TerrainClassifier

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = [
    "CLASS_ORDER",
    "SCHEMES",
    "CVOptions",
    "ConfusionTable",
    "WindowSet",
    "check_labels",
    "class_order",
    "confusion_table",
    "cross_validate",
    "cross_validate_scored",
    "evaluate_dataset",
    "evaluations",
    "extract_windows",
    "merge_labels",
    "merged_suffix",
    "save_tables",
]

#: The two validation schemes, in the order they are run.
SCHEMES: tuple[str, ...] = ("kfold", "lolo")


class CVOptions(TypedDict, total=False):
    """The options :func:`cross_validate`, :func:`evaluations` and
    :func:`evaluate_dataset` pass on to :func:`cross_validate_scored`, which documents
    them and holds their defaults: ``merges`` (``()``), ``k`` (10), ``seed`` (0), ``C``
    (1.0), ``estimator`` (``None``: :class:`hexfeat.TerrainClassifier`), ``config``
    (``None``), ``show_progress`` (``None``: on a terminal)."""

    merges: Sequence[str]
    k: int
    seed: int
    C: float
    estimator: BaseEstimator | None
    config: FeatureConfig | None
    show_progress: bool | None


def _default_estimator(C: float, config: FeatureConfig | None) -> BaseEstimator:
    try:
        c = float(C)
    except (TypeError, ValueError):
        c = math.nan
    if isinstance(C, bool) or not (math.isfinite(c) and c > 0):
        raise InputError(f"C: the SVM regularisation must be a finite number > 0, got {C!r}")
    est: BaseEstimator = TerrainClassifier(config=config, C=c)
    return est


def check_labels(labels: npt.ArrayLike, merges: Sequence[str] = ()) -> npt.NDArray[np.str_]:
    """``labels`` with ``merges`` applied (:func:`~hexfeat.evaluation.confusion.merge_labels`),
    checked to hold two or more classes."""
    y = merge_labels(labels, merges)
    classes = np.unique(y)
    if len(classes) < 2:
        have = f"one class only ({str(classes[0])!r})" if len(classes) else "no label"
        raise InputError(f"labels: the data hold {have}; classification needs two or more")
    return y


def _check_scheme(windows: WindowSet, y: npt.NDArray[np.str_], scheme: str, k: int) -> str:
    """The title of ``scheme`` after checking that it can run on the windows."""
    if scheme == "kfold":
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 2:
            raise InputError(f"k: the number of folds must be an integer >= 2, got {k!r}")
        counts = np.unique(y, return_counts=True)[1]
        if counts.min() < k:
            raise InputError(
                f"k: stratified {k}-fold needs at least {k} windows per class, have {counts.min()}"
            )
        return f"stratified {k}-fold cross-validation"
    if scheme == "lolo":
        n_loc = len(np.unique(windows.groups))
        if n_loc < 2:
            raise InputError(f"groups: leave-one-location-out needs two or more, have {n_loc}")
        return "leave-one-location-out cross-validation"
    raise InputError(f"scheme: expected 'kfold' or 'lolo', got {scheme!r}")


def cross_validate(
    windows: WindowSet, scheme: str, **options: Unpack[CVOptions]
) -> tuple[npt.NDArray[np.str_], ConfusionTable]:
    """Cross-validated predictions of every window and their confusion table
    (:func:`cross_validate_scored` with the same options, without the fold record)."""
    pred, table, _ = cross_validate_scored(windows, scheme, **options)
    return pred, table


def cross_validate_scored(
    windows: WindowSet,
    scheme: str,
    *,
    merges: Sequence[str] = (),
    k: int = 10,
    seed: int = 0,
    C: float = 1.0,
    estimator: BaseEstimator | None = None,
    config: FeatureConfig | None = None,
    show_progress: bool | None = None,
    scores: bool = False,
) -> tuple[npt.NDArray[np.str_], ConfusionTable, CVPredictions]:
    """Cross-validated predictions of every window and their confusion table.

    ``scheme`` is ``"kfold"`` (stratified, ``k`` folds, shuffled with ``seed``) or
    ``"lolo"`` (leave one location out). ``estimator`` defaults to
    :class:`hexfeat.TerrainClassifier` (standard scaling + linear one-vs-one SVM,
    regularisation ``C``). Each fold fits a fresh clone of the estimator on the other
    folds, as :func:`sklearn.model_selection.cross_val_predict`; a progress bar over the
    folds is drawn on a terminal (``show_progress=None``). ``scores``: the fold record
    also keeps every fold's ``decision_function`` (:meth:`CVPredictions.decisions`).
    """
    y = check_labels(windows.y, merges)
    est = clone(estimator) if estimator is not None else _default_estimator(C, config)
    title = _check_scheme(windows, y, scheme, k)
    if merges:
        title += " (merged: " + ", ".join(merges) + ")"
    cv = cross_validate_predictions(
        est,
        windows.X,
        y,
        scheme="stratified" if scheme == "kfold" else "logo",
        groups=windows.groups,
        k=k,
        seed=seed,
        desc=title,
        show_progress=show_progress,
        scores=scores,
    )
    pred_s = cv.predictions().astype(np.str_)
    return pred_s, confusion_table(y, pred_s, title=title), cv


def evaluations(
    windows: WindowSet, **options: Unpack[CVOptions]
) -> Iterator[tuple[str, ConfusionTable]]:
    """``(scheme, table)`` of each of :data:`SCHEMES` in turn, as each is computed (so a
    caller can show the first table before the second is done); ``options`` those of
    :func:`cross_validate_scored`."""
    for scheme in SCHEMES:
        _, table = cross_validate(windows, scheme, **options)
        yield scheme, table


def evaluate_dataset(
    recordings: Sequence[Any],
    out_dir: str | Path | None = None,
    *,
    windows: WindowSet | None = None,
    **options: Unpack[CVOptions],
) -> dict[str, ConfusionTable]:
    """Run k-fold and leave-one-location-out validation; optionally save the JSON tables.

    Returns ``{"kfold": table, "lolo": table}``. ``windows`` (from
    :func:`~hexfeat.features.windows.extract_windows`) saves extracting them again;
    ``options`` are those of :func:`cross_validate_scored`. With ``out_dir``, writes
    ``confusion_<scheme>.json`` there (``_merged`` appended to the names when
    ``merges`` are given).
    """
    ws = windows
    if ws is None:
        ws = extract_windows(recordings, show_progress=options.get("show_progress"))
    tables = dict(evaluations(ws, **options))
    if out_dir is not None:
        save_tables(tables, out_dir, suffix=merged_suffix(options.get("merges", ())))
    return tables


def merged_suffix(merges: Sequence[str]) -> str:
    """The file-name suffix of tables computed with ``merges``: ``"_merged"`` or ``""``."""
    return "_merged" if merges else ""
