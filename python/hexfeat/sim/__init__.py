"""A MuJoCo simulation of a PhantomX-like hexapod walking on terrain (optional extra).

Install with ``pip install "hexfeat[sim]"`` (needs the ``mujoco`` package). The robot
has 18 emulated AX-12A servos (:mod:`hexfeat.sim.servo`), walks the open-loop tripod
gait of Best et al. 2013 (:mod:`hexfeat.sim.gait`) over terrain drawn from five
families (:mod:`hexfeat.sim.terrain`), and records the six front-leg servos at about
20 Hz with serial-bus timing (:mod:`hexfeat.sim.simulate`) as
:class:`hexfeat.recording.Recording` objects::

    from hexfeat.sim import draw_location, simulate_location
    rec = simulate_location(draw_location("grass", 0, seed=1), seconds=30.0, seed=1)
"""

from __future__ import annotations

from hexfeat.sim.robot import FRONT_SERVOS, JOINTS
from hexfeat.sim.simulate import (
    ROBOT_NAME,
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
    "ROBOT_NAME",
    "TERRAINS",
    "WALKING_TERRAINS",
    "LocationParams",
    "SimConfig",
    "Simulation",
    "draw_location",
    "heightfield",
    "simulate_course",
    "simulate_location",
]
