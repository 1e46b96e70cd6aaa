"""Mrva 2015's rough courses in MuJoCo, the simulator as a :class:`~hexfeat.robot.mrva.ServoBus`,
and one walk of either gait over a course.

Courses (x forward from the robot's start, metres; all of hard, wood-like ground:
friction 0.8, stiff contact) are boxes on a flat floor at z = 0, the obstacle starting
at ``obstacle_x_m``:

- ``slope10``, ``slope20``: an inclined plane of 10° / 20° rising along x for 0.9 m
  of its surface, then a level top;
- ``stairs``: steps 4 cm high and 12 cm deep, eight of them;
- ``blocks``: a field of 10 × 10 cm blocks, 1.0 m long and 1.0 m wide, heights in
  3–15 cm drawn by the paper's rule that "the tallest blocks cannot be just next to the
  lowest ones": each block's height is uniform over the heights within
  :data:`BLOCK_STEP_M` (4 cm, what the legs reach above and below the stance plane) of
  its already drawn side neighbours (the block before it in x, the one beside it in y;
  the floor before the first row), so no two blocks sharing a side differ by more
  (``seed``);
- ``blocks_beyond`` (beyond the paper): the same field with every height drawn
  independently from 3–15 cm, so side neighbours differ by up to 12 cm;
- ``flat``: the floor alone (the smoke test's course).

The obstacle starts 0.25 m ahead of the body centre (just ahead of the front feet);
a walk *crosses* a course when the body centre gets ``across_m`` (0.25 m) past the
obstacle's start: the rear feet (about 0.19 m behind the centre) then stand on it too,
and the whole robot has climbed onto the slope, the stairs or the blocks.

:class:`SimBus` is the robot's servo bus: 18 AX-12A servos emulated as in
:mod:`hexfeat.sim.servo` (goals quantised to ticks, present positions read back as
ticks with the potentiometer's noise; all 18 read together at the control frame, 50 Hz),
and it logs at each frame the body's position and attitude and each leg's true
contact force (foot sphere and tibia capsule with the course), MuJoCo's ground truth
for the contact detector.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from hexfeat.errors import ConfigError
from hexfeat.robot.kinematics import Hexapod
from hexfeat.robot.mrva import (
    BusReading,
    PentapodConfig,
    PentapodController,
    RegularPentapodController,
    StepRecord,
    neutral_stance,
)
from hexfeat.sim import servo
from hexfeat.sim.gait import TripodGait
from hexfeat.sim.robot import JOINTS, LEGS, build_mjcf, servo_direction

__all__ = [
    "COURSES",
    "EXTRA_COURSES",
    "GAITS",
    "Box",
    "Course",
    "RoughRun",
    "SimBus",
    "StartPose",
    "block_heights",
    "contact_rates",
    "draw_start",
    "make_course",
    "score_descents",
    "slip_per_step",
    "slip_summary",
    "walk_course",
]

Array = npt.NDArray[np.float64]

#: The paper's courses (``flat`` is the smoke test's).
COURSES: tuple[str, ...] = ("slope10", "slope20", "stairs", "blocks")
#: Courses beyond the paper's.
EXTRA_COURSES: tuple[str, ...] = ("blocks_beyond",)
#: The gaits: the adaptive pentapod, the regular pentapod (same leg order, fixed
#: trajectories) and the open-loop tripod.
GAITS: tuple[str, ...] = ("adaptive", "regular", "tripod")
#: Largest height difference of side neighbours in the paper-rule block field (m).
BLOCK_STEP_M = 0.04
OBSTACLE_X_M = 0.25
ACROSS_M = 0.25
FRICTION = 0.8
SOLREF = (0.005, 1.0)
SOLIMP = (0.95, 0.99, 0.001)
_FLOOR_HALF = (3.0, 1.0, 0.05)


@dataclass(frozen=True)
class Box:
    """A box geom: ``center`` (m), ``half`` sizes (m), turned by ``pitch_rad`` about y
    (positive turns +x towards -z, so a ramp rising along x has a negative pitch)."""

    name: str
    center: tuple[float, float, float]
    half: tuple[float, float, float]
    pitch_rad: float = 0.0

    def xml(self) -> str:
        """The box as an MJCF ``<geom>`` of the terrain class."""
        q = (math.cos(self.pitch_rad / 2), 0.0, math.sin(self.pitch_rad / 2), 0.0)
        f = " ".join
        return (
            f'<geom name="{self.name}" class="terrain" type="box" '
            f'pos="{f(f"{v:.6g}" for v in self.center)}" '
            f'size="{f(f"{v:.6g}" for v in self.half)}" quat="{f(f"{v:.9g}" for v in q)}" '
            f'friction="{FRICTION} 0.005 0.0001" solref="{SOLREF[0]} {SOLREF[1]}" '
            f'solimp="{SOLIMP[0]} {SOLIMP[1]} {SOLIMP[2]}"/>'
        )

    def top_at(self, x: float, y: float) -> float | None:
        """Height of the box's top face above (x, y), or None when (x, y) is not under it."""
        cx, cy, cz = self.center
        hx, hy, hz = self.half
        c, s = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        # top face: center + R (u, v, hz), R about y: x = cx + c u + s hz, z = cz - s u + c hz
        u = (x - cx - s * hz) / c
        if abs(u) > hx or abs(y - cy) > hy:
            return None
        return cz - s * u + c * hz


