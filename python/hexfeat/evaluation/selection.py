"""Forward feature selection (Hoffmann et al. 2014's Figs. 3-4 and the protocol of its
Tables 2-3), and the row/column layout the study's tables share.

Each run of :func:`forward_selection` scores candidate subsets by stratified k-fold CV
(:func:`hexfeat.evaluation.folds.cv_splits`), z-scoring the features with each
training fold's own mean and deviation. Two fast scorers give exactly the
classifier's CV predictions without refitting a pipeline per candidate:

- naive Bayes (``estimator=None``): the log-likelihood is a sum over features, so every
  candidate of a step is scored at once from per-feature terms;
- the paper's SVM (``estimator="svm"``: ``SVC(kernel="rbf", C=1, gamma=1/n_features)``
  on the z-scored subset): the squared distances of the chosen features are kept per
  fold, so a candidate's RBF kernel is ``exp(-(D + d_j) / (m + 1))`` and the SVM is fitted
  on that precomputed kernel (``SVC(kernel="precomputed")``), folds in parallel
  processes (``n_jobs``). ``shortlist=M`` scores with the SVM only the ``M``
  candidates naive Bayes ranks best at that step (an approximation, reported as such).

Any other estimator is refitted for every candidate and fold (slow).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.base import clone

from hexfeat.errors import InputError
from hexfeat.evaluation.folds import cv_splits

__all__ = [
    "SelectionResult",
    "SelectionTable",
    "TableLayout",
    "forward_selection",
    "modality_of",
    "selection_table",
    "table_layout",
]

Array = npt.NDArray[np.float64]
Folds = list[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]]


def modality_of(name: str) -> str:
    """``"knee"`` of ``"knee.FL.kurtosis"``: a feature name up to its first dot."""
    return name.split(".", 1)[0]


# -- the tables' layout --------------------------------------------------------------


@dataclass
class TableLayout:
    """The rows and columns of the study's tables (Tables 2-3): rows ``pooled`` (the
    samples of the pooled gaits), ``per-gait`` (the same samples, one classifier per
    gait) and each gait alone; columns ``all`` and each modality alone. ``X``, ``y``,
    ``gaits`` the checked inputs, ``names`` the feature names."""

    X: Array
    y: npt.NDArray[Any]
    gaits: npt.NDArray[np.str_]
    names: list[str]
    rows: list[str]
    gait_rows: list[str]
    columns: list[str]
    colidx: dict[str, npt.NDArray[np.intp]]
    pool: list[str]

    def mask(self, row: str) -> npt.NDArray[np.bool_]:
        """The samples of ``row``."""
        if row in ("pooled", "per-gait"):
            return np.isin(self.gaits, self.pool)
        return np.asarray(self.gaits == row)

    def cells(self, rows: Sequence[str] | None = None) -> Iterator[tuple[str, str, Array, Any]]:
        """``(row, column, X of the cell, y of the cell)`` over ``rows`` (default all)
        and every column: the one loop both tables run."""
        for r in self.rows if rows is None else rows:
            m = self.mask(r)
            for c in self.columns:
                yield r, c, self.X[np.ix_(m, self.colidx[c])], self.y[m]

    def n_samples(self, row: str) -> int:
        """The number of samples of ``row``."""
        return int(self.mask(row).sum())


def table_layout(
    X: Any,
    y: Any,
    gaits: Sequence[Any],
    names: Sequence[str],
    pooled_gaits: Sequence[Any] | None = None,
    modality: Callable[[str], str] = modality_of,
) -> TableLayout:
    """The checked :class:`TableLayout` of a study's inputs."""
    Xa = np.asarray(X, dtype=np.float64)
    ya = np.asarray(y)
    nm = [str(n) for n in names]
    garr = np.asarray([str(v) for v in gaits])
    if Xa.ndim != 2 or Xa.shape != (ya.shape[0], len(nm)) or garr.shape[0] != ya.shape[0]:
        raise InputError(
            f"X, y, gaits, names: expected X (n, {len(nm)}), y and gaits of n, got X "
            f"{Xa.shape}, y {ya.shape}, {garr.shape[0]} gaits"
        )
    mods = list(dict.fromkeys(modality(n) for n in nm))
    colidx = {"all": np.arange(len(nm))}
    colidx.update({m: np.array([i for i, n in enumerate(nm) if modality(n) == m]) for m in mods})
    gait_rows = list(dict.fromkeys(garr.tolist()))
    pool = gait_rows if pooled_gaits is None else [str(p) for p in pooled_gaits]
    return TableLayout(
        Xa,
        ya,
        garr,
        nm,
        ["pooled", "per-gait", *gait_rows],
        gait_rows,
        ["all", *mods],
        colidx,
        pool,
    )


