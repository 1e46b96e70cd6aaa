"""NumPy baseline of docs/math.md §2: linear one-vs-one SVM prediction (as `SVC(kernel="linear")`).

Written from ``docs/math.md`` §2, as the speed baseline for
``hexfeat.LinearOvoSvm.predict``; vectorized over rows, no Python loop over samples:

* z-score with the scaler's mean and scale (``StandardScaler``);
* decisions ``d = Z @ coef.T + intercept``, one column per class pair ``(i, j)``, ``i < j``,
  in lexicographic order;
* more than two classes: ``d_p > 0`` is a vote for ``i``, otherwise for ``j``; most votes
  wins, a tie going to the lowest class index (``argmax`` returns the first maximum);
* two classes: scikit-learn's sign rule, ``d > 0`` means ``classes_[1]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["NumpyOvoSvm"]


class NumpyOvoSvm:
    """A linear one-vs-one SVM predictor in plain NumPy."""

    def __init__(
        self,
        classes: Any,
        coef: Any,
        intercept: Any,
        mean: Any = None,
        scale: Any = None,
    ) -> None:
        self.classes_ = np.asarray(classes)
        self.coef = np.ascontiguousarray(coef, dtype=np.float64)
        self._coef_t = np.ascontiguousarray(self.coef.T)  # (n_features, n_pairs) for matmul
        self.intercept = np.ascontiguousarray(intercept, dtype=np.float64)
        n_features = self.coef.shape[1]
        self.mean = np.zeros(n_features) if mean is None else np.asarray(mean, dtype=np.float64)
        self.scale = np.ones(n_features) if scale is None else np.asarray(scale, dtype=np.float64)
        n_classes = len(self.classes_)
        pairs = [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]
        n_pairs = 1 if n_classes == 2 else len(pairs)
        if self.coef.shape[0] != n_pairs or self.intercept.shape != (n_pairs,):
            raise ValueError(
                f"{n_classes} classes need {n_pairs} decision rows, got coef "
                f"{self.coef.shape} and intercept {self.intercept.shape}"
            )
        self.first = np.array([p[0] for p in pairs], dtype=np.intp)
        self.second = np.array([p[1] for p in pairs], dtype=np.intp)

    @classmethod
    def from_sklearn(cls, svc: Any, scaler: Any = None) -> NumpyOvoSvm:
        """From a fitted ``SVC(kernel="linear")`` and an optional fitted ``StandardScaler``."""
        coef = svc.coef_
        if hasattr(coef, "toarray"):
            coef = coef.toarray()
        mean = None if scaler is None else scaler.mean_
        scale = None if scaler is None else scaler.scale_
        return cls(svc.classes_, coef, svc.intercept_, mean, scale)

    def decision_function(self, X: Any) -> np.ndarray:
        """``(n, n_pairs)`` decisions ``w_p . z + b_p`` on the z-scored rows (1-D: one row)."""
        x = np.asarray(X, dtype=np.float64)
        if x.ndim == 1:
            x = x[None, :]
        z = x - self.mean
        z /= self.scale
        d = z @ self._coef_t
        d += self.intercept
        return d

    def predict_indices(self, X: Any) -> np.ndarray:
        """Index into ``classes_`` of the predicted class of every row."""
        d = self.decision_function(X)
        n = d.shape[0]
        n_classes = len(self.classes_)
        if n_classes == 2:
            return (d[:, 0] > 0).astype(np.intp)
        winners = np.where(d > 0, self.first, self.second)  # (n, n_pairs)
        flat = winners + n_classes * np.arange(n, dtype=np.intp)[:, None]
        votes = np.bincount(flat.ravel(), minlength=n * n_classes).reshape(n, n_classes)
        return np.argmax(votes, axis=1)  # first maximum: ties go to the lowest index

    def predict(self, X: Any) -> np.ndarray:
        """Predicted labels (``(n, n_features)``; a 1-D ``X`` is one row)."""
        return self.classes_.take(self.predict_indices(X))
