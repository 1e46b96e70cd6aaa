"""One classifier per gait (Hoffmann et al. 2014), run in Rust.

::

    clf = hexfeat.GaitConditionedClassifier(hexfeat.models.paper_svm()).fit(Xg, y)
    model = hexfeat.PerGaitModel.from_sklearn(clf, feature_set=fs)   # or clf.to_rust(...)
    model.save("per_gait.json")
    hexfeat.load_model("per_gait.json").predict(Xg)        # equal to clf.predict(Xg)

:class:`PerGaitModel` routes each row of ``X`` by its gait code (the value in the
column ``gait_column``) to its gait's exported model (any of the other formats: a
linear or kernel SVM, naive Bayes, logistic regression, boosted trees), with the gait
column removed, or answers it with a constant for a gait whose training samples were
all of one class — as ``GaitConditionedClassifier`` does. A gait code no gait has is an
:class:`~hexfeat.InputError` naming the row and column, unless the classifier was
fitted with ``unknown_gait="pooled"`` (then its pooled classifier answers). The
description (``feature_names``, ``feature_set``, ``config``) is that of the features
besides the gait column, the same for every gait's model. The file is the
``"hexfeat-per-gait"`` format of ``docs/model-format.md``; the Rust core and
``examples/classify-csv`` (``--gait CODE``) read it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from numbers import Real
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat.errors import ConfigError, InputError, ModelError
from hexfeat.features.channels import Segments
from hexfeat.features.featureset import FeatureSet
from hexfeat.features.servo import FeatureConfig
from hexfeat.models.base import ExportedModel, wrap_native
from hexfeat.models.exported import export_sklearn

__all__ = ["PerGaitModel", "check_gait", "gait_code"]

Label = int | str


def _label(arg: str, v: Any) -> Label:
    """A class label as a file holds it: a Python ``int`` or ``str``."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool) or not isinstance(v, (int, str)):
        raise ModelError(f"{arg}: labels must be integers or strings, got {v!r}")
    return v


