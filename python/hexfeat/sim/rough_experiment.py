"""Mrva 2015's experiment in simulation: both gaits over every course from random starts,
and the contact detector's false- and missed-contact rates against MuJoCo's contacts.

1. **Detector sweep** (seed ``S``): the adaptive gait walks the ``blocks`` course of
   seed ``S`` for 40 s once per setting of :data:`SWEEP_THRESHOLDS` ×
   :data:`SWEEP_PERSISTENCE`; the setting with the fewest false, missed and late
   (more than :data:`LATE_S` after the true contact) detections, then the smaller median
   timing error, then the higher threshold, is chosen.
2. **Experiment** (seed ``S + 1``): the open-loop tripod, the regular pentapod (same
   leg order, fixed trajectories) and the adaptive gait (with the chosen detector) walk
   each course of :data:`~hexfeat.sim.rough.COURSES` and
   :data:`~hexfeat.sim.rough.EXTRA_COURSES` (blocks of seed ``S + 1``) from ``starts``
   random starts (:func:`~hexfeat.sim.rough.draw_start`). As in the paper, the body is
   moved forward on the inclines and the stairs: both pentapod gaits stand
   :data:`PAPER_OFFSET_M` ahead of their feet there (:data:`COURSE_OFFSET_M`), and not
   on the blocks. The contact rates of the adaptive gait's descents there are the
   reported ones: a seed the setting was not chosen on.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from hexfeat._progress import progress as _bar
from hexfeat.errors import ConfigError
from hexfeat.robot.mrva import PentapodConfig
from hexfeat.sim.rough import (
    COURSES,
    EXTRA_COURSES,
    GAITS,
    RoughRun,
    contact_rates,
    draw_start,
    make_course,
    score_descents,
    slip_per_step,
    walk_course,
)

__all__ = [
    "ADAPTIVE_SECONDS",
    "COURSE_OFFSET_M",
    "LATE_S",
    "PAPER_OFFSET_M",
    "REGULAR_SECONDS",
    "SWEEP_PERSISTENCE",
    "SWEEP_THRESHOLDS",
    "TRIPOD_SECONDS",
    "format_table",
    "run_experiment",
    "sweep_detector",
    "table_rows",
]

#: Longest walk of each gait (s of simulation after the settle); the pentapod gaits
#: make about 1.9 cm/s (adaptive) and 2.7 cm/s (regular) on flat ground, the tripod
#: 25 cm/s, 2–4 s for a course when it gets across.
ADAPTIVE_SECONDS = 120.0
REGULAR_SECONDS = 60.0
TRIPOD_SECONDS = 20.0
#: The forward body offset (m) on the inclines and stairs (Mrva 2015's "moved slightly
#: the body position forward"); chosen on development runs (docs/rough-terrain.md).
PAPER_OFFSET_M = 0.04
#: The offset per course: the paper's on the slopes and stairs, none on the blocks.
COURSE_OFFSET_M: dict[str, float] = {
    "slope10": PAPER_OFFSET_M,
    "slope20": PAPER_OFFSET_M,
    "stairs": PAPER_OFFSET_M,
}
SWEEP_SECONDS = 40.0
SWEEP_THRESHOLDS: tuple[float, ...] = (3.0, 4.0, 5.0, 6.0)
SWEEP_PERSISTENCE: tuple[int, ...] = (2, 3)
#: A detection this much after the true contact counts as late in the sweep: the leg has
#: pushed on for 2 cm (at 0.1 m/s), lifting the body.
LATE_S = 0.2


def sweep_detector(
    seed: int, *, seconds: float = SWEEP_SECONDS, show: bool | None = None
) -> dict[str, Any]:
    """The detector sweep (module docs, step 1): every setting's rates and the choice."""
    course = make_course("blocks", seed)
    start = draw_start(seed, 0)
    grid = [(t, p) for t in SWEEP_THRESHOLDS for p in SWEEP_PERSISTENCE]
    rows = []
    for thr, per in _bar(grid, total=len(grid), desc="detector sweep", enabled=show):
        cfg = PentapodConfig(threshold_ticks=thr, persistence=per)
        run = walk_course(course, "adaptive", start, seconds=seconds, seed=seed, config=cfg)
        scored = score_descents(run)
        late = sum(1 for s in scored if s["verdict"] == "hit" and s["error_s"] > LATE_S)
        rates = contact_rates(scored)
        rows.append({"threshold_ticks": thr, "persistence": per, "late": late, **rates})

    def key(r: dict[str, Any]) -> tuple[float, float, float]:
        timing = r["timing_median_s"]
        errors = r["false"] + r["missed"] + r["late"]
        return (errors, timing if timing is not None else 1e9, -r["threshold_ticks"])

    best = min(rows, key=key)
    return {
        "seed": seed,
        "course": "blocks",
        "seconds": seconds,
        "settings": rows,
        "chosen": {"threshold_ticks": best["threshold_ticks"], "persistence": best["persistence"]},
    }


