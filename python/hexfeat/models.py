"""Kernel SVM and Gaussian naive Bayes models, exported from scikit-learn, run in Rust.

::

    svc = hexfeat.models.paper_svm().fit(X, y)           # Pipeline(StandardScaler, SVC)
    model = hexfeat.KernelOvoSvm.from_sklearn(svc, feature_set=fs)
    model.save("terrain.json")
    hexfeat.load_model("terrain.json").predict(X)        # equal to svc.predict(X)

:class:`KernelOvoSvm` predicts exactly as ``sklearn.svm.SVC`` (RBF, linear, polynomial
or sigmoid kernel; LIBSVM's one-vs-one vote with its tie rule) and gives
``decision_function`` in the one-vs-one layout (``decision_function_shape="ovo"``);
:class:`GaussianNaiveBayes` predicts as ``sklearn.naive_bayes.GaussianNB``, with
``predict_proba``. Either takes a fitted ``Pipeline(StandardScaler(), estimator)`` as
well as a bare estimator (the scaler is kept and applied in Rust). A model can carry
the :class:`~hexfeat.FeatureSet` (or servo :class:`~hexfeat.FeatureConfig`) its features
come from, and refuses features of another (:class:`~hexfeat.FeatureMismatchError`).
The file format is documented in ``docs/model-format.md``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TypedDict, TypeVar

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import InputError, ModelError, ModelFormatError
from hexfeat.features import FeatureConfig
from hexfeat.featureset import DescribedModel, FeatureSet, feature_set_json
from hexfeat.svm import LinearOvoSvm, check_labels

__all__ = [
    "GaussianNaiveBayes",
    "KernelOvoSvm",
    "load_model",
    "model_from_json",
    "paper_naive_bayes",
    "paper_svm",
]

_KERNELS = ("rbf", "linear", "poly", "sigmoid")
_M = TypeVar("_M", bound="_Model")


def paper_svm(scale: bool = True) -> Any:
    """Hoffmann et al.'s RBF SVM, unfitted: ``SVC(kernel="rbf", C=1, gamma="auto")``
    (scikit-learn's ``gamma="auto"`` is exactly ``1 / n_features``, taken at ``fit``),
    behind a ``StandardScaler`` when ``scale`` (a ``Pipeline``)."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    svc = SVC(kernel="rbf", C=1.0, gamma="auto")
    return make_pipeline(StandardScaler(), svc) if scale else svc


def paper_naive_bayes() -> Any:
    """Hoffmann et al.'s naive Bayes, unfitted: ``GaussianNB()`` (no scaler: a per-class
    Gaussian per feature does not depend on the features' units)."""
    from sklearn.naive_bayes import GaussianNB

    return GaussianNB()


def _split_pipeline(arg: str, est: Any, scaler: Any) -> tuple[Any, Any]:
    """``(estimator, scaler)`` of a bare estimator or a fitted ``Pipeline``."""
    steps = getattr(est, "steps", None)
    if steps is None:
        return est, scaler
    if scaler is not None:
        raise ModelError(f"scaler: {arg} is a Pipeline that holds its own scaler; pass scaler=None")
    objs = [s for _, s in steps if s is not None and s != "passthrough"]
    if len(objs) == 1:
        return objs[0], None
    if len(objs) == 2 and type(objs[0]).__name__ == "StandardScaler":
        return objs[1], objs[0]
    names = [type(s).__name__ for s in objs]
    raise ModelError(
        f"{arg}: expected a Pipeline(StandardScaler, estimator) or a bare estimator, got "
        f"the steps {names}"
    )


def _scaler_arrays(
    scaler: Any, n: int
) -> tuple[npt.NDArray[np.float64] | None, npt.NDArray[np.float64] | None]:
    if scaler is None:
        return None, None
    from sklearn.preprocessing import StandardScaler

    if not isinstance(scaler, StandardScaler):
        raise ModelError(f"scaler: expected a fitted StandardScaler, got {type(scaler).__name__}")
    if not hasattr(scaler, "n_features_in_"):
        raise ModelError("scaler: the StandardScaler is not fitted (call fit first)")
    if scaler.n_features_in_ != n:
        raise ModelError(f"scaler: fitted on {scaler.n_features_in_} features, the model has {n}")
    m = getattr(scaler, "mean_", None)
    s = getattr(scaler, "scale_", None)
    mean = np.zeros(n) if m is None else as_f64("scaler.mean_", m, 1)
    scale = np.ones(n) if s is None else as_f64("scaler.scale_", s, 1)
    return mean, scale


def _description(
    est: Any,
    feature_names: Sequence[str] | None,
    feature_set: FeatureSet | FeatureConfig | None,
) -> tuple[FeatureConfig | None, list[str] | None, str | None]:
    """``(config, names, feature set JSON)`` for the native constructor."""
    config = feature_set if isinstance(feature_set, FeatureConfig) else None
    fs = feature_set if isinstance(feature_set, FeatureSet) else None
    if feature_set is not None and config is None and fs is None:
        raise ModelError(
            f"feature_set: expected a hexfeat.FeatureSet or FeatureConfig, got {feature_set!r}"
        )
    names = None if feature_names is None else [str(n) for n in feature_names]
    if names is None and fs is not None and fs.names is not None:
        names = list(fs.names)
    if names is None and hasattr(est, "feature_names_in_"):
        names = [str(n) for n in est.feature_names_in_]
    if names is not None and fs is not None and fs.names is not None:
        if list(fs.names) != names:
            raise ModelError("feature_names: differ from the feature set's names")
    return config, names, feature_set_json(fs)


class _Parts(TypedDict):
    """The keyword arguments every native model constructor shares."""

    scaler_mean: npt.NDArray[np.float64] | None
    scaler_scale: npt.NDArray[np.float64] | None
    config: FeatureConfig | None
    feature_names: list[str] | None
    feature_set: str | None
    metadata: dict[str, str]


def _export_parts(
    est: Any,
    scaler: Any,
    n_features: int,
    feature_names: Sequence[str] | None,
    feature_set: FeatureSet | FeatureConfig | None,
    exported_from: str,
    metadata: Mapping[str, str] | None,
) -> tuple[list[int] | list[str], _Parts]:
    """The checked ``classes_`` of a fitted estimator ``est`` of ``n_features`` and the
    rest of an export: the scaler's arrays, the description (names from ``scaler``
    when it was fitted on a DataFrame, else from ``est``) and the metadata
    (``exported_from`` first, then ``metadata``)."""
    classes = check_labels("classes_", est.classes_)
    mean, scale = _scaler_arrays(scaler, n_features)
    config, names, fs_json = _description(
        scaler if scaler is not None and hasattr(scaler, "feature_names_in_") else est,
        feature_names,
        feature_set,
    )
    meta = {"exported_from": exported_from}
    meta.update(dict(metadata or {}))
    parts: _Parts = {
        "scaler_mean": mean,
        "scaler_scale": scale,
        "config": config,
        "feature_names": names,
        "feature_set": fs_json,
        "metadata": meta,
    }
    return classes, parts


def _dense(arg: str, a: Any, ndim: int) -> npt.NDArray[np.float64]:
    if hasattr(a, "toarray"):
        a = a.toarray()
    return as_f64(arg, a, ndim)


class _Model(DescribedModel):
    """Shared face of the exported models over a native one."""

    __slots__ = ("_classes", "_native")
    _native_type: Any = None

    def __init__(self, native: Any) -> None:
        self._native = native
        self._classes = np.asarray(native.classes)

    @property
    def classes_(self) -> npt.NDArray[Any]:
        """Class labels, sorted, as the estimator's ``classes_``."""
        return self._classes

    @property
    def n_features_in_(self) -> int:
        n: int = self._native.n_features
        return n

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
        x = as_f64("X", X, (1, 2))
        if x.ndim == 1:
            i = self._native.predict_index(x)
            return self._classes[i : i + 1]
        out: npt.NDArray[Any] = self._classes.take(self._native.predict_indices(x))
        return out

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
        return cls(cls._native_type.load(_path(path), max_bytes))

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, _Model)
            and type(other) is type(self)
            and self.to_json() == other.to_json()
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        classes = ", ".join(repr(c) for c in self._classes.tolist())
        return f"{type(self).__name__}(classes=[{classes}], n_features={self.n_features_in_})"


