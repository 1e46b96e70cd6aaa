"""Leg kinematics of a coxa–femur–tibia hexapod, and body leveling of many stances.

Units and frames: metres and radians; body frame x forward, y left, z up. A leg is
mounted at ``mount_xyz`` with its coxa pointing outwards at ``mount_yaw`` (about z):

- coxa angle ``q1`` about body z (after the mount yaw);
- femur angle ``q2`` about the leg's −y axis: 0 horizontal, positive lifts the knee;
- tibia angle ``q3`` about the same axis: 0 perpendicular to the femur (straight down
  when ``q2 = 0``), positive swings the foot outwards.

The foot tip (``tibia_m`` from the tibia joint) is at
``mount + u·(coxa + femur·cos q2 + tibia·sin(q2+q3)) + z·(femur·sin q2 − tibia·cos(q2+q3))``
with ``u = (cos(yaw+q1), sin(yaw+q1), 0)``: the MJCF of :mod:`hexfeat.sim.robot`, whose
PhantomX Mark II is :meth:`Hexapod.phantomx` (the default everywhere).

Inverse kinematics gives the **knee-up** solution (femur above the femur-to-foot line),
the branch the simulator's gait uses, with the coxa turned straight at the target (or,
failing that, straight away from it: a foot behind the coxa axis).
Targets out of reach or needing an angle outside the joint limits raise
:class:`~hexfeat.ConfigError` naming the leg and the target.

Angle and foot arrays put legs in the hexapod's leg order (``Hexapod.names``; for the
PhantomX FL, FR, ML, MR, RL, RR, as the simulator's actuators: ``angles.reshape(6, 3)``
of its 18 joint goals) and, per leg, (coxa, femur, tibia) or (x, y, z).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, ShapeError

__all__ = [
    "BodyLevelBatch",
    "Hexapod",
    "LegGeometry",
    "leg_fk",
    "leg_ik",
    "level_body_batch",
]

Array = npt.NDArray[np.float64]

_PHANTOMX_LIMITS = ((-1.4, 1.4), (-1.75, 1.75), (-2.5, 0.45))


@dataclass(frozen=True)
class LegGeometry:
    """One leg: mount pose (body frame, m and rad), segment lengths (m), joint limits (rad).

    ``limits`` holds ``(lo, hi)`` for coxa, femur and tibia.
    """

    name: str
    mount_xyz: tuple[float, float, float]
    mount_yaw: float
    coxa_m: float = 0.052
    femur_m: float = 0.066
    tibia_m: float = 0.133
    limits: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = _PHANTOMX_LIMITS


class Hexapod:
    """A robot of legs with forward and inverse kinematics (module docs for conventions).

    ``Hexapod()`` is the simulator's PhantomX Mark II; pass ``legs`` for another robot.
    """

    def __init__(self, legs: Sequence[LegGeometry] | None = None) -> None:
        if legs is None:
            self._native = _native.Hexapod.phantomx()
        else:
            legs = list(legs)
            if not legs or not all(isinstance(leg, LegGeometry) for leg in legs):
                raise ConfigError("legs: expected a non-empty sequence of LegGeometry")
            names = [leg.name for leg in legs]
            if len(set(names)) != len(names):
                raise ConfigError(f"legs: leg names must be unique, got {names}")
            try:
                mounts = np.array([leg.mount_xyz for leg in legs], dtype=np.float64)
                yaws = np.array([leg.mount_yaw for leg in legs], dtype=np.float64)
                lengths = np.array(
                    [(leg.coxa_m, leg.femur_m, leg.tibia_m) for leg in legs], dtype=np.float64
                )
                limits = np.array([leg.limits for leg in legs], dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"legs: a leg's numbers cannot be read ({exc})") from None
            self._native = _native.Hexapod(names, mounts, yaws, lengths, limits)
        self.names: tuple[str, ...] = tuple(self._native.names)
        """Leg names, in the order of every per-leg array."""

    @classmethod
    def phantomx(cls) -> Hexapod:
        """The PhantomX Mark II of :mod:`hexfeat.sim.robot`."""
        return cls()

    @property
    def legs(self) -> tuple[LegGeometry, ...]:
        """The legs' geometry."""
        m, y, n = self._native.mount_xyz, self._native.mount_yaw, self._native.lengths
        lim = self._native.limits
        return tuple(
            LegGeometry(
                name,
                (float(m[i, 0]), float(m[i, 1]), float(m[i, 2])),
                float(y[i]),
                float(n[i, 0]),
                float(n[i, 1]),
                float(n[i, 2]),
                (
                    (float(lim[i, 0, 0]), float(lim[i, 0, 1])),
                    (float(lim[i, 1, 0]), float(lim[i, 1, 1])),
                    (float(lim[i, 2, 0]), float(lim[i, 2, 1])),
                ),
            )
            for i, name in enumerate(self.names)
        )

    def __repr__(self) -> str:
        return f"Hexapod(legs={list(self.names)})"

    def _stances(self, arg: str, value: Any) -> tuple[Array, bool]:
        a = as_f64(arg, value, (2, 3))
        k = len(self.names)
        if a.shape[-2:] != (k, 3):
            raise ShapeError(
                f"{arg}: expected shape ({k}, 3) or (n, {k}, 3) (legs {', '.join(self.names)};"
                f" 3 values each), got {a.shape}"
            )
        return (a[np.newaxis], True) if a.ndim == 2 else (a, False)

    def fk(self, angles: Any) -> Array:
        """Foot tips (m, body frame) of joint angles (rad).

        ``angles``: ``(n_legs, 3)`` for one stance or ``(n, n_legs, 3)`` for many
        (coxa, femur, tibia per leg); returns the same shape of (x, y, z). Any finite
        angles are accepted (the joint limits bound only :meth:`ik`).
        """
        a, one = self._stances("angles", angles)
        out = self._native.fk(a)
        return out[0] if one else out

    def ik(self, targets: Any) -> Array:
        """Joint angles (rad) putting every foot tip at its target (m, body frame).

        ``targets``: ``(n_legs, 3)`` or ``(n, n_legs, 3)``; returns the same shape of
        (coxa, femur, tibia), knee up. Raises :class:`~hexfeat.ConfigError` naming the
        first unreachable target (``targets[i]`` with ``i = stance * n_legs + leg``)
        and its leg.
        """
        p, one = self._stances("targets", targets)
        out = self._native.ik(p)
        return out[0] if one else out

    def leg_index(self, leg: str | int) -> int:
        """Index of ``leg`` given by name (``"FL"``) or index."""
        if isinstance(leg, str):
            if leg not in self.names:
                raise ConfigError(f"leg: unknown leg {leg!r}; the legs are {list(self.names)}")
            return self.names.index(leg)
        if isinstance(leg, (int, np.integer)) and not isinstance(leg, (bool, np.bool_)):
            if not 0 <= int(leg) < len(self.names):
                raise ConfigError(f"leg: index {leg} outside 0..{len(self.names) - 1}")
            return int(leg)
        raise ConfigError(f"leg: expected a leg name or index, got {leg!r}")

    def _triples(self, arg: str, value: Any) -> tuple[Array, bool]:
        a = as_f64(arg, value, (1, 2))
        if a.shape[-1] != 3:
            raise ShapeError(f"{arg}: expected shape (3,) or (n, 3), got {a.shape}")
        return (a[np.newaxis], True) if a.ndim == 1 else (a, False)

    def leg_fk(self, leg: str | int, angles: Any) -> Array:
        """Foot tip of one leg: ``angles`` (3,) or (n, 3) rad -> (3,) or (n, 3) m."""
        i = self.leg_index(leg)
        a, one = self._triples("angles", angles)
        out = self._native.leg_fk(i, a)
        return out[0] if one else out

    def leg_ik(self, leg: str | int, targets: Any) -> Array:
        """Joint angles of one leg: ``targets`` (3,) or (n, 3) m -> (3,) or (n, 3) rad."""
        i = self.leg_index(leg)
        p, one = self._triples("targets", targets)
        out = self._native.leg_ik(i, p)
        return out[0] if one else out