# -- forward selection ---------------------------------------------------------------


@dataclass
class SelectionResult:
    """Forward selection over ``runs`` runs: ``chosen[r]`` the feature indices run ``r``
    chose in order, ``scores[r]`` the CV accuracy after each choice; ``names``."""

    names: list[str]
    chosen: list[list[int]]
    scores: list[list[float]]
    modality: Callable[[str], str] = modality_of

    def feature_counts(self) -> Counter[str]:
        """How many runs chose each feature."""
        return Counter(self.names[j] for run in self.chosen for j in run)

    def modality_counts(self) -> Counter[str]:
        """How often each modality was chosen, over all runs and steps."""
        return Counter(self.modality(self.names[j]) for run in self.chosen for j in run)

    def to_json(self) -> dict[str, Any]:
        """A JSON-safe dict of the runs and the counts."""
        return {
            "chosen": [[self.names[j] for j in run] for run in self.chosen],
            "scores": self.scores,
            "feature_counts": dict(self.feature_counts().most_common()),
            "modality_counts": dict(self.modality_counts().most_common()),
        }


def _nb_loglik_terms(
    Xtr: Array, ytr: npt.NDArray[Any], Xte: Array, classes: npt.NDArray[Any]
) -> tuple[Array, Array]:
    """Per-feature Gaussian log-likelihood terms ``(n_test, n_classes, n_features)`` and
    log priors ``(n_classes,)``, as GaussianNB computes them (variance floor
    ``1e-9 * max variance`` over all features)."""
    eps = 1e-9 * float(np.var(Xtr, axis=0).max())
    mu = np.stack([Xtr[ytr == c].mean(axis=0) for c in classes])
    var = np.stack([Xtr[ytr == c].var(axis=0) for c in classes]) + eps
    prior = np.array([np.mean(ytr == c) for c in classes])
    d = Xte[:, None, :] - mu[None, :, :]
    terms = -0.5 * np.log(2.0 * math.pi * var)[None] - 0.5 * d * d / var[None]
    return terms, np.log(prior)


def _zscore_fold(X: Array, tr: npt.NDArray[np.intp]) -> Array:
    """``X`` z-scored with the training rows' mean and deviation (a scaler fitted inside
    the fold: nothing of the test rows leaks in)."""
    mu, sd = X[tr].mean(axis=0), X[tr].std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    return np.asarray((X - mu) / sd, dtype=np.float64)


class _NbScorer:
    """Naive Bayes' CV hits of every candidate added to a chosen set, from per-feature
    log-likelihood terms of each fold."""

    def __init__(self, X: Array, y: npt.NDArray[Any], folds: Folds) -> None:
        self.classes = np.unique(y)
        self.parts = []
        for tr, te in folds:
            Z = _zscore_fold(X, tr)
            terms, lp = _nb_loglik_terms(Z[tr], y[tr], Z[te], self.classes)
            self.parts.append((terms, lp, np.searchsorted(self.classes, y[te])))

    def hits(self, chosen: Sequence[int]) -> Array:
        """CV hits (summed over folds) of ``chosen`` plus each feature."""
        out = np.zeros(self.parts[0][0].shape[2])
        for terms, lp, yt in self.parts:
            base = terms[:, :, list(chosen)].sum(axis=2) + lp
            total = base[:, :, None] + terms  # (n_test, classes, features)
            out += (np.argmax(total, axis=1) == yt[:, None]).sum(axis=0)
        return out


