"""Calibration of predicted probabilities: expected calibration error and reliability.

The confidence of a window is its largest class probability, the prediction that
class. With the windows split into ``n_bins`` equal-width confidence bins
``((b - 1)/B, b/B]`` (the first bin also holds 0), the expected calibration error is
(docs/math.md §7)::

    ECE = Σ_b (n_b / n) |acc_b - conf_b|

``acc_b`` the share of the bin's windows predicted right and ``conf_b`` their mean
confidence (Guo et al. 2017, "On calibration of modern neural networks").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, InputError, ShapeError

__all__ = [
    "CALIBRATORS",
    "CalibrationRow",
    "Reliability",
    "expected_calibration_error",
    "fit_calibrator",
    "log_loss",
    "log_odds_gap",
    "mix",
    "nested_calibration",
    "reliability",
    "temperature_scale",
    "top_label",
]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Reliability:
    """Per confidence bin: ``edges`` ``(B + 1,)``, window ``count`` ``(B,)``, mean
    ``confidence`` and ``accuracy`` ``(B,)`` (NaN in an empty bin), and the ``ece``."""

    edges: Array
    count: npt.NDArray[np.int64]
    confidence: Array
    accuracy: Array
    ece: float


def reliability(proba: Any, y_true: Any, classes: Any, n_bins: int = 10) -> Reliability:
    """The reliability table of probabilities ``proba`` ``(n, K)`` (columns in the order
    of ``classes``) against the true labels ``y_true`` ``(n,)``."""
    p = as_f64("proba", proba, 2)
    y = np.asarray(y_true)
    cl = np.asarray(classes)
    if y.shape != (p.shape[0],):
        raise ShapeError(f"y_true: expected shape ({p.shape[0]},), got {y.shape}")
    if cl.shape != (p.shape[1],):
        raise ShapeError(f"classes: expected {p.shape[1]} classes (one per column), got {cl.shape}")
    if isinstance(n_bins, bool) or not isinstance(n_bins, (int, np.integer)) or n_bins < 1:
        raise ConfigError(f"n_bins: expected an integer >= 1, got {n_bins!r}")
    if p.shape[0] == 0:
        raise ShapeError("proba: no window")
    conf = p.max(axis=1)
    right = (cl[p.argmax(axis=1)] == y).astype(np.float64)
    edges = np.linspace(0.0, 1.0, int(n_bins) + 1)
    b = np.clip(np.ceil(conf * n_bins).astype(np.int64) - 1, 0, n_bins - 1)
    count = np.bincount(b, minlength=n_bins).astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mc = np.bincount(b, weights=conf, minlength=n_bins) / count
        ma = np.bincount(b, weights=right, minlength=n_bins) / count
    used = count > 0
    ece = float(np.sum(count[used] / p.shape[0] * np.abs(ma[used] - mc[used])))
    return Reliability(edges=edges, count=count, confidence=mc, accuracy=ma, ece=ece)


def expected_calibration_error(proba: Any, y_true: Any, classes: Any, n_bins: int = 10) -> float:
    """The ECE of :func:`reliability` (0 = calibrated)."""
    return reliability(proba, y_true, classes, n_bins).ece


# --- Calibrators fitted on out-of-run probabilities, and their nested test -------------

#: The calibrators of :func:`nested_calibration` (docs/math.md §7): maps of a model's
#: probabilities fitted on out-of-run probabilities of the training runs, and
#: scikit-learn's one-vs-rest ``CalibratedClassifierCV`` (``isotonic_ovr``,
#: ``sigmoid_ovr``; ``ensemble=False``, the inner grouped folds) as the reference.
CALIBRATORS: tuple[str, ...] = (
    "none",
    "temperature",
    "mix_uniform",
    "mix_prior",
    "temperature_mix",
    "toplabel_constant",
    "toplabel_isotonic",
    "toplabel_gap",
    "toplabel_gap_novelty",
    "isotonic_ovr",
    "sigmoid_ovr",
)

#: The floor of a probability before its logarithm (a naive Bayes' probabilities reach 0).
LOG_FLOOR = 1e-300
#: The largest log-odds gap used (``-log(LOG_FLOOR)`` is about 690).
GAP_CAP = 700.0
_ALPHAS = np.linspace(0.0, 1.0, 101)


def _log_p(proba: Array) -> Array:
    return np.asarray(np.log(np.maximum(proba, LOG_FLOOR)), dtype=np.float64)


def log_loss(proba: Any, y_idx: Any) -> float:
    """The mean ``-log p_true`` (``p`` floored at :data:`LOG_FLOOR`); ``y_idx`` the
    column of each row's true class."""
    p = as_f64("proba", proba, 2)
    yi = np.asarray(y_idx, dtype=np.intp)
    return float(-np.mean(np.log(np.maximum(p[np.arange(yi.size), yi], LOG_FLOOR))))


