"""The linear one-vs-one SVM (docs/math.md §2): exported from scikit-learn, run in Rust."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ModelError
from hexfeat.features.featureset import FeatureSet, feature_set_json
from hexfeat.features.servo import FeatureConfig, recording_features, window_features
from hexfeat.models.base import ExportedModel

__all__ = ["LinearOvoSvm", "check_labels"]

FORMAT_DOC = """\
A model file is UTF-8 JSON:

    {
      "format": "hexfeat-linear-ovo-svm",
      "version": 1,
      "checksum": "fnv1a64:<hex of the compact JSON of 'model'>",
      "model": {
        "classes": [...],            # labels, int or str, sorted as classes_
        "config": {...} | null,      # the FeatureConfig the features were made with
        "feature_names": [...],      # one per feature, in layout order
        "scaler": {"mean": [...], "scale": [...]} | null,
        "pairs": [[0, 1], ...],      # one-vs-one class pairs, lexicographic
        "coef": [[...], ...],        # (n_pairs, n_features) weights on z-scored features
        "intercept": [...],          # (n_pairs,)
        "metadata": {"key": "value"}
      }
    }
"""


def check_labels(arg: str, labels: Any) -> list[int] | list[str]:
    """The distinct labels of ``labels``, in first-seen order, checked against the one rule.

    Labels are all strings (``str``/``numpy.str_``) or all integers (``int``/NumPy
    integers, not ``bool``). Booleans, floats, other objects and a mix of strings and
    integers raise :class:`ModelError` naming ``arg`` (``"classes_"`` for a model,
    ``"y"`` for training labels). The same rule holds on export, in the native model
    and when a model file is loaded.
    """
    values = np.asarray(labels) if not isinstance(labels, np.ndarray) else labels
    kind = values.dtype.kind
    if kind == "U":
        return [str(v) for v in dict.fromkeys(values.ravel().tolist())]
    if kind in "iu":
        return [int(v) for v in dict.fromkeys(values.ravel().tolist())]
    if kind != "O":
        raise ModelError(
            f"{arg}: labels must be all integers or all strings, got dtype {values.dtype}"
        )
    distinct = list(dict.fromkeys(values.ravel().tolist()))
    for v in distinct:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, str, np.integer)):
            raise ModelError(f"{arg}: labels must be all integers or all strings, got {v!r}")
    n_str = sum(isinstance(v, str) for v in distinct)
    if 0 < n_str < len(distinct):
        raise ModelError(
            f"{arg}: labels must be all integers or all strings, got {n_str} strings and "
            f"{len(distinct) - n_str} integers"
        )
    if n_str:
        return [str(v) for v in distinct]
    return [int(v) for v in distinct]


class LinearOvoSvm(ExportedModel):
    """A linear one-vs-one SVM, predicting in Rust exactly as ``SVC(kernel="linear")``.

    Build it with :meth:`from_sklearn` (or :meth:`hexfeat.TerrainClassifier.export`),
    save it with :meth:`save` and read it back, in Python or Rust, with :meth:`load`.
    The file holds the classes, the scaler, the weights and the feature config with
    the feature names, so the model knows which features it expects.
    """

    __slots__ = ()
    _native_type = _native.LinearOvoSvm

    # construction -------------------------------------------------------------------
    @classmethod
    def from_sklearn(
        cls,
        svc: Any,
        scaler: Any = None,
        config: FeatureConfig | None = None,
        *,
        feature_names: Sequence[str] | None = None,
        metadata: Mapping[str, str] | None = None,
        feature_set: FeatureSet | None = None,
    ) -> LinearOvoSvm:
        """Export a fitted ``sklearn.svm.SVC(kernel="linear")`` and optional ``StandardScaler``.

        ``config`` is the :class:`FeatureConfig` the features were computed with; it
        defaults to ``FeatureConfig()`` (660 features) unless ``feature_names`` is given,
        in which case the model describes a feature set of your own. ``feature_set``
        is the :class:`~hexfeat.FeatureSet` the features come from (its names are the
        default ``feature_names``); the model then refuses features of another set.
        """
        if not hasattr(svc, "support_vectors_") or not hasattr(svc, "classes_"):
            raise ModelError(f"svc: expected a fitted sklearn.svm.SVC, got {type(svc).__name__}")
        if getattr(svc, "kernel", None) != "linear":
            raise ModelError(
                f"svc: only kernel='linear' can be exported, got kernel={svc.kernel!r}"
            )
        coef = svc.coef_
        if hasattr(coef, "toarray"):
            coef = coef.toarray()
        coef = as_f64("svc.coef_", coef, 2)
        intercept = as_f64("svc.intercept_", svc.intercept_, 1)
        classes = check_labels("classes_", svc.classes_)
        mean = scale = None
        if scaler is not None:
            if not hasattr(scaler, "n_features_in_"):
                raise ModelError(
                    f"scaler: expected a fitted StandardScaler, got {type(scaler).__name__}"
                )
            n = coef.shape[1]
            m = getattr(scaler, "mean_", None)
            s = getattr(scaler, "scale_", None)
            mean = np.zeros(n) if m is None else as_f64("scaler.mean_", m, 1)
            scale = np.ones(n) if s is None else as_f64("scaler.scale_", s, 1)
        if feature_names is None and feature_set is not None and feature_set.names is not None:
            feature_names = feature_set.names
        fs_json = feature_set_json(feature_set)
        if config is None and feature_names is None:
            config = FeatureConfig()
        meta = {"exported_from": f"sklearn {type(svc).__name__}(C={svc.C!r})"}
        meta.update(dict(metadata or {}))
        native = _native.LinearOvoSvm(
            classes,
            coef,
            intercept,
            mean,
            scale,
            config,
            None if feature_names is None else [str(n) for n in feature_names],
            meta,
            fs_json,
        )
        return cls(native)

    # properties ----------------------------------------------------------------------
    @property
    def n_pairs(self) -> int:
        """Number of decision columns: ``C(C-1)/2``, or 1 for two classes."""
        n: int = self._native.n_pairs
        return n

    @property
    def pairs(self) -> list[tuple[int, int]]:
        """Class index pairs ``(i, j)`` of the decision columns."""
        return [(int(i), int(j)) for i, j in self._native.pairs]

    @property
    def coef_(self) -> npt.NDArray[np.float64]:
        w: npt.NDArray[np.float64] = self._native.coef
        return w

    @property
    def intercept_(self) -> npt.NDArray[np.float64]:
        b: npt.NDArray[np.float64] = self._native.intercept
        return b

    # prediction ----------------------------------------------------------------------
    def decision_function(self, X: Any) -> npt.NDArray[np.float64]:
        """One-vs-one decision values, shape ``(n, n_pairs)``; a 1-D ``X`` is one row.

        Column ``p`` is ``w_p . z + b_p`` for pair ``pairs[p]``; positive means the
        pair's first class, zero or negative its second. For two classes the sign is
        scikit-learn's: ``d >= 0`` means ``classes_[1]``. A decision that overflows
        for finite ``X`` (features near 1e308) raises :class:`ModelError` naming the row.
        """
        d: npt.NDArray[np.float64] = self._native.decision_function(self._rows(X))
        return d

    def check_config(self, config: FeatureConfig) -> None:
        """Raise :class:`ModelError` unless ``config`` is the config the model was trained on."""
        own = self.config
        if own is None:
            raise ModelError("config: this model was not trained on hexfeat window features")
        if own != config:
            raise ModelError(f"config: the model was trained with {own!r}, not {config!r}")

    def predict_window(self, t: Any, goal: Any, actual: Any, t_start: float) -> Any:
        """Features of one window with the model's own config, then its predicted label."""
        cfg = self._own_config()
        return self.predict(window_features(t, goal, actual, t_start, cfg))[0]

    def predict_recording(
        self, t: Any, goal: Any, actual: Any, hop: float | None = None, **kwargs: Any
    ) -> tuple[npt.NDArray[Any], npt.NDArray[np.float64]]:
        """Labels of every window of a recording: ``(labels, starts)``."""
        X, starts = recording_features(t, goal, actual, self._own_config(), hop, **kwargs)
        if len(starts) == 0:
            return self._classes[:0], starts
        return self.predict(X), starts

    def _own_config(self) -> FeatureConfig:
        cfg = self.config
        if cfg is None:
            raise ModelError("config: this model was not trained on hexfeat window features")
        return cfg
