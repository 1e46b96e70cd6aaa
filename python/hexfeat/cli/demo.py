"""``hexfeat demo``: simulate (cached), train, evaluate both ways, walk a course.

The first thing to run: it simulates a small dataset (cached under ``$HEXFEAT_CACHE``,
else ``$XDG_CACHE_HOME/hexfeat``, else ``~/.cache/hexfeat``), evaluates the classifier
with 10-fold and leave-one-location-out validation (and with rocks and mulch merged),
walks a course of unseen terrain patches and prints the tables and where the plots are.
Needs the ``sim`` extra; without matplotlib the figures are skipped with a warning.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._progress import Progress
from hexfeat.cli._common import output_folder, print_table, require, try_figures
from hexfeat.evaluation.confusion import ConfusionTable, class_order, save_tables
from hexfeat.evaluation.cross_validation import evaluations, merged_suffix
from hexfeat.features.servo import FeatureConfig, recording_features
from hexfeat.features.windows import WindowSet, extract_windows
from hexfeat.io.recording import (
    DatasetError,
    Recording,
    dataset_files,
    read_dataset,
    write_recording,
)
from hexfeat.models.estimators import TerrainClassifier

__all__ = ["cache_dir", "run"]

DEMO_VERSION = "demo-v4"
DEMO_LOCATIONS = 5
DEMO_RUNS = 4
DEMO_SECONDS = 60.0
DEMO_SEED = 2013
DEMO_COURSE = ("grass", "rocks", "mulch", "concrete")
DEMO_PATCH_M = 4.0
DEMO_MERGES = ((), ("rocks+mulch",))


def cache_dir() -> Path:
    """The user cache folder of hexfeat."""
    env = os.environ.get("HEXFEAT_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "hexfeat"


def _ensure_demo_dataset(root: Path) -> Path:
    from hexfeat.sim.dataset import simulate_dataset

    ds = root / DEMO_VERSION / "dataset"
    done = ds / ".complete"
    if done.is_file():
        try:
            dataset_files(ds)
            print(f"using the cached demo dataset in {ds}", file=sys.stderr)
            return ds
        except DatasetError:  # emptied since: simulate it again
            pass
    simulate_dataset(DEMO_LOCATIONS, DEMO_SECONDS, ds, seed=DEMO_SEED, runs=DEMO_RUNS)
    done.write_text("ok\n", encoding="utf-8")
    return ds


def _validate(ws: WindowSet, out: Path) -> dict[str, ConfusionTable]:
    """Both schemes, plain and merged; each table printed and saved as it is done."""
    tables: dict[str, ConfusionTable] = {}
    for merges in DEMO_MERGES:
        for scheme, table in evaluations(ws, merges=merges):
            name = scheme + merged_suffix(merges)
            print_table(table)
            save_tables({name: table}, out)
            tables[name] = table
    return tables


@dataclass
class _Course:
    """The walk over unseen patches and what the classifier said of each window."""

    recording: Recording
    centre_s: npt.NDArray[np.float64]
    predicted: list[str]
    actual: list[str]

    @property
    def hits(self) -> int:
        return sum(a == b for a, b in zip(self.predicted, self.actual, strict=True))


def _patch_at(t_s: float, patches: list[dict[str, Any]]) -> str:
    label = "?"
    for p in patches:
        if p["t_start_s"] is not None and p["t_start_s"] <= t_s <= p["t_end_s"]:
            label = str(p["terrain"])
    return label


def _walk_course(ws: WindowSet, cfg: FeatureConfig, out: Path) -> _Course:
    """Unseen locations of each walking class, one after another, classified by a
    model trained on all windows of the dataset."""
    from hexfeat.sim import draw_location, simulate_course

    locs = [draw_location(t, 90 + i, DEMO_SEED) for i, t in enumerate(DEMO_COURSE)]
    bar = Progress("walking the course " + " -> ".join(DEMO_COURSE), 1.0)
    course = simulate_course(locs, patch_length_m=DEMO_PATCH_M, seed=DEMO_SEED, progress=bar.update)
    bar.close()
    write_recording(course, out / "course.csv")
    clf = TerrainClassifier(config=cfg, C=1.0).fit(ws.X, ws.y)
    Xc, starts = recording_features(course.t, course.goal, course.actual, cfg)
    pred = [str(p) for p in clf.predict(np.asarray(Xc))]
    centre = np.asarray(starts, dtype=np.float64) + cfg.window_s / 2
    truth = [_patch_at(float(c), course.meta["patches"]) for c in centre]
    return _Course(course, centre, pred, truth)


def _figures(
    recs: list[Recording],
    ws: WindowSet,
    tables: dict[str, ConfusionTable],
    course: _Course,
    out: Path,
) -> list[Path]:
    from hexfeat.evaluation.plots import (
        plot_confusions,
        plot_gait_phase,
        plot_goal_actual,
        plot_timeline,
    )

    return [
        *plot_confusions(tables, out),
        plot_timeline(
            course.centre_s,
            course.predicted,
            course.recording.meta["patches"],
            out / "fig6_course_timeline.png",
            classes=class_order(list(ws.y)),
            note=f"unseen locations; {course.hits} of {len(course.predicted)} windows agree",
        ),
        plot_gait_phase(
            [next(r for r in recs if r.terrain == t) for t in ("concrete", "grass", "rocks")],
            out / "fig4_gait_phase.png",
        ),
        plot_goal_actual(
            next(r for r in recs if r.terrain == "grass"), out / "fig3_goal_actual.png"
        ),
    ]


def run(args: argparse.Namespace) -> int:
    """``hexfeat demo``: simulate (cached), train, evaluate both ways, walk the course."""
    t_start = time.perf_counter()
    # Where it writes, checked before minutes of simulation.
    given = getattr(args, "cache", None)
    root = output_folder("--cache" if given else "the cache folder", Path(given or cache_dir()))
    out = Path(args.out) if getattr(args, "out", None) else root / DEMO_VERSION / "results"
    output_folder("--out", out)
    require("mujoco")
    ds = _ensure_demo_dataset(root)
    out.mkdir(parents=True, exist_ok=True)
    recs = read_dataset(ds)
    cfg = FeatureConfig()
    ws = extract_windows(recs, config=cfg)
    n_loc = len(set(ws.groups.tolist()))
    print(f"\n{len(recs)} recordings, {n_loc} locations, {len(ws)} windows of {cfg.window_s:g} s\n")
    tables = _validate(ws, out)
    summary: dict[str, Any] = {k: v.to_json() for k, v in tables.items()}
    course = _walk_course(ws, cfg, out)
    n = len(course.predicted)
    print(f"course: {course.hits} of {n} windows predicted as the patch under the front feet")
    summary["course"] = {
        "predicted": course.predicted,
        "actual": course.actual,
        "window_centre_s": course.centre_s.tolist(),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    try_figures("demo", lambda: _figures(recs, ws, tables, course, out))
    print(f"\nplots and tables in {out}:")
    for p in sorted(out.glob("*.png")):
        print(f"  {p}")
    print(f"  {out / 'summary.json'}")
    print(f"demo finished in {time.perf_counter() - t_start:.0f} s")
    return 0