@dataclass(frozen=True)
class Course:
    """A course: its boxes, where the obstacle starts, where a walk has crossed it."""

    name: str
    boxes: tuple[Box, ...]
    obstacle_x_m: float = OBSTACLE_X_M
    across_m: float = ACROSS_M
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def goal_x_m(self) -> float:
        """Body x at which the course is crossed."""
        return self.obstacle_x_m + self.across_m

    def height_at(self, x: float, y: float) -> float:
        """Ground height (m) at (x, y): the highest top face above it."""
        tops = [h for b in self.boxes if (h := b.top_at(x, y)) is not None]
        return max(tops) if tops else -math.inf

    def to_meta(self) -> dict[str, Any]:
        """The course as a JSON-ready dict."""
        return {
            "name": self.name,
            "obstacle_x_m": self.obstacle_x_m,
            "goal_x_m": self.goal_x_m,
            "params": dict(self.params),
        }


def _floor() -> Box:
    return Box("floor", (_FLOOR_HALF[0] - 1.0, 0.0, -_FLOOR_HALF[2]), _FLOOR_HALF)


def _slope(angle_deg: float) -> Course:
    a = math.radians(angle_deg)
    run, half_t = 0.9, 0.025
    x0 = OBSTACLE_X_M
    top_c = (x0 + 0.5 * run * math.cos(a), 0.5 * run * math.sin(a))
    # the box centre sits half a thickness below the top face's centre, along the normal
    center = (top_c[0] + half_t * math.sin(a), 0.0, top_c[1] - half_t * math.cos(a))
    ramp = Box("ramp", center, (run / 2, 1.0, half_t), -a)
    z_top = run * math.sin(a)
    x_top = x0 + run * math.cos(a)
    plateau = Box("top", (x_top + 1.0, 0.0, z_top / 2 - 0.025), (1.0, 1.0, z_top / 2 + 0.025))
    return Course(f"slope{angle_deg:g}", (_floor(), ramp, plateau), params={"angle_deg": angle_deg})


def _stairs(rise_m: float = 0.04, tread_m: float = 0.12, n: int = 8) -> Course:
    end = OBSTACLE_X_M + n * tread_m + 1.0
    boxes = [_floor()]
    for k in range(1, n + 1):
        x = OBSTACLE_X_M + (k - 1) * tread_m
        top = k * rise_m
        boxes.append(Box(f"step{k}", ((x + end) / 2, 0.0, top / 2), ((end - x) / 2, 1.0, top / 2)))
    return Course("stairs", tuple(boxes), params={"rise_m": rise_m, "tread_m": tread_m, "steps": n})


