"""Simulator speed: seconds of simulated walking per second of wall time (one core).

The issue asks for faster than real time; this measures it instead of asserting it.
No NumPy baseline exists for a physics simulation, so the row reports the real-time
factor alone.
"""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco")

from bench_meta import tag

from hexfeat.sim import draw_location, draw_run_pose, simulate_location

SIM_SECONDS = 8.0


@pytest.mark.benchmark(group="4 simulator")
@pytest.mark.parametrize("terrain", ["concrete", "rocks", "mulch"])
def test_simulate_location(benchmark, terrain):
    loc = draw_location(terrain, 1, seed=1)
    tag(
        benchmark,
        f"simulate_location: {SIM_SECONDS:.0f} s of walking on {terrain} (one core)",
        "hexfeat",
        items=int(SIM_SECONDS),
        unit="simulated s",
        target="faster than real time",
        target_min_rate=1.0,
        label="hexfeat.sim.simulate_location",
    )
    # A dataset run: its own line over the site (the heightfield patch is cut from the
    # site's ground along it), as hexfeat.sim.simulate_dataset runs it.
    pose = draw_run_pose(loc, 1, seed=1)
    rec = benchmark.pedantic(
        simulate_location, args=(loc, SIM_SECONDS), kwargs={"seed": 1, "pose": pose}, rounds=3
    )
    assert rec.t.shape[0] > 100
