"""The open-loop tripod gait of Best et al. (2013): 0.9 s cycle, about 25 cm/s.

Two tripods (FL, MR, RL) and (FR, ML, RR) alternate; each foot is on the ground for
half the cycle and moves backwards in a straight line at the walking speed, then swings
forwards on a smooth arc. The foot targets go through the legs' inverse kinematics to
joint angles, which the gait engine sends to the servos as goal positions at a fixed
frame rate. The trajectory does not depend on the terrain (open loop); only a slow
heading correction, as an operator steering the robot would apply, bends the stance
lines by a small turn rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hexfeat.sim.robot import COXA_M, FEMUR_M, FOOT_RADIUS_M, LEGS, TIBIA_M

__all__ = ["TripodGait", "leg_ik"]

# Tripod membership: 0 = first tripod (FL, MR, RL), 1 = second.
_TRIPOD = {"FL": 0, "MR": 0, "RL": 0, "FR": 1, "ML": 1, "RR": 1}


def leg_ik(radial_m: float, down_m: float, yaw_rad: float) -> tuple[float, float, float]:
    """Joint angles (coxa, femur, tibia) in radians for a foot in the leg's frame.

    ``radial_m`` is the horizontal distance of the foot centre from the coxa axis,
    ``down_m`` its depth below the femur axis (positive down), ``yaw_rad`` the coxa
    angle. Femur angle 0 is horizontal (positive lifts), tibia angle 0 is perpendicular
    to the femur (positive swings the foot outwards). Knee-up solution.
    """
    lt = TIBIA_M - FOOT_RADIUS_M
    r = radial_m - COXA_M
    d = math.hypot(r, down_m)
    d = min(max(d, abs(FEMUR_M - lt) + 1e-6), FEMUR_M + lt - 1e-6)
    alpha = math.atan2(-down_m, r)
    cos_beta = (FEMUR_M**2 + d**2 - lt**2) / (2.0 * FEMUR_M * d)
    beta = math.acos(min(1.0, max(-1.0, cos_beta)))
    cos_gamma = (FEMUR_M**2 + lt**2 - d**2) / (2.0 * FEMUR_M * lt)
    gamma = math.acos(min(1.0, max(-1.0, cos_gamma)))
    return yaw_rad, alpha + beta, gamma - math.pi / 2.0


@dataclass
class TripodGait:
    """Foot trajectories and joint goals of the tripod gait.

    Attributes: ``period_s`` gait cycle, ``speed_m_s`` walking speed, ``step_height_m``
    swing height, ``reach_m`` neutral horizontal distance of each foot from its coxa
    axis, ``body_height_m`` height of the femur axes above the feet.
    """

    period_s: float = 0.9
    speed_m_s: float = 0.25
    step_height_m: float = 0.05
    reach_m: float = 0.135
    body_height_m: float = 0.105

    def neutral_feet(self) -> npt.NDArray[np.float64]:
        """(6, 2) neutral foot positions (x, y) in the body frame, metres."""
        return np.array(
            [
                [leg.x + self.reach_m * math.cos(leg.yaw), leg.y + self.reach_m * math.sin(leg.yaw)]
                for leg in LEGS
            ]
        )

    def joint_goals(
        self, t_s: float, turn_rad_s: float = 0.0, amplitude: float = 1.0
    ) -> npt.NDArray[np.float64]:
        """(18,) joint angle goals (rad) at gait time ``t_s``.

        ``turn_rad_s`` is a yaw rate added to the straight walk; ``amplitude`` scales the
        stride and lift (0 = standing, used to ramp the gait in).
        """
        feet = self.neutral_feet()
        out = np.empty(18, dtype=np.float64)
        half = self.period_s / 2.0
        for i, leg in enumerate(LEGS):
            px, py = feet[i]
            # Body-frame foot velocity during stance: backwards plus the turn's rotation.
            vx = -self.speed_m_s + turn_rad_s * py
            vy = -turn_rad_s * px
            phase = ((t_s / self.period_s) + 0.5 * _TRIPOD[leg.name]) % 1.0
            if phase < 0.5:
                s = phase * self.period_s - half / 2.0  # time from mid-stance
                ox, oy, lift = vx * s, vy * s, 0.0
            else:
                u = (phase - 0.5) * 2.0  # 0..1 through the swing
                smooth = 0.5 - 0.5 * math.cos(math.pi * u)
                s = half / 2.0 - half * smooth
                ox, oy = vx * s, vy * s
                lift = self.step_height_m * math.sin(math.pi * u)
            fx = px + amplitude * ox - leg.x
            fy = py + amplitude * oy - leg.y
            # Foot position in the leg's frame (rotated by the leg's outward yaw).
            c, sn = math.cos(leg.yaw), math.sin(leg.yaw)
            lx = c * fx + sn * fy
            ly = -sn * fx + c * fy
            yaw = math.atan2(ly, lx)
            radial = math.hypot(lx, ly)
            down = self.body_height_m - amplitude * lift
            out[3 * i : 3 * i + 3] = leg_ik(radial, down, yaw)
        return out
