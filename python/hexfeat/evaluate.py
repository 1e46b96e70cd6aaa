"""Evaluation as in Best et al. (2013): 10-fold and leave-one-location-out validation.

Windows are cut from every recording of a dataset (one feature vector per 2.7 s
window, every 0.9 s) and carry their recording's terrain label and location. Two
schemes are run on them:

- **stratified k-fold** (k = 10, shuffled): windows of one location fall in the
  training and the test folds alike, so the classifier can recognise the *site*
  (the paper's Table 1);
- **leave-one-location-out**: every location is held out in turn and predicted by a
  model trained on all other locations, which asks whether the *class* generalises
  to a new site (Table 2).

Class merges such as ``"rocks+mulch"`` relabel those classes as one before training
(Table 3). Confusion matrices are laid out as in the paper: columns are the actual
class, rows the predicted one, the precision of each predicted class in the right
margin and the recall of each actual class in the bottom margin.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, clone
from sklearn.model_selection import LeaveOneGroupOut, StratifiedKFold, cross_val_predict

from hexfeat.errors import InputError
from hexfeat.recording import Recording

if TYPE_CHECKING:
    from hexfeat import FeatureConfig

__all__ = [
    "CLASS_ORDER",
    "ConfusionTable",
    "WindowSet",
    "confusion_table",
    "cross_validate",
    "evaluate_dataset",
    "extract_windows",
    "merge_labels",
]

#: Display order of the paper's classes; other labels follow alphabetically.
CLASS_ORDER: tuple[str, ...] = ("concrete", "grass", "mulch", "rocks", "free")


@dataclass
class WindowSet:
    """Feature windows of a dataset.

    ``X`` (m, F) features, ``y`` (m,) terrain labels, ``groups`` (m,) locations,
    ``recording`` (m,) index of the source recording, ``start_s`` (m,) window start.
    """

    X: npt.NDArray[np.float64]
    y: npt.NDArray[np.str_]
    groups: npt.NDArray[np.str_]
    recording: npt.NDArray[np.int64]
    start_s: npt.NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.X.shape[0])


def extract_windows(
    recordings: Sequence[Recording],
    config: FeatureConfig | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> WindowSet:
    """Cut every recording into feature windows with :func:`hexfeat.recording_features`.

    ``progress(done, total)`` is called after each recording. Errors of feature
    extraction (:class:`hexfeat.GaitPhaseError` and others) are re-raised with the
    recording's location in the message.
    """
    import hexfeat

    cfg = config if config is not None else hexfeat.FeatureConfig()
    xs: list[npt.NDArray[np.float64]] = []
    ys: list[str] = []
    gs: list[str] = []
    idx: list[int] = []
    starts: list[float] = []
    for i, r in enumerate(recordings):
        try:
            X, st = hexfeat.recording_features(r.t, r.goal, r.actual, config=cfg)
        except InputError as exc:
            raise type(exc)(f"recording {i} ({r.terrain}/{r.location}): {exc}") from exc
        X = np.asarray(X, dtype=np.float64)
        xs.append(X)
        ys += [r.terrain] * len(X)
        gs += [r.location] * len(X)
        idx += [i] * len(X)
        starts += [float(s) for s in np.asarray(st, dtype=np.float64).ravel()]
        if progress is not None:
            progress(i + 1, len(recordings))
    if not xs or sum(len(x) for x in xs) == 0:
        raise InputError("the recordings hold no feature window (each needs more than 2.7 s)")
    return WindowSet(
        X=np.vstack(xs),
        y=np.array(ys, dtype=np.str_),
        groups=np.array(gs, dtype=np.str_),
        recording=np.array(idx, dtype=np.int64),
        start_s=np.array(starts, dtype=np.float64),
    )


def merge_labels(y: npt.ArrayLike, merges: Sequence[str] = ()) -> npt.NDArray[np.str_]:
    """Relabel classes joined by ``+`` (e.g. ``"rocks+mulch"``) as that joined name."""
    out = np.array(y, dtype=object)
    seen: set[str] = set()
    for m in merges:
        parts = [p.strip() for p in m.split("+") if p.strip()]
        if len(parts) < 2:
            raise InputError(f"merge must name two or more classes joined by '+', got {m!r}")
        overlap = seen.intersection(parts)
        if overlap:
            raise InputError(f"class {sorted(overlap)[0]!r} appears in more than one merge")
        seen.update(parts)
        name = "+".join(parts)
        out[np.isin(out, parts)] = name
    return np.array(out.tolist(), dtype=np.str_)


def class_order(labels: Sequence[str] | npt.NDArray[Any]) -> list[str]:
    """Labels in the paper's order (merged classes where their first member would be)."""
    uniq = sorted({str(v) for v in labels})

    def key(c: str) -> tuple[int, str]:
        first = c.split("+")[0]
        return (CLASS_ORDER.index(first) if first in CLASS_ORDER else len(CLASS_ORDER), c)

    return sorted(uniq, key=key)


