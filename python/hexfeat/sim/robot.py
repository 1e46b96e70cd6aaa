"""The PhantomX-like hexapod as MJCF, generated from the figures below.

Figures of the Trossen Robotics PhantomX AX Hexapod Mark II (kit documentation and
the NUKE gait engine's defaults; coordinates x forward, y left, z up, metres):

- leg segments: coxa 52 mm, femur 66 mm, tibia 133 mm (joint axis to foot tip);
- coxa joints of the front and rear legs at x = ±120 mm, y = ±60 mm, of the middle
  legs at y = ±100 mm; legs point outwards at 45° (front), 90°, 135° (rear);
- 18 AX-12A servos of 54.6 g each; total mass about 2 kg with the 3S LiPo battery,
  ArbotiX-M controller and the two body plates.

Mass budget used here (kg): body 0.88 (plates 0.30, battery 0.15, controller and
wiring 0.10, the six coxa servos 0.33), per leg coxa link 0.08 (femur servo and
bracket), femur link 0.075 (tibia servo and brackets), tibia 0.035 (bracket and
tip): 0.88 + 6 · 0.19 = 2.02 kg.

Only the feet, tibias and the body's underside collide, and only with the terrain.
The terrain is a row of heightfield patches along x, each with its own friction and
contact softness (``solref``/``solimp``); the terrain geoms have ``priority`` 1 so
that their contact parameters, not the feet's, are used in every foot contact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hexfeat.sim import servo

__all__ = [
    "COXA_M",
    "FEMUR_M",
    "FOOT_RADIUS_M",
    "FRONT_SERVOS",
    "JOINTS",
    "LEGS",
    "TIBIA_M",
    "Leg",
    "PatchGeometry",
    "build_mjcf",
    "servo_direction",
]

COXA_M = 0.052
FEMUR_M = 0.066
TIBIA_M = 0.133
FOOT_RADIUS_M = 0.009
BODY_SIZE_M = (0.25, 0.13, 0.045)  # length, width, height of the plate stack
BODY_MASS_KG = 0.88
COXA_MASS_KG = 0.08
FEMUR_MASS_KG = 0.075
TIBIA_MASS_KG = 0.035
SERVO_BOX_M = (0.032, 0.050, 0.040)  # AX-12A case


@dataclass(frozen=True)
class Leg:
    """One leg: name, coxa joint position in the body frame (m), outward angle (rad)."""

    name: str
    x: float
    y: float
    yaw: float

    @property
    def side(self) -> int:
        """+1 for a left leg, -1 for a right leg."""
        return 1 if self.y > 0 else -1


LEGS: tuple[Leg, ...] = (
    Leg("FL", 0.120, 0.060, math.radians(45.0)),
    Leg("FR", 0.120, -0.060, math.radians(-45.0)),
    Leg("ML", 0.0, 0.100, math.radians(90.0)),
    Leg("MR", 0.0, -0.100, math.radians(-90.0)),
    Leg("RL", -0.120, 0.060, math.radians(135.0)),
    Leg("RR", -0.120, -0.060, math.radians(-135.0)),
)

#: Actuated joints in actuator order: leg by leg, coxa, femur, tibia.
JOINTS: tuple[str, ...] = tuple(
    f"{leg.name}_{part}" for leg in LEGS for part in ("coxa", "femur", "tibia")
)
#: The recorded servos (front-left coxa, femur, tibia, front-right coxa, femur, tibia);
#: servo 0, the front-left coxa, is the gait-phase reference.
FRONT_SERVOS: tuple[str, ...] = JOINTS[:6]


def servo_direction() -> npt.NDArray[np.float64]:
    """Tick direction per actuated joint (+1 left side, -1 right side: mirrored mounts)."""
    return np.array([float(leg.side) for leg in LEGS for _ in range(3)], dtype=np.float64)


@dataclass(frozen=True)
class PatchGeometry:
    """One terrain patch as the model sees it.

    ``heights_m`` is (nrow, ncol), row = y from -width/2 to +width/2, column = x from
    ``x0_m`` to ``x0_m + length_m``; heights in metres above the patch's lowest point.
    """

    name: str
    x0_m: float
    length_m: float
    width_m: float
    heights_m: npt.NDArray[np.float64]
    z_offset_m: float
    friction: float
    solref: tuple[float, float]
    solimp: tuple[float, float, float]


def _f(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _leg_xml(leg: Leg) -> str:
    qx, qz = 0.0, 0.0
    half = leg.yaw / 2.0
    quat = _f(math.cos(half), qx, qz, math.sin(half))
    n = leg.name
    # Joint ranges of the PhantomX legs (about ±80° coxa, ±100° femur, -145..+25° tibia).
    return f"""
    <body name="{n}_coxa" pos="{_f(leg.x, leg.y, 0.0)}" quat="{quat}">
      <joint name="{n}_coxa" axis="0 0 1" range="-1.4 1.4"/>
      <geom class="visual" type="box" pos="{_f(COXA_M / 2, 0, 0)}"
            size="{_f(COXA_M / 2, 0.012, 0.012)}" mass="{COXA_MASS_KG}"/>
      <body name="{n}_femur" pos="{_f(COXA_M, 0, 0)}">
        <joint name="{n}_femur" axis="0 -1 0" range="-1.75 1.75"/>
        <geom class="visual" type="box" pos="{_f(FEMUR_M / 2, 0, 0)}"
              size="{_f(FEMUR_M / 2, 0.014, 0.018)}" mass="{FEMUR_MASS_KG}"/>
        <body name="{n}_tibia" pos="{_f(FEMUR_M, 0, 0)}">
          <joint name="{n}_tibia" axis="0 -1 0" range="-2.5 0.45"/>
          <geom class="collide" type="capsule" fromto="{_f(0, 0, -0.03, 0, 0, -(TIBIA_M - 0.03))}"
                size="0.008" mass="{TIBIA_MASS_KG}"/>
          <geom name="{n}_foot" class="collide" type="sphere"
                pos="{_f(0, 0, -(TIBIA_M - FOOT_RADIUS_M))}" size="{FOOT_RADIUS_M}" mass="0.001"/>
        </body>
      </body>
    </body>"""


def build_mjcf(
    patches: list[PatchGeometry],
    *,
    free: bool,
    body_height_m: float,
    timestep_s: float = 0.002,
    course_geoms: Sequence[str] = (),
) -> str:
    """The model as an MJCF string; heightfield data is filled in after compiling.

    ``free=True`` holds the body fixed in the air (no free joint, no terrain).
    ``course_geoms`` are extra world geoms (MJCF ``<geom>`` elements of class
    ``terrain``, e.g. the boxes of :mod:`hexfeat.sim.rough`), added after the patches.
    """
    assets = []
    terrain = []
    if not free:
        for p in patches:
            nrow, ncol = p.heights_m.shape
            elev = max(float(p.heights_m.max()), 1e-4)
            assets.append(
                f'<hfield name="{p.name}" nrow="{nrow}" ncol="{ncol}" '
                f'size="{_f(p.length_m / 2, p.width_m / 2, elev, 0.05)}"/>'
            )
            terrain.append(
                f'<geom name="{p.name}" class="terrain" type="hfield" hfield="{p.name}" '
                f'pos="{_f(p.x0_m + p.length_m / 2, 0.0, p.z_offset_m)}" '
                f'friction="{_f(p.friction, 0.005, 0.0001)}" solref="{_f(*p.solref)}" '
                f'solimp="{_f(*p.solimp)}"/>'
            )
    root_joint = "" if free else '<freejoint name="root"/>'
    body_z = 0.30 if free else body_height_m
    legs = "".join(_leg_xml(leg) for leg in LEGS)
    actuators = "\n    ".join(
        f'<position name="{j}" joint="{j}" kp="{servo.KP_NM_PER_RAD:.6g}" '
        f'kv="{servo.KV_NMS_PER_RAD:.6g}" '
        f'forcerange="{_f(-servo.STALL_TORQUE_NM, servo.STALL_TORQUE_NM)}" '
        f'forcelimited="true" ctrlrange="-2.6 2.6" ctrllimited="true"/>'
        for j in JOINTS
    )
    bx, by, bz = BODY_SIZE_M
    return f"""<mujoco model="phantomx_ax_mk2_sim">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep_s}" integrator="implicitfast"/>
  <default>
    <joint armature="{servo.ARMATURE_KGM2}" frictionloss="{servo.FRICTIONLOSS_NM}" damping="0.01"/>
    <default class="visual"><geom contype="0" conaffinity="0" rgba="0.2 0.2 0.2 1"/></default>
    <default class="collide"><geom contype="1" conaffinity="0" condim="3"
      friction="0.1 0.005 0.0001" rgba="0.8 0.3 0.1 1"/></default>
    <default class="terrain"><geom contype="0" conaffinity="1" condim="3" priority="1"
      rgba="0.5 0.45 0.35 1"/></default>
  </default>
  <asset>{"".join(assets)}</asset>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    {"".join(terrain)}{"".join(course_geoms) if not free else ""}
    <body name="body" pos="{_f(0, 0, body_z)}">
      {root_joint}
      <geom name="body" class="collide" type="box" size="{_f(bx / 2, by / 2, bz / 2)}"
            pos="0 0 0.01" mass="{BODY_MASS_KG}"/>
      {legs}
    </body>
  </worldbody>
  <actuator>
    {actuators}
  </actuator>
</mujoco>
"""