def block_heights(
    seed: int, *, rule: bool = True, lo: float = 0.03, hi: float = 0.15, n: int = 10
) -> Array:
    """(n, n) block heights (m), index [i, j] = [x row, y column]: by the paper's rule
    (module docs; side neighbours and the floor before row 0 within :data:`BLOCK_STEP_M`)
    or, with ``rule=False``, each uniform in ``[lo, hi]``."""
    rng = np.random.default_rng([seed, 0xB10C])
    if not rule:
        return rng.uniform(lo, hi, (n, n))
    h = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            a, b = lo, hi
            before = h[i - 1, j] if i > 0 else 0.0  # the floor before the first row
            a, b = max(a, before - BLOCK_STEP_M), min(b, before + BLOCK_STEP_M)
            if j > 0:
                a, b = max(a, h[i, j - 1] - BLOCK_STEP_M), min(b, h[i, j - 1] + BLOCK_STEP_M)
            # never empty: both neighbours are within the step of the block diagonal to
            # this one (or of the floor), so within two steps of each other
            h[i, j] = rng.uniform(a, b)
    return h


def _blocks(seed: int, *, rule: bool, size: float = 0.10) -> Course:
    heights = block_heights(seed, rule=rule)
    nx, ny = heights.shape
    boxes = [_floor()]
    for i in range(nx):
        for j in range(ny):
            h = float(heights[i, j])
            cx = OBSTACLE_X_M + (i + 0.5) * size
            cy = (j + 0.5 - ny / 2) * size
            boxes.append(Box(f"block{i}_{j}", (cx, cy, h / 2), (size / 2, size / 2, h / 2)))
    return Course(
        "blocks" if rule else "blocks_beyond",
        tuple(boxes),
        params={
            "seed": seed,
            "size_m": size,
            "height_range_m": [0.03, 0.15],
            "grid": [nx, ny],
            "neighbour_step_max_m": BLOCK_STEP_M if rule else None,
        },
    )


def make_course(name: str, seed: int = 0) -> Course:
    """The course ``name`` (``flat`` or one of :data:`COURSES`); ``seed`` draws the blocks."""
    if name == "flat":
        return Course("flat", (_floor(),))
    if name in ("slope10", "slope20"):
        return _slope(float(name[5:]))
    if name == "stairs":
        return _stairs()
    if name in ("blocks", "blocks_beyond"):
        return _blocks(seed, rule=name == "blocks")
    raise ConfigError(
        f"course: unknown course {name!r}; the courses are flat, "
        f"{', '.join(COURSES + EXTRA_COURSES)}"
    )


@dataclass(frozen=True)
class StartPose:
    """A random start: body offset (m), heading (rad), tripod gait phase (0..1)."""

    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0
    gait_phase: float = 0.0

    def to_meta(self) -> dict[str, float]:
        """The pose as a JSON-ready dict."""
        return {"x_m": self.x_m, "y_m": self.y_m, "yaw_rad": self.yaw_rad, "phase": self.gait_phase}


def draw_start(seed: int, index: int) -> StartPose:
    """Start ``index`` of ``seed``: x ±3 cm, y ±5 cm, heading ±5°, any tripod phase."""
    rng = np.random.default_rng([seed, index, 0x57A7])
    return StartPose(
        float(rng.uniform(-0.03, 0.03)),
        float(rng.uniform(-0.05, 0.05)),
        float(rng.uniform(-math.radians(5), math.radians(5))),
        float(rng.uniform(0.0, 1.0)),
    )


