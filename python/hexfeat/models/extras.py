"""Probabilities and "unknown terrain" for any exported model, fitted on training data.

:func:`calibrate` fits a scikit-learn estimator and a **calibration map** of its
scores (the one-vs-one decisions of an SVM, the probabilities of a probabilistic
model), fitted on *out-of-run* scores, each window scored by a model fitted without its
run (``GroupKFold``), so that the map learns how confident the model is on a run it has
not seen: for an SVM by default a temperature over its one-vs-one votes, else a
top-label map of its vote (the vote's label, a logistic confidence of its vote margin
and duel) or a temperature over its per-class decision sums; for a probabilistic
model a temperature over its log-probabilities or a top-label map; or a multinomial
logistic regression of the scores (:func:`fit_calibration`).
:func:`with_novelty` adds the ``"loglik"`` novelty score
(:class:`~hexfeat.models.novelty.NoveltyScore`) and its grouped threshold. Both travel
in the model file (``docs/model-format.md``) and run in Rust: ``model.predict_proba``,
``model.novelty_score``, the streams' ``unknown`` results::

    model = hexfeat.calibrate(paper_svm(), X, y, groups, feature_set=fs)
    model = hexfeat.with_novelty(model, X, y, groups)
    model.save("terrain.json")
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, InputError, ShapeError
from hexfeat.features.featureset import FeatureSet
from hexfeat.features.servo import FeatureConfig
from hexfeat.models.base import ExportedModel
from hexfeat.models.exported import (
    AnyExported,
    GaussianNaiveBayes,
    GradientBoostedTrees,
    LogisticClassifier,
    export_sklearn,
)
from hexfeat.models.novelty import NoveltyScore, grouped_threshold, novelty_payload

__all__ = [
    "CALIBRATIONS",
    "GAP_CAP",
    "LOG_FLOOR",
    "calibrate",
    "fit_calibration",
    "log_odds_gap",
    "model_scores",
    "ovo_votes",
    "svm_top_label_proba",
    "temperature_of",
    "vote_features",
    "with_novelty",
]

Array = npt.NDArray[np.float64]


def model_scores(model: ExportedModel, X: Any) -> Array:
    """The scores ``(n, n_scores)`` the Rust core gives a model's rows: the one-vs-one
    decisions of an SVM (one column for two classes), the model's own probabilities
    for naive Bayes, logistic regression and boosted trees (before any calibration map)."""
    x = as_f64("X", X, 2)
    if isinstance(model, (GaussianNaiveBayes, LogisticClassifier, GradientBoostedTrees)):
        p: Array = model._native.predict_proba(x)
        return p
    d = np.asarray(model.decision_function(x), dtype=np.float64)  # type: ignore[attr-defined]
    return d.reshape(len(x), -1)


def _checked(X: Any, y: Any, groups: Any) -> tuple[Array, npt.NDArray[Any], npt.NDArray[Any]]:
    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if ya.shape != (len(Xa),) or ga.shape != (len(Xa),):
        raise ShapeError(
            f"y, groups: expected shape ({len(Xa)},) (one per row of X), got {ya.shape} and "
            f"{ga.shape}"
        )
    return Xa, ya, ga


def _names(X: Array) -> list[str]:
    # explicit names: the linear SVM's export otherwise assumes the servo features
    return [f"x{i}" for i in range(X.shape[1])]


#: The calibration maps :func:`fit_calibration` fits.
CALIBRATIONS = (
    "temperature",
    "votes",
    "logistic",
    "top_label",
    "top_label_novelty",
    "svm_top_label",
    "svm_top_label_novelty",
)

_WITH_NOVELTY = ("top_label_novelty", "svm_top_label_novelty")

#: The floor of a probability before its logarithm in a ``"temperature"`` calibration
#: of a model's own probabilities (the Rust core's ``LOG_FLOOR``, the same value).
LOG_FLOOR = 1e-300
#: The largest log-odds gap of a ``"top_label"`` calibration (the Rust core's ``GAP_CAP``).
GAP_CAP = 700.0


def _class_sums(n_classes: int, n_scores: int, proba: bool) -> Array:
    """``M`` ``(C, n_scores)``: the per-class score ``u = M d`` of a row of one-vs-one
    decisions ``d``: ``u_k`` sums the decisions of the pairs in favour of ``k``
    (``d_p`` for ``p = (k, j)``, ``-d_p`` for ``p = (i, k)``; two classes: ``u = (-d, d)``)."""
    if n_classes == 2:
        return np.array([[-1.0], [1.0]])
    M = np.zeros((n_classes, n_scores))
    pairs = [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]
    for p, (i, j) in enumerate(pairs):
        M[i, p] += 1.0
        M[j, p] -= 1.0
    return M


def ovo_votes(d: Any, n_classes: int) -> Array:
    """The one-vs-one votes ``(n, C)`` of an SVM's decisions ``d`` ``(n, n_pairs)``
    (scikit-learn's ``decision_function`` layout, pairs ``(i, j)``, ``i < j``, in
    lexicographic order): pair ``(i, j)`` votes ``i`` when its decision is ``> 0``, else
    ``j``; two classes (one decision): class 1 when ``d >= 0`` (LIBSVM's rule, the Rust
    core's ``ovo_vote``). The first maximum of a row is the SVM's prediction."""
    D = as_f64("d", d, 2)
    v = np.zeros((len(D), n_classes))
    if n_classes == 2:
        v[:, 1] = D[:, 0] >= 0
        v[:, 0] = 1.0 - v[:, 1]
        return v
    pairs = [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]
    if D.shape[1] != len(pairs):
        raise ShapeError(f"d: expected {len(pairs)} decisions a row, got {D.shape[1]}")
    for p, (i, j) in enumerate(pairs):
        win = D[:, p] > 0
        v[:, i] += win
        v[:, j] += ~win
    return v


def vote_features(d: Any, n_classes: int) -> tuple[Array, Array, Array]:
    """What an SVM's vote shows, per row of decisions ``d`` ``(n, n_pairs)``: the
    winner ``w`` (the first maximum of :func:`ovo_votes`, the SVM's prediction), the
    vote margin ``v_w - v_r`` over the runner-up ``r`` (the other class with the most
    votes, the first of them; two classes: 1) and the duel, the decision of the pair of
    ``w`` and ``r`` oriented towards ``w`` (``d_p`` when ``w < r``, else ``-d_p``; two
    classes: ``d`` when ``w = 1``, else ``-d``): ``(winner, margin, duel)``, each
    ``(n,)``, the features of the ``"svm_top_label"`` map (docs/math.md §2)."""
    D = as_f64("d", d, 2)
    V = ovo_votes(D, n_classes)
    rows = np.arange(len(V))
    w = V.argmax(axis=1)
    others = V.copy()
    others[rows, w] = -np.inf
    r = others.argmax(axis=1)
    margin = V[rows, w] - V[rows, r]
    if n_classes == 2:
        duel = np.where(w == 1, D[:, 0], -D[:, 0])
    else:
        lo, hi = np.minimum(w, r), np.maximum(w, r)
        at = lo * (2 * n_classes - lo - 1) // 2 + (hi - lo - 1)
        duel = np.where(w < r, D[rows, at], -D[rows, at])
    return w.astype(np.float64), margin, np.asarray(duel, dtype=np.float64)


def _signed_log1p(x: Array) -> Array:
    return np.asarray(np.sign(x) * np.log1p(np.abs(x)), dtype=np.float64)


def svm_top_label_proba(d: Any, n_classes: int, calibration: Mapping[str, Any]) -> Array:
    """The probabilities ``(n, C)`` of an ``"svm_top_label"`` map ``calibration`` (the
    file's object, no novelty coefficient) of decisions ``d`` ``(n, n_pairs)``, in NumPy,
    as the Rust core computes them (docs/math.md §2): for evaluations that hold
    scikit-learn decisions rather than a model file (``servo_fusion``)."""
    coef = [float(v) for v in calibration["coef"]]
    if len(coef) != 2:
        raise ConfigError("calibration: expected 2 coefficients (margin, duel), no novelty")
    D = as_f64("d", d, 2)
    k = n_classes
    V = ovo_votes(D, k)
    w, margin, duel = vote_features(D, k)
    rows, wi = np.arange(len(D)), w.astype(np.intp)
    z = coef[0] * margin + coef[1] * _signed_log1p(duel) + float(calibration["intercept"])
    c = np.clip(1.0 / (1.0 + np.exp(-z)), 1.0 / k + 1e-9, 1.0)
    others = V.copy()
    others[rows, wi] = -np.inf
    e = np.exp((others - others.max(axis=1, keepdims=True)) / float(calibration["temperature"]))
    omega = e / e.sum(axis=1, keepdims=True)
    u, rest = 1.0 / (k - 1), 1.0 - c
    top, c_hat = omega.max(axis=1), 0.5 * (c + rest * u)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(rest * top <= c_hat, 1.0, (c_hat - rest * u) / (rest * (top - u)))
    P = rest[:, None] * (lam[:, None] * omega + (1.0 - lam[:, None]) * u)
    P[rows, wi] = c
    return np.asarray(P, dtype=np.float64)


def _svm_top_label(
    D: Array, y_idx: npt.NDArray[np.intp], k: int, novelty: Array | None, C: float
) -> dict[str, Any]:
    """The ``"svm_top_label"`` object of out-of-run decisions ``D``: the votes'
    temperature (as ``"votes"``) for the others' share, and ``LogisticRegression(C)`` of
    "the vote is right" on the margin, ``sign(duel) log1p(|duel|)`` [and the novelty
    scores' ``sign(s) log1p(|s|)``]; a constant confidence when every vote is right (or
    wrong)."""

    t = _temperature(ovo_votes(D, k), y_idx, np.eye(k))
    w, margin, duel = vote_features(D, k)
    cols = [margin, _signed_log1p(duel)]
    if novelty is not None:
        cols.append(_signed_log1p(novelty))
    coef, b = _right_logistic(np.column_stack(cols), (w == y_idx).astype(np.float64), C)
    return {"method": "svm_top_label", "coef": coef, "intercept": b, "temperature": t}


def _right_logistic(feats: Array, right: Array, C: float) -> tuple[list[float], float]:
    """``(coef, intercept)`` of ``LogisticRegression(C)`` of ``right`` (0/1) on
    ``feats``; zero coefficients and the log-odds of the (clipped) share right when
    every row is right, or every row wrong."""
    from sklearn.linear_model import LogisticRegression

    if len(np.unique(right)) < 2:
        share = float(np.clip(right.mean(), 1e-6, 1 - 1e-6))
        return [0.0] * feats.shape[1], float(np.log(share / (1 - share)))
    lr = LogisticRegression(C=C, max_iter=5000).fit(feats, right)
    return [float(v) for v in lr.coef_[0]], float(lr.intercept_[0])


def _temperature(S: Array, y_idx: npt.NDArray[np.int64], M: Array) -> float:
    """The ``T`` minimising the log-loss of ``softmax(M s / T)`` on ``S`` (bounded
    search over ``log T`` in [-4, 4])."""
    from scipy.optimize import minimize_scalar
    from scipy.special import log_softmax

    U = S @ M.T

    def loss(log_t: float) -> float:
        lp = log_softmax(U / np.exp(log_t), axis=1)
        return float(-lp[np.arange(len(y_idx)), y_idx].mean())

    r = minimize_scalar(loss, bounds=(-4.0, 4.0), method="bounded")
    return float(np.exp(r.x))


def temperature_of(proba: Any, y_idx: Any) -> float:
    """The ``T`` minimising the log-loss of ``softmax(log max(q, LOG_FLOOR) / T)`` on
    probabilities ``proba`` ``(n, C)`` with true columns ``y_idx`` ``(n,)`` (bounded
    search over ``log T`` in [-3, 12]: a naive Bayes may need ``T`` in the hundreds)."""
    from scipy.optimize import minimize_scalar
    from scipy.special import log_softmax

    L = np.log(np.maximum(as_f64("proba", proba, 2), LOG_FLOOR))
    yi = np.asarray(y_idx, dtype=np.intp)
    if yi.shape != (len(L),):
        raise ShapeError(f"y_idx: expected shape ({len(L)},), got {yi.shape}")
    rows = np.arange(len(yi))

    def loss(log_t: float) -> float:
        return float(-log_softmax(L / np.exp(log_t), axis=1)[rows, yi].mean())

    r = minimize_scalar(loss, bounds=(-3.0, 12.0), method="bounded")
    return float(np.exp(r.x))


def log_odds_gap(proba: Any) -> Array:
    """``min(log q_(1) - log q_(2), GAP_CAP)`` per row of probabilities ``(n, C)``, the
    two largest, floored at :data:`LOG_FLOOR`: how far the best class is ahead."""
    L = np.sort(np.log(np.maximum(as_f64("proba", proba, 2), LOG_FLOOR)), axis=1)
    return np.asarray(np.minimum(L[:, -1] - L[:, -2], GAP_CAP), dtype=np.float64)


def _top_label(S: Array, right: Array, novelty: Array | None, C: float) -> dict[str, Any]:
    """The ``"top_label"`` object: ``LogisticRegression(C)`` of ``right`` on
    ``log1p(gap)`` [and ``sign(s) log1p(|s|)`` of the novelty scores]; a constant
    confidence when every row is right (or wrong)."""

    F = [np.log1p(log_odds_gap(S))]
    if novelty is not None:
        F.append(_signed_log1p(novelty))
    feats = np.column_stack(F)
    coef, b = _right_logistic(feats, right, C)
    return {"method": "top_label", "coef": coef, "intercept": b}


def fit_calibration(
    estimator: Any,
    X: Any,
    y: Any,
    groups: Any,
    *,
    method: str | None = None,
    n_splits: int = 5,
    C: float = 1.0,
) -> dict[str, Any]:
    """The ``calibration`` object of a model file for ``estimator`` (unfitted; cloned
    per fold), fitted on the out-of-run scores of ``X`` (``GroupKFold`` over ``groups``
    with ``min(n_splits, n_groups)`` folds; every fold's training runs must hold every
    class):

    - ``"votes"`` (the default for an SVM): ``p = softmax(v / T)``, ``v`` the
      one-vs-one votes of each class (:func:`ovo_votes`), one temperature ``T``
      minimising the out-of-run log-loss. Its argmax is the SVM's prediction, but tied
      votes share their probability, so it is under-confident with five classes
      (docs/any-sensor.md);
    - ``"temperature"`` (the default for a model with probabilities): one temperature
      ``T`` minimising the out-of-run log-loss. For an SVM ``p = softmax(M d / T)``,
      ``M d`` the per-class sums of the one-vs-one decisions in favour of each class
      (stored as the logistic map ``A = M / T``; its argmax can differ from the SVM's
      vote: on the simulator's seed 2013, leave-one-location-out, it is right on 72 %
      of windows against the vote's 89 %, docs/simulator.md); for a model with
      probabilities ``q`` of its own (naive Bayes, logistic regression, boosted trees)
      ``p = softmax(log q / T)`` (the file's
      ``"temperature"`` map, ``q`` floored at :data:`LOG_FLOOR`). Monotone in each
      class's evidence and keeps the argmax, so it cannot learn that one terrain's runs
      "look like" another's from a handful of runs;
    - ``"logistic"``: a ``LogisticRegression(C=C)`` on the scores (any linear map; for
      an SVM on BorealTC-dev it overfits the run-level confusions, docs/any-sensor.md);
    - ``"top_label"`` (models with probabilities of their own): a
      ``LogisticRegression(C=C)`` of "the argmax is right" on ``log1p`` of the log-odds
      gap of the two best classes (:func:`log_odds_gap`); the argmax class gets that
      confidence, the others share the rest equally;
    - ``"top_label_novelty"``: the same on the gap and ``sign(s) log1p(|s|)`` of the
      out-of-run ``"loglik"`` novelty scores ``s`` (each fold's
      :class:`~hexfeat.models.novelty.NoveltyScore` fitted on its training runs); the
      file's map then takes the file's novelty score (:func:`calibrate` adds it);
    - ``"svm_top_label"`` (SVMs): the label stays the vote; a
      ``LogisticRegression(C=C)`` of "the out-of-run vote is right" on the vote margin
      and ``sign(δ) log1p(|δ|)`` of the winner's decision against the runner-up
      (:func:`vote_features`) gives its confidence, the other classes share the rest
      by ``softmax(v / T)`` among them (``T`` the ``"votes"`` temperature), flattened
      so that none reaches the winner;
      ``"svm_top_label_novelty"`` adds the novelty score as ``"top_label_novelty"``.
      Its argmax is the SVM's prediction; by nested leave-one-run-out on borealtc-dev
      its ECE is 0.03-0.10 below the ``"votes"`` map's at 5 inner folds, but not for
      the RBF SVM with inner leave-one-run-out, nor on the simulator (per window 0.071
      against 0.027), so it is not the default (docs/any-sensor.md).

    The file's objects are those of ``docs/model-format.md``."""
    from sklearn.base import clone
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold

    if method is not None and method not in CALIBRATIONS:
        raise ConfigError(f"method: expected one of {CALIBRATIONS}, got {method!r}")
    Xa, ya, ga = _checked(X, y, groups)
    classes = np.unique(ya)
    k = min(n_splits, len(np.unique(ga)))
    if k < 2:
        raise InputError("groups: a grouped calibration needs two or more runs")
    scores: Array | None = None
    novelty = np.empty(len(Xa)) if method in _WITH_NOVELTY else None
    for tr, te in GroupKFold(n_splits=k).split(Xa, ya, ga):
        if len(np.unique(ya[tr])) != len(classes):
            raise InputError(
                "groups: a fold's training runs miss a class; every class needs runs in "
                "at least two groups to calibrate by grouped CV"
            )
        fold = export_sklearn(clone(estimator).fit(Xa[tr], ya[tr]), _names(Xa))
        proba = isinstance(fold, (GaussianNaiveBayes, LogisticClassifier, GradientBoostedTrees))
        s = model_scores(fold, Xa[te])
        if scores is None:
            scores = np.empty((len(Xa), s.shape[1]))
        scores[te] = s
        if novelty is not None:
            novelty[te] = NoveltyScore("loglik").fit(Xa[tr], ya[tr]).score(Xa[te])
    assert scores is not None
    if method is None:
        method = "temperature" if proba else "votes"
    if method == "votes":
        if proba:
            raise ConfigError(
                "method: 'votes' maps an SVM's one-vs-one decisions; a model with "
                "probabilities of its own takes 'temperature', 'top_label' or 'logistic'"
            )
        V = ovo_votes(scores, len(classes))
        t = _temperature(V, np.searchsorted(classes, ya), np.eye(len(classes)))
        return {"method": "votes", "temperature": t}
    if method in ("svm_top_label", "svm_top_label_novelty"):
        if proba:
            raise ConfigError(
                f"method: {method!r} maps an SVM's one-vs-one decisions; a model with "
                "probabilities of its own takes 'temperature', 'top_label' or 'logistic'"
            )
        return _svm_top_label(scores, np.searchsorted(classes, ya), len(classes), novelty, C)
    if method in ("top_label", "top_label_novelty"):
        if not proba:
            raise ConfigError(
                f"method: {method!r} maps a model's own probabilities; an SVM takes "
                "'svm_top_label', 'votes', 'temperature' or 'logistic'"
            )
        right = (classes[scores.argmax(axis=1)] == ya).astype(np.float64)
        return _top_label(scores, right, novelty, C)
    if method == "temperature" and proba:  # the evidence is log q, not linear in q
        t = temperature_of(scores, np.searchsorted(classes, ya))
        return {"method": "temperature", "temperature": t}
    if method == "temperature":
        M = _class_sums(len(classes), scores.shape[1], proba)
        t = _temperature(scores, np.searchsorted(classes, ya), M)
        A = M / t
        if len(classes) == 2:  # sigmoid(a d): softmax((-d, d) / T) is sigmoid(2 d / T)
            A = A[1:] - A[:1]
        return {
            "method": "logistic",
            "coef": A.tolist(),
            "intercept": [0.0] * A.shape[0],
        }
    lr = LogisticRegression(C=C, max_iter=5000).fit(scores, ya)
    return {
        "method": "logistic",
        "coef": lr.coef_.tolist(),
        "intercept": np.asarray(lr.intercept_, dtype=np.float64).tolist(),
    }


def calibrate(
    estimator: Any,
    X: Any,
    y: Any,
    groups: Any,
    *,
    method: str | None = None,
    n_splits: int = 5,
    C: float = 1.0,
    feature_names: Sequence[str] | None = None,
    feature_set: FeatureSet | FeatureConfig | None = None,
    metadata: Mapping[str, str] | None = None,
) -> AnyExported:
    """``estimator`` (unfitted, cloned) fitted on all of ``X, y`` and exported
    (:func:`~hexfeat.models.exported.export_sklearn`), carrying the calibration map of
    :func:`fit_calibration`: its ``predict_proba`` is then defined for any model. With
    ``method="top_label_novelty"`` (or ``"svm_top_label_novelty"``) it also carries the
    ``"loglik"`` novelty score (as
    :func:`with_novelty` with its defaults), which the map takes."""
    from sklearn.base import clone

    Xa, ya, ga = _checked(X, y, groups)
    cal = fit_calibration(estimator, Xa, ya, ga, method=method, n_splits=n_splits, C=C)
    if feature_names is None and feature_set is None:
        feature_names = _names(Xa)
    model = export_sklearn(
        clone(estimator).fit(Xa, ya), feature_names, feature_set, metadata=metadata
    )
    if method in _WITH_NOVELTY:  # the map takes the file's novelty score
        score = NoveltyScore("loglik").fit(Xa, ya)
        threshold = grouped_threshold(Xa, ya, ga, 0.95, 5, "loglik")  # with_novelty's
        return model.with_extras(calibration=cal, novelty=novelty_payload(score, threshold))
    return model.with_extras(calibration=cal)


def with_novelty(
    model: AnyExported,
    X: Any,
    y: Any,
    groups: Any,
    *,
    quantile: float = 0.95,
    n_splits: int = 5,
) -> AnyExported:
    """``model`` carrying the ``"loglik"`` novelty score fitted on its training
    windows ``X, y`` and the threshold of :func:`grouped_threshold` (the ``quantile``
    of out-of-run scores: about ``1 - quantile`` of a new run's known windows lost)."""
    Xa, ya, ga = _checked(X, y, groups)
    if Xa.shape[1] != model.n_features_in_:
        raise ShapeError(f"X: the model has {model.n_features_in_} features, X has {Xa.shape[1]}")
    score = NoveltyScore("loglik").fit(Xa, ya)
    threshold = grouped_threshold(Xa, ya, ga, quantile, n_splits, "loglik")
    return model.with_extras(novelty=novelty_payload(score, threshold))