def _path(path: Any) -> str:
    """The path of a model file to read: a str, not a directory."""
    p = os.fspath(path)
    if not isinstance(p, str):
        raise InputError(f"path: expected a str or os.PathLike[str] path, got {p!r}")
    if os.path.isdir(p):
        raise ModelFormatError(f"model file {p}: a directory, not a model file")
    return p


class KernelOvoSvm(_Model):
    """A kernel one-vs-one SVM predicting in Rust exactly as ``sklearn.svm.SVC``.

    Build it with :meth:`from_sklearn`; ``decision_function`` has one column per class
    pair ``(i, j)``, ``i < j``, lexicographic (``SVC(decision_function_shape="ovo")``);
    for two classes one column, scikit-learn's sign (``>= 0`` means ``classes_[1]``).
    """

    __slots__ = ()
    _native_type = _native.KernelOvoSvm

    @classmethod
    def from_sklearn(
        cls,
        svc: Any,
        scaler: Any = None,
        feature_names: Sequence[str] | None = None,
        feature_set: FeatureSet | FeatureConfig | None = None,
        *,
        metadata: Mapping[str, str] | None = None,
    ) -> KernelOvoSvm:
        """Export a fitted ``SVC`` (or ``Pipeline(StandardScaler(), SVC)``) and an
        optional fitted ``StandardScaler``; ``feature_set`` is the :class:`FeatureSet`
        or servo :class:`FeatureConfig` the features come from, ``feature_names`` the
        names (default: the feature set's, the estimator's ``feature_names_in_``, or
        ``x0, x1, ...``)."""
        from sklearn.svm import SVC

        est, scaler = _split_pipeline("svc", svc, scaler)
        if not isinstance(est, SVC):
            raise ModelError(f"svc: expected a fitted sklearn.svm.SVC, got {type(est).__name__}")
        if not hasattr(est, "support_vectors_"):
            raise ModelError("svc: the SVC is not fitted (call fit first)")
        if est.kernel not in _KERNELS:
            raise ModelError(
                f"svc: kernel {est.kernel!r} cannot be exported (known: {', '.join(_KERNELS)})"
            )
        if est.break_ties and est.decision_function_shape == "ovr" and len(est.classes_) > 2:
            raise ModelError(
                "svc: break_ties=True predicts from the one-vs-rest scores, not the "
                "one-vs-one vote; fit with break_ties=False to export"
            )
        sv = _dense("svc.support_vectors_", est.support_vectors_, 2)
        dual = _dense("svc.dual_coef_", est.dual_coef_, 2)
        intercept = as_f64("svc.intercept_", est.intercept_, 1)
        n_support = [int(v) for v in np.asarray(est.n_support_).tolist()]
        classes, parts = _export_parts(
            est,
            scaler,
            sv.shape[1],
            feature_names,
            feature_set,
            f"sklearn SVC(kernel={est.kernel!r}, C={est.C!r})",
            metadata,
        )
        native = _native.KernelOvoSvm(
            classes,
            est.kernel,
            sv,
            n_support,
            dual,
            intercept,
            gamma=float(est._gamma),
            coef0=float(est.coef0),
            degree=int(est.degree),
            **parts,
        )
        return cls(native)

    @property
    def kernel(self) -> str:
        return str(self._native.kernel)

    @property
    def gamma(self) -> float:
        """The fitted gamma (``SVC._gamma``; 0.0 for the linear kernel)."""
        return float(self._native.gamma)

    @property
    def pairs(self) -> list[tuple[int, int]]:
        """Class index pairs ``(i, j)`` of the decision columns."""
        return list(self._native.pairs)

    @property
    def support_vectors_(self) -> npt.NDArray[np.float64]:
        sv: npt.NDArray[np.float64] = self._native.support_vectors
        return sv

    @property
    def n_support_(self) -> npt.NDArray[np.int64]:
        return np.asarray(self._native.n_support, dtype=np.int64)

    @property
    def dual_coef_(self) -> npt.NDArray[np.float64]:
        d: npt.NDArray[np.float64] = self._native.dual_coef
        return d

    @property
    def intercept_(self) -> npt.NDArray[np.float64]:
        b: npt.NDArray[np.float64] = self._native.intercept
        return b

    def decision_function(self, X: Any) -> npt.NDArray[np.float64]:
        """One-vs-one decision values ``(n, n_pairs)`` (``(n,)`` for two classes, as
        scikit-learn); a 1-D ``X`` is one row."""
        d: npt.NDArray[np.float64] = self._native.decision_function(self._rows(X))
        return d[:, 0] if len(self._classes) == 2 else d


