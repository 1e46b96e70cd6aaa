"""The ``hexfeat simulate``, ``hexfeat evaluate`` and ``hexfeat demo`` commands.

``hexfeat demo`` is the first thing to run: it simulates a small dataset (cached under
``$HEXFEAT_CACHE``, else ``$XDG_CACHE_HOME/hexfeat``, else ``~/.cache/hexfeat``),
trains the classifier, evaluates it with 10-fold and leave-one-location-out
validation (and with rocks and mulch merged), walks a course of unseen terrain patches
and prints the tables and where the plots are.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from hexfeat._progress import Progress
from hexfeat.recording import Recording, dataset_files, read_dataset, write_dataset, write_recording

__all__ = [
    "add_subcommands",
    "cache_dir",
    "demo_main",
    "evaluate_main",
    "simulate_dataset",
    "simulate_main",
]

DEMO_VERSION = "demo-v3"
DEMO_LOCATIONS = 5
DEMO_RUNS = 4
DEMO_SECONDS = 60.0
DEMO_SEED = 2013
DEMO_COURSE = ("grass", "rocks", "mulch", "concrete")
DEMO_PATCH_M = 4.0


def cache_dir() -> Path:
    """The user cache folder of hexfeat."""
    env = os.environ.get("HEXFEAT_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "hexfeat"


#: A walking run whose body covered less than this share of the gait's 25 cm/s has
#: stalled (an open-loop gait can dig in or hang up); it is run again with a new seed.
MIN_SPEED_SHARE = 0.5
MAX_REDRAWS = 3


def _simulate_task(task: tuple[str, int, int, int, float]) -> Recording:
    from hexfeat.sim import draw_location, simulate_location
    from hexfeat.sim.gait import TripodGait

    terrain, index, run, seed, seconds = task
    loc = draw_location(terrain, index, seed)
    base = seed * 1000 + index * 10 + run
    rec = simulate_location(loc, seconds, seed=base)
    if terrain == "free":
        return rec
    for attempt in range(1, MAX_REDRAWS + 1):
        speed = float(rec.meta["distance_m"]) / max(rec.duration_s, 1e-9)
        if speed >= MIN_SPEED_SHARE * TripodGait().speed_m_s:
            break
        rec = simulate_location(loc, seconds, seed=base + 100_000 * attempt)
        rec.meta["redraws"] = attempt
    return rec


def simulate_dataset(
    n_locations: int,
    seconds: float,
    out: str | Path,
    *,
    seed: int = 0,
    runs: int = 1,
    terrains: Sequence[str] | None = None,
    workers: int | None = None,
) -> list[Path]:
    """Simulate ``n_locations`` locations of every terrain, ``runs`` runs of ``seconds``
    each, and write them as a dataset to ``out`` (in parallel over ``workers``)."""
    from hexfeat.sim import TERRAINS

    terr = list(terrains) if terrains is not None else list(TERRAINS)
    tasks = [
        (t, i, r, seed, seconds) for t in terr for i in range(n_locations) for r in range(runs)
    ]
    n_workers = workers if workers is not None else max(1, min(len(tasks), os.cpu_count() or 1))
    bar = Progress(f"simulating {len(tasks)} runs of {seconds:g} s", len(tasks))
    bar.update(0)
    recs: list[Recording] = []
    if n_workers <= 1:
        for k, task in enumerate(tasks):
            recs.append(_simulate_task(task))
            bar.update(k + 1)
    else:
        with ProcessPoolExecutor(max_workers=n_workers) as pool:
            for k, rec in enumerate(pool.map(_simulate_task, tasks)):
                recs.append(rec)
                bar.update(k + 1)
    return write_dataset(recs, out)


def _print_table(text: str) -> None:
    print(text)
    print()


def simulate_main(args: argparse.Namespace) -> int:
    """``hexfeat simulate --locations N --seconds S --out DIR [--seed] [--runs] [--workers]``."""
    paths = simulate_dataset(
        args.locations, args.seconds, args.out, seed=args.seed, runs=args.runs, workers=args.workers
    )
    print(f"wrote {len(paths)} recordings to {args.out}")
    return 0


def _extract(recs: Sequence[Recording]) -> Any:
    from hexfeat.evaluate import extract_windows

    bar = Progress(f"features of {len(recs)} recordings", len(recs))
    return extract_windows(recs, progress=lambda done, total: bar.update(done))


def evaluate_main(args: argparse.Namespace) -> int:
    """``hexfeat evaluate DATASET [--merge rocks+mulch] [--out DIR] [--folds 10] [-C 1]``."""
    from hexfeat.evaluate import evaluate_dataset

    recs = read_dataset(args.dataset)
    ws = _extract(recs)
    merges = list(args.merge or [])
    out = Path(args.out) if args.out else Path(args.dataset) / "evaluation"
    tables = evaluate_dataset(recs, out, merges=merges, k=args.folds, C=args.C, windows=ws)
    for t in tables.values():
        _print_table(t.to_text())
    print(f"confusion matrices (JSON and PNG) in {out}")
    return 0


def _ensure_demo_dataset(root: Path) -> Path:
    ds = root / DEMO_VERSION / "dataset"
    done = ds / ".complete"
    if done.is_file():
        try:
            dataset_files(ds)
            print(f"using the cached demo dataset in {ds}", file=sys.stderr)
            return ds
        except Exception:
            pass
    simulate_dataset(DEMO_LOCATIONS, DEMO_SECONDS, ds, seed=DEMO_SEED, runs=DEMO_RUNS)
    done.write_text("ok\n", encoding="utf-8")
    return ds


def demo_main(args: argparse.Namespace) -> int:
    """``hexfeat demo``: simulate (cached), train, evaluate both ways, walk the course."""
    import hexfeat
    from hexfeat import plots
    from hexfeat.evaluate import cross_validate, save_tables
    from hexfeat.sim import draw_location, simulate_course

    t_start = time.perf_counter()
    root = Path(args.cache) if getattr(args, "cache", None) else cache_dir()
    ds = _ensure_demo_dataset(root)
    out = Path(args.out) if getattr(args, "out", None) else root / DEMO_VERSION / "results"
    out.mkdir(parents=True, exist_ok=True)
    recs = read_dataset(ds)
    ws = _extract(recs)
    n_loc = len(set(ws.groups.tolist()))
    print(f"\n{len(recs)} recordings, {n_loc} locations, {len(ws)} windows of 2.7 s\n")
    tables = {}
    for name, scheme, merges in (
        ("kfold", "kfold", ()),
        ("lolo", "lolo", ()),
        ("kfold_merged", "kfold", ("rocks+mulch",)),
        ("lolo_merged", "lolo", ("rocks+mulch",)),
    ):
        print(
            f"{scheme} cross-validation{' (rocks+mulch merged)' if merges else ''} ...",
            file=sys.stderr,
        )
        _, table = cross_validate(ws, scheme, merges=merges)
        tables[name] = table
        _print_table(table.to_text())
    save_tables(tables, out)
    summary: dict[str, Any] = {k: v.to_json() for k, v in tables.items()}

    # The course: unseen locations of each walking class, one after another.
    course_locs = [draw_location(t, 90 + i, DEMO_SEED) for i, t in enumerate(DEMO_COURSE)]
    bar = Progress("walking the course " + " -> ".join(DEMO_COURSE), 1.0)
    course = simulate_course(
        course_locs, patch_length_m=DEMO_PATCH_M, seed=DEMO_SEED, progress=bar.update
    )
    write_recording(course, out / "course.csv")
    clf = hexfeat.TerrainClassifier(config=hexfeat.FeatureConfig(), C=1.0)
    clf.fit(ws.X, ws.y)
    Xc, starts = hexfeat.recording_features(course.t, course.goal, course.actual)
    pred = [str(p) for p in clf.predict(np.asarray(Xc))]
    centre = np.asarray(starts, dtype=np.float64) + 1.35
    patches = course.meta["patches"]
    truth = []
    for c in centre:
        lab = "?"
        for p in patches:
            if p["t_start_s"] is not None and p["t_start_s"] <= c <= p["t_end_s"]:
                lab = p["terrain"]
        truth.append(lab)
    hits = sum(a == b for a, b in zip(pred, truth, strict=True))
    print(f"course: {hits} of {len(pred)} windows predicted as the patch under the front feet")
    summary["course"] = {"predicted": pred, "actual": truth, "window_centre_s": centre.tolist()}

    from hexfeat.evaluate import class_order

    figs = [
        plots.plot_timeline(
            centre,
            pred,
            patches,
            out / "fig6_course_timeline.png",
            classes=class_order(list(ws.y)),
            note=f"unseen locations; {hits} of {len(pred)} windows agree",
        ),
        plots.plot_gait_phase(
            [next(r for r in recs if r.terrain == t) for t in ("concrete", "grass", "rocks")],
            out / "fig4_gait_phase.png",
        ),
        plots.plot_goal_actual(
            next(r for r in recs if r.terrain == "grass"), out / "fig3_goal_actual.png"
        ),
    ]
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    print(f"\nplots and tables in {out}:")
    for p in sorted(out.glob("*.png")):
        print(f"  {p}")
    print(f"  {out / 'summary.json'}")
    del figs
    print(f"demo finished in {time.perf_counter() - t_start:.0f} s")
    return 0


def add_subcommands(subparsers: Any) -> None:
    """Register ``simulate``, ``evaluate`` and ``demo`` on an argparse subparsers object;
    each sets ``func`` to its ``*_main(args)`` (returns the exit status)."""
    p = subparsers.add_parser("simulate", help="simulate a dataset of servo recordings")
    p.add_argument("--locations", type=int, required=True, help="locations per terrain class")
    p.add_argument("--seconds", type=float, required=True, help="recorded seconds per run")
    p.add_argument("--out", required=True, help="dataset folder to write")
    p.add_argument("--seed", type=int, default=0, help="seed of the location draws and runs")
    p.add_argument("--runs", type=int, default=1, help="runs per location (default 1)")
    p.add_argument("--workers", type=int, default=None, help="parallel processes (default: CPUs)")
    p.set_defaults(func=simulate_main)

    e = subparsers.add_parser("evaluate", help="10-fold and leave-one-location-out validation")
    e.add_argument("dataset", help="dataset folder")
    e.add_argument(
        "--merge", action="append", metavar="A+B", help="merge classes, e.g. rocks+mulch"
    )
    e.add_argument(
        "--out", default=None, help="folder for JSON and PNG (default DATASET/evaluation)"
    )
    e.add_argument("--folds", type=int, default=10, help="k of the stratified k-fold (default 10)")
    e.add_argument("-C", type=float, default=1.0, help="SVM regularisation (default 1)")
    e.set_defaults(func=evaluate_main)

    d = subparsers.add_parser("demo", help="simulate, train, evaluate and walk a course")
    d.add_argument("--cache", default=None, help=argparse.SUPPRESS)
    d.add_argument("--out", default=None, help=argparse.SUPPRESS)
    d.set_defaults(func=demo_main)


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry point (``python -m hexfeat.demo demo``)."""
    parser = argparse.ArgumentParser(prog="hexfeat")
    add_subcommands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    status: int = args.func(args)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