def _select_nb(
    X: Array,
    y: npt.NDArray[Any],
    folds: Folds,
    max_features: int,
    tol: float,
) -> tuple[list[int], list[float]]:
    nb = _NbScorer(X, y, folds)
    n = X.shape[0]
    chosen: list[int] = []
    scores: list[float] = []
    best_prev = -math.inf
    # the chosen terms summed incrementally, in the order chosen (as before)
    acc_sum = [np.zeros((t.shape[0], nb.classes.size)) + lp for t, lp, _ in nb.parts]
    while len(chosen) < min(max_features, X.shape[1]):
        hits = np.zeros(X.shape[1])
        for (terms, _, yt), base in zip(nb.parts, acc_sum, strict=True):
            total = base[:, :, None] + terms  # (n_test, classes, features)
            hits += (np.argmax(total, axis=1) == yt[:, None]).sum(axis=0)
        hits[chosen] = -1.0
        j = int(np.argmax(hits))  # ties: the lowest index
        score = float(hits[j]) / n
        if score <= best_prev + tol:
            break
        chosen.append(j)
        scores.append(score)
        best_prev = score
        for k, (terms, _, _) in enumerate(nb.parts):
            acc_sum[k] = acc_sum[k] + terms[:, :, j]
    return chosen, scores


def _svm_fold_hits(
    Z: Array,
    y: npt.NDArray[Any],
    tr: npt.NDArray[np.intp],
    te: npt.NDArray[np.intp],
    chosen: Sequence[int],
    candidates: Sequence[int],
    C: float,
) -> Array:
    """The SVM's hits on the test rows of one fold for ``chosen`` plus each candidate:
    the RBF kernel with ``gamma = 1 / (len(chosen) + 1)`` precomputed from the squared
    distances of the z-scored features."""
    from sklearn.svm import SVC

    Ztr, Zte = np.ascontiguousarray(Z[tr]), np.ascontiguousarray(Z[te])
    d_tr = np.zeros((tr.size, tr.size))
    d_te = np.zeros((te.size, tr.size))
    for j in chosen:
        d_tr += (Ztr[:, j, None] - Ztr[None, :, j]) ** 2
        d_te += (Zte[:, j, None] - Ztr[None, :, j]) ** 2
    gamma = 1.0 / (len(chosen) + 1)
    ytr, yte = y[tr], y[te]
    out = np.zeros(len(candidates))
    for i, j in enumerate(candidates):
        k_tr = np.exp(-gamma * (d_tr + (Ztr[:, j, None] - Ztr[None, :, j]) ** 2))
        k_te = np.exp(-gamma * (d_te + (Zte[:, j, None] - Ztr[None, :, j]) ** 2))
        m = SVC(kernel="precomputed", C=C).fit(k_tr, ytr)
        out[i] = float(np.sum(m.predict(k_te) == yte))
    return out