def temperature_scale(proba: Any, temperature: float) -> Array:
    """``softmax(log p / T)`` per row: temperature scaling of probabilities."""
    from scipy.special import softmax

    out: Array = softmax(_log_p(as_f64("proba", proba, 2)) / temperature, axis=1)
    return out


def mix(proba: Any, alpha: float, prior: Any) -> Array:
    """``(1 - α) p + α π`` per row: the probabilities mixed with the distribution ``π``
    ``(K,)`` (uniform or the training class shares). Keeps the argmax for a uniform
    ``π``."""
    p = as_f64("proba", proba, 2)
    return np.asarray((1.0 - alpha) * p + alpha * np.asarray(prior, dtype=np.float64))


def log_odds_gap(proba: Any) -> Array:
    """``log p_(1) - log p_(2)`` per row, the two largest probabilities (capped at
    :data:`GAP_CAP`): how far the best class is ahead, also where ``p_(1)`` is 1.0."""
    L = np.sort(_log_p(as_f64("proba", proba, 2)), axis=1)
    return np.asarray(np.minimum(L[:, -1] - L[:, -2], GAP_CAP), dtype=np.float64)


def top_label(proba: Any, confidence: Any) -> Array:
    """The probabilities whose largest is ``confidence`` ``(n,)`` (clipped to
    ``(1/K, 1]``, so that the argmax stays), the rest shared equally by the other
    classes: a top-label calibration."""
    p = as_f64("proba", proba, 2)
    n, k = p.shape
    c = np.clip(np.asarray(confidence, dtype=np.float64), 1.0 / k + 1e-9, 1.0)
    top = p.argmax(axis=1)
    out = np.repeat(((1.0 - c) / (k - 1))[:, None], k, axis=1)
    out[np.arange(n), top] = c
    return out


def _slog(v: Array) -> Array:
    return np.asarray(np.sign(v) * np.log1p(np.abs(v)), dtype=np.float64)


Calibrator = Callable[[Array, "Array | None"], Array]


