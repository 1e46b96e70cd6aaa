"""A MuJoCo simulation of a PhantomX-like hexapod walking on terrain (optional extra).

Install with ``pip install "hexfeat[sim]"`` (needs the ``mujoco`` package). The robot
has 18 emulated AX-12A servos (:mod:`hexfeat.sim.servo`), walks the open-loop tripod
gait of Best et al. 2013 (:mod:`hexfeat.sim.gait`) over terrain drawn from five
families (:mod:`hexfeat.sim.terrain`), and records the six front-leg servos at about
20 Hz with serial-bus timing (:mod:`hexfeat.sim.simulate`) as
:class:`hexfeat.io.recording.Recording` objects::

    from hexfeat.sim import draw_location, draw_run_pose, simulate_location
    site = draw_location("grass", 0, seed=1)
    rec = simulate_location(site, seconds=30.0, seed=1, pose=draw_run_pose(site, 0, seed=1))

:func:`simulate_dataset` (:mod:`hexfeat.sim.dataset`) simulates a whole dataset, every
run at a location from its own start pose on the site. :mod:`hexfeat.sim.puppy` is a
Puppy-like quadruped with many gaits (Hoffmann et al. 2014).
"""

from __future__ import annotations

from hexfeat.sim.dataset import (
    MAX_REDRAWS,
    MIN_SPEED_SHARE,
    SITE_RADIUS_M,
    draw_run_pose,
    simulate_dataset,
    simulate_run,
)
from hexfeat.sim.puppy import read_puppy_dataset, simulate_puppy, simulate_puppy_dataset
from hexfeat.sim.robot import FRONT_SERVOS, JOINTS
from hexfeat.sim.simulate import (
    ROBOT_NAME,
    RunPose,
    SimConfig,
    Simulation,
    simulate_course,
    simulate_location,
)
from hexfeat.sim.terrain import (
    TERRAINS,
    WALKING_TERRAINS,
    LocationParams,
    draw_location,
    heightfield,
)

__all__ = [
    "FRONT_SERVOS",
    "JOINTS",
    "MAX_REDRAWS",
    "MIN_SPEED_SHARE",
    "ROBOT_NAME",
    "SITE_RADIUS_M",
    "TERRAINS",
    "WALKING_TERRAINS",
    "LocationParams",
    "RunPose",
    "SimConfig",
    "Simulation",
    "draw_location",
    "draw_run_pose",
    "heightfield",
    "read_puppy_dataset",
    "simulate_course",
    "simulate_dataset",
    "simulate_location",
    "simulate_puppy",
    "simulate_puppy_dataset",
    "simulate_run",
]
