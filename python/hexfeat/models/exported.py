"""Kernel SVM and Gaussian naive Bayes models, exported from scikit-learn, run in Rust.

::

    svc = hexfeat.models.exported.paper_svm().fit(X, y)           # Pipeline(StandardScaler, SVC)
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
from typing import Any, TypedDict

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ModelError
from hexfeat.features.featureset import FeatureSet, feature_set_json
from hexfeat.features.servo import FeatureConfig
from hexfeat.models.base import ExportedModel, model_path, wrap_native
from hexfeat.models.linear import LinearOvoSvm, check_labels

__all__ = [
    "AnyExported",
    "GaussianNaiveBayes",
    "GradientBoostedTrees",
    "KernelOvoSvm",
    "LogisticClassifier",
    "export_sklearn",
    "linear_svm",
    "load_model",
    "model_from_json",
    "paper_naive_bayes",
    "paper_svm",
]

_KERNELS = ("rbf", "linear", "poly", "sigmoid")


def paper_svm(scale: bool = True) -> Any:
    """Hoffmann et al.'s RBF SVM, unfitted: ``SVC(kernel="rbf", C=1, gamma="auto")``
    (scikit-learn's ``gamma="auto"`` is exactly ``1 / n_features``, taken at ``fit``),
    behind a ``StandardScaler`` when ``scale`` (a ``Pipeline``). The study, the
    BorealTC evaluation and the per-gait classifier all use this one."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    svc = SVC(kernel="rbf", C=1.0, gamma="auto")
    return make_pipeline(StandardScaler(), svc) if scale else svc


def paper_naive_bayes(scale: bool = False) -> Any:
    """Hoffmann et al.'s naive Bayes, unfitted: ``GaussianNB()``. Without a scaler by
    default (a per-class Gaussian per feature does not depend on the features' units);
    ``scale=True`` puts a ``StandardScaler`` before it, as the study does (z-scoring only
    changes GaussianNB's variance floor, ``1e-9`` times the largest variance)."""
    from sklearn.naive_bayes import GaussianNB
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    return make_pipeline(StandardScaler(), GaussianNB()) if scale else GaussianNB()


def linear_svm(C: float = 1.0, scale: bool = True) -> Any:
    """Best et al.'s linear one-vs-one SVM, unfitted: ``SVC(kernel="linear", C=C)``
    behind a ``StandardScaler`` when ``scale``."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    svc = SVC(kernel="linear", C=C)
    return make_pipeline(StandardScaler(), svc) if scale else svc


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


def _fitted(
    arg: str, estimator: Any, scaler: Any, kind: type, name: str, attr: str
) -> tuple[Any, Any]:
    """``(estimator, scaler)`` of a fitted ``kind`` (scikit-learn's ``name``), bare or
    after a ``StandardScaler`` in a ``Pipeline``; fitted means it has ``attr``."""
    est, scaler = _split_pipeline(arg, estimator, scaler)
    if not isinstance(est, kind):
        raise ModelError(f"{arg}: expected a fitted {name}, got {type(est).__name__}")
    if not hasattr(est, attr):
        raise ModelError(f"{arg}: the {kind.__name__} is not fitted (call fit first)")
    return est, scaler


def _exported(
    cls: type[Any],
    est: Any,
    scaler: Any,
    arrays: tuple[Any, ...],
    n_features: int,
    exported_from: str,
    feature_names: Sequence[str] | None,
    feature_set: FeatureSet | FeatureConfig | None,
    metadata: Mapping[str, str] | None,
    **native_kwargs: Any,
) -> Any:
    """``cls`` over its native type built from ``classes_``, the estimator's own
    ``arrays`` (positional, after the classes) and the parts every export shares."""
    classes, parts = _export_parts(
        est, scaler, n_features, feature_names, feature_set, exported_from, metadata
    )
    return cls(cls._native_type(classes, *arrays, **native_kwargs, **parts))


def _dense(arg: str, a: Any, ndim: int) -> npt.NDArray[np.float64]:
    if hasattr(a, "toarray"):
        a = a.toarray()
    return as_f64(arg, a, ndim)


class KernelOvoSvm(ExportedModel):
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


class GaussianNaiveBayes(ExportedModel):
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

        est, scaler = _fitted(
            "nb", nb, scaler, GaussianNB, "sklearn.naive_bayes.GaussianNB", "theta_"
        )
        theta = as_f64("nb.theta_", est.theta_, 2)
        var = as_f64("nb.var_", est.var_, 2)
        prior = as_f64("nb.class_prior_", est.class_prior_, 1)
        out: GaussianNaiveBayes = _exported(
            cls,
            est,
            scaler,
            (theta, var, prior),
            theta.shape[1],
            f"sklearn GaussianNB(var_smoothing={est.var_smoothing!r})",
            feature_names,
            feature_set,
            metadata,
        )
        return out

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

    def predict_log_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Log class probabilities ``(n, n_classes)``."""
        p: npt.NDArray[np.float64] = self._native.predict_log_proba(self._rows(X))
        return p

    def predict_joint_log_proba(self, X: Any) -> npt.NDArray[np.float64]:
        """Joint log likelihoods ``log P(x, c)`` ``(n, n_classes)``."""
        p: npt.NDArray[np.float64] = self._native.joint_log_likelihood(self._rows(X))
        return p


class LogisticClassifier(ExportedModel):
    """A logistic regression predicting in Rust as ``sklearn.linear_model.LogisticRegression``
    (multinomial for three or more classes, as scikit-learn >= 1.5): ``predict``,
    ``decision_function`` and ``predict_proba`` equal scikit-learn's."""

    __slots__ = ()
    _native_type = _native.LogisticRegression

    @classmethod
    def from_sklearn(
        cls,
        lr: Any,
        scaler: Any = None,
        feature_names: Sequence[str] | None = None,
        feature_set: FeatureSet | FeatureConfig | None = None,
        *,
        metadata: Mapping[str, str] | None = None,
    ) -> LogisticClassifier:
        """Export a fitted ``LogisticRegression`` (or ``Pipeline(StandardScaler(),
        LogisticRegression)``) and an optional fitted ``StandardScaler``; arguments as
        :meth:`KernelOvoSvm.from_sklearn`."""
        from sklearn.linear_model import LogisticRegression

        est, scaler = _fitted(
            "lr",
            lr,
            scaler,
            LogisticRegression,
            "sklearn.linear_model.LogisticRegression",
            "coef_",
        )
        coef = _dense("lr.coef_", est.coef_, 2)
        intercept = as_f64("lr.intercept_", np.broadcast_to(est.intercept_, coef.shape[:1]), 1)
        out: LogisticClassifier = _exported(
            cls,
            est,
            scaler,
            (coef, intercept),
            coef.shape[1],
            f"sklearn LogisticRegression(C={est.C!r})",
            feature_names,
            feature_set,
            metadata,
        )
        return out

    @property
    def coef_(self) -> npt.NDArray[np.float64]:
        c: npt.NDArray[np.float64] = self._native.coef
        return c

    @property
    def intercept_(self) -> npt.NDArray[np.float64]:
        b: npt.NDArray[np.float64] = self._native.intercept
        return b

    def decision_function(self, X: Any) -> npt.NDArray[np.float64]:
        """Decision values ``(n, n_classes)`` (``(n,)`` for two classes, as
        scikit-learn); a 1-D ``X`` is one row."""
        d: npt.NDArray[np.float64] = self._native.decision_function(self._rows(X))
        return d[:, 0] if len(self._classes) == 2 else d


def _tree_arrays(arg: str, est: Any) -> tuple[list[int], list[npt.NDArray[Any]]]:
    """``(n_nodes, [feature, threshold, missing_left, left, right, value, is_leaf])``
    of every tree of a fitted ``HistGradientBoostingClassifier``, iteration-major,
    from its raw-threshold predictors (``_predictors[i][k].nodes``)."""
    nodes = [p.nodes for it in est._predictors for p in it]
    if any(bool(np.any(n["is_categorical"])) for n in nodes):
        raise ModelError(
            f"{arg}: a tree splits a categorical feature; hexfeat's trees take numerical "
            "features only (fit with categorical_features=None)"
        )
    cat = np.concatenate(nodes)
    feature = cat["feature_idx"]
    if feature.size and int(feature.min()) < 0:
        raise ModelError(f"{arg}: a node has a negative feature index")
    arrays: list[npt.NDArray[Any]] = [
        np.ascontiguousarray(feature, dtype=np.uint32),
        np.ascontiguousarray(cat["num_threshold"], dtype=np.float64),
        np.ascontiguousarray(cat["missing_go_to_left"], dtype=np.uint8),
        np.ascontiguousarray(cat["left"], dtype=np.uint32),
        np.ascontiguousarray(cat["right"], dtype=np.uint32),
        np.ascontiguousarray(cat["value"], dtype=np.float64),
        np.ascontiguousarray(cat["is_leaf"], dtype=np.uint8),
    ]
    return [len(n) for n in nodes], arrays


class GradientBoostedTrees(ExportedModel):
    """Gradient-boosted trees predicting in Rust as scikit-learn's
    ``HistGradientBoostingClassifier`` (numerical features; NaN goes each split's
    missing side): ``predict``, ``decision_function`` and ``predict_proba`` equal
    scikit-learn's (to rounding of the last bits in the probabilities)."""

    __slots__ = ()
    _native_type = _native.GradientBoostedTrees

    @classmethod
    def from_sklearn(
        cls,
        hgb: Any,
        scaler: Any = None,
        feature_names: Sequence[str] | None = None,
        feature_set: FeatureSet | FeatureConfig | None = None,
        *,
        metadata: Mapping[str, str] | None = None,
    ) -> GradientBoostedTrees:
        """Export a fitted ``HistGradientBoostingClassifier`` (or
        ``Pipeline(StandardScaler(), HistGradientBoostingClassifier)``) and an optional
        fitted ``StandardScaler``; arguments as :meth:`KernelOvoSvm.from_sklearn`."""
        from sklearn.ensemble import HistGradientBoostingClassifier as Hgb

        est, scaler = _fitted(
            "hgb",
            hgb,
            scaler,
            Hgb,
            "sklearn.ensemble.HistGradientBoostingClassifier",
            "_predictors",
        )
        n_nodes, arrays = _tree_arrays("hgb", est)
        baseline = as_f64("hgb._baseline_prediction", np.ravel(est._baseline_prediction), 1)
        n = int(est.n_features_in_)
        out: GradientBoostedTrees = _exported(
            cls,
            est,
            scaler,
            (n, baseline, n_nodes, *arrays),
            n,
            f"sklearn HistGradientBoostingClassifier(max_iter={est.max_iter!r}, "
            f"learning_rate={est.learning_rate!r}, max_leaf_nodes={est.max_leaf_nodes!r})",
            feature_names,
            feature_set,
            metadata,
        )
        return out

    @property
    def n_iter_(self) -> int:
        """Boosting iterations (scikit-learn's ``n_iter_``)."""
        return int(self._native.n_iter)

    @property
    def n_trees_per_iteration_(self) -> int:
        return int(self._native.n_trees_per_iteration)

    @property
    def baseline(self) -> npt.NDArray[np.float64]:
        """``_baseline_prediction`` ``(K,)``."""
        b: npt.NDArray[np.float64] = self._native.baseline
        return b

    def decision_function(self, X: Any) -> npt.NDArray[np.float64]:
        """Raw values ``(n, n_classes)`` (``(n,)`` for two classes, as scikit-learn);
        a 1-D ``X`` is one row."""
        d: npt.NDArray[np.float64] = self._native.decision_function(self._rows(X))
        return d[:, 0] if len(self._classes) == 2 else d


AnyExported = (
    LinearOvoSvm | KernelOvoSvm | GaussianNaiveBayes | LogisticClassifier | GradientBoostedTrees
)


def export_sklearn(
    estimator: Any,
    feature_names: Sequence[str] | None = None,
    feature_set: FeatureSet | FeatureConfig | None = None,
    *,
    metadata: Mapping[str, str] | None = None,
) -> AnyExported:
    """The one export: a fitted scikit-learn estimator as hexfeat's Rust predictor.

    ``SVC(kernel="linear")`` becomes a :class:`~hexfeat.LinearOvoSvm`, any other
    ``SVC`` a :class:`KernelOvoSvm`, ``GaussianNB`` a :class:`GaussianNaiveBayes`,
    ``LogisticRegression`` a :class:`LogisticClassifier`,
    ``HistGradientBoostingClassifier`` a :class:`GradientBoostedTrees`; each
    alone or after a ``StandardScaler`` in a ``Pipeline``. ``feature_set``: the
    :class:`~hexfeat.FeatureSet` or servo :class:`~hexfeat.FeatureConfig` the features
    come from. A fitted :class:`~hexfeat.models.pooled.PooledNaiveBayes` (the pool of
    naive Bayes and logistic regression) is its equivalent naive Bayes, a
    :class:`GaussianNaiveBayes`, with the pool's settings in the metadata (``pool``).
    Anything else is a :class:`~hexfeat.ModelError`."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.linear_model import LogisticRegression
    from sklearn.naive_bayes import GaussianNB
    from sklearn.svm import SVC

    from hexfeat.models.pooled import PooledNaiveBayes

    if isinstance(estimator, PooledNaiveBayes):
        if not hasattr(estimator, "pipeline_"):
            raise ModelError("estimator: the PooledNaiveBayes is not fitted (call fit first)")
        metadata = {"pool": estimator.describe(), **(metadata or {})}
        estimator = estimator.pipeline_
    final, scaler = _split_pipeline("estimator", estimator, None)
    if isinstance(final, HistGradientBoostingClassifier):
        return GradientBoostedTrees.from_sklearn(
            final, scaler, feature_names, feature_set, metadata=metadata
        )
    if isinstance(final, LogisticRegression):
        return LogisticClassifier.from_sklearn(
            final, scaler, feature_names, feature_set, metadata=metadata
        )
    if isinstance(final, SVC) and final.kernel == "linear":
        return LinearOvoSvm.from_sklearn(
            final,
            scaler,
            config=feature_set if isinstance(feature_set, FeatureConfig) else None,
            feature_names=feature_names,
            metadata=metadata,
            feature_set=feature_set if isinstance(feature_set, FeatureSet) else None,
        )
    if isinstance(final, SVC):
        return KernelOvoSvm.from_sklearn(
            final, scaler, feature_names, feature_set, metadata=metadata
        )
    if isinstance(final, GaussianNB):
        return GaussianNaiveBayes.from_sklearn(
            final, scaler, feature_names, feature_set, metadata=metadata
        )
    kernel = f"(kernel={final.kernel!r})" if isinstance(final, SVC) else ""
    raise ModelError(
        f"estimator: {type(final).__name__}{kernel} has no Rust predictor in hexfeat "
        "(exportable: SVC, GaussianNB, LogisticRegression, HistGradientBoostingClassifier, "
        "alone or after a StandardScaler)"
    )


def load_model(path: str | os.PathLike[str], max_bytes: int | None = None) -> ExportedModel:
    """Read a model file of any format: a :class:`~hexfeat.LinearOvoSvm`,
    :class:`KernelOvoSvm`, :class:`GaussianNaiveBayes`, :class:`LogisticClassifier`,
    :class:`GradientBoostedTrees` or :class:`~hexfeat.PerGaitModel`, whichever the file
    holds (with its calibration map and novelty score, if any) (checks as
    :meth:`KernelOvoSvm.load`)."""
    return wrap_native(_native.load_model(model_path(path), max_bytes))


def model_from_json(text: str, path: str = "<string>") -> ExportedModel:
    """Parse a model file's text of any format (``path`` labels error messages)."""
    return wrap_native(_native.model_from_json(text, path))
