"""A log-linear pool of Gaussian naive Bayes and logistic regression, exported as naive Bayes.

On z-scored features ``z``, a Gaussian naive Bayes (``GaussianNB``, means ``θ``,
variances ``v``, priors ``π``) and a multinomial logistic regression (weights ``W``,
intercepts ``b``) fitted on the same rows are pooled with a weight ``w`` in ``(0, 1]``::

    log p(c | z) = w · log p_NB(c | z) + (1 − w) · log p_LR(c | z) − log Z(z)

Both terms are quadratic in ``z`` per class, with no cross terms, so the pool **is** a
Gaussian naive Bayes (docs/math.md §9): variances ``v' = v / w``, means
``θ' = θ + (1 − w) · v · W / w`` and log-priors ``log π' = w · log π − (w/2) Σ log(2π v)
− (w/2) Σ θ²/v + (1 − w) · b + (1/2) Σ log(2π v') + (1/2) Σ θ'²/v'``, normalised
(a constant over the classes cancels). :func:`pool_naive_bayes` builds that
``GaussianNB``; :class:`PooledNaiveBayes` fits both members and predicts through it,
so that :func:`hexfeat.models.exported.export_sklearn` exports it as a
:class:`~hexfeat.models.exported.GaussianNaiveBayes` and it predicts, with
probabilities, in Rust with no new model kind. ``w = 1`` is the naive Bayes alone.

Why: the naive Bayes alone says ``max p ≈ 1`` on almost every window; a small ``w``
(the inner folds chose 0.1 in most folds on BorealTC-dev, docs/any-sensor.md) brings its
log-likelihoods to the logistic regression's scale, and the pool is right more often by
run than either member.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, InputError, ModelError

__all__ = ["PooledNaiveBayes", "check_weight", "pool_naive_bayes"]

Array = npt.NDArray[np.float64]


def check_weight(weight: Any) -> float:
    """``weight`` as a float in ``(0, 1]``, else :class:`~hexfeat.ConfigError`."""
    try:
        w = float(weight)
    except (TypeError, ValueError):
        raise ConfigError(f"weight: expected a number in (0, 1], got {weight!r}") from None
    if not (np.isfinite(w) and 0.0 < w <= 1.0):
        raise ConfigError(f"weight: expected a number in (0, 1], got {weight!r}")
    return w


def _logits(lr: Any, n_classes: int) -> tuple[Array, Array]:
    """``(W (K, f), b (K,))`` with ``log p_LR(c | z) = W[c] · z + b[c] − log Z``."""
    coef = as_f64("lr.coef_", lr.coef_, 2)
    icpt = as_f64("lr.intercept_", lr.intercept_, 1)
    if n_classes == 2 and coef.shape[0] == 1:  # binary: logit of class 1, class 0 at 0
        return np.vstack([np.zeros_like(coef), coef]), np.array([0.0, icpt[0]])
    return coef, icpt


def pool_naive_bayes(nb: Any, lr: Any, weight: float) -> GaussianNB:
    """The ``GaussianNB`` whose probabilities are the log-linear pool ``weight · log
    p_nb + (1 − weight) · log p_lr`` (normalised) of a fitted ``GaussianNB`` ``nb`` and a
    fitted (multinomial or binary) ``LogisticRegression`` ``lr`` on the same features and
    classes. Raises :class:`~hexfeat.ModelError` for unfitted members or different
    classes / feature counts, :class:`~hexfeat.ConfigError` for a ``weight`` outside
    ``(0, 1]``. The members are not modified."""
    w = check_weight(weight)
    if not isinstance(nb, GaussianNB) or not hasattr(nb, "theta_"):
        raise ModelError(f"nb: expected a fitted sklearn GaussianNB, got {type(nb).__name__}")
    if not isinstance(lr, LogisticRegression) or not hasattr(lr, "coef_"):
        raise ModelError(
            f"lr: expected a fitted sklearn LogisticRegression, got {type(lr).__name__}"
        )
    if not np.array_equal(np.asarray(nb.classes_), np.asarray(lr.classes_)):
        raise ModelError(
            f"nb, lr: the members have different classes ({list(nb.classes_)} against "
            f"{list(lr.classes_)})"
        )
    theta = as_f64("nb.theta_", nb.theta_, 2)
    var = as_f64("nb.var_", nb.var_, 2)
    prior = as_f64("nb.class_prior_", nb.class_prior_, 1)
    W, b = _logits(lr, theta.shape[0])
    if W.shape != theta.shape:
        raise ModelError(
            f"nb, lr: the members see different features ({theta.shape[1]} against {W.shape[1]})"
        )
    var_p = var / w
    theta_p = theta + (1.0 - w) * var * W / w
    log2pi = np.log(2.0 * np.pi)
    log_prior = (
        w * np.log(prior)
        - 0.5 * w * np.sum(log2pi + np.log(var), axis=1)
        - 0.5 * w * np.sum(theta**2 / var, axis=1)
        + (1.0 - w) * b
        + 0.5 * np.sum(log2pi + np.log(var_p), axis=1)
        + 0.5 * np.sum(theta_p**2 / var_p, axis=1)
    )
    log_prior -= log_prior.max()
    if np.any(log_prior < -700.0):
        raise ModelError(
            "nb, lr: the pooled class priors span more than 700 nats, beyond float64 "
            "(use a larger weight or a smaller C)"
        )
    pi = np.exp(log_prior)
    out = GaussianNB(var_smoothing=nb.var_smoothing)
    out.classes_ = np.asarray(nb.classes_).copy()
    out.theta_ = theta_p
    out.var_ = var_p
    out.class_prior_ = pi / pi.sum()
    out.class_count_ = np.asarray(nb.class_count_, dtype=np.float64).copy()
    out.epsilon_ = float(nb.epsilon_) / w
    out.n_features_in_ = theta.shape[1]
    if hasattr(nb, "feature_names_in_"):
        out.feature_names_in_ = np.asarray(nb.feature_names_in_).copy()
    return out


class PooledNaiveBayes(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """``StandardScaler`` then a ``GaussianNB(var_smoothing)`` and a
    ``LogisticRegression(C, max_iter)`` fitted on the same z-scored rows, pooled
    log-linearly with ``weight`` in ``(0, 1]`` (:func:`pool_naive_bayes`). After ``fit``:
    ``pipeline_`` (``StandardScaler`` + the pooled ``GaussianNB``, what
    :func:`hexfeat.models.exported.export_sklearn` exports), ``naive_bayes_`` and
    ``logistic_`` (the members), ``classes_``."""

    def __init__(
        self,
        weight: float = 0.1,
        var_smoothing: float = 1e-9,
        C: float = 0.1,
        max_iter: int = 2000,
    ) -> None:
        self.weight = weight
        self.var_smoothing = var_smoothing
        self.C = C
        self.max_iter = max_iter

    def fit(self, X: Any, y: Any) -> PooledNaiveBayes:
        w = check_weight(self.weight)
        Xa = as_f64("X", X, 2)
        ya = np.asarray(y)
        if ya.shape != (Xa.shape[0],):
            raise InputError(f"y: expected {Xa.shape[0]} labels (one per row), got {ya.shape}")
        if len(np.unique(ya)) < 2:
            raise InputError("y: the rows hold fewer than two classes")
        scaler = StandardScaler().fit(Xa)
        Z = scaler.transform(Xa)
        self.naive_bayes_ = GaussianNB(var_smoothing=self.var_smoothing).fit(Z, ya)
        self.logistic_ = LogisticRegression(C=self.C, max_iter=self.max_iter).fit(Z, ya)
        pooled = pool_naive_bayes(self.naive_bayes_, self.logistic_, w)
        self.pipeline_: Pipeline = make_pipeline(scaler, pooled)
        self.classes_ = pooled.classes_
        self.n_features_in_ = Xa.shape[1]
        return self

    def describe(self) -> str:
        """The pool's settings as one line (the exported model's ``pool`` metadata)."""
        return (
            f"weight={self.weight!r} x GaussianNB(var_smoothing={self.var_smoothing!r}) + "
            f"(1 - weight) x LogisticRegression(C={self.C!r}), log-linear, z-scored features"
        )

    def _check(self, X: Any) -> Array:
        if not hasattr(self, "pipeline_"):
            raise ModelError("PooledNaiveBayes: not fitted (call fit first)")
        Xa = as_f64("X", X, 2)
        if Xa.shape[1] != self.n_features_in_:
            raise InputError(f"X: expected {self.n_features_in_} features, got {Xa.shape[1]}")
        return Xa

    def predict_log_proba(self, X: Any) -> Array:
        Xa = self._check(X)
        out: Array = self.pipeline_.predict_log_proba(Xa)
        return out

    def predict_proba(self, X: Any) -> Array:
        Xa = self._check(X)
        out: Array = self.pipeline_.predict_proba(Xa)
        return out

    def predict(self, X: Any) -> npt.NDArray[Any]:
        Xa = self._check(X)
        out: npt.NDArray[Any] = self.pipeline_.predict(Xa)
        return out
