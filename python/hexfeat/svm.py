"""The linear one-vs-one SVM predictor (spec §2), exported from scikit-learn, run in Rust."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ModelError, ModelFormatError
from hexfeat.features import FeatureConfig, recording_features, window_features

__all__ = ["LinearOvoSvm"]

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


def _label(value: Any) -> int | str:
    if isinstance(value, (bool, np.bool_)):
        raise ModelError(f"classes: boolean labels are not supported, got {value!r}")
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (str, np.str_)):
        return str(value)
    raise ModelError(f"classes: labels must be integers or strings, got {value!r}")


class LinearOvoSvm:
    """A linear one-vs-one SVM, predicting in Rust exactly as ``SVC(kernel="linear")``.

    Build it with :meth:`from_sklearn` (or :meth:`hexfeat.TerrainClassifier.export`),
    save it with :meth:`save` and read it back, in Python or Rust, with :meth:`load`.
    The file holds the classes, the scaler, the weights and the feature config with
    the feature names, so the model knows which features it expects.
    """

    __slots__ = ("_classes", "_native")

    def __init__(self, native: _native.OvoSvm) -> None:
        self._native = native
        self._classes = np.asarray(native.classes)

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
    ) -> LinearOvoSvm:
        """Export a fitted ``sklearn.svm.SVC(kernel="linear")`` and optional ``StandardScaler``.

        ``config`` is the :class:`FeatureConfig` the features were computed with; it
        defaults to ``FeatureConfig()`` (660 features) unless ``feature_names`` is given,
        in which case the model describes a feature set of your own.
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
        classes = [_label(c) for c in svc.classes_]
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
        if config is None and feature_names is None:
            config = FeatureConfig()
        if config is not None and coef.shape[1] != config.n_features:
            raise ModelError(
                f"svc: was fitted on {coef.shape[1]} features, but config gives "
                f"{config.n_features}; pass the FeatureConfig the features were made with"
            )
        meta = {"exported_from": f"sklearn {type(svc).__name__}(C={svc.C!r})"}
        meta.update(dict(metadata or {}))
        native = _native.OvoSvm(
            classes,
            coef,
            intercept,
            mean,
            scale,
            config,
            None if feature_names is None else [str(n) for n in feature_names],
            meta,
        )
        return cls(native)

    # properties ----------------------------------------------------------------------
    @property
    def classes_(self) -> npt.NDArray[Any]:
        """Class labels, sorted, as ``SVC.classes_``."""
        return self._classes

    @property
    def n_features_in_(self) -> int:
        return self._native.n_features

    @property
    def n_pairs(self) -> int:
        """Number of decision columns: ``C(C-1)/2``, or 1 for two classes."""
        return self._native.n_pairs

    @property
    def pairs(self) -> list[tuple[int, int]]:
        """Class index pairs ``(i, j)`` of the decision columns."""
        return self._native.pairs

    @property
    def coef_(self) -> npt.NDArray[np.float64]:
        return self._native.coef

    @property
    def intercept_(self) -> npt.NDArray[np.float64]:
        return self._native.intercept

    @property
    def scaler_mean(self) -> npt.NDArray[np.float64] | None:
        return self._native.scaler_mean

    @property
    def scaler_scale(self) -> npt.NDArray[np.float64] | None:
        return self._native.scaler_scale

    @property
    def config(self) -> FeatureConfig | None:
        """The feature config the model was trained on (None for a custom feature set)."""
        return self._native.config

    @property
    def feature_names(self) -> list[str]:
        return self._native.feature_names

    @property
    def metadata(self) -> dict[str, str]:
        return self._native.metadata

    def __repr__(self) -> str:
        classes = ", ".join(repr(c) for c in self._classes.tolist())
        return f"LinearOvoSvm(classes=[{classes}], n_features={self.n_features_in_})"

    # prediction ----------------------------------------------------------------------
    def _rows(self, X: Any) -> npt.NDArray[np.float64]:
        x = as_f64("X", X, (1, 2))
        return x.reshape(1, -1) if x.ndim == 1 else x

    def decision_function(self, X: Any) -> npt.NDArray[np.float64]:
        """One-vs-one decision values, shape ``(n, n_pairs)``; a 1-D ``X`` is one row.

        Column ``p`` is ``w_p . z + b_p`` for pair ``pairs[p]``; positive means the
        pair's first class (for two classes: ``classes_[1]``, as scikit-learn).
        """
        return self._native.decision_function(self._rows(X))

    def predict(self, X: Any) -> npt.NDArray[Any]:
        """Predicted labels of ``X`` (``(n, n_features)``; a 1-D ``X`` is one row)."""
        x = as_f64("X", X, (1, 2))
        if x.ndim == 1:  # the robot's case: one window, one label, no batch overhead
            i = self._native.predict_index(x)
            return self._classes[i : i + 1]
        return self._classes.take(self._native.predict_indices(x))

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

    # files ----------------------------------------------------------------------------
    def to_json(self) -> str:
        """The model file's text (see ``hexfeat.svm.FORMAT_DOC``)."""
        return self._native.to_json()

    @classmethod
    def from_json(cls, text: str, path: str = "<string>") -> LinearOvoSvm:
        return cls(_native.OvoSvm.from_json(text, path))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model file (UTF-8 JSON, format version 1)."""
        Path(path).write_text(self.to_json(), encoding="utf-8")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LinearOvoSvm:
        """Read a model file; a file of another version, truncated or edited, is a
        :class:`ModelFormatError`."""
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ModelFormatError(f"model file {p}: not UTF-8 text ({exc})") from None
        return cls.from_json(text, str(p))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, LinearOvoSvm) and self.to_json() == other.to_json()

    __hash__ = None  # type: ignore[assignment]
