"""From labelled recordings to an exported model, the scikit-learn way.

Two pieces:

* :func:`~hexfeat.features.windows.windows_dataset` turns recordings into a window-level dataset
  ``(X, y, groups)``: one row per window, the recording's label on each of its rows, and
  a group (the location) for grouped cross-validation;
* :class:`TerrainClassifier` is a scikit-learn classifier on those rows
  (``StandardScaler`` + ``SVC(kernel="linear")``, as the paper), usable in ``Pipeline``,
  ``cross_val_score`` and ``GridSearchCV``; after ``fit`` it predicts with the Rust
  :class:`~hexfeat.LinearOvoSvm` it exports.

:func:`train` does both and returns the exported model::

    model = hexfeat.train(recordings, labels)
    model.save("terrain.json")
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ModelError, NonFiniteError
from hexfeat.features.servo import FeatureConfig
from hexfeat.features.windows import windows_dataset
from hexfeat.models.linear import LinearOvoSvm, check_labels

__all__ = ["TerrainClassifier", "train", "windows_dataset"]


def _labels(y: Any, n: int) -> npt.NDArray[Any]:
    """Training labels as a 1-D array of ``n``, checked by the one label rule."""
    if y is None or isinstance(y, (str, bytes)):
        raise InputError(f"y: expected one label per row of X, got {y!r}")
    if not isinstance(y, np.ndarray):
        # an object array first, so that mixed ints and strings are seen as mixed
        y = np.asarray(list(y) if isinstance(y, Iterable) else y, dtype=object)
    if y.ndim != 1 or len(y) != n:
        raise InputError(f"y: expected {n} labels (one per row of X), got shape {y.shape}")
    check_labels("y", y)
    return np.asarray(y.tolist()) if y.dtype.kind == "O" else y


class TerrainClassifier(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """Z-scored features and a linear one-vs-one SVM, as Best et al. 2013.

    Parameters
    ----------
    C : float
        SVM regularisation (``SVC(C=...)``).
    config : FeatureConfig or None
        The feature config of the rows; ``None`` means ``FeatureConfig()``. ``fit``
        checks that ``X`` has ``config.n_features`` columns.
    scale : bool
        Z-score the features (``StandardScaler``) before the SVM.
    class_weight : dict, "balanced" or None
        Passed to ``SVC``.
    """

    def __init__(
        self,
        C: float = 1.0,
        config: FeatureConfig | None = None,
        scale: bool = True,
        class_weight: Any = None,
    ) -> None:
        self.C = C
        self.config = config
        self.scale = scale
        self.class_weight = class_weight

    def _cfg(self) -> FeatureConfig:
        return self.config if self.config is not None else FeatureConfig()

    def fit(self, X: Any, y: Any) -> TerrainClassifier:
        """Fit scaler and SVM on window rows ``X`` ``(n, n_features)`` with labels ``y``."""
        cfg = self._cfg()
        X = as_f64("X", X, 2)  # complex, bool, str or object X is refused, as in predict
        if X.shape[1] != cfg.n_features:
            raise ModelError(
                f"X: expected shape (n_windows, {cfg.n_features}) for {cfg!r}, got {X.shape}"
            )
        bad = np.argwhere(~np.isfinite(X))
        if bad.size:
            i, j = (int(v) for v in bad[0])
            raise NonFiniteError(f"X: row {i}, feature {j} is {X[i, j]} (NaN/inf)")
        y = _labels(y, len(X))
        if len(check_labels("y", y)) < 2:
            raise InputError("y: at least two classes are needed to fit a classifier")
        self.scaler_ = StandardScaler().fit(X) if self.scale else None
        Z = self.scaler_.transform(X) if self.scaler_ is not None else X
        self.svc_ = SVC(kernel="linear", C=self.C, class_weight=self.class_weight)
        self.svc_.fit(Z, y)
        self.model_ = LinearOvoSvm.from_sklearn(self.svc_, self.scaler_, cfg)
        self.classes_ = self.svc_.classes_
        self.n_features_in_ = cfg.n_features
        return self

    def _model(self) -> LinearOvoSvm:
        model: LinearOvoSvm | None = getattr(self, "model_", None)
        if model is None:
            from sklearn.exceptions import NotFittedError

            raise NotFittedError("TerrainClassifier is not fitted yet; call fit(X, y) first")
        return model

    def predict(self, X: Any) -> npt.NDArray[Any]:
        """Predicted labels, computed by the exported Rust predictor."""
        return self._model().predict(X)

    def decision_function(self, X: Any) -> npt.NDArray[np.float64]:
        """One-vs-one decision values ``(n, n_pairs)``."""
        return self._model().decision_function(X)

    def export(self, path: str | os.PathLike[str] | None = None) -> LinearOvoSvm:
        """The fitted model as a :class:`LinearOvoSvm`; saved to ``path`` if given."""
        model = self._model()
        if path is not None:
            model.save(path)
        return model


def train(
    recordings: Iterable[Any],
    labels: Sequence[Any] | None = None,
    config: FeatureConfig | None = None,
    *,
    C: float = 1.0,
    hop: float | None = None,
    path: str | os.PathLike[str] | None = None,
    on_phase_error: str = "raise",
    show_progress: bool | None = None,
) -> LinearOvoSvm:
    """Features of all windows, a fitted :class:`TerrainClassifier`, the exported model.

    Saves the model to ``path`` when given.
    """
    X, y, _ = windows_dataset(
        recordings,
        labels,
        config=config,
        hop=hop,
        on_phase_error=on_phase_error,
        show_progress=show_progress,
    )
    return TerrainClassifier(C=C, config=config).fit(X, y).export(path)
