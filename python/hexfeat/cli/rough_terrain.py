"""``hexfeat rough-terrain``: Mrva 2015's slope/stairs/blocks experiment (needs ``sim``).

Sweeps the contact detector on seed ``S``, then walks the open-loop tripod, the regular
pentapod and the adaptive pentapod gait over each course from ``--starts`` random starts of seed
``S + 1`` (:mod:`hexfeat.sim.rough_experiment`); prints the table (or, with ``--json``,
the JSON) and writes ``rough_terrain.json`` and, with the ``plots`` extra, the figures
``rough_<course>.png`` and ``rough_gait.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from hexfeat.cli._common import require, try_figures

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """``hexfeat rough-terrain [--out DIR] [--starts N] [--seed S] [--json]``."""
    require("mujoco")
    from hexfeat.robot.mrva import PentapodConfig
    from hexfeat.sim.rough import (
        COURSES,
        EXTRA_COURSES,
        contact_rates,
        make_course,
        score_descents,
    )
    from hexfeat.sim.rough_experiment import (
        COURSE_OFFSET_M,
        format_table,
        run_experiment,
        run_json,
        sweep_detector,
        table_rows,
    )

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seed = int(args.seed)
    t0 = time.perf_counter()
    sweep = sweep_detector(seed)
    chosen = sweep["chosen"]
    cfg = PentapodConfig(
        threshold_ticks=chosen["threshold_ticks"], persistence=chosen["persistence"]
    )
    courses = COURSES + EXTRA_COURSES
    runs = run_experiment(args.starts, seed + 1, config=cfg)
    scored = [s for r in runs if r.gait == "adaptive" for s in score_descents(r)]
    rates = contact_rates(scored)
    rows = table_rows(runs)
    wall = time.perf_counter() - t0
    report: dict[str, Any] = {
        "seed": seed,
        "experiment_seed": seed + 1,
        "starts": args.starts,
        "wall_s": wall,
        "detector_sweep": sweep,
        "detector": {**chosen, "baseline_samples": cfg.baseline_samples, "lagged_goal": True},
        "config": dataclasses.asdict(cfg),
        "body_offset_m": {c: COURSE_OFFSET_M.get(c, 0.0) for c in courses},
        "contact_rates": rates,
        "table": rows,
        "courses": {c: make_course(c, seed + 1).to_meta() for c in courses},
        "runs": [run_json(r) for r in runs],
    }
    (out / "rough_terrain.json").write_text(json.dumps(report, indent=1))

    def draw() -> list[Path]:
        from hexfeat.sim.rough_plots import plot_course, plot_gait_sequence

        paths = []
        for c in courses:
            course = make_course(c, seed + 1)
            rs = [r for r in runs if r.course == c]
            goal = course.goal_x_m
            paths.append(plot_course(rs, out / f"rough_{c}.png", goal_x_m=goal))
        adaptive = [r for r in runs if r.gait == "adaptive" and r.records]
        if adaptive:
            paths.append(plot_gait_sequence(adaptive[0].records, out / "rough_gait.png"))
        return paths

    figures = try_figures("rough-terrain", draw)
    if args.json:
        print(json.dumps({k: report[k] for k in report if k != "runs"}, indent=1))
        return 0
    print(format_table(rows))
    print()
    print(
        f"contact detector (threshold {chosen['threshold_ticks']:g} ticks, persistence "
        f"{chosen['persistence']}; chosen on seed {seed}, measured on seed {seed + 1}): "
        f"{rates['descents']} descents, false-contact rate {rates['false_rate']:.1%} "
        f"({rates['false']}/{rates['detections']}), missed-contact rate "
        f"{rates['missed_rate']:.1%} ({rates['missed']}/{rates['true_contacts']}), timing "
        f"error median {_ms(rates['timing_median_s'])}, p90 {_ms(rates['timing_p90_s'])}"
    )
    print(f"wrote {out / 'rough_terrain.json'}" + (" and the figures:" if figures else ""))
    for fig in figures or []:
        print(f"  {fig}")
    print(f"took {wall:.0f} s")
    return 0


def _ms(v: float | None) -> str:
    return "—" if v is None else f"{1000 * v:.0f} ms"