class PerGaitModel(ExportedModel):
    """One exported model (or one class) per gait code, predicting in Rust as
    ``GaitConditionedClassifier`` (see the module). ``n_features_in_`` counts the gait
    column; ``feature_names`` name the other columns."""

    __slots__ = ()
    _native_type = _native.PerGaitModel

    @classmethod
    def from_sklearn(
        cls,
        clf: Any,
        feature_names: Sequence[str] | None = None,
        feature_set: FeatureSet | FeatureConfig | None = None,
        *,
        metadata: Mapping[str, str] | None = None,
    ) -> PerGaitModel:
        """Export a fitted :class:`~hexfeat.GaitConditionedClassifier`: each gait's
        estimator by :func:`~hexfeat.export_sklearn` (``feature_names``,
        ``feature_set``: of the features besides the gait column), each one-class gait
        as its constant, the pooled classifier of ``unknown_gait="pooled"``."""
        for attr in ("gaits_", "estimators_", "constant_", "classes_", "n_features_in_"):
            if not hasattr(clf, attr):
                raise ModelError(
                    f"clf: expected a fitted GaitConditionedClassifier, got "
                    f"{type(clf).__name__} (no {attr}; call fit first)"
                )
        n_in = int(clf.n_features_in_)
        col = int(clf.gait_column) % n_in

        def export(est: Any) -> Any:
            return export_sklearn(est, feature_names, feature_set)._native

        gaits: list[tuple[float, Any, Label | None]] = []
        for g in clf.gaits_.tolist():
            est = clf.estimators_[g]
            if est is None:
                gaits.append((float(g), None, _label("constant_", clf.constant_[g])))
            else:
                gaits.append((float(g), export(est), None))
        pooled: tuple[Any, Label | None] | None = None
        if getattr(clf, "unknown_gait", "error") == "pooled":
            p = getattr(clf, "pooled_", None)
            pooled = (
                (export(p), None) if p is not None else (None, _label("classes_", clf.classes_[0]))
            )
        names = None if feature_names is None else [str(n) for n in feature_names]
        if names is None and all(m is None for _, m, _ in gaits) and pooled is None:
            fs_names = feature_set.names if isinstance(feature_set, FeatureSet) else None
            if isinstance(feature_set, FeatureConfig):
                fs_names = feature_set.feature_names()
            names = list(fs_names) if fs_names is not None else [f"x{i}" for i in range(n_in - 1)]
        est = getattr(clf, "estimator", None)
        inner = "default" if est is None else type(est).__name__
        meta = {"exported_from": f"hexfeat GaitConditionedClassifier(estimator={inner})"}
        meta.update(dict(metadata or {}))
        return cls(_native.PerGaitModel(col, gaits, pooled, names, meta))

    @property
    def gait_column(self) -> int:
        """The column of ``X`` holding the gait code."""
        return int(self._native.gait_column)

    @property
    def n_features_in(self) -> int:
        """The columns of ``X``, the gait column included (``n_features_in_``)."""
        return self.n_features_in_

    @property
    def gaits(self) -> list[float]:
        """The gait codes, in the file's order."""
        return [float(g) for g, _, _ in self._native.gaits]

    @property
    def models(self) -> dict[float, ExportedModel | None]:
        """Gait code -> its exported model (None for a gait answered by a constant)."""
        return {float(g): None if m is None else wrap_native(m) for g, m, _ in self._native.gaits}

    @property
    def constant(self) -> dict[float, Label]:
        """Gait code -> the one class of a gait answered by a constant."""
        return {float(g): c for g, m, c in self._native.gaits if m is None}

    @property
    def pooled(self) -> ExportedModel | Label | None:
        """What answers a gait code no gait has: a model, a constant class, or None
        (such a row is an error)."""
        p = self._native.pooled
        if p is None:
            return None
        m, c = p
        return wrap_native(m) if m is not None else c

    def predict_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Class probabilities ``(n, n_classes)``: each row its gait's model's, a class
        that model never saw 0, a constant gait's class 1 (as
        ``GaitConditionedClassifier.predict_proba``). Every gait's model must give
        probabilities (naive Bayes, logistic regression, boosted trees, or a model
        carrying a calibration map); else a :class:`~hexfeat.ModelError` naming the
        gait."""
        if not self.has_proba:
            for g, m in self.models.items():
                if m is not None and not m.has_proba:
                    raise ModelError(
                        f"predict_proba: the model of gait {g!r} ({type(m).__name__}) has no "
                        "probabilities; calibrate it (hexfeat.calibrate) before exporting"
                    )
            raise ModelError("predict_proba: the pooled model has no probabilities")
        return super().predict_proba(X)

    def with_gait(self, X: Any, gait: float) -> npt.NDArray[np.float64]:
        """``X`` (features besides the gait column, ``(n, n_features_in_ - 1)``) with
        the gait code ``gait`` inserted at :attr:`gait_column` for every row (a new
        array)."""
        x = np.asarray(X, dtype=np.float64)
        if x.ndim == 1:
            x = x.reshape(1, -1)
        if x.ndim != 2 or x.shape[1] != self.n_features_in_ - 1:
            raise InputError(
                f"X: expected rows of the {self.n_features_in_ - 1} features besides the gait "
                f"column, got shape {x.shape}"
            )
        return np.insert(x, self.gait_column, float(gait), axis=1)

    def predict_features(  # type: ignore[override]
        self, segments: Segments | Sequence[Segments], gait: float
    ) -> npt.NDArray[Any]:
        """Labels of ``segments`` walked in gait ``gait``, their features computed with
        the model's own feature set."""
        return self.predict(self.with_gait(self.features(segments), gait))


def gait_code(gait: Any, arg: str = "gait") -> float | None:
    """``gait`` as the gait rule takes it: None, or a real number as a float (not a
    bool; whether it is finite and one of a model's codes is the core's rule,
    :func:`check_gait`). Anything else is a :class:`~hexfeat.ConfigError` naming
    ``arg``."""
    if gait is None:
        return None
    if isinstance(gait, (bool, np.bool_)) or not isinstance(gait, Real):
        raise ConfigError(
            f"{arg}: expected the gait code the recording is walked in, a finite number "
            f"(got {gait!r})"
        )
    return float(gait)


def check_gait(model: Any, gait: Any, arg: str = "gait") -> float | None:
    """The gait rule of every front end (the streams' and the fleet's ``gait=``,
    ``hexfeat classify --gait``, ``examples/classify-csv``), stated once in the core
    (``hexfeat_core::model::per_gait``): a :class:`PerGaitModel` needs the code of the
    gait the recording is walked in, finite and one of its :attr:`~PerGaitModel.gaits`
    (unless it has a pooled model); any other model (or None) takes none. Returns the
    code as a float, or None. A missing, non-numeric or non-finite code, or a code for
    another model, is a :class:`~hexfeat.ConfigError`, a code the model does not have a
    :class:`~hexfeat.ModelError`; both name ``arg`` (``"--gait"`` on the command line,
    whose messages then say ``pass --gait CODE``)."""
    code = gait_code(gait, arg)
    target = model._native if isinstance(model, PerGaitModel) else model
    try:
        return _native.check_gait(target, code)
    except (ConfigError, ModelError) as exc:
        if arg == "gait":
            raise
        text = str(exc).removeprefix("gait")
        raise type(exc)(arg + text.replace("pass gait=CODE", f"pass {arg} CODE")) from None