def _select_svm(
    X: Array,
    y: npt.NDArray[Any],
    folds: Folds,
    max_features: int,
    tol: float,
    shortlist: int | None,
    n_jobs: int,
    C: float = 1.0,
) -> tuple[list[int], list[float]]:
    zs = [_zscore_fold(X, tr) for tr, _ in folds]
    nb = _NbScorer(X, y, folds) if shortlist is not None else None
    n = X.shape[0]
    chosen: list[int] = []
    scores: list[float] = []
    best_prev = -math.inf
    while len(chosen) < min(max_features, X.shape[1]):
        free = [j for j in range(X.shape[1]) if j not in chosen]
        if nb is not None and shortlist is not None and len(free) > shortlist:
            h = nb.hits(chosen)
            h[chosen] = -1.0
            # the best by naive Bayes, ties to the lower index, scored in index order
            free = sorted(np.argsort(-h, kind="stable")[:shortlist].tolist())
        if n_jobs > 1:
            from joblib import Parallel, delayed  # type: ignore[import-untyped]

            per_fold = Parallel(n_jobs=n_jobs)(
                delayed(_svm_fold_hits)(Z, y, tr, te, chosen, free, C)
                for Z, (tr, te) in zip(zs, folds, strict=True)
            )
        else:
            per_fold = [
                _svm_fold_hits(Z, y, tr, te, chosen, free, C)
                for Z, (tr, te) in zip(zs, folds, strict=True)
            ]
        hits = np.sum(per_fold, axis=0)
        i = int(np.argmax(hits))  # ties: the lowest index
        score = float(hits[i]) / n
        if score <= best_prev + tol:
            break
        chosen.append(int(free[i]))
        scores.append(score)
        best_prev = score
    return chosen, scores


def _select_generic(
    est: Any,
    X: Array,
    y: npt.NDArray[Any],
    folds: Folds,
    max_features: int,
    tol: float,
) -> tuple[list[int], list[float]]:
    chosen: list[int] = []
    scores: list[float] = []
    best_prev = -math.inf
    n = X.shape[0]
    while len(chosen) < min(max_features, X.shape[1]):
        best_j, best = -1, -math.inf
        for j in range(X.shape[1]):
            if j in chosen:
                continue
            cols = np.array([*chosen, j], dtype=np.intp)
            hits = 0.0
            for tr, te in folds:
                m = clone(est).fit(X[np.ix_(tr, cols)], y[tr])
                hits += float(np.sum(m.predict(X[np.ix_(te, cols)]) == y[te]))
            if hits / n > best:
                best_j, best = j, hits / n
        if best <= best_prev + tol:
            break
        chosen.append(best_j)
        scores.append(best)
        best_prev = best
    return chosen, scores