class GaussianNaiveBayes(_Model):
    """Gaussian naive Bayes predicting in Rust as ``sklearn.naive_bayes.GaussianNB``."""

    __slots__ = ()
    _native_type = _native.GaussianNaiveBayes

    @classmethod
    def from_sklearn(
        cls,
        nb: Any,
        scaler: Any = None,
        feature_names: Sequence[str] | None = None,
        feature_set: FeatureSet | FeatureConfig | None = None,
        *,
        metadata: Mapping[str, str] | None = None,
    ) -> GaussianNaiveBayes:
        """Export a fitted ``GaussianNB`` (or ``Pipeline(StandardScaler(), GaussianNB)``)
        and an optional fitted ``StandardScaler``; arguments as
        :meth:`KernelOvoSvm.from_sklearn`."""
        from sklearn.naive_bayes import GaussianNB

        est, scaler = _split_pipeline("nb", nb, scaler)
        if not isinstance(est, GaussianNB):
            raise ModelError(
                f"nb: expected a fitted sklearn.naive_bayes.GaussianNB, got {type(est).__name__}"
            )
        if not hasattr(est, "theta_"):
            raise ModelError("nb: the GaussianNB is not fitted (call fit first)")
        theta = as_f64("nb.theta_", est.theta_, 2)
        var = as_f64("nb.var_", est.var_, 2)
        prior = as_f64("nb.class_prior_", est.class_prior_, 1)
        classes, parts = _export_parts(
            est,
            scaler,
            theta.shape[1],
            feature_names,
            feature_set,
            f"sklearn GaussianNB(var_smoothing={est.var_smoothing!r})",
            metadata,
        )
        native = _native.GaussianNaiveBayes(classes, theta, var, prior, **parts)
        return cls(native)

    @property
    def theta_(self) -> npt.NDArray[np.float64]:
        t: npt.NDArray[np.float64] = self._native.theta
        return t

    @property
    def var_(self) -> npt.NDArray[np.float64]:
        v: npt.NDArray[np.float64] = self._native.var
        return v

    @property
    def class_prior_(self) -> npt.NDArray[np.float64]:
        p: npt.NDArray[np.float64] = self._native.class_prior
        return p

    def predict_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Class probabilities ``(n, n_classes)``; a 1-D ``X`` is one row."""
        p: npt.NDArray[np.float64] = self._native.predict_proba(self._rows(X))
        return p

    def predict_log_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Log class probabilities ``(n, n_classes)``."""
        p: npt.NDArray[np.float64] = self._native.predict_log_proba(self._rows(X))
        return p

    def predict_joint_log_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Joint log likelihoods ``log P(x, c)`` ``(n, n_classes)``."""
        p: npt.NDArray[np.float64] = self._native.joint_log_likelihood(self._rows(X))
        return p


_WRAPPERS: dict[type, type] = {
    _native.LinearOvoSvm: LinearOvoSvm,
    _native.KernelOvoSvm: KernelOvoSvm,
    _native.GaussianNaiveBayes: GaussianNaiveBayes,
}


def _wrap(native: Any) -> LinearOvoSvm | KernelOvoSvm | GaussianNaiveBayes:
    out: LinearOvoSvm | KernelOvoSvm | GaussianNaiveBayes = _WRAPPERS[type(native)](native)
    return out


def load_model(
    path: str | os.PathLike[str], max_bytes: int | None = None
) -> LinearOvoSvm | KernelOvoSvm | GaussianNaiveBayes:
    """Read a model file of any format: a :class:`~hexfeat.LinearOvoSvm`,
    :class:`KernelOvoSvm` or :class:`GaussianNaiveBayes`, whichever the file holds
    (checks as :meth:`KernelOvoSvm.load`)."""
    return _wrap(_native.load_model(_path(path), max_bytes))


def model_from_json(
    text: str, path: str = "<string>"
) -> LinearOvoSvm | KernelOvoSvm | GaussianNaiveBayes:
    """Parse a model file's text of any format (``path`` labels error messages)."""
    return _wrap(_native.model_from_json(text, path))