@dataclass
class ConfusionTable:
    """A confusion matrix laid out as the paper's: ``matrix[predicted, actual]``.

    ``precision[i]`` is the share of windows predicted as ``classes[i]`` that are
    ``classes[i]`` (row margin), ``recall[j]`` the share of actual ``classes[j]``
    windows predicted as such (column margin); both 0 when their margin is empty.
    """

    classes: list[str]
    matrix: npt.NDArray[np.int64]
    title: str = ""

    @property
    def precision(self) -> npt.NDArray[np.float64]:
        rows = self.matrix.sum(axis=1)
        diag = np.diag(self.matrix).astype(np.float64)
        return np.asarray(np.divide(diag, rows, out=np.zeros_like(diag), where=rows > 0))

    @property
    def recall(self) -> npt.NDArray[np.float64]:
        cols = self.matrix.sum(axis=0)
        diag = np.diag(self.matrix).astype(np.float64)
        return np.asarray(np.divide(diag, cols, out=np.zeros_like(diag), where=cols > 0))

    @property
    def accuracy(self) -> float:
        total = int(self.matrix.sum())
        return float(np.trace(self.matrix)) / total if total else 0.0

    def to_text(self) -> str:
        """The table as text: actual classes across, predicted classes down."""
        names = self.classes
        w = max(9, *(len(c) for c in names)) + 1
        lines = []
        if self.title:
            lines.append(self.title)
        lines.append(" " * w + "actual".center(w * len(names)))
        lines.append("predicted".ljust(w) + "".join(c.rjust(w) for c in names) + "  precision")
        for i, c in enumerate(names):
            cells = "".join(str(int(v)).rjust(w) for v in self.matrix[i])
            lines.append(c.ljust(w) + cells + f"  {100 * self.precision[i]:8.1f} %")
        lines.append("recall".ljust(w) + "".join(f"{100 * r:.1f} %".rjust(w) for r in self.recall))
        lines.append(f"accuracy {100 * self.accuracy:.1f} % of {int(self.matrix.sum())} windows")
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict: classes, matrix (rows predicted, columns actual), margins."""
        return {
            "title": self.title,
            "layout": "matrix[predicted][actual]",
            "classes": list(self.classes),
            "matrix": self.matrix.astype(int).tolist(),
            "precision": [float(v) for v in self.precision],
            "recall": [float(v) for v in self.recall],
            "accuracy": self.accuracy,
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> ConfusionTable:
        """Inverse of :meth:`to_json`."""
        return cls(
            list(d["classes"]), np.array(d["matrix"], dtype=np.int64), str(d.get("title", ""))
        )


def confusion_table(
    y_true: npt.ArrayLike,
    y_pred: npt.ArrayLike,
    classes: Sequence[str] | None = None,
    title: str = "",
) -> ConfusionTable:
    """Count predictions into a :class:`ConfusionTable` (rows predicted, columns actual)."""
    yt = np.asarray(y_true).astype(str)
    yp = np.asarray(y_pred).astype(str)
    if yt.shape != yp.shape or yt.ndim != 1:
        raise InputError(
            f"y_true and y_pred must be 1-D of one length, got {yt.shape} and {yp.shape}"
        )
    names = list(classes) if classes is not None else class_order(np.concatenate([yt, yp]))
    pos = {c: i for i, c in enumerate(names)}
    unknown = sorted(set(yt.tolist() + yp.tolist()) - set(names))
    if unknown:
        raise InputError(f"labels {unknown} are not among classes {names}")
    m = np.zeros((len(names), len(names)), dtype=np.int64)
    for a, p in zip(yt.tolist(), yp.tolist(), strict=True):
        m[pos[p], pos[a]] += 1
    return ConfusionTable(names, m, title)


def _default_estimator(C: float, config: FeatureConfig | None) -> BaseEstimator:
    import hexfeat

    cfg = config if config is not None else hexfeat.FeatureConfig()
    est: BaseEstimator = hexfeat.TerrainClassifier(config=cfg, C=C)
    return est


def cross_validate(
    windows: WindowSet,
    scheme: str,
    *,
    merges: Sequence[str] = (),
    k: int = 10,
    seed: int = 0,
    C: float = 1.0,
    estimator: BaseEstimator | None = None,
    config: FeatureConfig | None = None,
) -> tuple[npt.NDArray[np.str_], ConfusionTable]:
    """Cross-validated predictions of every window and their confusion table.

    ``scheme`` is ``"kfold"`` (stratified, ``k`` folds, shuffled with ``seed``) or
    ``"lolo"`` (leave one location out). ``estimator`` defaults to
    :class:`hexfeat.TerrainClassifier` (standard scaling + linear one-vs-one SVM).
    """
    y = merge_labels(windows.y, merges)
    est = clone(estimator) if estimator is not None else _default_estimator(C, config)
    if scheme == "kfold":
        counts = np.unique(y, return_counts=True)[1]
        if counts.min() < k:
            raise InputError(
                f"stratified {k}-fold needs at least {k} windows per class, have {counts.min()}"
            )
        cv: Any = StratifiedKFold(n_splits=k, shuffle=True, random_state=seed)
        pred = cross_val_predict(est, windows.X, y, cv=cv)
        title = f"stratified {k}-fold cross-validation"
    elif scheme == "lolo":
        if len(np.unique(windows.groups)) < 2:
            raise InputError("leave-one-location-out needs at least two locations")
        cv = LeaveOneGroupOut()
        pred = cross_val_predict(est, windows.X, y, cv=cv, groups=windows.groups)
        title = "leave-one-location-out cross-validation"
    else:
        raise InputError(f"scheme must be 'kfold' or 'lolo', got {scheme!r}")
    if merges:
        title += " (merged: " + ", ".join(merges) + ")"
    pred_s = np.asarray(pred).astype(np.str_)
    return pred_s, confusion_table(y, pred_s, title=title)


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def evaluate_dataset(
    recordings: Sequence[Recording],
    out_dir: str | Path | None = None,
    *,
    merges: Sequence[str] = (),
    k: int = 10,
    seed: int = 0,
    C: float = 1.0,
    windows: WindowSet | None = None,
    estimator: BaseEstimator | None = None,
) -> dict[str, ConfusionTable]:
    """Run k-fold and leave-one-location-out validation; optionally save JSON and PNGs.

    Returns ``{"kfold": table, "lolo": table}``. With ``out_dir``, writes
    ``confusion_<scheme>.json`` and ``confusion_<scheme>.png`` there (``_merged``
    appended to the names when ``merges`` are given).
    """
    ws = windows if windows is not None else extract_windows(recordings)
    tables: dict[str, ConfusionTable] = {}
    for scheme in ("kfold", "lolo"):
        _log(f"hexfeat: {scheme} cross-validation on {len(ws)} windows ...")
        _, table = cross_validate(
            ws, scheme, merges=merges, k=k, seed=seed, C=C, estimator=estimator
        )
        tables[scheme] = table
    if out_dir is not None:
        save_tables(tables, out_dir, suffix="_merged" if merges else "")
    return tables


def save_tables(
    tables: dict[str, ConfusionTable], out_dir: str | Path, suffix: str = ""
) -> list[Path]:
    """Write each table as ``confusion_<name><suffix>.json`` and ``.png`` in ``out_dir``."""
    from hexfeat.plots import plot_confusion

    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, table in tables.items():
        jp = d / f"confusion_{name}{suffix}.json"
        jp.write_text(json.dumps(table.to_json(), indent=1) + "\n", encoding="utf-8")
        pp = d / f"confusion_{name}{suffix}.png"
        plot_confusion(table, pp)
        written += [jp, pp]
    return written