_DEFAULT: Hexapod | None = None


def _robot(hexapod: Hexapod | None) -> Hexapod:
    global _DEFAULT
    if hexapod is not None:
        if not isinstance(hexapod, Hexapod):
            raise ConfigError(f"hexapod: expected a Hexapod, got {type(hexapod).__name__}")
        return hexapod
    if _DEFAULT is None:
        _DEFAULT = Hexapod()
    return _DEFAULT


def leg_fk(angles: Any, leg: str | int = "FL", hexapod: Hexapod | None = None) -> Array:
    """Foot tip (m, body frame) of ``leg`` for joint angles (coxa, femur, tibia) in rad.

    ``angles`` (3,) or (n, 3); ``hexapod`` defaults to the PhantomX Mark II.
    """
    return _robot(hexapod).leg_fk(leg, angles)


def leg_ik(targets: Any, leg: str | int = "FL", hexapod: Hexapod | None = None) -> Array:
    """Joint angles (rad, knee up) putting the foot tip of ``leg`` at ``targets`` (m).

    ``targets`` (3,) or (n, 3); raises :class:`~hexfeat.ConfigError` naming the leg and
    the target when it is out of reach or outside the joint limits.
    """
    return _robot(hexapod).leg_ik(leg, targets)


class BodyLevelBatch(NamedTuple):
    """The result of :func:`level_body_batch`, one row per stance (see :class:`BodyLevel`)."""

    rotation: Array
    """``R`` per stance, (n, 3, 3)."""
    translation: Array
    """``t`` per stance, (n, 3)."""
    feet: Array
    """Leveled feet ``R^T p_i - t``, (n, n_feet, 3)."""
    plane: Array
    """``(a, b, c)`` of ``z = a x + b y + c`` per stance, (n, 3)."""


def level_body_batch(feet: Any, height_m: float = 0.1) -> BodyLevelBatch:
    """Level the body over each stance of ``feet`` ``(n, n_feet, 3)`` (m), in parallel.

    Each stance is leveled as by :func:`~hexfeat.level_body` (docs/math.md §4),
    at the same ``height_m``. Raises :class:`~hexfeat.ShapeError` for fewer than three
    feet or malformed stances, :class:`~hexfeat.InputError` for collinear feet and
    :class:`~hexfeat.NonFiniteError` for NaN/inf (``feet[s]`` names the first bad stance).
    """
    p = as_f64("feet", feet, 3)
    if p.shape[2] != 3:
        raise ShapeError(f"feet: expected shape (n_stances, n_feet, 3), got {p.shape}")
    # the native side checks height_m as level_body does (a real number, else a
    # ShapeError naming it)
    rot, t, leveled, plane = _native.level_body_batch(p, height_m)
    return BodyLevelBatch(rot, t, leveled, plane)