def run_experiment(
    starts: int,
    seed: int,
    *,
    config: PentapodConfig | None = None,
    courses: tuple[str, ...] = COURSES + EXTRA_COURSES,
    gaits: tuple[str, ...] = ("tripod", "regular", "adaptive"),
    adaptive_s: float = ADAPTIVE_SECONDS,
    regular_s: float = REGULAR_SECONDS,
    tripod_s: float = TRIPOD_SECONDS,
    offsets: dict[str, float] | None = None,
    show: bool | None = None,
    on_run: Callable[[RoughRun], None] | None = None,
) -> list[RoughRun]:
    """The ``gaits`` over ``courses`` from ``starts`` starts of ``seed`` (module docs,
    step 2); ``offsets`` (default :data:`COURSE_OFFSET_M`) sets the pentapod gaits'
    ``body_offset_m`` per course (0 where absent)."""
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ConfigError(f"starts: expected an integer >= 1, got {starts!r}")
    bad = [g for g in gaits if g not in GAITS]
    if bad or not gaits:
        raise ConfigError(f"gaits: expected some of {', '.join(GAITS)}, got {list(gaits)!r}")
    offsets = COURSE_OFFSET_M if offsets is None else offsets
    base = config or PentapodConfig()
    seconds = {"adaptive": adaptive_s, "regular": regular_s, "tripod": tripod_s}
    jobs = [(c, g, k) for c in courses for g in gaits for k in range(starts)]
    out = []
    for name, gait, k in _bar(jobs, total=len(jobs), desc="rough terrain", enabled=show):
        course = make_course(name, seed)
        run = walk_course(
            course,
            gait,
            draw_start(seed, k),
            seconds=seconds[gait],
            seed=seed * 1000 + k,
            config=replace(base, body_offset_m=float(offsets.get(name, 0.0))),
        )
        run = replace(run, start=k)
        out.append(run)
        if on_run is not None:
            on_run(run)
    return out


def table_rows(runs: list[RoughRun]) -> list[dict[str, Any]]:
    """One row per course and gait: crossings, progress, time to cross, steps, attitude."""
    rows = []
    keys: list[tuple[str, str]] = []
    for r in runs:
        if (r.course, r.gait) not in keys:
            keys.append((r.course, r.gait))
    for course, gait in keys:
        rs = [r for r in runs if r.course == course and r.gait == gait]
        sums = [r.summary() for r in rs]
        prog = np.array([r.progress_m for r in rs])
        crossed = [r for r in rs if r.crossed]
        rows.append(
            {
                "course": course,
                "gait": gait,
                "starts": len(rs),
                "crossed": len(crossed),
                "unstable": sum(1 for r in rs if r.unstable),
                "fell": sum(1 for r in rs if r.fell),
                "progress_m_mean": float(prog.mean()),
                "progress_m_min": float(prog.min()),
                "progress_m_max": float(prog.max()),
                "time_to_cross_s_median": float(np.median([r.time_s for r in crossed]))
                if crossed
                else None,
                "steps_mean": float(np.mean([r.steps for r in rs])),
                "max_abs_roll_deg": float(max(s["max_abs_roll_deg"] for s in sums)),
                "max_abs_pitch_deg": float(max(s["max_abs_pitch_deg"] for s in sums)),
                "belly_contact_share": float(np.mean([s["belly_contact_share"] for s in sums])),
                "slip_x_mm_mean": _mean([s["slip_x_mm_mean"] for s in sums]),
                "slip_mm_median": _mean([s["slip_mm_median"] for s in sums]),
            }
        )
    return rows


def _mean(values: list[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows of :func:`table_rows` as a Markdown table (slip: per pentapod step, the
    standing feet's mean x slide, averaged over the starts, and the median distance)."""
    head = (
        "| course | gait | crossed | progress m (mean, min–max) | time to cross s (median) "
        "| steps (mean) | max abs roll ° | max abs pitch ° | belly on ground "
        "| slip x mm/step | slip mm/step (median) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        t = r["time_to_cross_s_median"]
        lines.append(
            f"| {r['course']} | {r['gait']} | {r['crossed']}/{r['starts']}"
            f"{f' ({n} unstable)' if (n := r.get('unstable', 0)) else ''}"
            f"{f' ({n} fell off)' if (n := r.get('fell', 0)) else ''} "
            f"| {r['progress_m_mean']:.2f} ({r['progress_m_min']:.2f}–{r['progress_m_max']:.2f}) "
            f"| {'—' if t is None else f'{t:.1f}'} | {r['steps_mean']:.0f} "
            f"| {r['max_abs_roll_deg']:.1f} | {r['max_abs_pitch_deg']:.1f} "
            f"| {100 * r['belly_contact_share']:.0f} % "
            f"| {_mm(r['slip_x_mm_mean'])} | {_mm(r['slip_mm_median'])} |"
        )
    return "\n".join(lines)


def _mm(v: float | None) -> str:
    return "—" if v is None else f"{v:.1f}"


def run_json(run: RoughRun, every_s: float = 0.2) -> dict[str, Any]:
    """A walk's summary with its body track and attitude every ``every_s`` seconds."""
    log = run.log
    t = log["t_s"]
    grid = np.arange(t[0], t[-1], every_s) if t.size else np.zeros(0)
    keep = np.unique(np.searchsorted(t, grid)).astype(np.int64)
    out = run.summary()
    out["track"] = {
        "t_s": [round(float(v), 3) for v in t[keep]],
        "x_m": [round(float(v), 4) for v in log["body_xyz_m"][keep, 0]],
        "z_m": [round(float(v), 4) for v in log["body_xyz_m"][keep, 2]],
        "roll_deg": [round(float(v), 2) for v in np.degrees(log["roll"][keep])],
        "pitch_deg": [round(float(v), 2) for v in np.degrees(log["pitch"][keep])],
    }
    if run.records:
        out["outcomes"] = {
            o: sum(1 for r in run.records if r.outcome == o)
            for o in ("contact", "no_ground", "fixed")
        }
        out["slip_per_step"] = [
            {k: (round(v, 5) if isinstance(v, float) else v) for k, v in s.items()}
            for s in slip_per_step(run)
        ]
    return out