def fit_calibrator(
    kind: str, proba: Any, y_idx: Any, novelty: Any = None, prior: Any = None
) -> Calibrator:
    """The calibrator ``kind`` (:data:`CALIBRATORS` but the scikit-learn ones) fitted on
    out-of-run probabilities ``proba`` ``(n, K)`` with true columns ``y_idx``:
    a function ``(proba, novelty) -> calibrated proba``. ``novelty``: the out-of-run
    novelty scores ``(n,)`` (``toplabel_gap_novelty`` only); ``prior`` the class
    shares (default: those of ``y_idx``). Choices, all by the log-loss of the fitted
    rows but ``toplabel_*`` (the likelihood of "the argmax is right"):

    - ``temperature``: ``softmax(log p / T)``, ``log T`` in ``[-3, 12]`` (bounded search);
    - ``mix_uniform`` / ``mix_prior``: :func:`mix` with ``α`` on a grid of 0.01;
    - ``temperature_mix``: ``T`` on ``e^0 … e^10`` (11 points) and ``α`` on a grid of 0.05;
    - ``toplabel_constant``: the share of fitted rows whose argmax is right, for every row;
    - ``toplabel_isotonic``: isotonic regression of "right" on ``max p``;
    - ``toplabel_gap``: logistic regression (``C = 1``) of "right" on
      ``log1p(gap)`` (:func:`log_odds_gap`);
    - ``toplabel_gap_novelty``: the same on ``log1p(gap)`` and the signed
      ``log1p`` of the novelty score.
    """
    from scipy.optimize import minimize_scalar
    from scipy.special import log_softmax
    from sklearn.isotonic import IsotonicRegression
    from sklearn.linear_model import LogisticRegression

    P = as_f64("proba", proba, 2)
    yi = np.asarray(y_idx, dtype=np.intp)
    n, k = P.shape
    if yi.shape != (n,):
        raise ShapeError(f"y_idx: expected shape ({n},), got {yi.shape}")
    pi = np.bincount(yi, minlength=k) / n if prior is None else np.asarray(prior, np.float64)
    uni = np.full(k, 1.0 / k)
    right = (P.argmax(axis=1) == yi).astype(np.float64)
    if kind == "none":
        return lambda Q, N: Q
    if kind == "temperature":
        L = _log_p(P)

        def nll(lt: float) -> float:
            return float(-np.mean(log_softmax(L / np.exp(lt), axis=1)[np.arange(n), yi]))

        t = float(np.exp(minimize_scalar(nll, bounds=(-3.0, 12.0), method="bounded").x))
        return lambda Q, N: temperature_scale(Q, t)
    if kind in ("mix_uniform", "mix_prior"):
        d = uni if kind == "mix_uniform" else pi
        a = float(min(_ALPHAS, key=lambda a: log_loss(mix(P, a, d), yi)))
        return lambda Q, N: mix(Q, a, d)
    if kind == "temperature_mix":
        cands = [(float(t), float(a)) for t in np.exp(np.linspace(0, 10, 11)) for a in _ALPHAS[::5]]
        scaled = {t: temperature_scale(P, t) for t, _ in cands}
        t, a = min(cands, key=lambda c: log_loss(mix(scaled[c[0]], c[1], pi), yi))
        return lambda Q, N: mix(temperature_scale(Q, t), a, pi)
    if kind == "toplabel_constant":
        share = float(right.mean())
        return lambda Q, N: top_label(Q, np.full(len(Q), share))
    if kind == "toplabel_isotonic":
        iso = IsotonicRegression(y_min=1.0 / k, y_max=1.0, out_of_bounds="clip")
        iso.fit(P.max(axis=1), right)
        return lambda Q, N: top_label(Q, iso.predict(Q.max(axis=1)))
    if kind in ("toplabel_gap", "toplabel_gap_novelty"):
        if len(np.unique(right)) < 2:  # every fitted row right (or wrong): constant
            c = float(right.mean())
            return lambda Q, N: top_label(Q, np.full(len(Q), c))
        use_nov = kind == "toplabel_gap_novelty"
        if use_nov and novelty is None:
            raise InputError(f"novelty: {kind} needs the out-of-run novelty scores")

        def feats(Q: Array, N: Array | None) -> Array:
            g = np.log1p(log_odds_gap(Q))[:, None]
            if not use_nov:
                return np.asarray(g)
            if N is None:
                raise InputError(f"novelty: {kind} needs the novelty scores of the rows")
            return np.column_stack([g, _slog(np.asarray(N, dtype=np.float64))])

        lr = LogisticRegression(C=1.0).fit(feats(P, novelty), right)
        return lambda Q, N: top_label(Q, lr.predict_proba(feats(Q, N))[:, 1])
    raise ConfigError(f"kind: unknown calibrator {kind!r} (known: {', '.join(CALIBRATORS)})")


@dataclass(frozen=True)
class CalibrationRow:
    """One calibrator under nested leave-one-run-out: ``ece``, ``log_loss``,
    ``accuracy`` of the argmax, ``mean_confidence``, and the ``ece_runs`` median and
    5-95 % range of the ECE over 200 bootstrap resamples of the runs (seed 0)."""

    ece: float
    log_loss: float
    accuracy: float
    mean_confidence: float
    ece_runs: tuple[float, float, float]


def _run_bootstrap(
    P: Array, y: npt.NDArray[Any], classes: npt.NDArray[Any], g: npt.NDArray[Any]
) -> tuple[float, float, float]:
    rng = np.random.default_rng(0)
    runs = np.unique(g)
    rows = {r: np.flatnonzero(g == r) for r in runs}
    v = [
        expected_calibration_error(
            P[ii := np.concatenate([rows[r] for r in rng.choice(runs, len(runs))])],
            y[ii],
            classes,
        )
        for _ in range(200)
    ]
    return (float(np.median(v)), float(np.quantile(v, 0.05)), float(np.quantile(v, 0.95)))


