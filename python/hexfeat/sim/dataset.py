"""Simulated datasets: several locations per terrain class, several runs per location.

A location is one site (:func:`~hexfeat.sim.terrain.draw_location`); each run at it
walks its own line over that site from its own :class:`~hexfeat.sim.simulate.RunPose`:
a start point drawn uniformly in a disc of radius :data:`SITE_RADIUS_M` around the
site's origin, a heading drawn uniformly over the full circle and a starting gait phase
drawn uniformly over the cycle. The runs of one location therefore meet the same
ground (same friction, softness, roughness, stones) at different places, in different
directions (the site's slope is felt uphill, downhill or across) and with the feet
landing at different points of the cycle: different contacts with the same ground,
not replays of one walk with new read noise.

A walking run whose body covered less than :data:`MIN_SPEED_SHARE` of the gait's speed
has stalled (an open-loop gait can dig in or hang up on a stone); it is run again from
a newly drawn pose, up to :data:`MAX_REDRAWS` times (``meta["redraws"]``), so a re-drawn
run is a physically different walk. Everything is deterministic per ``seed``.
"""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm  # type: ignore[import-untyped]

from hexfeat._progress import stage
from hexfeat.errors import InputError
from hexfeat.io.recording import Recording, write_dataset
from hexfeat.sim.gait import TripodGait
from hexfeat.sim.simulate import RunPose, simulate_location
from hexfeat.sim.terrain import TERRAINS, LocationParams, draw_location

__all__ = [
    "MAX_REDRAWS",
    "MIN_SPEED_SHARE",
    "SITE_RADIUS_M",
    "draw_run_pose",
    "simulate_dataset",
    "simulate_run",
]

#: A walking run whose body covered less than this share of the gait's 25 cm/s has
#: stalled; it is run again from a new pose.
MIN_SPEED_SHARE = 0.5
#: At most this many re-draws of a stalled run; the last attempt is kept as it is.
MAX_REDRAWS = 3
#: Runs start anywhere within this distance of a site's origin, metres (a site is
#: about 20 m across; a 60 s run walks about 16 m from its start in any direction).
SITE_RADIUS_M = 10.0


def _run_rng(params: LocationParams, run: int, seed: int, attempt: int, stream: int) -> Any:
    for name, v in (("run", run), ("attempt", attempt)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise InputError(f"{name} must be an integer >= 0, got {v!r}")
    if params.terrain not in TERRAINS:
        raise InputError(f"params.terrain must be one of {TERRAINS}, got {params.terrain!r}")
    key = [seed % 2**63, TERRAINS.index(params.terrain), params.seed % 2**63, run, attempt]
    return np.random.default_rng([*key, stream])


def draw_run_pose(params: LocationParams, run: int, seed: int, attempt: int = 0) -> RunPose:
    """The start pose of run ``run`` (re-draw ``attempt``) at location ``params``.

    Deterministic per (``seed``, terrain class, location, ``run``, ``attempt``); every
    run and every re-draw gets its own start point, heading and gait phase.
    """
    rng = _run_rng(params, run, seed, attempt, 0)
    radius = SITE_RADIUS_M * math.sqrt(float(rng.random()))
    angle = float(rng.uniform(0.0, 2.0 * math.pi))
    return RunPose(
        origin_m=(radius * math.cos(angle), radius * math.sin(angle)),
        heading_rad=float(rng.uniform(-math.pi, math.pi)),
        gait_phase=float(rng.random()),
    )


def _stalled(rec: Recording) -> bool:
    speed = float(rec.meta["distance_m"]) / max(rec.duration_s, 1e-9)
    return speed < MIN_SPEED_SHARE * TripodGait().speed_m_s


def simulate_run(
    params: LocationParams,
    seconds: float,
    *,
    run: int = 0,
    seed: int = 0,
    max_redraws: int = MAX_REDRAWS,
) -> Recording:
    """Run ``run`` at location ``params``: ``seconds`` of recording from its own pose.

    A stalled walking run (see the module docstring) is run again from the pose of the
    next re-draw, at most ``max_redraws`` times; ``meta["run"]``, ``meta["run_pose"]``
    and, after a re-draw, ``meta["redraws"]`` say which walk it is. ``seed`` is the
    dataset seed: it sets the poses and the read timing and noise.
    """
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise InputError(f"seconds must be a finite number > 0, got {seconds!r}")
    attempt = 0
    while True:
        pose = draw_run_pose(params, run, seed, attempt)
        read_seed = int(_run_rng(params, run, seed, attempt, 1).integers(0, 2**31 - 1))
        rec = simulate_location(params, seconds, seed=read_seed, pose=pose)
        rec.meta["run"] = run
        if attempt:
            rec.meta["redraws"] = attempt
        if params.terrain == "free" or attempt >= max_redraws or not _stalled(rec):
            return rec
        attempt += 1


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: the parent stops the pool and reports it
    # in one line; the workers should not each print a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _simulate_task(task: tuple[str, int, int, int, float]) -> Recording:
    terrain, index, run, seed, seconds = task
    return simulate_run(draw_location(terrain, index, seed), seconds, run=run, seed=seed)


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
    each, and write them as a dataset to ``out`` (in parallel over ``workers``
    processes, default one per CPU); returns the written files.

    Layout as :func:`hexfeat.io.recording.write_dataset` (``DIR/<terrain>/<location>.csv``,
    ``-2``, ``-3``, ... for further runs). A progress bar is drawn on a terminal.
    """
    terr = list(terrains) if terrains is not None else list(TERRAINS)
    bad = [t for t in terr if t not in TERRAINS]
    if bad or not terr:
        raise InputError(f"terrains must be a non-empty list of {TERRAINS}, got {terrains!r}")
    for name, v in (("n_locations", n_locations), ("runs", runs)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(f"{name} must be an integer >= 1, got {v!r}")
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise InputError(f"seconds must be a finite number > 0, got {seconds!r}")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise InputError(f"workers must be an integer >= 1 or None, got {workers!r}")
    tasks = [
        (t, i, r, seed, seconds) for t in terr for i in range(n_locations) for r in range(runs)
    ]
    n_workers = workers if workers is not None else max(1, min(len(tasks), os.cpu_count() or 1))
    recs: list[Recording] = []
    desc = f"simulating {len(tasks)} runs of {seconds:g} s"
    stage(desc)  # one line in a log (within stage_lines), the bar on a terminal
    with tqdm(total=len(tasks), desc=desc, disable=None) as bar:
        if n_workers <= 1:
            for task in tasks:
                recs.append(_simulate_task(task))
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=n_workers, initializer=_ignore_sigint) as pool:
                for rec in pool.map(_simulate_task, tasks):
                    recs.append(rec)
                    bar.update(1)
    return write_dataset(recs, out)