class SimBus:
    """The MuJoCo robot on a course as a :class:`~hexfeat.robot.mrva.ServoBus` (module docs).

    The log (:meth:`log_arrays`) has, per frame: ``t_s``, ``body_xyz_m`` (k, 3),
    ``roll``/``pitch``/``yaw`` (rad, Z-Y-X; positive pitch = nose down),
    ``leg_force_n`` (k, 6) each leg's normal contact force with the course (foot and
    tibia, legs in FL, FR, ML, MR, RL, RR order), ``belly_force_n`` (k,) the body's
    and ``foot_xyz_m`` (k, 6, 3) the foot spheres' centres (world frame, same leg order),
    from which :func:`slip_per_step` measures how far standing feet slide.
    """

    def __init__(
        self,
        course: Course,
        start: StartPose,
        initial_angles: Array,
        *,
        seed: int = 0,
        body_z_m: float = 0.12,
        timestep_s: float = 0.002,
        frame_s: float = 0.02,
    ) -> None:
        xml = build_mjcf(
            [],
            free=False,
            body_height_m=body_z_m,
            timestep_s=timestep_s,
            course_geoms=[b.xml() for b in course.boxes],
        )
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.course = course
        self._rng = np.random.default_rng([seed, 0x5E2])
        self._dir = servo_direction()
        self._dt = timestep_s
        self._frame_steps = max(1, round(frame_s / timestep_s))
        m = self.model
        self._qadr = np.array(
            [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in JOINTS]
        )
        tibia = [
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg.name}_tibia") for leg in LEGS
        ]
        self._geom_leg = np.full(m.ngeom, -1, dtype=np.int64)
        for k, b in enumerate(tibia):
            self._geom_leg[m.geom_bodyid == b] = k
        self._belly = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "body")
        self._feet = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg.name}_foot") for leg in LEGS]
        )
        q0 = np.asarray(initial_angles, dtype=np.float64).reshape(18)
        d = self.data
        d.qpos[0:3] = (start.x_m, start.y_m, body_z_m)
        d.qpos[3:7] = (math.cos(start.yaw_rad / 2), 0.0, 0.0, math.sin(start.yaw_rad / 2))
        d.qpos[self._qadr] = q0
        self.goals = q0.copy()
        d.ctrl[:] = q0
        mujoco.mj_forward(m, d)
        self._log: list[tuple[float, ...]] = []
        self._forces: list[Array] = []
        self._foot_xyz: list[Array] = []
        self._wrench = np.zeros(6)

    @property
    def t_s(self) -> float:
        """Simulation time (s)."""
        return float(self.data.time)

    def unstable(self) -> bool:
        """Whether MuJoCo has flagged bad positions, velocities or accelerations (it
        then resets the state)."""
        w = self.data.warning
        bad = (
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADQACC,
        )
        return any(int(w[k].number) > 0 for k in bad)

    @property
    def body_x_m(self) -> float:
        """The body centre's x (m)."""
        return float(self.data.qpos[0])

    def read(self) -> BusReading:
        """All 18 present positions as the servos report them (ticks with pot noise)."""
        q = self.data.qpos[self._qadr]
        noise = self._rng.normal(0.0, servo.POT_NOISE_TICKS, 18)
        ticks = [
            servo.read_ticks(float(q[k]), float(self._dir[k]), float(noise[k])) for k in range(18)
        ]
        return BusReading(self.t_s, servo.ticks_to_angle(np.array(ticks), self._dir))

    def write(self, goals_rad: Array) -> None:
        """Goal positions (rad), quantised to ticks as the servos receive them."""
        ticks = servo.angle_to_ticks(np.asarray(goals_rad, dtype=np.float64), self._dir)
        self.goals = servo.ticks_to_angle(ticks, self._dir)
        self.data.ctrl[:] = self.goals

    def wait(self, seconds: float) -> None:
        """Step the physics for ``seconds``, logging each frame."""
        n = max(1, round(seconds / self._dt))
        while n > 0:
            k = min(n, self._frame_steps)
            mujoco.mj_step(self.model, self.data, nstep=k)
            n -= k
            self._record()

    def _record(self) -> None:
        d = self.data
        w, x, y, z = (float(v) for v in d.qpos[3:7])
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        forces = np.zeros(7)
        for i in range(int(d.ncon)):
            con = d.contact[i]
            for g in (int(con.geom1), int(con.geom2)):
                leg = int(self._geom_leg[g])
                if leg >= 0 or g == self._belly:
                    mujoco.mj_contactForce(self.model, d, i, self._wrench)
                    forces[leg if leg >= 0 else 6] += abs(float(self._wrench[0]))
        p = d.qpos
        self._log.append((self.t_s, float(p[0]), float(p[1]), float(p[2]), roll, pitch, yaw))
        self._forces.append(forces)
        self._foot_xyz.append(d.geom_xpos[self._feet].copy())

    def log_arrays(self) -> dict[str, Array]:
        """The per-frame log (class docs)."""
        a = np.array(self._log, dtype=np.float64).reshape(-1, 7)
        f = np.array(self._forces, dtype=np.float64).reshape(-1, 7)
        return {
            "t_s": a[:, 0],
            "body_xyz_m": a[:, 1:4],
            "roll": a[:, 4],
            "pitch": a[:, 5],
            "yaw": a[:, 6],
            "leg_force_n": f[:, :6],
            "belly_force_n": f[:, 6],
            "foot_xyz_m": np.array(self._foot_xyz, dtype=np.float64).reshape(-1, 6, 3),
        }


