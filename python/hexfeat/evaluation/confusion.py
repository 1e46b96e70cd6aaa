"""Confusion tables laid out as in Best et al. (2013), class order and class merges.

Columns are the actual class, rows the predicted one, the precision of each predicted
class in the right margin and the recall of each actual class in the bottom margin.
Class merges such as ``"rocks+mulch"`` relabel those classes as one (the paper's
Table 3).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError

__all__ = [
    "CLASS_ORDER",
    "ConfusionTable",
    "class_order",
    "confusion_table",
    "merge_labels",
    "save_tables",
    "table_path",
]

#: Display order of the paper's classes; other labels follow alphabetically.
CLASS_ORDER: tuple[str, ...] = ("concrete", "grass", "mulch", "rocks", "free")


def merge_labels(y: npt.ArrayLike, merges: Sequence[str] = ()) -> npt.NDArray[np.str_]:
    """Relabel classes joined by ``+`` (e.g. ``"rocks+mulch"``) as that joined name.

    Every class named in a merge must occur in ``y``; a class may be in one merge only.
    """
    out = np.array(y, dtype=object)
    known = sorted({str(v) for v in out.tolist()})
    seen: set[str] = set()
    for m in merges:
        parts = [p.strip() for p in m.split("+") if p.strip()]
        if len(parts) < 2:
            raise InputError(f"merge: must name two or more classes joined by '+', got {m!r}")
        unknown = [p for p in parts if p not in known]
        if unknown:
            raise InputError(
                f"merge {m!r}: unknown class {unknown[0]!r} (known: {', '.join(known)})"
            )
        overlap = seen.intersection(parts)
        if overlap:
            raise InputError(f"merge: class {sorted(overlap)[0]!r} appears in more than one merge")
        seen.update(parts)
        out[np.isin(out, parts)] = "+".join(parts)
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
    def macro_f1(self) -> float:
        """The mean over the classes of ``2 P R / (P + R)`` (0 for a class with ``P + R = 0``),
        as ``sklearn.metrics.f1_score(average="macro")`` over the classes of the table."""
        p, r = self.precision, self.recall
        f1 = np.divide(2 * p * r, p + r, out=np.zeros_like(p), where=(p + r) > 0)
        return float(f1.mean()) if f1.size else 0.0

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
            "macro_f1": self.macro_f1,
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


def table_path(out_dir: str | Path, name: str, suffix: str, ext: str) -> Path:
    """Where the table ``name`` goes: ``out_dir/confusion_<name><suffix>.<ext>``."""
    return Path(out_dir) / f"confusion_{name}{suffix}.{ext}"


def save_tables(
    tables: dict[str, ConfusionTable], out_dir: str | Path, suffix: str = ""
) -> list[Path]:
    """Write each table as ``confusion_<name><suffix>.json`` in ``out_dir``; returns the
    paths. (:func:`hexfeat.evaluation.plots.plot_confusions` draws them as PNG.)"""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, table in tables.items():
        p = table_path(out_dir, name, suffix, "json")
        p.write_text(json.dumps(table.to_json(), indent=1) + "\n", encoding="utf-8")
        written.append(p)
    return written
