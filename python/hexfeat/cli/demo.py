"""``hexfeat demo``: simulate (cached), train, evaluate both ways, walk a course.

The first thing to run: it simulates a small dataset (cached under ``$HEXFEAT_CACHE``,
else ``$XDG_CACHE_HOME/hexfeat``, else ``~/.cache/hexfeat``), evaluates the classifier
with 10-fold and leave-one-location-out validation (and with rocks and mulch merged),
walks a course of unseen terrain patches and prints the tables and where the plots are.
Needs the ``sim`` extra; without matplotlib the figures are skipped with a warning.

Its first line says where it simulates (and caches) and where the results go
(``--out``, default beside the cache); off a terminal each stage is one line on stderr.
It ends with the README's summary table (:func:`summary_table`), writes the model it
walked the course with (``model.json``, for ``hexfeat classify``) and, with the
figures, ``figures.json``: the SHA-256 of each figure and of the printed results
(:func:`results_digest`), so ``.ci/check_demo_tables.py`` can tell that the figures in
``docs/`` come from a run that printed the README's tables.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat._progress import Progress, stage, stage_lines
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

__all__ = ["cache_dir", "results_digest", "run", "summary_table"]

DEMO_VERSION = "demo-v4"
DEMO_LOCATIONS = 5
DEMO_RUNS = 4
DEMO_SECONDS = 60.0
DEMO_SEED = 2013
DEMO_COURSE = ("grass", "rocks", "mulch", "concrete")
DEMO_PATCH_M = 4.0
DEMO_MERGES = ((), ("rocks+mulch",))
#: The rows of the README's summary table: (table name, row title).
SUMMARY_ROWS = (
    ("kfold", "stratified 10-fold (paper Table 1)"),
    ("lolo", "leave-one-location-out (Table 2)"),
    ("kfold_merged", "10-fold, rocks+mulch merged (Table 3)"),
    ("lolo_merged", "leave-one-location-out, merged"),
)
#: The figures of the demo that docs/ shows.
DOC_FIGURES = ("fig3_goal_actual.png", "fig4_gait_phase.png", "fig6_course_timeline.png")


def cache_dir() -> Path:
    """The user cache folder of hexfeat."""
    env = os.environ.get("HEXFEAT_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "hexfeat"


def _cached(ds: Path) -> bool:
    """Whether the demo dataset ``ds`` was simulated completely before."""
    if not (ds / ".complete").is_file():
        return False
    try:
        dataset_files(ds)
    except DatasetError:  # emptied since: simulate it again
        return False
    return True


def _ensure_demo_dataset(ds: Path) -> Path:
    from hexfeat.sim.dataset import simulate_dataset

    if _cached(ds):
        print(f"using the cached demo dataset in {ds}", file=sys.stderr)
        return ds
    simulate_dataset(DEMO_LOCATIONS, DEMO_SECONDS, ds, seed=DEMO_SEED, runs=DEMO_RUNS)
    (ds / ".complete").write_text("ok\n", encoding="utf-8")
    return ds


def _pct(share: float) -> str:
    text = f"{100 * share:.1f}"
    return "100" if text == "100.0" else text


def summary_table(tables: dict[str, ConfusionTable]) -> list[str]:
    """The README's table of the demo: precision / recall in % of each class and the
    accuracy, one row per validation (a merged class in the column of its first member
    in the paper's order, the other members' columns empty)."""
    cols = class_order(tables["kfold"].classes)
    lines = [
        f"| seed {DEMO_SEED} (the demo's) | " + " | ".join(cols) + " | accuracy |",
        "|---" * (len(cols) + 2) + "|",
    ]
    for name, title in SUMMARY_ROWS:
        t = tables[name]
        cells = [title]
        for c in cols:
            home = next((k for k in t.classes if c in k.split("+")), None)
            if home is None or next(m for m in cols if m in home.split("+")) != c:
                cells.append("")  # absent, or shown in the column of the merge's first member
                continue
            i = t.classes.index(home)
            merged = " (merged)" if "+" in home else ""
            cells.append(f"{_pct(t.precision[i])} / {_pct(t.recall[i])}{merged}")
        cells.append(f"{100 * t.accuracy:.1f} %")
        lines.append("|" + "|".join(f" {c} " if c else " " for c in cells) + "|")
    return lines


def results_digest(paragraphs: Sequence[str]) -> str:
    """SHA-256 of the printed results: the confusion tables, the course line and the
    summary table, each as printed without trailing spaces, joined by blank lines (as
    ``.ci/check_demo_tables.py`` computes it from the demo's output)."""
    text = "\n\n".join("\n".join(ln.rstrip() for ln in p.splitlines()) for p in paragraphs)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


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
    stage("training on every window, classifying the course")
    clf = TerrainClassifier(config=cfg, C=1.0).fit(ws.X, ws.y)
    clf.export(out / "model.json")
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


def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    found = []
    for dist in ("mujoco", "numpy", "scikit-learn"):
        try:
            found.append(f"{dist} {version(dist)}")
        except PackageNotFoundError:  # pragma: no cover - run from a source tree
            found.append(f"{dist} ?")
    return ", ".join(found)


def run(args: argparse.Namespace) -> int:
    """``hexfeat demo``: simulate (cached), train, evaluate both ways, walk the course."""
    require("mujoco")
    from hexfeat.sim.terrain import TERRAINS

    t_start = time.perf_counter()
    # Where it writes, checked before minutes of simulation.
    given = getattr(args, "cache", None)
    root = output_folder("--cache" if given else "the cache folder", Path(given or cache_dir()))
    ds = root / DEMO_VERSION / "dataset"
    out = Path(args.out) if getattr(args, "out", None) else root / DEMO_VERSION / "results"
    output_folder("--out", out)
    what = (
        f"reusing the dataset cached in {ds}"
        if _cached(ds)
        else f"simulating {DEMO_LOCATIONS * DEMO_RUNS * len(TERRAINS)} runs into the cache {ds} "
        "(a few minutes; reused next time)"
    )
    print(f"hexfeat demo: {what}; results, figures and model in {out} ({_versions()})")
    sys.stdout.flush()
    with stage_lines():
        return _run(ds, out, t_start)


def _run(ds: Path, out: Path, t_start: float) -> int:
    _ensure_demo_dataset(ds)
    out.mkdir(parents=True, exist_ok=True)
    stage("reading the dataset")
    recs = read_dataset(ds)
    cfg = FeatureConfig()
    ws = extract_windows(recs, config=cfg)
    n_loc = len(set(ws.groups.tolist()))
    print(f"\n{len(recs)} recordings, {n_loc} locations, {len(ws)} windows of {cfg.window_s:g} s\n")
    tables = _validate(ws, out)
    summary: dict[str, Any] = {k: v.to_json() for k, v in tables.items()}
    course = _walk_course(ws, cfg, out)
    n = len(course.predicted)
    course_line = (
        f"course: {course.hits} of {n} windows predicted as the patch under the front feet"
    )
    print(course_line)
    summary["course"] = {
        "predicted": course.predicted,
        "actual": course.actual,
        "window_centre_s": course.centre_s.tolist(),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    table = summary_table(tables)
    print("\nprecision / recall in % (the README's table):")
    print("\n".join(table), flush=True)
    digest = results_digest(
        [*(t.to_text() for t in tables.values()), course_line, "\n".join(table)]
    )
    stage("drawing the figures")
    figures = try_figures("demo", lambda: _figures(recs, ws, tables, course, out))
    if figures is not None:
        manifest = {
            "demo": DEMO_VERSION,
            "results_sha256": digest,
            "versions": _versions(),
            "figures": {p.name: _sha256(p) for p in sorted(figures) if p.name in DOC_FIGURES},
        }
        (out / "figures.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    print(f"\nplots and tables in {out}:")
    for p in sorted(out.glob("*.png")):
        print(f"  {p}")
    print(f"  {out / 'summary.json'}")
    model = out / "model.json"
    print(f"the model that walked the course: {model}")
    print(f"  (try: hexfeat classify {model} {out / 'course.csv'})")
    print(f"demo finished in {time.perf_counter() - t_start:.0f} s")
    return 0
