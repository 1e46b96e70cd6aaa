"""The study of Hoffmann et al. 2014 on any robot's recordings: one classifier per gait,
forward feature selection, PCA, and the accuracy table by gait and modality.

Everything works on a feature matrix ``X`` ``(n_periods, n_features)`` with feature
names ``SENSOR.CHANNEL.FEATURE`` (as :class:`hexfeat.FeatureSet` gives them), the
ground labels ``y`` and the gait of each period ``gaits``. A feature's **modality** is
its name up to the first dot (the sensor: ``knee``, ``acc``, ...), or what a
``modality`` function given by the user says.

:class:`GaitConditionedClassifier` needs the gait **inside** ``X`` so that it is a
plain scikit-learn classifier (``cross_val_score``, ``Pipeline``, ``GridSearchCV`` pass
only ``X`` and ``y``): the gait is the column ``gait_column`` of ``X`` (default the
last), holding a numeric code per gait; :func:`with_gait` appends such a column to a
feature matrix and returns the codes' gait names. The column is dropped before the
per-gait estimators see the features.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.metaestimators import available_if
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from hexfeat.errors import HexfeatError, InputError, ModelFormatError
from hexfeat.evaluation.folds import cross_validate_predictions
from hexfeat.evaluation.selection import (
    SelectionResult,
    SelectionTable,
    forward_selection,
    modality_of,
    selection_table,
    table_layout,
)
from hexfeat.models.exported import (
    export_sklearn,
    model_from_json,
    paper_naive_bayes,
    paper_svm,
)

__all__ = [
    "GaitConditionedClassifier",
    "GaitModels",
    "ModalityTable",
    "SelectionResult",
    "SelectionTable",
    "accuracy_table",
    "export_estimator",
    "forward_selection",
    "modality_of",
    "naive_bayes",
    "pca_components",
    "rbf_svm",
    "selection_table",
    "with_gait",
]

Array = npt.NDArray[np.float64]

#: The ``format`` of a :class:`GaitModels` file.
GAIT_MODELS_FORMAT = "hexfeat-gait-models"


def rbf_svm() -> Pipeline:
    """The paper's SVM, :func:`hexfeat.models.paper_svm`: z-scored features,
    ``SVC(kernel="rbf", C=1, gamma=1/n_features)``."""
    est: Pipeline = paper_svm(scale=True)
    return est


def naive_bayes() -> Pipeline:
    """The study's naive Bayes, :func:`hexfeat.models.paper_naive_bayes` on z-scored
    features (``scale=True``)."""
    est: Pipeline = paper_naive_bayes(scale=True)
    return est


def with_gait(X: Any, gaits: Sequence[Any]) -> tuple[Array, list[Any]]:
    """``X`` with the gait code of each row appended as its last column, and the gait of
    each code (code ``i`` is ``names[i]``, gaits in sorted order)."""
    Xa = np.asarray(X, dtype=np.float64)
    if Xa.ndim != 2:
        raise InputError(f"X: expected a 2-D feature matrix, got shape {Xa.shape}")
    g = list(gaits)
    if len(g) != Xa.shape[0]:
        raise InputError(f"gaits: expected one gait per row of X ({Xa.shape[0]}), got {len(g)}")
    names = sorted(set(g), key=str)
    code = {n: i for i, n in enumerate(names)}
    col = np.array([code[v] for v in g], dtype=np.float64).reshape(-1, 1)
    return np.hstack([Xa, col]), names


# -- the meta-estimator --------------------------------------------------------------


def _has_proba(self: GaitConditionedClassifier) -> bool:
    est = self.estimator if self.estimator is not None else rbf_svm()
    return hasattr(est, "predict_proba")


class GaitConditionedClassifier(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """One clone of ``estimator`` per gait; each sample is classified by its gait's clone.

    ``estimator``: any scikit-learn classifier (default :func:`rbf_svm`, the paper's
    SVM). ``gait_column``: the column of ``X`` that holds the gait code (default ``-1``,
    the last; see :func:`with_gait`); it is removed before the clones see ``X``.
    ``unknown_gait``: what to do with a gait code at prediction time that had no
    training sample: ``"error"`` (default) raises :class:`~hexfeat.InputError`;
    ``"pooled"`` uses one more clone trained on all samples.

    A gait whose training samples all carry one class is answered with that class
    (no clone is fitted, as a classifier cannot be trained on one class).

    Attributes after ``fit``: ``classes_``, ``gaits_`` (the gait codes seen, sorted),
    ``estimators_`` (gait code -> fitted clone, or ``None`` for a one-class gait),
    ``constant_`` (gait code -> class of a one-class gait), ``pooled_`` (the pooled
    clone or ``None``), ``n_features_in_`` (including the gait column).
    """

    def __init__(
        self, estimator: Any = None, gait_column: int = -1, unknown_gait: str = "error"
    ) -> None:
        self.estimator = estimator
        self.gait_column = gait_column
        self.unknown_gait = unknown_gait

    def _column(self, n_features: int) -> int:
        c = self.gait_column
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)):
            raise InputError(f"gait_column: expected an integer column index, got {c!r}")
        if not -n_features <= int(c) < n_features:
            raise InputError(
                f"gait_column: {c} is not a column of X, which has {n_features} columns"
            )
        return int(c) % n_features

    def _split(self, X: Array) -> tuple[Array, Array]:
        c = self._column(X.shape[1])
        return X[:, c], np.delete(X, c, axis=1)

    def fit(self, X: Any, y: Any) -> GaitConditionedClassifier:
        """Fit one clone per gait code found in ``X[:, gait_column]``."""
        if self.unknown_gait not in ("error", "pooled"):
            raise InputError(
                f"unknown_gait: expected 'error' or 'pooled', got {self.unknown_gait!r}"
            )
        X, y = validate_data(self, X, y, ensure_min_features=2)
        check_classification_targets(y)
        self.classes_ = np.unique(y)
        gait, Xf = self._split(X)
        base = self.estimator if self.estimator is not None else rbf_svm()
        self.gaits_ = np.unique(gait)
        self.estimators_: dict[float, Any] = {}
        self.constant_: dict[float, Any] = {}
        for g in self.gaits_.tolist():
            m = gait == g
            ym = y[m]
            if np.unique(ym).size == 1:
                self.estimators_[g] = None
                self.constant_[g] = ym[0]
            else:
                self.estimators_[g] = clone(base).fit(Xf[m], ym)
        self.pooled_ = None
        if self.unknown_gait == "pooled" and self.classes_.size > 1:
            self.pooled_ = clone(base).fit(Xf, y)
        return self

    def _routes(self, X: Any) -> tuple[Array, Array, list[tuple[Any, Any, npt.NDArray[Any]]]]:
        check_is_fitted(self)
        Xv = validate_data(self, X, reset=False)
        gait, Xf = self._split(Xv)
        known = np.isin(gait, self.gaits_)
        routes: list[tuple[Any, Any, npt.NDArray[Any]]] = []
        if not known.all():
            i = int(np.flatnonzero(~known)[0])
            if self.unknown_gait == "error" or (self.pooled_ is None and self.classes_.size > 1):
                raise InputError(
                    f"X[{i}, {self.gait_column}]: gait code {float(gait[i])!r} had no training "
                    f"samples (known: {self.gaits_.tolist()}); use unknown_gait='pooled' "
                    "to classify such samples with a classifier of all gaits"
                )
            routes.append(("pooled", self.pooled_, np.flatnonzero(~known)))
        for g in self.gaits_.tolist():
            idx = np.flatnonzero(gait == g)
            if idx.size:
                routes.append((g, self.estimators_[g], idx))
        return gait, Xf, routes

    def predict(self, X: Any) -> npt.NDArray[Any]:
        """The class of each row, by its gait's classifier."""
        _, Xf, routes = self._routes(X)
        out = np.empty(Xf.shape[0], dtype=self.classes_.dtype)
        for g, est, idx in routes:
            if est is None:
                out[idx] = self.constant_[g] if g != "pooled" else self.classes_[0]
            else:
                out[idx] = est.predict(Xf[idx])
        return out

    @available_if(_has_proba)  # type: ignore[untyped-decorator]
    def predict_proba(self, X: Any) -> Array:
        """Class probabilities ``(n, len(classes_))``; a gait's classifier that never saw
        a class gives it probability 0."""
        _, Xf, routes = self._routes(X)
        out = np.zeros((Xf.shape[0], self.classes_.size))
        for g, est, idx in routes:
            if est is None:
                c = self.constant_[g] if g != "pooled" else self.classes_[0]
                out[idx, int(np.searchsorted(self.classes_, c))] = 1.0
            else:
                cols = np.searchsorted(self.classes_, est.classes_)
                out[np.ix_(idx, cols)] = est.predict_proba(Xf[idx])
        return out

    def to_rust(self, feature_names: Sequence[str] | None = None) -> GaitModels:
        """Every gait's classifier exported to a Rust predictor (:func:`export_estimator`),
        as :class:`GaitModels`. ``feature_names``: the names of the features without the
        gait column."""
        check_is_fitted(self)
        models: dict[float, Any] = {}
        for g in self.gaits_.tolist():
            est = self.estimators_[g]
            models[g] = None if est is None else export_estimator(est, feature_names)
        return GaitModels(
            gait_column=self._column(int(self.n_features_in_)),
            n_features_in=int(self.n_features_in_),
            models=models,
            constant={g: self.constant_[g] for g in self.constant_},
        )


