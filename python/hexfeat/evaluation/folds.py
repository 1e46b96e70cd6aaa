"""One cross-validation road for every dataset: servo windows, BorealTC, the quadruped.

:func:`cv_splits` makes the folds of one of three schemes:

- ``"logo"``: leave one group out (a group is a run or a location): every group is
  predicted by a model trained on the others (the headline, grouped figures);
- ``"group"``: ``GroupKFold`` with ``k`` folds over the groups (no group is split);
- ``"stratified"``: stratified ``k``-fold over the windows, shuffled with ``seed``,
  ``repeats`` times (``RepeatedStratifiedKFold``; with one repeat exactly
  ``StratifiedKFold(k, shuffle=True, random_state=seed)``): the papers' protocols, in
  which windows of one run fall in training and test alike.

:func:`cross_validate_predictions` fits a fresh clone of the estimator on each training
fold and predicts its test fold, as :func:`sklearn.model_selection.cross_val_predict`;
a scaler must therefore be a step of the estimator (a ``Pipeline``), so that it is
fitted on the training fold only. It returns every fold's predictions
(:class:`CVPredictions`), from which the accuracy (pooled or the mean over folds, as
``cross_val_score``), macro-F1, confusion table and expected calibration error all come.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import clone
from sklearn.model_selection import (
    GroupKFold,
    LeaveOneGroupOut,
    RepeatedStratifiedKFold,
    StratifiedKFold,
)

from hexfeat._progress import progress
from hexfeat.errors import InputError
from hexfeat.evaluation.calibration import expected_calibration_error
from hexfeat.evaluation.confusion import ConfusionTable, confusion_table

__all__ = ["CV_SCHEMES", "CVPredictions", "cross_validate_predictions", "cv_splits"]

#: The schemes of :func:`cv_splits`.
CV_SCHEMES: tuple[str, ...] = ("logo", "group", "stratified")

Index = npt.NDArray[np.intp]
Split = tuple[Index, Index]


def _int_at_least(name: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise InputError(f"{name}: expected an integer >= {lo}, got {v!r}")
    return int(v)


def cv_splits(
    y: Any,
    *,
    scheme: str,
    groups: Any = None,
    k: int = 10,
    repeats: int = 1,
    seed: int = 0,
) -> list[Split]:
    """The ``(train, test)`` index pairs of ``scheme`` (:data:`CV_SCHEMES`) for labels
    ``y``; ``groups`` (one per row) for ``"logo"`` and ``"group"``. A scheme that
    cannot be run on the data (fewer than ``k`` rows in a class for stratified folds,
    fewer than two groups, fewer groups than ``k`` folds) is an
    :class:`~hexfeat.InputError` saying so."""
    ya = np.asarray(y)
    if ya.ndim != 1:
        raise InputError(f"y: expected one label per row, got shape {ya.shape}")
    dummy = np.zeros((ya.shape[0], 1))
    if scheme == "stratified":
        k = _int_at_least("k", k, 2)
        repeats = _int_at_least("repeats", repeats, 1)
        classes, counts = np.unique(ya, return_counts=True)
        if len(classes) and counts.min() < k:
            raise InputError(
                f"k: stratified {k}-fold needs at least {k} rows per class, "
                f"{classes[int(np.argmin(counts))]!s} has {int(counts.min())}"
            )
        if repeats == 1:
            cv: Any = StratifiedKFold(n_splits=k, shuffle=True, random_state=seed)
        else:
            cv = RepeatedStratifiedKFold(n_splits=k, n_repeats=repeats, random_state=seed)
        return [(np.asarray(a), np.asarray(b)) for a, b in cv.split(dummy, ya)]
    if scheme in ("logo", "group"):
        if groups is None:
            raise InputError(f"groups: scheme {scheme!r} needs one group per row")
        ga = np.asarray(groups)
        if ga.shape != ya.shape:
            raise InputError(f"groups: expected shape {ya.shape} (one per row), got {ga.shape}")
        n_groups = len(np.unique(ga))
        if n_groups < 2:
            raise InputError(f"groups: grouped cross-validation needs two or more, have {n_groups}")
        if scheme == "logo":
            gen = LeaveOneGroupOut().split(dummy, ya, ga)
        else:
            k = _int_at_least("k", k, 2)
            if k > n_groups:
                raise InputError(f"k: {k} grouped folds need {k} groups, have {n_groups}")
            gen = GroupKFold(n_splits=k).split(dummy, ya, ga)
        return [(np.asarray(a), np.asarray(b)) for a, b in gen]
    raise InputError(f"scheme: expected one of {list(CV_SCHEMES)}, got {scheme!r}")


@dataclass
class CVPredictions:
    """Every fold's predictions: ``folds`` the ``(train, test)`` indices, ``pred[f]``
    the labels predicted for ``folds[f]``'s test rows, ``proba[f]`` their
    probabilities ``(n_test, len(classes))`` (columns ``classes``; ``None`` unless
    asked), ``y`` the true labels of all rows, ``repeats`` how many times each row is
    tested (the stratified scheme's repeats; folds of one repeat are consecutive)."""

    y: npt.NDArray[Any]
    classes: npt.NDArray[Any]
    folds: list[Split]
    pred: list[npt.NDArray[Any]]
    proba: list[npt.NDArray[np.float64]] | None = None
    repeats: int = 1
    #: ``decision_function`` of each fold's test rows, ``(n_test, n_scores)`` (``None``
    #: unless asked).
    scores: list[npt.NDArray[np.float64]] | None = None

    def fold_accuracies(self) -> npt.NDArray[np.float64]:
        """The accuracy of each fold (``cross_val_score``'s scores)."""
        return np.array(
            [np.mean(p == self.y[te]) for (_, te), p in zip(self.folds, self.pred, strict=True)],
            dtype=np.float64,
        )

    def mean_fold_accuracy(self) -> float:
        """The mean of :meth:`fold_accuracies` (``cross_val_score(...).mean()``)."""
        return float(np.mean(self.fold_accuracies()))

    def _repeat(self, repeat: int) -> list[int]:
        per = len(self.folds) // self.repeats
        if isinstance(repeat, bool) or not 0 <= repeat < self.repeats:
            raise InputError(f"repeat: expected 0 .. {self.repeats - 1}, got {repeat!r}")
        return list(range(repeat * per, (repeat + 1) * per))

    def predictions(self, repeat: int = 0) -> npt.NDArray[Any]:
        """The out-of-fold label of every row in ``repeat`` (``cross_val_predict``'s
        answer); a row no fold of the repeat tested is an :class:`~hexfeat.InputError`."""
        out = np.empty(self.y.shape[0], dtype=object)
        seen = np.zeros(self.y.shape[0], dtype=bool)
        for f in self._repeat(repeat):
            te = self.folds[f][1]
            out[te] = self.pred[f]
            seen[te] = True
        if not seen.all():
            raise InputError(f"folds: {int((~seen).sum())} rows were never tested")
        return np.asarray(out.tolist())

    def probabilities(self, repeat: int = 0) -> npt.NDArray[np.float64]:
        """The out-of-fold probabilities ``(n, len(classes))`` of ``repeat``."""
        if self.proba is None:
            raise InputError("proba: the predictions were made without probabilities")
        out = np.full((self.y.shape[0], len(self.classes)), np.nan)
        for f in self._repeat(repeat):
            out[self.folds[f][1]] = self.proba[f]
        return out

    def decisions(self, repeat: int = 0) -> npt.NDArray[np.float64]:
        """The out-of-fold decision scores ``(n, n_scores)`` of ``repeat``."""
        if not self.scores:
            raise InputError("scores: the predictions were made without decision scores")
        out = np.full((self.y.shape[0], self.scores[0].shape[1]), np.nan)
        for f in self._repeat(repeat):
            out[self.folds[f][1]] = self.scores[f]
        return out

    def confusion(self, title: str = "", repeat: int = 0) -> ConfusionTable:
        """The confusion table of ``repeat``'s out-of-fold predictions (accuracy and
        macro-F1 are its ``accuracy`` and ``macro_f1``)."""
        pred = self.predictions(repeat).astype(np.str_)
        return confusion_table(self.y.astype(np.str_), pred, title=title)

    def accuracy(self, repeat: int = 0) -> float:
        """The share of rows of ``repeat`` predicted right."""
        return float(np.mean(self.predictions(repeat) == self.y))

    def macro_f1(self, repeat: int = 0) -> float:
        """Macro-F1 of ``repeat``'s out-of-fold predictions."""
        return float(self.confusion(repeat=repeat).macro_f1)

    def ece(self, n_bins: int = 10, repeat: int = 0) -> float:
        """The expected calibration error of ``repeat``'s out-of-fold probabilities."""
        return expected_calibration_error(
            self.probabilities(repeat), self.y, self.classes, n_bins=n_bins
        )


def _fit_predict(
    est: Any,
    X: Any,
    y: npt.NDArray[Any],
    tr: Index,
    te: Index,
    classes: npt.NDArray[Any],
    proba: bool,
    scores: bool = False,
) -> tuple[npt.NDArray[Any], npt.NDArray[np.float64] | None, npt.NDArray[np.float64] | None]:
    m = clone(est).fit(X[tr], y[tr])
    pred = np.asarray(m.predict(X[te]))
    d = None
    if scores:
        d = np.asarray(m.decision_function(X[te]), dtype=np.float64).reshape(te.size, -1)
    if not proba:
        return pred, None, d
    p = np.zeros((te.size, len(classes)))
    p[:, np.searchsorted(classes, m.classes_)] = m.predict_proba(X[te])
    return pred, p, d


def cross_validate_predictions(
    estimator: Any,
    X: Any,
    y: Any,
    *,
    scheme: str = "logo",
    groups: Any = None,
    k: int = 10,
    repeats: int = 1,
    seed: int = 0,
    splits: Sequence[Split] | None = None,
    proba: bool = False,
    scores: bool = False,
    classes: Any = None,
    n_jobs: int = 1,
    desc: str = "",
    show_progress: bool | None = False,
) -> CVPredictions:
    """Cross-validated predictions of ``estimator`` on ``X``, ``y``.

    The folds are ``splits`` if given, else :func:`cv_splits` of ``scheme`` (``groups``,
    ``k``, ``repeats``, ``seed``). Each fold fits a fresh ``clone`` of ``estimator`` on
    its training rows only (so a ``Pipeline``'s scaler sees no test row). ``proba``:
    also ``predict_proba``, in the columns ``classes`` (default the sorted labels of
    ``y``); ``scores``: also ``decision_function`` (every fold's model must see every
    class for the columns to agree). ``n_jobs`` > 1 fits the folds in that many
    processes (joblib); the predictions do not depend on it. ``desc``/``show_progress``:
    a progress bar over the folds (sequential folds only).
    """
    ya = np.asarray(y)
    n = ya.shape[0]
    if getattr(X, "shape", (n,))[0] != n:
        raise InputError(f"X, y: expected one row of X per label ({n}), got {X.shape[0]}")
    folds = (
        [(np.asarray(a), np.asarray(b)) for a, b in splits]
        if splits is not None
        else cv_splits(ya, scheme=scheme, groups=groups, k=k, repeats=repeats, seed=seed)
    )
    cls = np.unique(ya) if classes is None else np.asarray(classes)
    jobs = _int_at_least("n_jobs", n_jobs, 1)
    if jobs > 1 and len(folds) > 1:
        from joblib import Parallel, delayed  # type: ignore[import-untyped]

        out = Parallel(n_jobs=jobs)(
            delayed(_fit_predict)(estimator, X, ya, tr, te, cls, proba, scores) for tr, te in folds
        )
    else:
        out = [
            _fit_predict(estimator, X, ya, tr, te, cls, proba, scores)
            for tr, te in progress(folds, desc=desc, enabled=show_progress)
        ]
    pred = [p for p, _, _ in out]
    probs = [q for _, q, _ in out if q is not None] if proba else None
    decs = [d for _, _, d in out if d is not None] if scores else None
    return CVPredictions(
        y=ya,
        classes=cls,
        folds=folds,
        pred=pred,
        proba=probs,
        repeats=repeats if splits is None and scheme == "stratified" else 1,
        scores=decs,
    )
