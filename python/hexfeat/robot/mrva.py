"""The adaptive pentapod gait of Mrva 2015 and the controller that walks it.

A blind hexapod feels for the ground with each leg in turn and re-levels its body over
the new footholds. The controller talks to the robot only through a :class:`ServoBus`:
read the 18 present positions (with their time), write 18 goal positions, let time
pass. The MuJoCo simulator implements it (:class:`hexfeat.sim.rough.SimBus`); a real
robot's Dynamixel bus can implement the same three methods.

One step of leg ``L`` (legs in the paper's order LF–RR–LM–RF–LR–RM, the project's
FL, RR, ML, FR, RL, MR: :data:`PENTAPOD_ORDER`), the other five standing:

1. **lift**: the foot rises to ``lift_m`` above the stance plane (body frame);
2. **swing**: it moves forward to its neutral point plus half a stride, and holds
   there for ``settle_s`` (part of the swing in :class:`StepRecord`);
3. **descend**: it goes down at ``descent_speed_m_s`` while a
   :class:`~hexfeat.ContactDetector` watches the femur and tibia goal-vs-actual error
   (in AX-12 ticks). On contact the foot is held where the measured angles put it,
   ``press_m`` lower; if the foot reaches ``max_depth_m`` below the stance plane (or
   the leg's reach) without contact, the outcome is ``"no_ground"``: the foot stays at
   that limit and the gait carries on, that leg is left out of the next leveling;
4. **level**: the feet positions from forward kinematics of the *measured* joint
   angles go through :func:`~hexfeat.level_body` (docs/math.md §4); every foot target
   becomes its leveled position, so the body turns parallel to the footholds' plane,
   stands ``body_height_m`` above it and centres over the feet; as the stepped foot is
   half a stride ahead, the centring is what moves the body forward (a sixth of a
   stride per step). The move is spread over ``level_s``.

Frames: body frame x forward, y left, z up (metres, radians), joint angles and legs
in :class:`~hexfeat.Hexapod` order (FL, FR, ML, MR, RL, RR; coxa, femur, tibia).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from hexfeat.errors import ConfigError, HexfeatError, ShapeError
from hexfeat.robot.contact import ContactDetector
from hexfeat.robot.kinematics import Hexapod
from hexfeat.robot.leveling import level_body

__all__ = [
    "PENTAPOD_ORDER",
    "PHASES",
    "BusReading",
    "Correction",
    "PentapodConfig",
    "PentapodController",
    "RegularPentapodController",
    "ServoBus",
    "StepRecord",
    "attitude",
    "neutral_stance",
]

Array = npt.NDArray[np.float64]

#: The paper's leg order LF, RR, LM, RF, LR, RM in the project's leg names.
PENTAPOD_ORDER: tuple[str, ...] = ("FL", "RR", "ML", "FR", "RL", "MR")
#: The phases of one leg's step, in order.
PHASES: tuple[str, ...] = ("lift", "swing", "descend", "level")

#: AX-12A position scale: 1023 ticks over 300 degrees (the detector works in ticks).
TICKS_PER_RAD = 1023.0 / math.radians(300.0)

Outcome = Literal["contact", "no_ground", "fixed"]


class BusReading(NamedTuple):
    """Present positions read from the servos: time ``t_s`` (s) and ``positions_rad`` (18,)."""

    t_s: float
    positions_rad: Array


@runtime_checkable
class ServoBus(Protocol):
    """What the controller needs from a robot: 18 servos in :class:`~hexfeat.Hexapod`
    order, joint angles in radians (the bus converts to and from its own units)."""

    def read(self) -> BusReading:
        """The latest present positions and the time they were read."""
        ...

    def write(self, goals_rad: Array) -> None:
        """Send 18 goal positions (rad)."""
        ...

    def wait(self, seconds: float) -> None:
        """Let ``seconds`` pass (a simulator steps its physics; a robot sleeps)."""
        ...


def attitude(rotation: Any) -> tuple[float, float]:
    """``(roll, pitch)`` in rad of a rotation matrix, Z-Y-X Euler angles
    (``R = Rz(yaw) Ry(pitch) Rx(roll)``; positive pitch turns the nose down)."""
    r = np.asarray(rotation, dtype=np.float64)
    if r.shape != (3, 3):
        raise ShapeError(f"rotation: expected shape (3, 3), got {r.shape}")
    pitch = math.asin(max(-1.0, min(1.0, -float(r[2, 0]))))
    roll = math.atan2(float(r[2, 1]), float(r[2, 2]))
    return roll, pitch


@dataclass(frozen=True)
class PentapodConfig:
    """Settings of the adaptive gait (metres, seconds; ``threshold_ticks`` in AX-12 ticks).

    ``body_height_m``: body frame origin (femur axes) above the footholds' plane;
    ``reach_m``: neutral horizontal distance of a foot from its coxa joint;
    ``stride_m``: forward stride per cycle of six steps; ``lift_m``: swing height
    above the stance plane; ``max_depth_m``: the reach limit of a descent below the
    stance plane; ``press_m``: how far below the felt foothold the foot is then held;
    ``frame_s``: control period; ``lift_s``, ``swing_s``, ``level_s``: phase durations;
    ``settle_s``: a pause at the top before the descent, so that the swing's servo lag
    has died out before the detector takes its baseline; ``lagged_goal``: the detector
    compares each reading with the goal sent one frame before it (the servo's tracking
    delay), not the latest goal;
    ``descent_speed_m_s``: the speed of the descent's last ``approach_m`` above the
    expected ground (the mean height of the grounded feet, measured at the lift, in the
    body frame)
    and below it; above that the foot descends at ``approach_speed_m_s``, the detector
    watching all the way (a ground higher than expected is still felt);
    the detector settings are those of :class:`~hexfeat.ContactDetector` on the
    stepping leg's femur and tibia.

    **Forward body offset** (Mrva 2015: "we moved slightly the body position forward in
    the case of inclined plane and stairs"): after each leveling the body stands
    ``body_offset_m`` ahead of the feet's centre along its own x. The reason is static
    stability: with the body parallel to an incline of angle θ, the centre of mass,
    ``body_height_m`` above the footholds' plane, projects along gravity ``h tan θ``
    downhill of the point above the feet's centre, towards the rear edge of the support
    polygon; moving the body uphill by that much puts it back over the centre. With
    ``auto_offset`` the offset is ``body_offset_m + body_height_m * tan(climb)``, the
    climb being the body's pitch up (:attr:`PentapodController.body_rotation`, composed
    from the leveling commands: the servos' own estimate, no inertial sensor), the sum
    clipped to ``±max_offset_m``.
    """

    body_height_m: float = 0.11
    reach_m: float = 0.10
    stride_m: float = 0.09
    lift_m: float = 0.045
    max_depth_m: float = 0.04
    press_m: float = 0.0
    frame_s: float = 0.02
    lift_s: float = 0.06
    swing_s: float = 0.08
    level_s: float = 0.08
    settle_s: float = 0.04
    descent_speed_m_s: float = 0.10
    threshold_ticks: float = 4.0
    persistence: int = 3
    baseline_samples: int = 0
    lagged_goal: bool = True
    approach_speed_m_s: float = 0.30
    approach_m: float = 0.008
    approach_threshold_ticks: float = 40.0
    approach_hold_s: float = 0.04
    body_offset_m: float = 0.0
    auto_offset: bool = False
    max_offset_m: float = 0.06

    def __post_init__(self) -> None:
        for name in (
            "body_height_m",
            "reach_m",
            "lift_m",
            "max_depth_m",
            "frame_s",
            "lift_s",
            "swing_s",
            "level_s",
            "settle_s",
            "descent_speed_m_s",
            "threshold_ticks",
            "approach_speed_m_s",
            "approach_threshold_ticks",
            "approach_hold_s",
            "max_offset_m",
        ):
            v = _real(name, getattr(self, name))
            if not v > 0 or not math.isfinite(v):
                raise ConfigError(f"{name}: expected a finite number > 0, got {v!r}")
            object.__setattr__(self, name, v)
        for name in ("stride_m", "press_m", "approach_m"):
            v = _real(name, getattr(self, name))
            if not 0 <= v < 1:
                raise ConfigError(f"{name}: expected a number in [0, 1) m, got {v!r}")
            object.__setattr__(self, name, v)
        for name, lo in (("persistence", 1), ("baseline_samples", 0)):
            v = getattr(self, name)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ConfigError(f"{name}: expected an integer >= {lo}, got {v!r}")
            object.__setattr__(self, name, int(v))
        v = _real("body_offset_m", self.body_offset_m)
        if not abs(v) < 1:
            raise ConfigError(f"body_offset_m: expected a number in (-1, 1) m, got {v!r}")
        object.__setattr__(self, "body_offset_m", v)
        for name in ("lagged_goal", "auto_offset"):
            flag = getattr(self, name)
            if not isinstance(flag, (bool, np.bool_)):
                raise ConfigError(f"{name}: expected True or False, got {flag!r}")
            object.__setattr__(self, name, bool(flag))


def _real(name: str, v: Any) -> float:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{name}: expected a number, got {v!r}")
    return float(v)


class Correction(NamedTuple):
    """A leveling command relative to the body's current frame: ``roll``/``pitch``
    (rad, as :func:`attitude`), ``dz_m`` the body origin's move along its old z
    (the new origin is at ``R t`` in the old frame), and the
    plane ``(a, b, c)`` fitted through the footholds used (``feet_used``, leg names)."""

    roll: float
    pitch: float
    dz_m: float
    plane: tuple[float, float, float]
    feet_used: tuple[str, ...]


@dataclass
class StepRecord:
    """One leg's step: the phase start times (s, bus time), the descent's outcome and
    detector times, the foothold (body frame, m, before leveling), the lowest foot
    target commanded in the descent and the leveling command that followed."""

    leg: str
    t_lift_s: float
    t_swing_s: float = math.nan
    t_descend_s: float = math.nan
    t_level_s: float = math.nan
    t_end_s: float = math.nan
    outcome: Outcome = "no_ground"
    t_contact_s: float | None = None
    onset_s: float | None = None
    foothold_m: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    lowest_target_z_m: float = math.nan
    correction: Correction | None = None
    ik_clamped: int = 0

    def to_meta(self) -> dict[str, Any]:
        """The record as a JSON-ready dict."""
        c = self.correction
        return {
            "leg": self.leg,
            "t_lift_s": self.t_lift_s,
            "t_swing_s": self.t_swing_s,
            "t_descend_s": self.t_descend_s,
            "t_level_s": self.t_level_s,
            "t_end_s": self.t_end_s,
            "outcome": self.outcome,
            "t_contact_s": self.t_contact_s,
            "onset_s": self.onset_s,
            "foothold_m": list(self.foothold_m),
            "lowest_target_z_m": self.lowest_target_z_m,
            "correction": None
            if c is None
            else {
                "roll": c.roll,
                "pitch": c.pitch,
                "dz_m": c.dz_m,
                "plane": list(c.plane),
                "feet_used": list(c.feet_used),
            },
            "ik_clamped": self.ik_clamped,
        }


@dataclass
class _State:
    targets: Array
    goals: Array
    grounded: list[bool] = field(default_factory=lambda: [True] * 6)
    offset_m: float = 0.0


def neutral_stance(config: PentapodConfig | None = None, hexapod: Hexapod | None = None) -> Array:
    """(6, 3) neutral feet (body frame, m): each foot ``reach_m`` out from its coxa joint
    along the leg's mount direction, ``body_height_m`` below the body."""
    cfg = config or PentapodConfig()
    hx = hexapod or Hexapod()
    out = np.empty((len(hx.names), 3))
    for i, leg in enumerate(hx.legs):
        x, y, _ = leg.mount_xyz
        out[i] = (
            x + cfg.reach_m * math.cos(leg.mount_yaw),
            y + cfg.reach_m * math.sin(leg.mount_yaw),
            -cfg.body_height_m,
        )
    return out


class PentapodController:
    """Walks the adaptive pentapod gait through a :class:`ServoBus` (module docs).

    ``hexapod`` defaults to the PhantomX Mark II; ``detector`` builds the contact
    detector of a descent (default: from the config's threshold and persistence).
    :attr:`steps` collects a :class:`StepRecord` per step; :attr:`corrections` the
    leveling commands; :attr:`body_rotation` the body's attitude relative to the
    ground it stood up on, composed from those commands (3, 3).
    """

    def __init__(
        self,
        bus: ServoBus,
        config: PentapodConfig | None = None,
        *,
        hexapod: Hexapod | None = None,
        detector: Callable[[], ContactDetector] | None = None,
    ) -> None:
        if not isinstance(bus, ServoBus):
            raise ConfigError(
                f"bus: expected an object with read(), write() and wait(), got {type(bus).__name__}"
            )
        self.bus = bus
        self.config = config or PentapodConfig()
        if not isinstance(self.config, PentapodConfig):
            raise ConfigError(f"config: expected a PentapodConfig, got {type(config).__name__}")
        self.hexapod = hexapod or Hexapod()
        if len(self.hexapod.names) != 6 or set(self.hexapod.names) != set(PENTAPOD_ORDER):
            raise ConfigError(
                f"hexapod: the pentapod gait needs the legs {sorted(PENTAPOD_ORDER)},"
                f" got {list(self.hexapod.names)}"
            )
        cfg = self.config
        self._detector = detector or (
            lambda: ContactDetector(
                cfg.threshold_ticks,
                cfg.persistence,
                baseline_samples=cfg.baseline_samples,
                n_servos=2,
            )
        )
        self.neutral = neutral_stance(self.config, self.hexapod)
        self.steps: list[StepRecord] = []
        self.corrections: list[Correction] = []
        self.body_rotation: Array = np.eye(3)
        self._state: _State | None = None

    def standing_angles(self) -> Array:
        """(18,) joint angles of the neutral stance (rad)."""
        return self.hexapod.ik(self.neutral).reshape(18)

    # -- motion -----------------------------------------------------------------------

    def _ik(self, targets: Array, previous: Array) -> tuple[Array, int]:
        """Joint goals of the foot targets; a leg whose target is out of reach keeps its
        previous goals (counted)."""
        try:
            return self.hexapod.ik(targets), 0
        except HexfeatError:
            out = previous.copy()
            bad = 0
            for i in range(6):
                try:
                    out[i] = self.hexapod.leg_ik(i, targets[i])
                except HexfeatError:
                    bad += 1
            return out, bad

    def _send(self, targets: Array) -> int:
        st = self._require()
        goals, bad = self._ik(targets, st.goals)
        st.goals = goals
        st.targets = targets.copy()
        self.bus.write(goals.reshape(18).copy())
        self.bus.wait(self.config.frame_s)
        return bad

    def _move(self, targets: Array, seconds: float) -> int:
        st = self._require()
        start = st.targets.copy()
        n = max(1, math.ceil(seconds / self.config.frame_s - 1e-9))
        bad = 0
        for k in range(1, n + 1):
            u = k / n
            s = 0.5 - 0.5 * math.cos(math.pi * u)
            bad += self._send(start + (targets - start) * s)
        return bad

    def _require(self) -> _State:
        if self._state is None:
            raise HexfeatError("the controller has not stood up yet: call stand() first")
        return self._state

    def measured_feet(self) -> tuple[float, Array]:
        """Bus time and the (6, 3) feet positions (body frame, m) of the measured angles."""
        reading = self.bus.read()
        q = np.asarray(reading.positions_rad, dtype=np.float64)
        if q.shape != (18,):
            raise ShapeError(f"bus.read(): expected 18 positions, got shape {q.shape}")
        return float(reading.t_s), self.hexapod.fk(q.reshape(6, 3))

    def hold(self) -> None:
        """Adopt the measured stance as the commanded one, without moving (the start of
        a walk from wherever the robot stands)."""
        reading = self.bus.read()
        q = np.asarray(reading.positions_rad, dtype=np.float64)
        if q.shape != (18,):
            raise ShapeError(f"bus.read(): expected 18 positions, got shape {q.shape}")
        q = q.reshape(6, 3)
        self._state = _State(targets=self.hexapod.fk(q), goals=q.copy())

    def stand(self, seconds: float = 0.5) -> None:
        """:meth:`hold`, then move the feet to the neutral stance over ``seconds``."""
        self.hold()
        self._move(self.neutral.copy(), seconds)

    # -- the gait ---------------------------------------------------------------------

    def step_leg(self, leg: str) -> StepRecord:
        """Lift, swing, descend and level for one leg (module docs); returns its record."""
        st = self._require()
        cfg = self.config
        i = self.hexapod.leg_index(leg)
        name = self.hexapod.names[i]
        t_lift, feet = self.measured_feet()
        rec = StepRecord(name, t_lift_s=t_lift)
        # the measured stance plane (the stance legs' sag under load included): the mean
        # height of the grounded feet, in the body frame the leveling made level with them
        expected_z = float(np.mean(feet[[k for k in range(6) if st.grounded[k]] or [i], 2]))
        top = -cfg.body_height_m + cfg.lift_m
        t = st.targets.copy()
        t[i, 2] = top
        rec.ik_clamped += self._move(t, cfg.lift_s)
        rec.t_swing_s = float(self.bus.read().t_s)
        t = st.targets.copy()
        t[i, 0] = self.neutral[i, 0] + cfg.stride_m / 2.0 - st.offset_m
        t[i, 1] = self.neutral[i, 1]
        rec.ik_clamped += self._move(t, cfg.swing_s)
        rec.ik_clamped += self._move(t, cfg.settle_s)
        rec.t_descend_s = float(self.bus.read().t_s)
        self._descend(i, rec, expected_z)
        st.grounded[i] = rec.outcome != "no_ground"
        rec.t_level_s = float(self.bus.read().t_s)
        rec.correction = self.level()
        rec.t_end_s = float(self.bus.read().t_s)
        self.steps.append(rec)
        return rec

    def _descent_plan(self, z0: float, expected_z: float) -> list[tuple[float, bool]]:
        """The descent's foot heights (body z, m) frame by frame, each flagged True in
        the fast part: a cosine-eased move at ``approach_speed_m_s`` on average to
        ``approach_m`` above the expected ground, held there for ``approach_hold_s``
        (none of this if the foot is already below that height), then
        ``descent_speed_m_s`` down to the reach limit."""
        cfg = self.config
        bottom = -cfg.body_height_m - cfg.max_depth_m
        slow_from = max(bottom, expected_z + cfg.approach_m)
        plan: list[tuple[float, bool]] = []
        z = z0
        if z0 > slow_from + 1e-9:
            n = max(1, math.ceil((z0 - slow_from) / (cfg.approach_speed_m_s * cfg.frame_s)))
            for k in range(1, n + 1):
                s = 0.5 - 0.5 * math.cos(math.pi * k / n)
                plan.append((z0 + (slow_from - z0) * s, True))
            z = slow_from
            # the servo lags an accelerating goal by more than a frame; holding lets it
            # catch up, so the slow part starts from rest, where the one-frame lag holds
            hold = math.ceil(cfg.approach_hold_s / cfg.frame_s - 1e-9)
            plan.extend([(z, True)] * hold)
        dz = cfg.descent_speed_m_s * cfg.frame_s
        while z > bottom + 1e-12:
            z = max(bottom, z - dz)
            plan.append((z, False))
        return plan

    def _descend(self, i: int, rec: StepRecord, expected_z: float) -> None:
        st = self._require()
        cfg = self.config
        fast = ContactDetector(
            cfg.approach_threshold_ticks, cfg.persistence, baseline_samples=0, n_servos=2
        )
        det = self._detector()
        det.reset()
        t = st.targets.copy()
        lowest = float(t[i, 2])
        for z, is_fast in self._descent_plan(lowest, expected_z):
            t[i, 2] = z
            try:
                self.hexapod.leg_ik(i, t[i])
            except HexfeatError:  # the leg cannot reach lower: its reach limit
                break
            lowest = z
            before = st.goals[i, 1:3].copy()
            rec.ik_clamped += self._send(t)
            reading = self.bus.read()
            q = np.asarray(reading.positions_rad, dtype=np.float64).reshape(6, 3)
            # the servo tracks a moving goal about one frame late (its lag grows with the
            # joint speed, which changes along a straight descent): compare the reading
            # with the goal of the frame before, so the free leg's error stays flat
            goal = (before if cfg.lagged_goal else st.goals[i, 1:3]) * TICKS_PER_RAD
            actual = q[i, 1:3] * TICKS_PER_RAD
            # the fast part has its own, coarser detector (the lag of a fast, eased move
            # is larger); the fine one starts where the slow part starts
            out = (fast if is_fast else det).push(float(reading.t_s), goal, actual)
            if out.contact:
                foot = self.hexapod.leg_fk(i, q[i])
                rec.outcome = "contact"
                rec.t_contact_s = out.t_s
                rec.onset_s = out.onset_s
                rec.foothold_m = (float(foot[0]), float(foot[1]), float(foot[2]))
                hold = st.targets.copy()
                hold[i] = foot - np.array([0.0, 0.0, cfg.press_m])
                rec.ik_clamped += self._send(hold)
                break
        rec.lowest_target_z_m = lowest
        if rec.outcome != "contact":
            end = det.end_descent(float(self.bus.read().t_s))
            rec.t_contact_s = end.t_s
            foot = st.targets[i]
            rec.foothold_m = (float(foot[0]), float(foot[1]), float(foot[2]))

    def level(self) -> Correction:
        """Re-level the body over the measured footholds and move there over ``level_s``.

        Feet whose last descent found no ground are left out of the plane while at least
        three others remain; they keep their place relative to the ground (their targets
        go through the same transform). Returns the command (also in :attr:`corrections`).
        """
        st = self._require()
        cfg = self.config
        _, feet = self.measured_feet()
        use = [k for k in range(6) if st.grounded[k]]
        if len(use) < 3:
            use = list(range(6))
        lv = level_body(feet[use], cfg.body_height_m)
        rot, shift = lv.rotation, lv.translation
        new = st.targets @ rot - shift  # rows: R^T p - t
        new[use] = lv.feet
        self.body_rotation = self.body_rotation @ rot
        st.offset_m = self.body_offset()
        new[:, 0] -= st.offset_m
        roll, pitch = attitude(rot)
        a, b, c = (float(v) for v in lv.plane)
        corr = Correction(
            roll,
            pitch,
            float((rot @ shift)[2]),
            (a, b, c),
            tuple(self.hexapod.names[k] for k in use),
        )
        self.corrections.append(corr)
        self._move(new, cfg.level_s)
        return corr

    def body_offset(self) -> float:
        """The forward body offset (m) for the current :attr:`body_rotation`
        (:class:`PentapodConfig`'s offset settings)."""
        cfg = self.config
        d = cfg.body_offset_m
        if cfg.auto_offset:
            climb = -attitude(self.body_rotation)[1]
            d += cfg.body_height_m * math.tan(climb)
        return max(-cfg.max_offset_m, min(cfg.max_offset_m, d))

    def walk(
        self,
        steps: int,
        *,
        until: Callable[[], bool] | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> list[StepRecord]:
        """Take ``steps`` leg steps in :data:`PENTAPOD_ORDER` (continuing the order across
        calls); stop early when ``until()`` is true after a step."""
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ConfigError(f"steps: expected an integer >= 0, got {steps!r}")
        if self._state is None:
            self.stand()
        out = []
        for k in range(steps):
            leg = PENTAPOD_ORDER[len(self.steps) % 6]
            out.append(self.step_leg(leg))
            if progress is not None:
                progress(k + 1)
            if until is not None and until():
                break
        return out


class RegularPentapodController(PentapodController):
    """The regular gait of the comparison: the same pentapod leg order, phases, stride
    and forward body offset as :class:`PentapodController` on fixed trajectories.

    Each foot descends at ``approach_speed_m_s`` to the stance plane, ``body_height_m``
    below the body, whatever the ground does (outcome ``"fixed"``; no contact detection),
    and after each step the body is recentred over the *commanded* feet (no plane fit,
    no leveling: it never tilts relative to its feet). On flat ground it moves exactly
    as the adaptive gait does.
    """

    def _descend(self, i: int, rec: StepRecord, expected_z: float) -> None:
        st = self._require()
        cfg = self.config
        t = st.targets.copy()
        t[i, 2] = -cfg.body_height_m
        drop = float(st.targets[i, 2]) + cfg.body_height_m
        rec.ik_clamped += self._move(t, max(cfg.frame_s, abs(drop) / cfg.approach_speed_m_s))
        rec.outcome = "fixed"
        rec.lowest_target_z_m = -cfg.body_height_m
        rec.foothold_m = (float(t[i, 0]), float(t[i, 1]), float(t[i, 2]))

    def level(self) -> Correction:
        """Recentre the body over the commanded feet, plus the forward offset, over
        ``level_s``; the stance plane stays where it is. Returns the (zero-tilt) command."""
        st = self._require()
        cfg = self.config
        new = st.targets.copy()
        centre = new[:, :2].mean(axis=0)
        new[:, :2] -= centre
        st.offset_m = self.body_offset()
        new[:, 0] -= st.offset_m
        new[:, 2] = -cfg.body_height_m
        corr = Correction(0.0, 0.0, 0.0, (0.0, 0.0, -cfg.body_height_m), self.hexapod.names)
        self.corrections.append(corr)
        self._move(new, cfg.level_s)
        return corr
