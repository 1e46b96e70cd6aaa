"""On the robot (Mrva 2015): leg kinematics, body leveling over a least-squares plane
through the feet, tactile ground contact from servo feedback, and the adaptive pentapod
gait controller on a servo bus.

- :mod:`~hexfeat.robot.kinematics`: ``LegGeometry``, ``Hexapod``, ``leg_fk``, ``leg_ik``,
  ``level_body_batch``;
- :mod:`~hexfeat.robot.leveling`: ``level_body`` (docs/math.md §4);
- :mod:`~hexfeat.robot.contact`: ``ContactDetector``;
- :mod:`~hexfeat.robot.mrva`: the servo-bus protocol and ``PentapodController``.
"""

from hexfeat.robot.contact import ContactDetector, ContactOutcome
from hexfeat.robot.kinematics import (
    BodyLevelBatch,
    Hexapod,
    LegGeometry,
    leg_fk,
    leg_ik,
    level_body_batch,
)
from hexfeat.robot.leveling import BodyLevel, level_body
from hexfeat.robot.mrva import PentapodConfig, PentapodController, RegularPentapodController

__all__ = [
    "BodyLevel",
    "BodyLevelBatch",
    "ContactDetector",
    "ContactOutcome",
    "Hexapod",
    "LegGeometry",
    "PentapodConfig",
    "PentapodController",
    "RegularPentapodController",
    "leg_fk",
    "leg_ik",
    "level_body",
    "level_body_batch",
]
