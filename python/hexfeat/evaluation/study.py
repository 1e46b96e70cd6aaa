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

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.metaestimators import available_if
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from hexfeat.errors import InputError
from hexfeat.evaluation.folds import cross_validate_predictions
from hexfeat.evaluation.selection import (
    SelectionResult,
    SelectionTable,
    forward_selection,
    modality_of,
    selection_table,
    table_layout,
)
from hexfeat.features.featureset import FeatureSet
from hexfeat.features.servo import FeatureConfig
from hexfeat.models.exported import export_sklearn, paper_naive_bayes, paper_svm
from hexfeat.models.per_gait import PerGaitModel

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

#: The exported per-gait predictors (the one model face's per-gait class).
GaitModels = PerGaitModel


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

    def to_rust(
        self,
        feature_names: Sequence[str] | None = None,
        feature_set: FeatureSet | FeatureConfig | None = None,
        *,
        metadata: Mapping[str, str] | None = None,
    ) -> PerGaitModel:
        """Every gait's classifier exported to a Rust predictor, as one
        :class:`~hexfeat.PerGaitModel` (:meth:`~hexfeat.PerGaitModel.from_sklearn`;
        a model file of the ``"hexfeat-per-gait"`` format, read by
        :func:`hexfeat.load_model` and the Rust core). ``feature_names``,
        ``feature_set``: of the features without the gait column."""
        check_is_fitted(self)
        self._column(int(self.n_features_in_))
        return PerGaitModel.from_sklearn(self, feature_names, feature_set, metadata=metadata)


def export_estimator(est: Any, feature_names: Sequence[str] | None = None) -> Any:
    """A fitted estimator as hexfeat's Rust predictor, by
    :func:`hexfeat.models.exported.export_sklearn`, its features named ``feature_names``
    (default ``f0, f1, ...``)."""
    names = None if feature_names is None else [str(n) for n in feature_names]
    if names is None:
        final = est.steps[-1][1] if isinstance(est, Pipeline) else est
        names = [f"f{i}" for i in range(int(getattr(final, "n_features_in_", 0)))]
    return export_sklearn(est, names)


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
