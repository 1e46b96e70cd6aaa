"""Dynamixel AX-12A emulation: figures, tick conversion and the position loop's gains.

Figures (ROBOTIS AX-12A e-manual):

- stall torque 1.5 N·m at 12 V (1.5 A);
- no-load speed 59 rpm at 12 V (0.169 s / 60°), i.e. 6.18 rad/s;
- position sensor: potentiometer, 10 bit, 0..1023 over 300° (0.29° per tick),
  512 = centre; goal position register 0..1023 with the same scale;
- gear reduction 254:1, mass 54.6 g, 1 Mbps half-duplex TTL bus, default return
  delay 250 × 2 µs = 0.5 ms;
- compliance margin 1 tick and compliance slope 32 ticks (defaults): the servo pushes
  with a torque that grows with the position error and reaches its limit about 32
  ticks (9.4°) from the goal.

The emulation is a proportional-derivative position loop on the tick-quantised goal
whose torque is clipped to the stall torque. The proportional gain is the one that
reaches stall torque at the compliance slope (1.5 N·m / 0.164 rad ≈ 9.2 N·m/rad); the
derivative gain is the DC motor's back-EMF seen at the output, stall torque over
no-load speed (1.5 / 6.18 ≈ 0.24 N·m·s/rad), so the servo cannot exceed its no-load
speed. The reflected rotor inertia (armature) and the gearbox friction are joint
properties in the model (:mod:`hexfeat.sim.robot`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = [
    "ARMATURE_KGM2",
    "CENTER_TICK",
    "COMPLIANCE_SLOPE_TICKS",
    "FRICTIONLOSS_NM",
    "KP_NM_PER_RAD",
    "KV_NMS_PER_RAD",
    "NO_LOAD_SPEED_RAD_S",
    "POT_NOISE_TICKS",
    "RANGE_RAD",
    "STALL_TORQUE_NM",
    "TICKS_FULL_SCALE",
    "TICKS_PER_RAD",
    "angle_to_ticks",
    "read_ticks",
    "ticks_to_angle",
]

STALL_TORQUE_NM = 1.5
NO_LOAD_SPEED_RAD_S = 59.0 * 2.0 * math.pi / 60.0
TICKS_FULL_SCALE = 1023
RANGE_RAD = math.radians(300.0)
TICKS_PER_RAD = TICKS_FULL_SCALE / RANGE_RAD
CENTER_TICK = 512
COMPLIANCE_SLOPE_TICKS = 32
KP_NM_PER_RAD = STALL_TORQUE_NM / (COMPLIANCE_SLOPE_TICKS / TICKS_PER_RAD)
KV_NMS_PER_RAD = STALL_TORQUE_NM / NO_LOAD_SPEED_RAD_S
# Reflected rotor inertia: a coreless-class 12 V motor rotor (~1e-7 kg·m²) times 254².
ARMATURE_KGM2 = 0.0065
# Gear train friction at the output, ~3 % of stall torque.
FRICTIONLOSS_NM = 0.05
# Potentiometer read noise (standard deviation before quantisation); the same for
# every terrain, it only makes the lowest bit flicker as on the real servo.
POT_NOISE_TICKS = 0.3


def angle_to_ticks(
    angle_rad: npt.ArrayLike, direction: npt.ArrayLike = 1.0
) -> npt.NDArray[np.int64]:
    """Joint angle(s) in radians to integer AX-12 ticks in 0..1023 (rounded, clipped).

    ``direction`` is +1 or -1 per servo (mirrored mounting on the right side).
    """
    raw = CENTER_TICK + np.asarray(direction) * np.asarray(angle_rad) * TICKS_PER_RAD
    return np.asarray(np.clip(np.rint(raw), 0, TICKS_FULL_SCALE), dtype=np.int64)


def ticks_to_angle(ticks: npt.ArrayLike, direction: npt.ArrayLike = 1.0) -> npt.NDArray[np.float64]:
    """AX-12 ticks to joint angle(s) in radians (inverse of :func:`angle_to_ticks`)."""
    t = np.asarray(ticks, dtype=np.float64)
    return np.asarray((t - CENTER_TICK) / TICKS_PER_RAD * np.asarray(direction), dtype=np.float64)


def read_ticks(angle_rad: float, direction: float, noise_ticks: float) -> float:
    """The present-position register read back from a joint at ``angle_rad``: ticks
    with the potentiometer's read noise ``noise_ticks`` added before rounding, clipped
    to 0..1023.

    This is the whole path from the simulated joint to a recorded ``actual`` value; it
    has no terrain argument, so the ground can change a reading only by moving the
    joint.
    """
    raw = CENTER_TICK + direction * angle_rad * TICKS_PER_RAD + noise_ticks
    return float(min(max(round(raw), 0), TICKS_FULL_SCALE))
