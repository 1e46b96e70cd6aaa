"""``hexfeat study``: Hoffmann et al. 2014's quadruped study on the simulated Puppy.

``--setup real`` (default; Table 2) or ``sim`` (Table 3), :data:`hexfeat.sim.puppy.SETUPS`:
simulates (cached) the setup's runs on each of the four grounds, the gait changing at
random every 2 s (:mod:`hexfeat.sim.puppy`); keeps the second 1-s period of every epoch
(:func:`hexfeat.features.channels.cut_periods`); computes the 19 period features of each
channel of the setup's sensors; then prints and saves the accuracy table by gait and
modality (all features, 10 x 10-fold CV), the paper's protocol table (naive Bayes after
forward selection of at most 10 features), with ``--svm-selection`` the SVM-scored
selection (Figs. 3-4; :data:`SVM_RUNS`, :data:`SVM_SHORTLIST`), PCA (the components for
90 % of the variance, pooled and per gait) and the 2-D projections (Fig. 2). Needs the
``sim`` extra; without matplotlib the figures are skipped with a warning.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._progress import Progress
from hexfeat.cli._common import output_folder, require, try_figures
from hexfeat.cli.demo import cache_dir

__all__ = ["STUDY_SEED", "SVM_RUNS", "SVM_SHORTLIST", "run"]

STUDY_VERSION = "study-v4"
STUDY_SEED = 2014
SELECT_MAX = 10


def _say(msg: str, quiet: bool) -> None:
    print(msg, file=sys.stderr if quiet else sys.stdout)


def _dataset(root: Path, seed: int, sim_runs: int, setup: str) -> Path:
    from hexfeat.sim.puppy import SETUPS, simulate_puppy_dataset

    ds = root / STUDY_VERSION / f"{setup}-seed{seed}-runs{sim_runs}"
    done = ds / ".complete"
    if done.is_file():
        print(f"using the cached Puppy dataset in {ds}", file=sys.stderr)
        return ds
    simulate_puppy_dataset(ds, sim_runs, seed=seed, seconds=SETUPS[setup].seconds, setup=setup)
    done.write_text("ok\n", encoding="utf-8")
    return ds


def features(
    ds: Path, modalities: Sequence[str] | None = None
) -> tuple[npt.NDArray[np.float64], list[str], list[str], list[str]]:
    """``(X, names, grounds, gaits)`` of every kept period of the dataset ``ds``, the
    channels of ``modalities`` (sensor names; default all)."""
    from hexfeat.features.channels import cut_periods
    from hexfeat.features.featureset import FeatureSet, PeriodStats
    from hexfeat.sim.puppy import SAMPLE_RATE_HZ, read_puppy_dataset

    recs = read_puppy_dataset(ds)
    segs = [cut_periods(r, period_s=1.0, rate_hz=SAMPLE_RATE_HZ) for r in recs]
    chans = ["*"] if modalities is None else [f"{m}.*" for m in modalities]
    fs = FeatureSet([PeriodStats(chans)], rate_hz=SAMPLE_RATE_HZ)
    X, names = fs.transform(segs)
    grounds = [
        str(r.meta["ground"]) for r, s in zip(recs, segs, strict=True) for _ in range(len(s))
    ]
    gaits = [str(g) for s in segs for g in (s.labels or [])]
    return X, names, grounds, gaits


def _pca(X: npt.NDArray[np.float64], gaits: list[str]) -> dict[str, int]:
    from hexfeat.evaluation.study import pca_components

    g = np.asarray(gaits)
    out = {"pooled": pca_components(X[g != "random"])}
    for name in dict.fromkeys(gaits):
        out[name] = pca_components(X[g == name])
    return out


def _figures(
    X: npt.NDArray[np.float64],
    grounds: list[str],
    gaits: list[str],
    table: Any,
    selection: Any,
    out: Path,
    seed: int,
) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sklearn.decomposition import PCA
    from sklearn.manifold import TSNE
    from sklearn.preprocessing import StandardScaler

    paths: list[Path] = []
    # accuracy table as a heat map
    rows, cols = table.rows, table.columns
    acc = np.array([[table.svm[r][c] for c in cols] for r in rows])
    fig, ax = plt.subplots(figsize=(1.3 * len(cols) + 2, 0.42 * len(rows) + 1.5))
    ax.imshow(acc, vmin=0.25, vmax=1.0, cmap="viridis", aspect="auto")
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            txt = f"{100 * table.svm[r][c]:.0f}\n({100 * table.nb[r][c]:.0f})"
            ax.text(j, i, txt, ha="center", va="center", fontsize=7, color="w")
    ax.set_xticks(range(len(cols)), cols)
    ax.set_yticks(range(len(rows)), rows)
    ax.set_title("accuracy %: SVM (naive Bayes)")
    paths.append(_save(fig, out / "study_table.png"))
    # selection: modality counts and the most chosen features
    mc = selection.modality_counts()
    fc = selection.feature_counts().most_common(15)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    a1.bar(list(mc), list(mc.values()))
    a1.set_title(f"modalities chosen ({len(selection.chosen)} runs of forward selection)")
    a2.barh([n for n, _ in fc][::-1], [v for _, v in fc][::-1])
    a2.set_title("features chosen most often")
    a2.tick_params(axis="y", labelsize=7)
    paths.append(_save(fig, out / "study_selection.png"))
    # Fig. 2: PCA and t-SNE, coloured by ground, marked by gait
    g = np.asarray(gaits)
    keep = g != "random"
    Xs = StandardScaler().fit_transform(X[keep])
    pc = PCA(n_components=2).fit_transform(Xs)
    emb = TSNE(n_components=2, init="pca", random_state=seed, perplexity=30).fit_transform(Xs)
    gr = np.asarray(grounds)[keep]
    gk = g[keep]
    markers = "os^vD<>Pp*"
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    for ax, pts, title in ((axes[0], pc, "PCA"), (axes[1], emb, "t-SNE")):
        for ci, ground in enumerate(dict.fromkeys(grounds)):
            for mi, gait in enumerate(dict.fromkeys(gk.tolist())):
                m = (gr == ground) & (gk == gait)
                ax.scatter(
                    pts[m, 0],
                    pts[m, 1],
                    s=9,
                    c=f"C{ci}",
                    marker=markers[mi % len(markers)],
                    label=ground if mi == 0 else None,
                    alpha=0.7,
                )
        ax.set_title(f"{title} of the period features (colour: ground, marker: gait)")
    axes[0].legend(loc="best", fontsize=8)
    paths.append(_save(fig, out / "study_embedding.png"))
    return paths


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


#: The SVM-scored selection's protocol (``--svm-selection``): 10-fold CV, this many
#: runs, and at each step the SVM scores naive Bayes' best ``SVM_SHORTLIST`` candidates
#: (one pooled candidate and fold costs about 0.3 s on the shared two-core machine:
#: every candidate of 209 in every step would take about 1.7 h per pooled run).
SVM_RUNS = 1
SVM_SHORTLIST = 20


def _svm_selection(
    args: argparse.Namespace,
    X: npt.NDArray[np.float64],
    grounds: list[str],
    gaits: list[str],
    names: list[str],
    seed: int,
    pooled: list[str],
) -> Any:
    """The selection table scored by the paper's SVM, or ``None`` when not asked."""
    mode = str(getattr(args, "svm_selection", None) or "off")
    if mode == "off":
        return None
    from hexfeat.evaluation.selection import selection_table

    g = list(dict.fromkeys(gaits))
    return selection_table(
        X,
        grounds,
        gaits,
        names,
        pooled_gaits=pooled,
        max_features=SELECT_MAX,
        runs=SVM_RUNS,
        folds=10,
        seed=seed,
        estimator="svm",
        shortlist=SVM_SHORTLIST,
        n_jobs=2,
        rows=["pooled", "per-gait", *g],
        columns=None if mode == "table" else ["all"],
    )