@dataclass
class RoughRun:
    """One walk: which course, gait and start; ``crossed``, ``progress_m`` (body x
    gained), ``time_s`` (to the crossing, else the whole walk), ``steps`` (leg steps
    of the adaptive gait; tripod steps, i.e. half cycles, of the regular one), the
    bus log and, for the pentapod gaits, the step records; ``unstable``: MuJoCo flagged
    the simulation unstable (bad positions, velocities or accelerations) and the walk
    was stopped there, its
    progress taken at the last frame before; ``fell``: the body centre dropped below
    the floor's top (the robot left the 2-m-wide course), the walk stopped the same way."""

    course: str
    gait: str
    start: int
    pose: StartPose
    crossed: bool
    progress_m: float
    time_s: float
    steps: int
    log: dict[str, Array]
    records: list[StepRecord] = field(default_factory=list)
    unstable: bool = False
    fell: bool = False

    def summary(self) -> dict[str, Any]:
        """The walk's figures as a JSON-ready dict (no per-frame log)."""
        roll, pitch = np.degrees(self.log["roll"]), np.degrees(self.log["pitch"])
        return {
            "course": self.course,
            "gait": self.gait,
            "start": self.start,
            "pose": self.pose.to_meta(),
            "crossed": self.crossed,
            "unstable": self.unstable,
            "fell": self.fell,
            "progress_m": self.progress_m,
            "time_s": self.time_s,
            "steps": self.steps,
            "max_abs_roll_deg": float(np.abs(roll).max()) if roll.size else 0.0,
            "max_abs_pitch_deg": float(np.abs(pitch).max()) if pitch.size else 0.0,
            "belly_contact_share": float(np.mean(self.log["belly_force_n"] > 0.5))
            if roll.size
            else 0.0,
            **slip_summary(slip_per_step(self)),
        }


SETTLE_S = 0.5


