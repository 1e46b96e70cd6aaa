"""Simulated datasets: every terrain, several locations and runs, written to a folder.

Runs whose body stalled are simulated again with a new seed (see ``MIN_SPEED_SHARE``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from hexfeat._progress import Progress
from hexfeat.recording import Recording, write_dataset

__all__ = ["MAX_REDRAWS", "MIN_SPEED_SHARE", "simulate_dataset"]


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