def run(args: argparse.Namespace) -> int:
    """``hexfeat study``: simulate (cached), extract, tables, selection, PCA, figures."""
    t0 = time.perf_counter()
    # Where it writes, checked before minutes of simulation.
    given = getattr(args, "cache", None)
    root = output_folder("--cache" if given else "the cache folder", Path(given or cache_dir()))
    out = Path(args.out) if getattr(args, "out", None) else root / STUDY_VERSION / "results"
    output_folder("--out", out)
    require("mujoco")
    from hexfeat.evaluation.study import accuracy_table, forward_selection, selection_table
    from hexfeat.sim.puppy import GAITS, SETUPS

    seed = int(getattr(args, "seed", STUDY_SEED))
    cv_runs = int(getattr(args, "runs", 10))
    quiet = bool(getattr(args, "json", False))
    setup = SETUPS[str(getattr(args, "setup", None) or "real")]
    sim_runs = int(getattr(args, "sim_runs", None) or setup.runs)
    ds = _dataset(root, seed, sim_runs, setup.name)
    t_sim = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    X, names, grounds, gaits = features(ds, setup.modalities)
    _say(
        f"\n{len(grounds)} periods of 1 s, {X.shape[1]} features "
        f"({X.shape[1] // 19} channels x 19), grounds {sorted(set(grounds))}\n",
        quiet,
    )
    rows = ["pooled", "per-gait", *dict.fromkeys(gaits)]
    bar = Progress(f"accuracy table ({cv_runs} x 10-fold CV)", float(len(rows)))
    done = [0.0]

    def step(_row: str) -> None:
        bar.update(done[0])
        done[0] += 1.0

    table = accuracy_table(
        X,
        grounds,
        gaits,
        names,
        pooled_gaits=list(GAITS),
        runs=cv_runs,
        folds=10,
        seed=seed,
        n_jobs=2,
        progress=step,
    )
    bar.update(float(len(rows)))
    _say(table.to_text(), quiet)
    # the paper's protocol: accuracies after forward selection (naive Bayes scoring
    # itself; the SVM's selection is too slow here, see docs/study.md)
    protocol = selection_table(
        X,
        grounds,
        gaits,
        names,
        pooled_gaits=list(GAITS),
        max_features=SELECT_MAX,
        runs=cv_runs,
        folds=10,
        seed=seed,
    )
    _say(protocol.to_text(), quiet)
    t_svm = time.perf_counter()
    svm_sel = _svm_selection(args, X, grounds, gaits, names, seed, list(GAITS))
    t_svm = time.perf_counter() - t_svm
    if svm_sel is not None:
        _say(svm_sel.to_text(), quiet)
        for r, cs in svm_sel.selections.items():
            _say(f"  SVM selection {r}: {dict(cs['all'].modality_counts().most_common())}", quiet)
    g = np.asarray(gaits)
    coord = g != "random"
    sel = forward_selection(
        X[coord],
        np.asarray(grounds)[coord],
        names,
        max_features=SELECT_MAX,
        runs=cv_runs,
        seed=seed,
    )
    per_gait_sel = {
        name: forward_selection(
            X[g == name], np.asarray(grounds)[g == name], names, runs=cv_runs, seed=seed
        )
        for name in dict.fromkeys(gaits)
    }
    mods = dict(sel.modality_counts().most_common())
    _say(f"forward selection (naive Bayes, pooled, {cv_runs} runs): modalities {mods}", quiet)
    _say(f"  most chosen features: {sel.feature_counts().most_common(8)}", quiet)
    for name, s in per_gait_sel.items():
        _say(f"  {name}: {dict(s.modality_counts().most_common())}", quiet)
    pca = _pca(X, gaits)
    _say(f"PCA components for 90 % of the variance: {pca}", quiet)
    summary: dict[str, Any] = {
        "seed": seed,
        "n_periods": len(grounds),
        "n_features": int(X.shape[1]),
        "table": table.to_json(),
        "setup": setup.name,
        "compare_with": setup.table,
        "protocol_table": protocol.to_json(),
        "svm_selection_table": None if svm_sel is None else svm_sel.to_json(),
        "selection_pooled": sel.to_json(),
        "selection_per_gait": {k: v.to_json() for k, v in per_gait_sel.items()},
        "pca_components_90": pca,
        "simulation_s": round(t_sim, 1),
        "svm_selection_s": round(t_svm, 1),
    }
    figs = try_figures("study", lambda: _figures(X, grounds, gaits, table, sel, out, seed))
    summary["seconds"] = round(time.perf_counter() - t0, 1)
    (out / "study.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    (out / "study_table.txt").write_text(
        table.to_text()
        + "\n"
        + protocol.to_text()
        + ("" if svm_sel is None else "\n" + svm_sel.to_text()),
        encoding="utf-8",
    )
    if quiet:
        print(json.dumps(summary, indent=1))
    else:
        print(f"\ntables and figures in {out}:")
        for p in figs or []:
            print(f"  {p}")
        print(f"  {out / 'study.json'}")
        print(f"study finished in {summary['seconds']:.0f} s")
    return 0