def walk_course(
    course: Course,
    gait: str,
    start: StartPose,
    *,
    seconds: float,
    seed: int = 0,
    config: PentapodConfig | None = None,
    progress: Callable[[float], None] | None = None,
) -> RoughRun:
    """Walk ``gait`` (one of :data:`GAITS`) over ``course`` from ``start`` for at most
    ``seconds`` after a 0.5-s settle, stopping once across (then 0.5 s more).

    The tripod gait is :class:`hexfeat.sim.gait.TripodGait` open loop, as the terrain
    demo walks it (ramped in over one cycle, no steering); the adaptive gait is
    :class:`hexfeat.robot.mrva.PentapodController` with ``config``, the regular one
    :class:`hexfeat.robot.mrva.RegularPentapodController` with the same ``config``.
    """
    if gait not in GAITS:
        raise ConfigError(f"gait: expected one of {', '.join(GAITS)}, got {gait!r}")
    cfg = config or PentapodConfig()
    frame = cfg.frame_s
    if gait != "tripod":
        q0 = Hexapod().ik(neutral_stance(cfg)).reshape(18)
        body_z = cfg.body_height_m + 0.006
    else:
        tri = TripodGait()
        q0 = tri.joint_goals(0.0, amplitude=0.0)
        body_z = tri.body_height_m + 0.009 + 0.006
    bus = SimBus(course, start, q0, seed=seed, body_z_m=body_z, frame_s=frame)
    bus.write(q0)
    bus.wait(SETTLE_S)
    x0 = bus.body_x_m
    t0 = bus.t_s
    end_t = t0 + seconds
    crossed_at: float | None = None
    last_x = x0
    unstable = fell = False

    def across() -> bool:
        nonlocal crossed_at, last_x, unstable, fell
        if bus.unstable():
            unstable = True
            return True
        if float(bus.data.qpos[2]) < 0.0:
            fell = True
            return True
        last_x = bus.body_x_m
        if crossed_at is None and bus.body_x_m >= course.goal_x_m:
            crossed_at = bus.t_s
        done = crossed_at is not None and bus.t_s >= crossed_at + 0.5
        if progress is not None:
            progress(min(1.0, (bus.t_s - t0) / seconds))
        return done or bus.t_s >= end_t

    records: list[StepRecord] = []
    if gait != "tripod":
        cls = PentapodController if gait == "adaptive" else RegularPentapodController
        ctrl = cls(bus, cfg)
        ctrl.stand(0.2)
        records = ctrl.walk(1_000_000, until=across)
        steps = len(records)
    else:
        phase0 = start.gait_phase * tri.period_s
        while not across():
            g = bus.t_s - t0
            amp = min(1.0, g / tri.period_s)
            bus.write(tri.joint_goals(phase0 + g, amplitude=amp))
            bus.wait(frame)
        steps = int((bus.t_s - t0) // (tri.period_s / 2))
    if progress is not None:
        progress(1.0)
    return RoughRun(
        course=course.name,
        gait=gait,
        start=-1,
        pose=start,
        crossed=crossed_at is not None,
        progress_m=last_x - x0,
        time_s=(crossed_at if crossed_at is not None else bus.t_s) - t0,
        steps=steps,
        log=bus.log_arrays(),
        records=records,
        unstable=unstable,
        fell=fell,
    )


#: A leg is truly on the ground when its contact force exceeds this (N).
TRUE_CONTACT_N = 1.0


def slip_per_step(run: RoughRun, force_n: float = TRUE_CONTACT_N) -> list[dict[str, Any]]:
    """How far the standing feet slid during each leg step of a pentapod walk.

    Per step (from its lift to its end), for each other leg whose foot is truly on the
    ground (contact force above ``force_n``) at the first and the last frame of the
    step: its foot's world displacement (m). ``slip_x_m`` is their mean along x (the
    course's forward direction; negative = backwards, downhill on the slopes),
    ``slip_m`` the mean horizontal distance, ``feet`` how many feet were measured.
    """
    t = run.log["t_s"]
    feet = run.log["foot_xyz_m"]
    force = run.log["leg_force_n"]
    names = [leg.name for leg in LEGS]
    out = []
    for rec in run.records:
        a = int(np.searchsorted(t, rec.t_lift_s))
        b = int(np.searchsorted(t, rec.t_end_s)) - 1
        if not 0 <= a < b < t.size:
            continue
        stepping = names.index(rec.leg)
        legs = [
            k for k in range(6) if k != stepping and force[a, k] > force_n and force[b, k] > force_n
        ]
        d = feet[b, legs, :2] - feet[a, legs, :2]
        out.append(
            {
                "leg": rec.leg,
                "t_lift_s": rec.t_lift_s,
                "feet": len(legs),
                "slip_x_m": float(d[:, 0].mean()) if legs else math.nan,
                "slip_m": float(np.linalg.norm(d, axis=1).mean()) if legs else math.nan,
            }
        )
    return out


def slip_summary(slips: list[dict[str, Any]]) -> dict[str, Any]:
    """Median and mean per-step slip (mm) of :func:`slip_per_step` (None without steps)."""
    x = np.array([s["slip_x_m"] for s in slips if s["feet"]], dtype=np.float64)
    m = np.array([s["slip_m"] for s in slips if s["feet"]], dtype=np.float64)
    if not x.size:
        return {"slip_x_mm_mean": None, "slip_mm_median": None, "slip_mm_p90": None}
    return {
        "slip_x_mm_mean": float(1000 * x.mean()),
        "slip_mm_median": float(1000 * np.median(m)),
        "slip_mm_p90": float(1000 * np.quantile(m, 0.9)),
    }


def score_descents(run: RoughRun, force_n: float = TRUE_CONTACT_N) -> list[dict[str, Any]]:
    """Each descent of an adaptive walk against MuJoCo's contacts.

    Per descent (from its start to the start of the leveling that followed): ``truth_s``
    the first frame with the leg's contact force above ``force_n``, else None;
    ``verdict`` is ``"hit"`` (detector fired at or after the true contact; ``error_s``
    = detection time - true time), ``"false"`` (fired before any true contact),
    ``"missed"`` (true contact, but the descent ended at the reach limit), or
    ``"no_ground"`` (neither).
    """
    t = run.log["t_s"]
    out = []
    for rec in run.records:
        leg = [leg.name for leg in LEGS].index(rec.leg)
        span = (t >= rec.t_descend_s) & (t <= rec.t_level_s)
        on = np.nonzero(span & (run.log["leg_force_n"][:, leg] > force_n))[0]
        truth = float(t[on[0]]) if on.size else None
        det = rec.t_contact_s if rec.outcome == "contact" else None
        if det is not None:
            verdict = "hit" if truth is not None and truth <= det + 1e-9 else "false"
        else:
            verdict = "missed" if truth is not None else "no_ground"
        out.append(
            {
                "leg": rec.leg,
                "t_descend_s": rec.t_descend_s,
                "truth_s": truth,
                "detected_s": det,
                "verdict": verdict,
                "error_s": (det - truth) if det is not None and truth is not None else None,
            }
        )
    return out


def contact_rates(scored: list[dict[str, Any]]) -> dict[str, Any]:
    """False-contact rate (false / detections), missed-contact rate (missed / descents
    that truly met the ground), and the timing error (s) of the hits (median, p90)."""
    n = len(scored)
    det = sum(1 for s in scored if s["verdict"] in ("hit", "false"))
    true = sum(1 for s in scored if s["verdict"] in ("hit", "missed"))
    false = sum(1 for s in scored if s["verdict"] == "false")
    missed = sum(1 for s in scored if s["verdict"] == "missed")
    err = np.array([s["error_s"] for s in scored if s["verdict"] == "hit"], dtype=np.float64)
    return {
        "descents": n,
        "detections": det,
        "true_contacts": true,
        "false": false,
        "missed": missed,
        "false_rate": false / det if det else 0.0,
        "missed_rate": missed / true if true else 0.0,
        "timing_median_s": float(np.median(err)) if err.size else None,
        "timing_p90_s": float(np.quantile(err, 0.9)) if err.size else None,
    }