def export_estimator(est: Any, feature_names: Sequence[str] | None = None) -> Any:
    """A fitted estimator as hexfeat's Rust predictor, by
    :func:`hexfeat.models.exported.export_sklearn`, its features named ``feature_names``
    (default ``f0, f1, ...``)."""
    names = None if feature_names is None else [str(n) for n in feature_names]
    if names is None:
        final = est.steps[-1][1] if isinstance(est, Pipeline) else est
        names = [f"f{i}" for i in range(int(getattr(final, "n_features_in_", 0)))]
    return export_sklearn(est, names)


def _model_from_json(text: str) -> Any:
    return model_from_json(text, "<a model inside a gait-models file>")


#: Largest :class:`GaitModels` file read (as ``hexfeat.load_model``'s default).
MAX_GAIT_MODELS_BYTES = 256 << 20
#: Most columns of a :class:`GaitModels` input (the limit of features per config).
MAX_GAIT_MODELS_COLUMNS = 10**7 + 1


def _int_field(p: Path, name: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ModelFormatError(f"{p}: {name}: expected an integer, got {v!r}")
    if not lo <= v <= hi:
        raise ModelFormatError(f"{p}: {name}: {v} is not in [{lo}, {hi}]")
    return v


def _finite(v: Any) -> bool:
    """``v`` is a number (not a bool) a float64 holds finitely: not NaN, not infinite,
    not an integer beyond float range."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _is_label(c: Any) -> bool:
    """A class label a file may hold: a string or a finite number."""
    return isinstance(c, str) or _finite(c)


def _gait_entries(
    p: Path, doc: dict[str, Any], n_features: int
) -> tuple[dict[float, Any], dict[float, Any]]:
    """The models and constants of the ``gaits`` of a :class:`GaitModels` file, each
    entry checked: a finite, distinct gait code; a model of ``n_features`` features or
    ``null`` with a ``constant`` class."""
    entries = doc.get("gaits")
    if not isinstance(entries, list) or not entries:
        raise ModelFormatError(f"{p}: gaits: expected a non-empty list of gait entries")
    models: dict[float, Any] = {}
    constant: dict[float, Any] = {}
    for i, e in enumerate(entries):
        where = f"{p}: gaits[{i}]"
        if not isinstance(e, dict):
            raise ModelFormatError(f"{where}: expected an object, got {type(e).__name__}")
        extra = sorted(set(e) - {"gait", "model", "constant"})
        if extra or "gait" not in e or "model" not in e:
            raise ModelFormatError(
                f"{where}: expected the keys 'gait', 'model' and 'constant', got {sorted(e)}"
            )
        g = e["gait"]
        if not _finite(g):
            raise ModelFormatError(f"{where}.gait: expected a finite gait code, got {g!r}")
        g = float(g)
        if g in models:
            raise ModelFormatError(f"{where}.gait: gait code {g!r} is given twice")
        text, c = e["model"], e.get("constant")
        if text is None:
            if not _is_label(c):
                raise ModelFormatError(
                    f"{where}.constant: a gait without a model needs its one class (a string "
                    f"or a finite number), got {c!r}"
                )
            models[g], constant[g] = None, c
            continue
        if not isinstance(text, str):
            raise ModelFormatError(
                f"{where}.model: expected a model file's text, got {type(text).__name__}"
            )
        try:
            model = _model_from_json(text)
        except HexfeatError as exc:
            raise ModelFormatError(f"{where}.model: {exc}") from exc
        n_in = int(getattr(model, "n_features_in_", -1))
        if n_in != n_features:
            raise ModelFormatError(
                f"{where}.model: a model of {n_in} features, but the gait models take "
                f"n_features_in - 1 = {n_features} features besides the gait column"
            )
        models[g] = model
        if c is not None:
            if not _is_label(c):
                raise ModelFormatError(f"{where}.constant: expected a class label, got {c!r}")
            constant[g] = c
    return models, constant


@dataclass
class GaitModels:
    """The exported per-gait predictors of a :class:`GaitConditionedClassifier`:
    ``models`` gait code -> Rust predictor (``None`` for a one-class gait, answered by
    ``constant``). :meth:`predict` routes rows as the classifier does; :meth:`save`
    writes one JSON file holding every model's own file text."""

    gait_column: int
    n_features_in: int
    models: dict[float, Any]
    constant: dict[float, Any] = field(default_factory=dict)

    def predict(self, X: Any) -> npt.NDArray[Any]:
        """The class of each row, by its gait's Rust predictor."""
        Xa = np.asarray(X, dtype=np.float64)
        if Xa.ndim != 2 or Xa.shape[1] != self.n_features_in:
            raise InputError(
                f"X: expected shape (n, {self.n_features_in}) with the gait in column "
                f"{self.gait_column}, got {Xa.shape}"
            )
        gait = Xa[:, self.gait_column]
        Xf = np.delete(Xa, self.gait_column, axis=1)
        out: list[Any] = [None] * Xa.shape[0]
        for i in np.flatnonzero(~np.isin(gait, list(self.models))).tolist():
            raise InputError(f"X[{i}, {self.gait_column}]: unknown gait code {float(gait[i])!r}")
        for g, model in self.models.items():
            idx = np.flatnonzero(gait == g)
            if not idx.size:
                continue
            pred = [self.constant[g]] * idx.size if model is None else model.predict(Xf[idx])
            for k, p in zip(idx.tolist(), list(pred), strict=True):
                out[k] = p
        return np.asarray(out)

    def to_json(self) -> str:
        """The file text: format, version, gait column, and each gait's model text."""
        entries = []
        for g, m in self.models.items():
            entries.append(
                {
                    "gait": g,
                    "model": None if m is None else m.to_json(),
                    "constant": _jsonable(self.constant.get(g)),
                }
            )
        doc = {
            "format": GAIT_MODELS_FORMAT,
            "version": 1,
            "gait_column": self.gait_column,
            "n_features_in": self.n_features_in,
            "gaits": entries,
        }
        return json.dumps(doc, indent=1) + "\n"

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_json` to ``path``."""
        Path(path).write_text(self.to_json(), encoding="utf-8")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GaitModels:
        """Read a file written by :meth:`save`. A file that is not one, or that holds
        what :meth:`predict` cannot use (a gait code that is not a finite number or is
        given twice, no gait, a gait column outside the columns, a model of another
        feature count), is a :class:`~hexfeat.ModelFormatError` naming the file and the
        field; a file over 256 MiB is refused unread."""
        p = Path(path)
        try:
            if p.is_dir():
                raise ModelFormatError(f"{p}: a directory, not a gait models file")
            size = p.stat().st_size
            if size > MAX_GAIT_MODELS_BYTES:
                raise ModelFormatError(
                    f"{p}: {size} bytes, over the {MAX_GAIT_MODELS_BYTES} a gait models file "
                    "may have"
                )
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ModelFormatError(f"{p}: not a JSON file (not UTF-8: {exc})") from exc
        try:
            doc = json.loads(text)  # NaN and Infinity are refused by the field checks
        except RecursionError as exc:
            raise ModelFormatError(f"{p}: not a gait models file (nested too deeply)") from exc
        except ValueError as exc:
            raise ModelFormatError(f"{p}: not a JSON file ({exc})") from exc
        if not isinstance(doc, dict) or doc.get("format") != GAIT_MODELS_FORMAT:
            raise ModelFormatError(f"{p}: expected format {GAIT_MODELS_FORMAT!r}")
        version = doc.get("version")
        if isinstance(version, bool) or not isinstance(version, int) or version != 1:
            raise ModelFormatError(f"{p}: unsupported version {version!r}")
        extra = sorted(set(doc) - {"format", "version", "gait_column", "n_features_in", "gaits"})
        if extra:
            raise ModelFormatError(f"{p}: unknown fields {extra}")
        n_in = _int_field(p, "n_features_in", doc.get("n_features_in"), 2, MAX_GAIT_MODELS_COLUMNS)
        col = _int_field(p, "gait_column", doc.get("gait_column"), -n_in, n_in - 1)
        models, constant = _gait_entries(p, doc, n_in - 1)
        return cls(col % n_in, n_in, models, constant)


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return v


# -- PCA -----------------------------------------------------------------------------


def pca_components(X: Any, share: float = 0.9) -> int:
    """The number of principal components of the z-scored ``X`` that explain at least
    ``share`` of the variance."""
    from sklearn.decomposition import PCA

    Xa = np.asarray(X, dtype=np.float64)
    if not 0.0 < share <= 1.0:
        raise InputError(f"share: expected a number in (0, 1], got {share!r}")
    if Xa.ndim != 2 or Xa.shape[0] < 2:
        raise InputError(f"X: expected a 2-D matrix of two or more rows, got {Xa.shape}")
    Xs = StandardScaler().fit_transform(Xa)
    ratio = PCA().fit(Xs).explained_variance_ratio_
    return int(np.searchsorted(np.cumsum(ratio), share - 1e-12) + 1)


# -- the accuracy table --------------------------------------------------------------


@dataclass
class ModalityTable:
    """Mean CV accuracy (0..1) by row (pooled, per gait, ...) and column (all modalities,
    each alone), for the SVM and naive Bayes; ``runs`` x ``folds`` CV."""

    rows: list[str]
    columns: list[str]
    svm: dict[str, dict[str, float]]
    nb: dict[str, dict[str, float]]
    n_samples: dict[str, int]
    runs: int
    folds: int

    def to_text(self) -> str:
        """The table as text: SVM accuracy % with naive Bayes in brackets."""
        w = max(len(r) for r in self.rows) + 2
        head = "".ljust(w) + "".join(c.rjust(14) for c in self.columns) + "      n"
        lines = [
            f"accuracy %, SVM (naive Bayes), {self.runs} x {self.folds}-fold CV",
            head,
        ]
        for r in self.rows:
            cells = "".join(
                f"{100 * self.svm[r][c]:.1f} ({100 * self.nb[r][c]:.1f})".rjust(14)
                for c in self.columns
            )
            lines.append(r.ljust(w) + cells + f"{self.n_samples[r]:7d}")
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict[str, Any]:
        """A JSON-safe dict."""
        return {
            "rows": self.rows,
            "columns": self.columns,
            "svm": self.svm,
            "naive_bayes": self.nb,
            "n_samples": self.n_samples,
            "runs": self.runs,
            "folds": self.folds,
        }


def _cv_mean(
    est: Any, X: Array, y: npt.NDArray[Any], runs: int, folds: int, seed: int, jobs: int
) -> float:
    cv = cross_validate_predictions(
        est, X, y, scheme="stratified", k=folds, repeats=runs, seed=seed, n_jobs=jobs
    )
    return cv.mean_fold_accuracy()


def accuracy_table(
    X: Any,
    y: Any,
    gaits: Sequence[Any],
    names: Sequence[str],
    *,
    pooled_gaits: Sequence[Any] | None = None,
    runs: int = 10,
    folds: int = 10,
    seed: int = 0,
    n_jobs: int | None = None,
    modality: Callable[[str], str] = modality_of,
    progress: Callable[[str], None] | None = None,
) -> ModalityTable:
    """Table 2/3 of Hoffmann et al. 2014: mean accuracy of ``runs`` runs of
    ``folds``-fold stratified CV (:func:`hexfeat.evaluation.folds.cross_validate_predictions`,
    the mean of the folds' accuracies), the SVM (:func:`rbf_svm`) and naive Bayes
    (:func:`naive_bayes`), with all features and with each modality's alone.

    Rows: ``pooled`` (one classifier for the samples of all ``pooled_gaits``, default
    every gait), ``per-gait`` (a :class:`GaitConditionedClassifier` on the same
    samples: one classifier per gait), then each gait alone (trained and tested on
    that gait's samples). ``progress`` is called with each row's name as it starts.
    """
    lay = table_layout(X, y, gaits, names, pooled_gaits, modality)
    svm: dict[str, dict[str, float]] = {r: {} for r in lay.rows}
    nb: dict[str, dict[str, float]] = {r: {} for r in lay.rows}
    jobs = 1 if n_jobs is None else n_jobs
    started: set[str] = set()
    for r, c, Xc, yc in lay.cells():
        if progress is not None and r not in started:
            progress(r)
        started.add(r)
        if r == "per-gait":
            Xg, _ = with_gait(Xc, list(lay.gaits[lay.mask(r)]))
            s_est: Any = GaitConditionedClassifier(rbf_svm())
            n_est: Any = GaitConditionedClassifier(naive_bayes())
            svm[r][c] = _cv_mean(s_est, Xg, yc, runs, folds, seed, jobs)
            nb[r][c] = _cv_mean(n_est, Xg, yc, runs, folds, seed, jobs)
        else:
            svm[r][c] = _cv_mean(rbf_svm(), Xc, yc, runs, folds, seed, jobs)
            nb[r][c] = _cv_mean(naive_bayes(), Xc, yc, runs, folds, seed, jobs)
    n_samples = {r: lay.n_samples(r) for r in lay.rows}
    return ModalityTable(lay.rows, lay.columns, svm, nb, n_samples, runs, folds)
