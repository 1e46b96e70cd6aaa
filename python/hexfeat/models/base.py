"""The one face of every exported classifier.

:class:`ExportedModel` is the base of :class:`~hexfeat.LinearOvoSvm`,
:class:`~hexfeat.KernelOvoSvm`, :class:`~hexfeat.GaussianNaiveBayes`,
:class:`~hexfeat.LogisticClassifier`, :class:`~hexfeat.GradientBoostedTrees` and
:class:`~hexfeat.PerGaitModel`: a Python object
over a native (Rust) model, with what they all offer stated once — the labels
(``classes_``), the width (``n_features_in_``), the scaler, the description of the
features (the servo ``config`` or a :class:`~hexfeat.FeatureSet`, ``feature_names``,
``metadata``) and the checks that refuse features of another set, ``predict``,
``predict_proba`` and the novelty score (with the file's calibration map and novelty
score, ``with_extras``), and the model file (``to_json``/``from_json``/``save``/``load``,
``docs/model-format.md``). A subclass adds its estimator's own attributes and scores
(``decision_function``, ``predict_log_proba``) and names its native type, by which
:func:`wrap_native` (``load_model``'s one dispatch) finds it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import FeatureMismatchError, InputError, ModelError, ModelFormatError
from hexfeat.features.channels import Segments
from hexfeat.features.featureset import FeatureSet
from hexfeat.features.servo import FeatureConfig

__all__ = ["ExportedModel", "model_path", "wrap_native"]

Array = npt.NDArray[np.float64]
_M = TypeVar("_M", bound="ExportedModel")


def model_path(path: Any) -> str:
    """``path`` as a ``str`` (any ``os.PathLike[str]``); :class:`InputError` otherwise."""
    p = os.fspath(path)
    if not isinstance(p, str):
        raise InputError(f"path: expected a str or os.PathLike[str] path, got {p!r}")
    if os.path.isdir(p):
        raise ModelFormatError(f"model file {p}: a directory, not a model file")
    return p


def _without_names(d: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if k != "names"}


#: Each native model class's Python class (every subclass naming its ``_native_type``).
_BY_NATIVE: dict[type, type[ExportedModel]] = {}


def wrap_native(native: Any) -> ExportedModel:
    """A native model object as its Python class (the one place that knows which is
    which: every :class:`ExportedModel` subclass registers its ``_native_type``)."""
    cls = _BY_NATIVE.get(type(native))
    if cls is None:
        raise ModelError(f"model: {type(native).__name__} is not a native hexfeat model")
    return cls(native)


class ExportedModel:
    """The shared face of the exported models over a native one (see the module)."""

    __slots__ = ("_classes", "_native")
    #: The native class a subclass wraps (``from_json`` and ``load`` build it).
    _native_type: Any = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls._native_type is not None:
            _BY_NATIVE[cls._native_type] = cls

    def __init__(self, native: Any) -> None:
        self._native = native
        self._classes = np.asarray(native.classes)

    @property
    def classes_(self) -> npt.NDArray[Any]:
        """Class labels, sorted, as the estimator's ``classes_``."""
        return self._classes

    @property
    def n_features_in_(self) -> int:
        """The width of a feature vector (scikit-learn's name)."""
        n: int = self._native.n_features
        return n

    @property
    def n_features(self) -> int:
        """The width of a feature vector (the native model's name)."""
        return self.n_features_in_

    @property
    def scaler_mean(self) -> npt.NDArray[np.float64] | None:
        m: npt.NDArray[np.float64] | None = self._native.scaler_mean
        return m

    @property
    def scaler_scale(self) -> npt.NDArray[np.float64] | None:
        s: npt.NDArray[np.float64] | None = self._native.scaler_scale
        return s

    def _rows(self, X: Any) -> npt.NDArray[np.float64]:
        x = as_f64("X", X, (1, 2))
        return x.reshape(1, -1) if x.ndim == 1 else x

    def predict(self, X: Any) -> npt.NDArray[Any]:
        """Predicted labels of ``X`` (``(n, n_features)``; a 1-D ``X`` is one row)."""
        if type(X) is np.ndarray:
            # The fast path: a C-contiguous float64 vector of the model's width is read
            # in place (None for anything else, which the general path converts and
            # checks, with its errors).
            j: int | None = self._native.predict_one(X)
            if j is not None:
                return self._classes[j : j + 1]
        x = as_f64("X", X, (1, 2))
        if x.ndim == 1:
            i = self._native.predict_index(x)
            return self._classes[i : i + 1]
        out: npt.NDArray[Any] = self._classes.take(self._native.predict_indices(x))
        return out

    @property
    def has_proba(self) -> bool:
        """Whether :meth:`predict_proba` is defined: the model's own probabilities
        (naive Bayes, logistic regression) or a calibration map in its file."""
        return bool(self._native.has_proba)

    @property
    def has_calibration(self) -> bool:
        """Whether the model file carries a calibration map of the scores."""
        return bool(self._native.has_calibration)

    @property
    def novelty_threshold(self) -> float | None:
        """The novelty score above which a window is unknown (None without a score)."""
        t: float | None = self._native.novelty_threshold
        return t

    def predict_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Class probabilities ``(n, n_classes)`` (columns in ``classes_`` order), in
        Rust: the calibration map of the scores when the model file carries one
        (:func:`hexfeat.calibrate`), else the model's own (``GaussianNB`` and
        ``LogisticRegression``'s ``predict_proba``). An SVM without a calibration map
        raises :class:`~hexfeat.ModelError`. A 1-D ``X`` is one row."""
        p: npt.NDArray[np.float64] = self._native.calibrated_proba(self._rows(X))
        return p

    def novelty_score(self, X: Any) -> npt.NDArray[np.float64]:
        """The novelty score ``(n,)`` of ``X`` in Rust (larger is stranger; above
        :attr:`novelty_threshold` is unknown). Needs a model carrying a score
        (:func:`hexfeat.with_novelty`)."""
        s: npt.NDArray[np.float64] = self._native.novelty_score(self._rows(X))
        return s

    def proba_and_novelty(self, X: Any) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``(predict_proba(X), novelty_score(X))`` in one call into Rust (what a robot
        asks of each window; cheaper than the two calls)."""
        if type(X) is np.ndarray:
            # The fast path of :meth:`predict`'s kind: a C-contiguous float64 vector of
            # the model's width is read in place (the same computation; None for
            # anything else, which the general path converts and checks).
            one = self._native.proba_and_novelty_one(X)
            if one is not None:
                p, s = one
                if s is None:
                    self._threshold()
                return p, s
        p, s = self._native.proba_and_novelty(self._rows(X))
        if s is None:
            self._threshold()  # raises, naming the missing novelty score
        return p, s

    def predict_or_unknown(self, X: Any, unknown: Any = "unknown") -> npt.NDArray[Any]:
        """Labels of ``X`` as :meth:`predict`, with ``unknown`` (default ``"unknown"``)
        where the novelty score is above the threshold (an object array)."""
        labels = np.asarray(self.predict(X), dtype=object)
        out: npt.NDArray[Any] = np.where(self.novelty_score(X) > self._threshold(), unknown, labels)
        return out

    def _threshold(self) -> float:
        t = self.novelty_threshold
        if t is None:
            raise ModelError(
                "novelty: this model carries no novelty score (hexfeat.with_novelty(...))"
            )
        return t

    def with_extras(
        self: _M,
        calibration: dict[str, Any] | None = None,
        novelty: dict[str, Any] | None = None,
    ) -> _M:
        """The same model carrying a calibration map and/or a novelty score (the
        ``calibration`` and ``novelty`` objects of ``docs/model-format.md``); what the
        model already carries is kept unless replaced. Checked in Rust
        (:class:`~hexfeat.ModelError` naming the field)."""
        own = json.loads(self.to_json())["model"]
        cal = calibration if calibration is not None else own.get("calibration")
        nov = novelty if novelty is not None else own.get("novelty")
        native = _native.model_with_extras(
            self.to_json(),
            None if cal is None else json.dumps(cal),
            None if nov is None else json.dumps(nov),
        )
        return type(self)(native)

    def to_json(self) -> str:
        """The model file's text (``docs/model-format.md``)."""
        text: str = self._native.to_json()
        return text

    @classmethod
    def from_json(cls: type[_M], text: str, path: str = "<string>") -> _M:
        """Parse a model file's text of this class's format (``path`` labels errors)."""
        return cls(cls._native_type.from_json(text, path))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model file (UTF-8 JSON, ``docs/model-format.md``). The checksum is
        an integrity check against accidents, not a signature."""
        Path(path).write_text(self.to_json(), encoding="utf-8")

    @classmethod
    def load(cls: type[_M], path: str | os.PathLike[str], max_bytes: int | None = None) -> _M:
        """Read a model file of this class's format written by :meth:`save` (a file over
        ``max_bytes``, default 256 MiB, is refused unread; an edited, truncated or
        other-format file is a :class:`~hexfeat.ModelFormatError`)."""
        return cls(cls._native_type.load(model_path(path), max_bytes))

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, ExportedModel)
            and type(other) is type(self)
            and self.to_json() == other.to_json()
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        classes = ", ".join(repr(c) for c in self._classes.tolist())
        return f"{type(self).__name__}(classes=[{classes}], n_features={self.n_features_in_})"

    def _described(self) -> Any:
        """The native model (``self._native`` of the class using the mixin)."""
        return self.__getattribute__("_native")

    @property
    def feature_names(self) -> list[str]:
        """One name per feature, in the model's order."""
        return list(self._described().feature_names)

    @property
    def metadata(self) -> dict[str, str]:
        return dict(self._described().metadata)

    @property
    def config(self) -> FeatureConfig | None:
        """The servo-feature config the model was trained on (None for other features)."""
        cfg: FeatureConfig | None = self._described().config
        return cfg

    @property
    def feature_set(self) -> FeatureSet | None:
        """The :class:`FeatureSet` the model expects (None when it has none)."""
        text = self._described().feature_set
        if text is None:
            return None
        return FeatureSet.from_dict(json.loads(text))

    def check_feature_names(self, names: Sequence[str]) -> None:
        """Raise :class:`~hexfeat.errors.FeatureMismatchError` naming the first
        difference between ``names`` and the model's feature names."""
        own = self.feature_names
        got = [str(n) for n in names]
        if got == own:  # equal lists compare in C; the loop names the difference
            return
        for i, (a, b) in enumerate(zip(own, got, strict=False)):
            if a != b:
                raise FeatureMismatchError(
                    f"feature names: feature {i} is {b!r}, the model expects {a!r}"
                )
        if len(got) != len(own):
            raise FeatureMismatchError(
                f"feature names: got {len(got)} features, the model expects {len(own)}"
            )

    def check_feature_set(self, feature_set: FeatureSet | FeatureConfig) -> None:
        """Raise :class:`~hexfeat.errors.FeatureMismatchError` unless ``feature_set``
        makes the features this model expects: the same extractors, channels and rate
        (and names, once known) for a :class:`FeatureSet`, the same config for a
        :class:`~hexfeat.FeatureConfig`."""
        if isinstance(feature_set, FeatureConfig):
            own_cfg = self.config
            if own_cfg is None:
                raise FeatureMismatchError(
                    "feature set: the model was not trained on hexfeat servo window features"
                )
            if own_cfg != feature_set:
                raise FeatureMismatchError(
                    f"feature set: the model was trained with {own_cfg!r}, not {feature_set!r}"
                )
            return
        if not isinstance(feature_set, FeatureSet):
            raise InputError(
                f"feature_set: expected a hexfeat.FeatureSet or FeatureConfig, got {feature_set!r}"
            )
        own = self.feature_set
        if own is None:
            raise FeatureMismatchError(
                "feature set: the model carries no feature set (it was exported without one)"
            )
        a, b = _without_names(own.to_dict()), _without_names(feature_set.to_dict())
        if a["rate_hz"] != b["rate_hz"]:
            raise FeatureMismatchError(
                f"feature set: rate {b['rate_hz']!r} Hz, the model expects {a['rate_hz']!r} Hz"
            )
        if a["extractors"] != b["extractors"]:
            for i, (ea, eb) in enumerate(zip(a["extractors"], b["extractors"], strict=False)):
                if ea != eb:
                    raise FeatureMismatchError(
                        f"feature set: extractor {i} is {eb!r}, the model expects {ea!r}"
                    )
            raise FeatureMismatchError(
                f"feature set: {len(b['extractors'])} extractors, the model expects "
                f"{len(a['extractors'])}"
            )
        if feature_set.names is not None:
            self.check_feature_names(feature_set.names)

    def features(self, segments: Segments | Sequence[Segments]) -> Array:
        """``X`` of ``segments`` computed with the model's own feature set, checked to
        give the model's feature names."""
        own = self.feature_set
        if own is None:
            raise FeatureMismatchError(
                "feature set: the model carries no feature set (it was exported without one)"
            )
        own.names = None  # the names of this recording are checked against the model's
        X, names = own.transform(segments)
        self.check_feature_names(names)
        return X

    def predict_features(self, segments: Segments | Sequence[Segments]) -> npt.NDArray[Any]:
        """Labels of ``segments`` (from :func:`hexfeat.cut_windows` and friends), their
        features computed with the model's own feature set."""
        return self.predict(self.features(segments))