def forward_selection(
    X: Any,
    y: Any,
    names: Sequence[str],
    *,
    estimator: Any = None,
    max_features: int = 10,
    runs: int = 10,
    folds: int = 10,
    tol: float = 0.0,
    seed: int = 0,
    modality: Callable[[str], str] = modality_of,
    shortlist: int | None = None,
    n_jobs: int = 1,
) -> SelectionResult:
    """Greedy forward selection of up to ``max_features`` features, repeated ``runs``
    times, each run scored by ``folds``-fold stratified CV with its own shuffle.

    At each step the feature whose addition gives the highest CV accuracy (the share
    of all samples predicted right over the folds; ties to the lower index) is added,
    as long as it improves the accuracy by more than ``tol``. ``estimator``: the
    classifier scored (default ``None``: Gaussian naive Bayes, the fast path: its
    log-likelihood is a sum over features, so every candidate of a step is scored at
    once from per-feature terms, exactly the GaussianNB of the chosen subset up to
    the variance floor, which is taken over all features), the features z-scored
    with each training fold's mean and deviation. Any other estimator is refitted for
    every candidate and fold (slow: use small data) on the raw features, so it should
    carry its own scaler (:func:`rbf_svm` does), fitted inside each training fold.
    ``estimator="svm"``: the paper's SVM on the fold-z-scored subset through
    precomputed kernels (the same predictions as refitting the scaler and the SVM,
    much faster), its folds in ``n_jobs`` processes; with ``shortlist=M`` only the
    ``M`` candidates naive Bayes ranks best at each step are scored by the SVM.
    """
    Xa = np.asarray(X, dtype=np.float64)
    ya = np.asarray(y)
    nm = [str(n) for n in names]
    if Xa.ndim != 2 or Xa.shape[1] != len(nm) or Xa.shape[0] != ya.shape[0]:
        raise InputError(
            f"X, y, names: expected X (n, {len(nm)}) and y (n,), got {Xa.shape} and {ya.shape}"
        )
    if not np.isfinite(Xa).all():
        raise InputError("X: contains NaN or infinity")
    for arg, v, lo in (("max_features", max_features, 1), ("runs", runs, 1), ("folds", folds, 2)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise InputError(f"{arg}: expected an integer >= {lo}, got {v!r}")
    chosen: list[list[int]] = []
    scores: list[list[float]] = []
    if shortlist is not None and (
        isinstance(shortlist, bool) or not isinstance(shortlist, int) or shortlist < 1
    ):
        raise InputError(f"shortlist: expected None or an integer >= 1, got {shortlist!r}")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
        raise InputError(f"n_jobs: expected an integer >= 1, got {n_jobs!r}")
    if isinstance(estimator, str) and estimator != "svm":
        raise InputError(f"estimator: expected None, 'svm' or an estimator, got {estimator!r}")
    for r in range(runs):
        cv = cv_splits(ya, scheme="stratified", k=folds, seed=seed + r)
        if estimator is None:
            c, s = _select_nb(Xa, ya, cv, max_features, tol)
        elif isinstance(estimator, str):
            c, s = _select_svm(Xa, ya, cv, max_features, tol, shortlist, n_jobs)
        else:
            c, s = _select_generic(estimator, Xa, ya, cv, max_features, tol)
        chosen.append(c)
        scores.append(s)
    return SelectionResult(nm, chosen, scores, modality)


@dataclass
class SelectionTable:
    """The paper's protocol for Tables 2–3: per row and column, the accuracy forward
    selection reaches (at most ``max_features`` features chosen by the classifier
    being scored, ``scorer``; the mean over ``runs`` runs of ``folds``-fold CV of each
    run's best accuracy), ``n_features`` the mean number chosen; ``shortlist`` the
    SVM's naive-Bayes shortlist per step (``None``: every candidate). ``nb`` holds the
    accuracies (named for the default scorer)."""

    rows: list[str]
    columns: list[str]
    nb: dict[str, dict[str, float]]
    n_features: dict[str, dict[str, float]]
    n_samples: dict[str, int]
    runs: int
    folds: int
    max_features: int
    scorer: str = "naive Bayes"
    shortlist: int | None = None
    #: each cell's selection runs: ``selections[row][column]``
    selections: dict[str, dict[str, SelectionResult]] = field(default_factory=dict)

    def to_text(self) -> str:
        """The table as text: accuracy % (mean features chosen)."""
        w = max(len(r) for r in self.rows) + 2
        head = "".ljust(w) + "".join(c.rjust(14) for c in self.columns) + "      n"
        short = "" if self.shortlist is None else f", SVM on naive Bayes' best {self.shortlist}"
        lines = [
            f"accuracy %, {self.scorer} after forward selection of <= {self.max_features} "
            f"features (mean chosen){short}, {self.runs} x {self.folds}-fold CV",
            head,
        ]
        for r in self.rows:
            cells = "".join(
                f"{100 * self.nb[r][c]:.1f} ({self.n_features[r][c]:.1f})".rjust(14)
                for c in self.columns
            )
            lines.append(r.ljust(w) + cells + f"{self.n_samples[r]:7d}")
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict[str, Any]:
        """A JSON-safe dict (the accuracies under ``"accuracy"``; with the naive Bayes
        scorer also under ``"naive_bayes"``, as before)."""
        out: dict[str, Any] = {
            "rows": self.rows,
            "columns": self.columns,
            "scorer": self.scorer,
            "accuracy": self.nb,
            "n_features": self.n_features,
            "n_samples": self.n_samples,
            "runs": self.runs,
            "folds": self.folds,
            "max_features": self.max_features,
            "shortlist": self.shortlist,
        }
        if self.scorer == "naive Bayes":
            out["naive_bayes"] = self.nb
        out["modality_counts"] = {
            r: {c: dict(v.modality_counts().most_common()) for c, v in cs.items()}
            for r, cs in self.selections.items()
        }
        return out


def selection_table(
    X: Any,
    y: Any,
    gaits: Sequence[Any],
    names: Sequence[str],
    *,
    pooled_gaits: Sequence[Any] | None = None,
    max_features: int = 10,
    runs: int = 10,
    folds: int = 10,
    seed: int = 0,
    modality: Callable[[str], str] = modality_of,
    estimator: Any = None,
    shortlist: int | None = None,
    n_jobs: int = 1,
    rows: Sequence[str] | None = None,
    columns: Sequence[str] | None = None,
) -> SelectionTable:
    """The paper's protocol (:class:`SelectionTable`), rows as :func:`accuracy_table`'s:
    ``pooled`` (the ``pooled_gaits``' samples together), ``per-gait`` (one selection
    and classifier per gait: the gait rows' accuracies weighted by their samples, over
    the pooled gaits), then each gait alone. ``estimator``, ``shortlist``, ``n_jobs``:
    as :func:`forward_selection` (default naive Bayes; ``"svm"`` the paper's SVM).
    ``rows``/``columns``: only these (``per-gait`` needs every pooled gait's row)."""
    lay = table_layout(X, y, gaits, names, pooled_gaits, modality)
    want_rows = lay.rows if rows is None else [str(r) for r in rows]
    cols = lay.columns if columns is None else [str(c) for c in columns]
    bad = [r for r in want_rows if r not in lay.rows] + [c for c in cols if c not in lay.columns]
    if bad:
        raise InputError(f"rows, columns: unknown {bad} (have {lay.rows} and {lay.columns})")
    used = [g for g in lay.gait_rows if g in lay.pool]
    fit_rows = [r for r in want_rows if r != "per-gait"]
    if "per-gait" in want_rows:
        fit_rows += [g for g in used if g not in fit_rows]
    acc: dict[str, dict[str, float]] = {r: {} for r in fit_rows}
    nf: dict[str, dict[str, float]] = {r: {} for r in fit_rows}
    n_samples = {r: lay.n_samples(r) for r in fit_rows}
    sels: dict[str, dict[str, SelectionResult]] = {r: {} for r in fit_rows}
    for r, c, Xc, yc in lay.cells(fit_rows):
        if c not in cols:
            continue
        sel = forward_selection(
            Xc,
            yc,
            [lay.names[j] for j in lay.colidx[c]],
            estimator=estimator,
            max_features=max_features,
            runs=runs,
            folds=folds,
            seed=seed,
            modality=modality,
            shortlist=shortlist,
            n_jobs=n_jobs,
        )
        acc[r][c] = float(np.mean([sc[-1] if sc else 0.0 for sc in sel.scores]))
        nf[r][c] = float(np.mean([len(ch) for ch in sel.chosen]))
        sels[r][c] = sel
    if "per-gait" in want_rows:
        n_samples["per-gait"] = sum(n_samples[g] for g in used)
        acc["per-gait"], nf["per-gait"] = {}, {}
        w = np.array([n_samples[g] for g in used], dtype=np.float64)
        for c in cols:
            acc["per-gait"][c] = float(np.average([acc[g][c] for g in used], weights=w))
            nf["per-gait"][c] = float(np.average([nf[g][c] for g in used], weights=w))
    out_rows = [r for r in lay.rows if r in acc]
    scorer = "naive Bayes" if estimator is None else ("SVM" if estimator == "svm" else "estimator")
    return SelectionTable(
        out_rows,
        cols,
        acc,
        nf,
        {r: n_samples[r] for r in out_rows},
        runs,
        folds,
        max_features,
        scorer,
        shortlist if estimator == "svm" else None,
        sels,
    )