def nested_calibration(
    estimator: Any,
    X: Any,
    y: Any,
    groups: Any,
    kinds: Sequence[str] = CALIBRATORS,
    inner: str = "loro",
) -> tuple[dict[str, CalibrationRow], dict[str, Array]]:
    """Each calibrator of ``kinds`` under nested leave-one-run-out: for every outer
    run, ``estimator`` (cloned) is fitted on the other runs; the calibrator is fitted on
    the training runs' out-of-run probabilities (``inner="loro"``: leave one training run
    out; ``"group5"``: ``GroupKFold(5)``), with the out-of-run ``loglik`` novelty scores
    for ``toplabel_gap_novelty``, and applied to the outer model's probabilities of the
    held-out run. Returns the rows by kind and the calibrated probabilities ``(n, K)``
    (columns the sorted classes)."""
    from sklearn.base import clone
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.model_selection import GroupKFold, LeaveOneGroupOut

    from hexfeat.models.novelty import NoveltyScore

    Xa = as_f64("X", X, 2)
    ya, ga = np.asarray(y), np.asarray(groups)
    if ya.shape != (len(Xa),) or ga.shape != (len(Xa),):
        raise ShapeError(f"y, groups: expected shape ({len(Xa)},) (one per row of X)")
    if inner not in ("loro", "group5"):
        raise ConfigError(f"inner: expected 'loro' or 'group5', got {inner!r}")
    for kd in kinds:
        if kd not in CALIBRATORS:
            raise ConfigError(f"kinds: unknown calibrator {kd!r} (known: {', '.join(CALIBRATORS)})")
    if len(np.unique(ga)) < 3:
        raise InputError("groups: nested leave-one-run-out needs three or more runs")
    classes = np.unique(ya)
    k = len(classes)
    out = {kd: np.zeros((len(ya), k)) for kd in kinds}

    def full(m: Any, Z: Array) -> Array:
        P = np.zeros((len(Z), k))
        P[:, np.searchsorted(classes, m.classes_)] = m.predict_proba(Z)
        return P

    nov = "toplabel_gap_novelty" in kinds
    for tr, te in LeaveOneGroupOut().split(Xa, ya, ga):
        Xt, yt, gt = Xa[tr], ya[tr], ga[tr]
        if inner == "loro":
            splits = list(LeaveOneGroupOut().split(Xt, yt, gt))
        else:
            splits = list(GroupKFold(n_splits=min(5, len(np.unique(gt)))).split(Xt, yt, gt))
        P_in = np.zeros((len(tr), k))
        N_in = np.zeros(len(tr)) if nov else None
        for a, b in splits:
            P_in[b] = full(clone(estimator).fit(Xt[a], yt[a]), Xt[b])
            if N_in is not None:
                N_in[b] = NoveltyScore().fit(Xt[a], yt[a]).score(Xt[b])
        yi = np.searchsorted(classes, yt)
        P_te = full(clone(estimator).fit(Xt, yt), Xa[te])
        N_te = NoveltyScore().fit(Xt, yt).score(Xa[te]) if nov else None
        for kd in kinds:
            if kd in ("isotonic_ovr", "sigmoid_ovr"):
                method = kd.split("_")[0]
                cal = CalibratedClassifierCV(
                    clone(estimator), method=method, cv=splits, ensemble=False
                ).fit(Xt, yt)
                out[kd][te] = full(cal, Xa[te])
            else:
                out[kd][te] = fit_calibrator(kd, P_in, yi, N_in)(P_te, N_te)
    rows: dict[str, CalibrationRow] = {}
    y_idx = np.searchsorted(classes, ya)
    for kd, P in out.items():
        rows[kd] = CalibrationRow(
            ece=expected_calibration_error(P, ya, classes),
            log_loss=log_loss(P, y_idx),
            accuracy=float(np.mean(classes[P.argmax(axis=1)] == ya)),
            mean_confidence=float(P.max(axis=1).mean()),
            ece_runs=_run_bootstrap(P, ya, classes, ga),
        )
    return rows, out
