"""A MuJoCo quadruped like Hoffmann et al.'s Puppy, running many gaits on four grounds.

The robot (figures chosen to match Puppy's size, coordinates x forward, y left, z up):

- a 20 x 10 x 3 cm body of 0.80 kg with an onboard accelerometer and gyroscope;
- four legs, hips at x = +-7.5 cm, y = +-5 cm; each leg about 6 cm long, as the
  paper's ("1 cm high ridges vs. 6 cm leg"): a 3 cm thigh driven by a hip servo about
  the y axis and a 3 cm shank on a **passive compliant knee**: a hinge with
  a spring across it (``stiffness`` :data:`KNEE_STIFFNESS_NM_RAD`, rest angle
  ``springref`` +-0.35 rad: front knees bent backwards, hind knees forwards, as a
  dog's elbows and hocks) and an angle sensor; a spherical foot with a pressure sensor
  (a MuJoCo ``touch`` sensor: the normal force on the foot, N);
- the hip servos are the hexapod's position-servo model (:mod:`hexfeat.sim.servo`:
  its gains, torque limit, rotor inertia and gear friction, goals quantised to ticks
  and read back through :func:`~hexfeat.sim.servo.read_ticks`).

Control: every hip follows ``offset + amplitude * sin(2 pi f t + 2 pi lag)`` with
``f`` = 1 Hz, one (amplitude, offset, lag) per motor; :data:`GAITS` holds the
repertoire's parameter sets (legs in the order FL, FR, HL, HR, a positive hip angle
swings the foot backwards). The ``random`` control gives each hip its own
low-passed random command (white noise through a second-order 1 Hz low-pass, scaled
to about the gaits' amplitude). A run changes the gait at random every 2 s (the next
gait always differs from the current one), the epochs of Hoffmann et al. 2014; the
period cutting of :func:`hexfeat.features.channels.cut_periods` then keeps only the second 1-s
period of each epoch.

Every sensor is sampled at 50 Hz (every 10th 2-ms physics step) with a little noise:
hip encoders through the servo's 0.29-degree ticks, knee encoders 12-bit (0.088
degree) with 0.002 rad of noise, pressure 0.05 N, accelerometer 0.05 m/s^2, gyroscope
0.01 rad/s. The noise, the start pose and the random commands come from the run's
seed; the ground's label never enters the simulation (:func:`simulate_puppy` takes
only :class:`GroundParams`' physical fields), so a ground reaches the data only
through the physics.

Grounds (:data:`GROUNDS`): plastic foil (friction 0.39), cardboard (0.64 / 1.10),
Styrofoam (0.74 / 1.06) and rubber (0.76 / 0.91). The paper's two values per ground
are those of the foot skin's two directions (its footnote), so they are modelled as
**direction-dependent friction fixed per ground**, not as a range: every foot–ground
contact is a MuJoCo contact ``<pair>`` with the anisotropic friction
``(low, high)``; on the floor MuJoCo's contact frame puts the first tangent along the
world y axis (along the ridges: the low value) and the second along x (across them:
the high value), checked in tests/sim/test_puppy.py. (The skin's directions turn with the
foot on the real robot; here they are fixed in the world, the robot's heading drawn
per run.) Cardboard and rubber are **ridged**: ridges 1 cm high and 1 cm wide
(capsules of 5 mm radius lying on the floor, the first at a phase drawn per run)
against the 6-cm leg, 3 cm apart on corrugated cardboard and 6 cm apart on the rubber
mat; foil and Styrofoam are flat. Styrofoam and rubber give under the feet (a soft
contact, MuJoCo ``solref`` time constant 20 ms), foil and cardboard hardly (5 ms).
Ridge spacing and softness are this simulation's assumptions (the paper gives no
figures for them). What differs between runs of a ground: the ridges' phase, the
start heading, the gait schedule, the random commands and the sensor noise.
The floor is 10 x 10 m (ridges over the central 5 x 10 m). By default it is **open**: no
walls; a run is short enough (:data:`RUN_SECONDS`) that the robot, starting at the centre
with a random heading, cannot leave it (its fastest gaits cover a few cm/s). With
``arena_m=(2.0, 1.0)`` (the real setup's walled 2 x 1 m arena, :data:`SETUPS`) four walls
enclose the robot, and at every epoch's start a robot whose heading points at a wall
closer than :data:`WALL_TRIGGER_M` (from the body's centre, along the heading) trots back
for that epoch instead of its scheduled gait, as the paper's real robot did near the
walls; the gaits actually run are the run's ``schedule``.

Two setups (:data:`SETUPS`, Hoffmann et al.'s two): ``real`` (the real Puppy's sensors,
knee, pressure and accelerometer; the nine gaits and random commands; the walled arena
with trot-back; Table 2) and ``sim`` (the simulated Puppy: all five modalities, the
nine gaits only, the open floor; Table 3). The paper's *simulated* grounds and their
friction values are not in this repository, so both setups use the grounds above (the
real grounds' friction values); see docs/study.md.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError
from hexfeat.features.channels import MultiChannelRecording, Sensor, read_sensor_csv
from hexfeat.sim import servo

__all__ = [
    "FREQUENCY_HZ",
    "GAITS",
    "GAIT_NAMES",
    "GROUNDS",
    "LEGS",
    "MODALITIES",
    "RUN_SECONDS",
    "SETUPS",
    "WALL_TRIGGER_M",
    "GaitParams",
    "GroundParams",
    "PuppyRun",
    "PuppySetup",
    "distance_to_wall",
    "draw_ground",
    "draw_schedule",
    "hip_targets",
    "puppy_mjcf",
    "read_puppy_dataset",
    "simulate_puppy",
    "simulate_puppy_dataset",
    "simulate_puppy_run",
    "write_puppy_run",
]

Array = npt.NDArray[np.float64]

LEGS: tuple[str, ...] = ("FL", "FR", "HL", "HR")
FREQUENCY_HZ = 1.0
SAMPLE_RATE_HZ = 50.0
TIMESTEP_S = 0.002
EPOCH_S = 2.0
RUN_SECONDS = 40.0
WARMUP_S = 1.0

BODY_SIZE_M = (0.20, 0.10, 0.03)
BODY_MASS_KG = 0.80
HIP_X_M = 0.075
HIP_Y_M = 0.05
THIGH_M = 0.03
SHANK_M = 0.03
FOOT_RADIUS_M = 0.008
THIGH_MASS_KG = 0.04
SHANK_MASS_KG = 0.02
KNEE_STIFFNESS_NM_RAD = 0.6
KNEE_DAMPING_NMS_RAD = 0.005
KNEE_REST_RAD = 0.35
RIDGE_HEIGHT_M = 0.01
RIDGE_WIDTH_M = 0.01
FLOOR_HALF_M = 5.0
#: Ridges cover |x| <= this (m): the fastest gaits cover a few cm/s, a run 40 s.
RIDGE_HALF_M = 2.5

#: Walls of the arena: height and thickness (m).
WALL_HEIGHT_M = 0.10
WALL_THICK_M = 0.02
#: A robot heading at a wall closer than this (body centre to wall, along the heading,
#: m) at an epoch's start trots back for that epoch (its 20-cm body leaves 10 cm).
WALL_TRIGGER_M = 0.25

KNEE_NOISE_RAD = 0.002
KNEE_LSB_RAD = 2.0 * math.pi / 4096
PRESSURE_NOISE_N = 0.05
ACC_NOISE = 0.05
GYRO_NOISE = 0.01

#: The five modalities: sensor name -> channels (a channel's full name is
#: ``SENSOR.CHANNEL``, e.g. ``knee.FL``).
MODALITIES: dict[str, tuple[str, ...]] = {
    "hip": LEGS,
    "knee": LEGS,
    "pressure": LEGS,
    "acc": ("x", "y", "z"),
    "gyro": ("x", "y", "z"),
}


@dataclass(frozen=True)
class GaitParams:
    """Hip sine targets per motor (legs FL, FR, HL, HR): amplitude and offset (rad)
    and phase lag (fraction of the 1-s cycle)."""

    amplitude: tuple[float, float, float, float]
    offset: tuple[float, float, float, float]
    lag: tuple[float, float, float, float]


def _g(amp: Sequence[float], off: Sequence[float], lag: Sequence[float]) -> GaitParams:
    a, o, p = (tuple(float(v) for v in s) for s in (amp, off, lag))
    return GaitParams(a, o, p)  # type: ignore[arg-type]


#: The gait repertoire (plus the ``random`` control, which has no parameters).
#: Legs FL, FR, HL, HR. The bounds move the front pair and the hind pair each in
#: phase, the hind pair a quarter cycle behind; bound left/right swing the right/left
#: hips wider, which curves the bound to the left/right; the turns do the same more
#: strongly with the hind pair closer in phase. Walk and crawl are four-beat lateral
#: sequences (FL, HL, FR, HR a quarter cycle apart; the crawl with shorter strokes),
#: trot back the same diagonal legs' sequence run the other way round (FL, HR, FR,
#: HL), pace moves the lateral pairs in phase. The directions (bound, walk, crawl
#: forward, trot back backward, turns and sided bounds to their side) were checked on
#: the flat grounds (tests/sim/test_puppy.py); on the ridged grounds the feet, which never
#: leave the ground far, often catch on the ridges and the straight gaits barely move.
GAITS: dict[str, GaitParams] = {
    "bound": _g((0.35, 0.35, 0.35, 0.35), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.25, 0.25)),
    "bound_left": _g((0.2, 0.4, 0.2, 0.4), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.25, 0.25)),
    "bound_right": _g((0.4, 0.2, 0.4, 0.2), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.25, 0.25)),
    "crawl": _g((0.2, 0.2, 0.2, 0.2), (0.0, 0.0, 0.0, 0.0), (0.0, 0.5, 0.25, 0.75)),
    "trot_back": _g((0.35, 0.35, 0.35, 0.35), (0.0, 0.0, 0.0, 0.0), (0.0, 0.5, 0.75, 0.25)),
    "walk": _g((0.3, 0.3, 0.3, 0.3), (0.0, 0.0, 0.0, 0.0), (0.0, 0.5, 0.25, 0.75)),
    "pace": _g((0.3, 0.3, 0.3, 0.3), (-0.1, -0.1, 0.1, 0.1), (0.0, 0.5, 0.0, 0.5)),
    "turn_left": _g((0.05, 0.45, 0.05, 0.45), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.15, 0.15)),
    "turn_right": _g((0.45, 0.05, 0.45, 0.05), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.15, 0.15)),
}
#: Every control of a run: the nine gaits, then ``random``.
GAIT_NAMES: tuple[str, ...] = (*GAITS, "random")

#: Grounds: friction (low, high) of the foot skin's two directions (fixed per ground;
#: low along world y, high along x), ridge spacing (m, 0: flat) and contact time
#: constant (s: larger is softer).
GROUNDS: dict[str, tuple[tuple[float, float], float, float]] = {
    "foil": ((0.39, 0.39), 0.0, 0.005),
    "cardboard": ((0.64, 1.10), 0.03, 0.005),
    "styrofoam": ((0.74, 1.06), 0.0, 0.02),
    "rubber": ((0.76, 0.91), 0.06, 0.02),
}


@dataclass(frozen=True)
class PuppySetup:
    """One of the paper's two setups: the ``modalities`` used for features, the
    ``controls`` a schedule draws from, the walled ``arena_m`` (x, y size, m; ``None``:
    the open floor) and what it is compared with (``table``)."""

    name: str
    modalities: tuple[str, ...]
    controls: tuple[str, ...]
    arena_m: tuple[float, float] | None
    table: str
    #: runs per ground and seconds per run of the study's dataset
    runs: int = 25
    seconds: float = RUN_SECONDS


#: The paper's two setups. ``real``: the real Puppy's sensors (knee angles, foot
#: pressure, accelerometer), nine gaits and random commands in a walled 2 x 1 m arena,
#: trotting back near a wall (Table 2). ``sim``: the simulated Puppy's five modalities,
#: the nine gaits only, the open floor (Table 3). The real setup's runs are 200 s (5 per
#: ground) so that the robot reaches the walls (a 40-s run stays within 0.3 m of the
#: centre); both give 500 epochs per ground.
SETUPS: dict[str, PuppySetup] = {
    "real": PuppySetup(
        "real", ("knee", "pressure", "acc"), GAIT_NAMES, (2.0, 1.0), "Table 2", 5, 200.0
    ),
    "sim": PuppySetup("sim", tuple(MODALITIES), tuple(GAITS), None, "Table 3", 25, RUN_SECONDS),
}


def distance_to_wall(xy: Sequence[float], yaw_rad: float, arena_m: tuple[float, float]) -> float:
    """Distance (m) from ``xy`` along the heading ``yaw_rad`` to the walls of an arena
    of size ``arena_m`` centred on the origin (``inf`` when the heading is parallel to
    both pairs of walls, which cannot happen for a real heading)."""
    x, y = float(xy[0]), float(xy[1])
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    hx, hy = arena_m[0] / 2.0, arena_m[1] / 2.0
    d = math.inf
    if c > 1e-12:
        d = min(d, (hx - x) / c)
    elif c < -1e-12:
        d = min(d, (-hx - x) / c)
    if s > 1e-12:
        d = min(d, (hy - y) / s)
    elif s < -1e-12:
        d = min(d, (-hy - y) / s)
    return max(d, 0.0)


@dataclass(frozen=True)
class GroundParams:
    """One run's ground: ``label`` (only for bookkeeping: the simulation never reads
    it), sliding ``friction`` (along world y; along x too unless ``friction_high``
    is given), ``ridge_spacing_m`` (0: flat), the ridges' ``ridge_phase_m`` (offset of
    the first ridge from the floor's centre, m), the contact's ``softness_s`` (MuJoCo
    ``solref`` time constant, s) and ``friction_high`` the sliding friction along
    world x (None: the same as ``friction``)."""

    label: str
    friction: float
    ridge_spacing_m: float = 0.0
    ridge_phase_m: float = 0.0
    softness_s: float = 0.005
    friction_high: float | None = None

    @property
    def friction_xy(self) -> tuple[float, float]:
        """Sliding friction ``(along y, along x)`` (MuJoCo's two tangent directions)."""
        hi = self.friction if self.friction_high is None else self.friction_high
        return (float(self.friction), float(hi))

    @property
    def ridged(self) -> bool:
        """Whether the ground has ridges."""
        return self.ridge_spacing_m > 0.0

    def physics(self) -> dict[str, Any]:
        """The fields the simulation uses (everything but the label)."""
        d = asdict(self)
        del d["label"]
        return d


def _rng(*key: int) -> np.random.Generator:
    return np.random.default_rng([int(k) % 2**63 for k in key])


def _check_int(name: str, v: Any, lo: int = 0) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise InputError(f"{name}: expected an integer >= {lo}, got {v!r}")
    return int(v)


def _check_seconds(seconds: Any) -> float:
    if not isinstance(seconds, (int, float)) or not math.isfinite(seconds) or seconds <= 0:
        raise InputError(f"seconds: expected a finite number > 0, got {seconds!r}")
    return float(seconds)


def draw_ground(label: str, run: int, seed: int) -> GroundParams:
    """Run ``run``'s ground ``label`` (one of :data:`GROUNDS`): its fixed
    direction-dependent friction and, for a ridged ground, the ridges' phase (drawn)."""
    if label not in GROUNDS:
        raise InputError(f"ground: expected one of {list(GROUNDS)}, got {label!r}")
    _check_int("run", run)
    (lo, hi), spacing, soft = GROUNDS[label]
    rng = _rng(seed, list(GROUNDS).index(label), run, 0)
    phase = float(rng.uniform(0.0, spacing)) if spacing > 0 else 0.0
    return GroundParams(label, lo, spacing, phase, soft, friction_high=hi)


def draw_schedule(seconds: float, seed: int, gaits: Sequence[str] = GAIT_NAMES) -> list[str]:
    """One gait per 2-s epoch, drawn at random, never the same twice in a row."""
    n = math.ceil(_check_seconds(seconds) / EPOCH_S)
    names = list(gaits)
    bad = [g for g in names if g not in GAIT_NAMES]
    if bad or not names:
        raise InputError(f"gaits: expected names from {list(GAIT_NAMES)}, got {list(gaits)!r}")
    rng = _rng(seed, 7)
    out: list[str] = []
    for _ in range(n):
        choices = [g for g in names if not out or g != out[-1]] or names
        out.append(choices[int(rng.integers(len(choices)))])
    return out


def hip_targets(gait: GaitParams, t_s: Any) -> Array:
    """The hip goals ``(len(t), 4)`` (rad) of ``gait`` at times ``t_s`` (s)."""
    t = np.asarray(t_s, dtype=np.float64).reshape(-1, 1)
    a, o, p = (np.asarray(v) for v in (gait.amplitude, gait.offset, gait.lag))
    return np.asarray(o + a * np.sin(2.0 * math.pi * (FREQUENCY_HZ * t + p)), dtype=np.float64)


def _random_commands(n: int, rng: np.random.Generator) -> Array:
    """``(n, 4)`` low-passed random hip commands at 50 Hz (rad): white noise through a
    second-order 1 Hz low-pass (two first-order stages), scaled to 0.3 rad std."""
    a = math.exp(-2.0 * math.pi * FREQUENCY_HZ / SAMPLE_RATE_HZ)
    w = rng.normal(size=(n + 100, 4))
    y = np.zeros_like(w)
    z = np.zeros(4)
    v = np.zeros(4)
    for k in range(w.shape[0]):
        z = a * z + (1 - a) * w[k]
        v = a * v + (1 - a) * z
        y[k] = v
    y = y[100:]
    sd = float(y.std()) or 1.0
    return np.asarray(0.3 * y / sd, dtype=np.float64)


def _f(*v: float) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _walls(arena_m: tuple[float, float] | None) -> str:
    if arena_m is None:
        return ""
    hx, hy = arena_m[0] / 2.0, arena_m[1] / 2.0
    t, h = WALL_THICK_M / 2.0, WALL_HEIGHT_M / 2.0
    boxes = [
        ("wall_xp", (hx + t, 0.0), (t, hy + 2 * t)),
        ("wall_xm", (-hx - t, 0.0), (t, hy + 2 * t)),
        ("wall_yp", (0.0, hy + t), (hx + 2 * t, t)),
        ("wall_ym", (0.0, -hy - t), (hx + 2 * t, t)),
    ]
    return "".join(
        f'<geom name="{n}" type="box" class="wall" pos="{_f(px, py, h)}" size="{_f(sx, sy, h)}"/>'
        for n, (px, py), (sx, sy) in boxes
    )


def puppy_mjcf(ground: GroundParams, arena_m: tuple[float, float] | None = None) -> str:
    """The MJCF of the robot on ``ground`` (only its physical fields are used), in a
    walled arena of size ``arena_m`` (x, y, m; centred on the origin) if given."""
    phys = ground.physics()
    legs = []
    for i, leg in enumerate(LEGS):
        x = HIP_X_M if leg[0] == "F" else -HIP_X_M
        y = HIP_Y_M if leg[1] == "L" else -HIP_Y_M
        rest = -KNEE_REST_RAD if leg[0] == "F" else KNEE_REST_RAD
        legs.append(
            f'<body name="thigh_{leg}" pos="{_f(x, y, 0)}">'
            f'<joint name="hip_{leg}" type="hinge" axis="0 1 0" class="servo" range="-1.2 1.2"/>'
            f'<geom type="capsule" fromto="0 0 0 0 0 {-THIGH_M}" size="0.007" '
            f'mass="{THIGH_MASS_KG}" class="limb"/>'
            f'<body name="shank_{leg}" pos="{_f(0, 0, -THIGH_M)}">'
            f'<joint name="knee_{leg}" type="hinge" axis="0 1 0" stiffness="'
            f'{KNEE_STIFFNESS_NM_RAD}" springref="{rest}" damping="{KNEE_DAMPING_NMS_RAD}" '
            f'range="{_f(rest - 0.9, rest + 0.9)}" armature="1e-5"/>'
            f'<geom type="capsule" fromto="0 0 0 0 0 {-SHANK_M}" size="0.005" '
            f'mass="{SHANK_MASS_KG}" class="limb"/>'
            f'<geom name="foot_{leg}" type="sphere" pos="{_f(0, 0, -SHANK_M)}" '
            f'size="{FOOT_RADIUS_M}" mass="0.005" class="foot"/>'
            f'<site name="foot_{leg}" pos="{_f(0, 0, -SHANK_M)}" size="{FOOT_RADIUS_M * 1.3}"/>'
            "</body></body>"
        )
        del i
    ridges: list[str] = []
    spacing = float(phys["ridge_spacing_m"])
    if spacing > 0.0:
        n = int(RIDGE_HALF_M / spacing)
        r = RIDGE_HEIGHT_M / 2  # a cylinder lying on the floor: 1 cm high, 1 cm wide
        for k in range(-n, n):
            xk = phys["ridge_phase_m"] + k * spacing
            ridges.append(
                f'<geom name="ridge{len(ridges)}" type="capsule" class="ground" size="{r}" '
                f'fromto="{_f(xk, -FLOOR_HALF_M, r, xk, FLOOR_HALF_M, r)}"/>'
            )
    lo, hi = ground.friction_xy
    # the feet touch the ground only through these pairs (the feet's contype does not
    # meet the ground's conaffinity): the pairs carry the anisotropic friction
    pairs = "".join(
        f'<pair geom1="foot_{leg}" geom2="{g}" condim="3" '
        f'friction="{_f(lo, hi, 0.005, 0.0001, 0.0001)}" '
        f'solref="{_f(phys["softness_s"], 1.0)}"/>'
        for leg in LEGS
        for g in ["floor", *(f"ridge{k}" for k in range(len(ridges)))]
    )
    actuators = "".join(
        f'<position name="hip_{leg}" joint="hip_{leg}" kp="{servo.KP_NM_PER_RAD:.6g}" '
        f'kv="{servo.KV_NMS_PER_RAD:.6g}" forcelimited="true" '
        f'forcerange="{_f(-servo.STALL_TORQUE_NM, servo.STALL_TORQUE_NM)}"/>'
        for leg in LEGS
    )
    sensors = (
        "".join(f'<jointpos name="hip_{leg}" joint="hip_{leg}"/>' for leg in LEGS)
        + "".join(f'<jointpos name="knee_{leg}" joint="knee_{leg}"/>' for leg in LEGS)
        + "".join(f'<touch name="pressure_{leg}" site="foot_{leg}"/>' for leg in LEGS)
        + '<accelerometer name="acc" site="imu"/><gyro name="gyro" site="imu"/>'
    )
    bx, by, bz = BODY_SIZE_M
    fr = phys["friction"]
    return f"""<mujoco model="puppy_sim">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP_S}" integrator="implicitfast"/>
  <default>
    <default class="servo"><joint armature="{servo.ARMATURE_KGM2}"
      frictionloss="{servo.FRICTIONLOSS_NM}" damping="0.01"/></default>
    <default class="limb"><geom contype="0" conaffinity="0"/></default>
    <default class="foot"><geom contype="1" conaffinity="0" condim="3"/></default>
    <default class="ground"><geom contype="0" conaffinity="2" condim="3" priority="1"
      friction="{_f(fr, 0.005, 0.0001)}" solref="{_f(phys["softness_s"], 1.0)}"/></default>
    <default class="wall"><geom contype="0" conaffinity="3" condim="3"
      rgba="0.6 0.6 0.6 1"/></default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" class="ground" size="{_f(FLOOR_HALF_M, FLOOR_HALF_M, 0.1)}"/>
    {"".join(ridges)}
    {_walls(arena_m)}
    <body name="body" pos="0 0 0.2">
      <freejoint name="root"/>
      <geom name="body" type="box" size="{_f(bx / 2, by / 2, bz / 2)}" mass="{BODY_MASS_KG}"
            contype="2" conaffinity="0" pos="0 0 0.01"/>
      <site name="imu" pos="0 0 0.01"/>
      {"".join(legs)}
    </body>
  </worldbody>
  <contact>{pairs}</contact>
  <actuator>{actuators}</actuator>
  <sensor>{sensors}</sensor>
</mujoco>
"""


@dataclass
class PuppyRun:
    """One simulated run: ``t`` ``(n,)`` s at 50 Hz from the end of the warm-up
    (``n = 100 * len(schedule) + 1``: the last sample closes the last epoch);
    ``data[sensor]`` ``(n, channels)`` per :data:`MODALITIES` sensor; ``schedule``
    the gait of each 2-s epoch; ``hip_goal`` ``(n, 4)`` the commanded hip angles (rad,
    after tick quantisation); ``body_xy_m`` ``(n, 2)`` and ``yaw_rad`` ``(n,)`` the
    body's pose (world frame, yaw unwrapped); ``ground`` and ``meta``."""

    t: Array
    data: dict[str, Array]
    schedule: list[str]
    hip_goal: Array
    body_xy_m: Array
    yaw_rad: Array
    ground: GroundParams
    meta: dict[str, Any]

    def to_recording(self) -> MultiChannelRecording:
        """The run as a :class:`~hexfeat.features.channels.MultiChannelRecording`: one sensor per
        modality, the gait of each epoch as labels, the ground in ``meta``."""
        sensors = [Sensor(s, self.t, self.data[s], MODALITIES[s]) for s in MODALITIES]
        times = [k * EPOCH_S for k in range(len(self.schedule))]
        return MultiChannelRecording(
            sensors,
            label_times=times,
            label_values=list(self.schedule),
            meta={"ground": self.ground.label, **self.meta},
        )


def _yaw(q: Array) -> float:
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def simulate_puppy(
    ground: GroundParams,
    schedule: Sequence[str],
    *,
    seed: int = 0,
    heading_rad: float = 0.0,
    arena_m: tuple[float, float] | None = None,
    wall_trigger_m: float = WALL_TRIGGER_M,
) -> PuppyRun:
    """Run the gaits of ``schedule`` (one per 2-s epoch) on ``ground``.

    ``seed`` draws the sensor noise and the random commands; ``heading_rad`` is the
    start heading (the ridges run along y). Only ``ground``'s physical fields reach
    the model; its label is copied to the result untouched. ``arena_m``: walls around
    an arena of that size (x, y, m; centred on the start); then an epoch that starts
    with the body heading at a wall closer than ``wall_trigger_m``
    (:func:`distance_to_wall`) runs ``trot_back`` instead of its scheduled gait. The
    result's ``schedule`` holds the gaits run; ``meta["trot_back_triggers"]`` counts
    the replaced epochs.
    """
    import mujoco

    sched = list(schedule)
    bad = [g for g in sched if g not in GAIT_NAMES]
    if bad or not sched:
        raise InputError(f"schedule: expected gait names from {list(GAIT_NAMES)}, got {sched!r}")
    if arena_m is not None:
        ok = len(arena_m) == 2 and all(
            isinstance(v, (int, float)) and math.isfinite(v) and v > 0.3 for v in arena_m
        )
        if not ok:
            raise InputError(f"arena_m: expected two finite sizes > 0.3 m, got {arena_m!r}")
        arena_m = (float(arena_m[0]), float(arena_m[1]))
    if not isinstance(wall_trigger_m, (int, float)) or not wall_trigger_m >= 0:
        raise InputError(f"wall_trigger_m: expected a distance >= 0 m, got {wall_trigger_m!r}")
    triggers = 0
    model = mujoco.MjModel.from_xml_string(puppy_mjcf(ground, arena_m))
    data = mujoco.MjData(model)
    rng = _rng(seed, 1)
    # one sample more than the epochs' length, so the last period ends inside the data
    n = round(len(sched) * EPOCH_S * SAMPLE_RATE_HZ) + 1
    n_warm = round(WARMUP_S * SAMPLE_RATE_HZ)
    steps = round(1.0 / (SAMPLE_RATE_HZ * TIMESTEP_S))
    rand_cmd = _random_commands(n, rng)
    # start: body above the floor at the heading, legs at rest
    data.qpos[0:3] = (0.0, 0.0, THIGH_M + SHANK_M + FOOT_RADIUS_M + 0.02)
    data.qpos[3:7] = (math.cos(heading_rad / 2), 0.0, 0.0, math.sin(heading_rad / 2))
    mujoco.mj_forward(model, data)
    hip_ids = [model.actuator(f"hip_{leg}").id for leg in LEGS]
    sadr = {s: int(model.sensor_adr[model.sensor(s).id]) for s in _sensor_names()}
    out = {s: np.empty((n, len(c))) for s, c in MODALITIES.items()}
    goal_out = np.empty((n, 4))
    xy = np.empty((n, 2))
    yaw = np.empty(n)
    t_cmd = 0.0
    ones = np.ones(4)
    for k in range(-n_warm, n):
        if k < 0:
            goal = np.zeros(4)
        else:
            epoch = min(int(k / (EPOCH_S * SAMPLE_RATE_HZ)), len(sched) - 1)
            if arena_m is not None and k == round(epoch * EPOCH_S * SAMPLE_RATE_HZ):
                ahead = distance_to_wall(data.qpos[0:2], _yaw(data.qpos[3:7]), arena_m)
                if ahead < wall_trigger_m and sched[epoch] != "trot_back":
                    sched[epoch] = "trot_back"
                    triggers += 1
            gait = sched[epoch]
            t_cmd = k / SAMPLE_RATE_HZ
            if gait == "random":
                goal = rand_cmd[k]
            else:
                goal = hip_targets(GAITS[gait], [t_cmd])[0]
        ticks = servo.angle_to_ticks(goal, ones)
        q_goal = servo.ticks_to_angle(ticks, ones)
        data.ctrl[hip_ids] = q_goal
        mujoco.mj_step(model, data, nstep=steps)
        if k < 0:
            continue
        sd = data.sensordata
        noise = rng.normal(0.0, servo.POT_NOISE_TICKS, 4)
        hip_q = [sd[sadr[f"hip_{leg}"]] for leg in LEGS]
        hip_ticks = [
            servo.read_ticks(float(q), 1.0, float(e)) for q, e in zip(hip_q, noise, strict=True)
        ]
        out["hip"][k] = servo.ticks_to_angle(hip_ticks, ones)
        knee = np.array([sd[sadr[f"knee_{leg}"]] for leg in LEGS])
        knee = knee + rng.normal(0.0, KNEE_NOISE_RAD, 4)
        out["knee"][k] = np.round(knee / KNEE_LSB_RAD) * KNEE_LSB_RAD
        press = np.array([sd[sadr[f"pressure_{leg}"]] for leg in LEGS])
        out["pressure"][k] = np.maximum(press + rng.normal(0.0, PRESSURE_NOISE_N, 4), 0.0)
        out["acc"][k] = sd[sadr["acc"] : sadr["acc"] + 3] + rng.normal(0.0, ACC_NOISE, 3)
        out["gyro"][k] = sd[sadr["gyro"] : sadr["gyro"] + 3] + rng.normal(0.0, GYRO_NOISE, 3)
        goal_out[k] = q_goal
        xy[k] = data.qpos[0:2]
        yaw[k] = _yaw(data.qpos[3:7])
    return PuppyRun(
        t=np.arange(n) / SAMPLE_RATE_HZ,
        data=out,
        schedule=sched,
        hip_goal=goal_out,
        body_xy_m=xy,
        yaw_rad=np.unwrap(yaw),
        ground=ground,
        meta={
            "seed": int(seed),
            "heading_rad": float(heading_rad),
            **ground.physics(),
            **(
                {}
                if arena_m is None
                else {"arena_m": list(arena_m), "trot_back_triggers": triggers}
            ),
        },
    )


def _sensor_names() -> list[str]:
    return [f"{m}_{leg}" for m in ("hip", "knee", "pressure") for leg in LEGS] + ["acc", "gyro"]


def _setup(setup: str | None) -> PuppySetup | None:
    if setup is None:
        return None
    if setup not in SETUPS:
        raise InputError(f"setup: expected one of {list(SETUPS)}, got {setup!r}")
    return SETUPS[setup]


def simulate_puppy_run(
    ground: str, run: int, seed: int, seconds: float = RUN_SECONDS, setup: str | None = None
) -> PuppyRun:
    """Run ``run`` of ground ``ground``: its ridge phase (:func:`draw_ground`), start
    heading, gait schedule and noise, all from (``seed``, ground, ``run``). ``setup``
    (a key of :data:`SETUPS`; ``None``: every control on the open floor) gives the
    controls drawn and the arena."""
    st = _setup(setup)
    params = draw_ground(ground, run, seed)
    key = (seed, list(GROUNDS).index(ground), run)
    rng = _rng(*key, 2)
    heading = float(rng.uniform(-math.pi, math.pi))
    controls = GAIT_NAMES if st is None else st.controls
    schedule = draw_schedule(seconds, int(rng.integers(2**62)), controls)
    res = simulate_puppy(
        params,
        schedule,
        seed=int(rng.integers(2**62)),
        heading_rad=heading,
        arena_m=None if st is None else st.arena_m,
    )
    res.meta["run"] = run
    if st is not None:
        res.meta["setup"] = st.name
    return res


# -- dataset: DIR/<ground>/run<k>/{hip,knee,...}.csv, labels.csv, meta.json -----------


def _write_csv(path: Path, header: Sequence[str], cols: Array) -> None:
    lines = [",".join(header)]
    lines.extend(",".join(repr(float(v)) for v in row) for row in cols)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_puppy_run(run: PuppyRun, directory: str | Path) -> Path:
    """Write ``run`` into ``directory``: one CSV per sensor (``time,CH,...``, readable by
    :func:`hexfeat.read_sensor_csv`), ``labels.csv`` (epoch start, gait) and
    ``meta.json`` (ground and physics). Returns the folder."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    for s, chans in MODALITIES.items():
        _write_csv(d / f"{s}.csv", ["time", *chans], np.column_stack([run.t, run.data[s]]))
    lab = ["time,gait"] + [f"{k * EPOCH_S!r},{g}" for k, g in enumerate(run.schedule)]
    (d / "labels.csv").write_text("\n".join(lab) + "\n", encoding="utf-8")
    meta = {"ground": run.ground.label, **run.meta}
    (d / "meta.json").write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    return d


def read_puppy_dataset(directory: str | Path) -> list[MultiChannelRecording]:
    """Every run written by :func:`simulate_puppy_dataset` under ``directory``, as
    :class:`~hexfeat.features.channels.MultiChannelRecording` (``meta["ground"]``, ``["run"]``)."""
    root = Path(directory)
    runs = sorted(p.parent for p in root.glob("*/*/meta.json"))
    if not runs:
        raise InputError(f"directory: no Puppy runs (GROUND/RUN/meta.json) under {root}")
    recs = []
    for d in runs:
        sensors = [read_sensor_csv(d / f"{s}.csv", s) for s in MODALITIES]
        rows = (d / "labels.csv").read_text(encoding="utf-8").splitlines()[1:]
        times = [float(r.split(",")[0]) for r in rows if r]
        gaits = [r.split(",")[1] for r in rows if r]
        meta = json.loads((d / "meta.json").read_text(encoding="utf-8"))
        recs.append(MultiChannelRecording(sensors, times, gaits, meta=meta))
    return recs


def _task(task: tuple[str, int, int, float, str, str | None]) -> str:
    ground, run, seed, seconds, out, setup = task
    res = simulate_puppy_run(ground, run, seed, seconds, setup)
    return str(write_puppy_run(res, Path(out) / ground / f"run{run:03d}"))


def simulate_puppy_dataset(
    out: str | Path,
    runs: int,
    *,
    seed: int = 0,
    seconds: float = RUN_SECONDS,
    grounds: Sequence[str] | None = None,
    workers: int | None = None,
    setup: str | None = None,
) -> list[Path]:
    """Simulate ``runs`` runs of ``seconds`` on every ground into ``out`` (in parallel
    over ``workers`` processes, default one per CPU, with a progress bar on a
    terminal, as :func:`hexfeat.sim.simulate_dataset`), in ``setup`` (a key of
    :data:`SETUPS`, see :func:`simulate_puppy_run`); returns the run folders."""
    _setup(setup)
    from tqdm import tqdm  # type: ignore[import-untyped]

    from hexfeat.sim.dataset import _ignore_sigint

    gs = list(GROUNDS) if grounds is None else list(grounds)
    bad = [g for g in gs if g not in GROUNDS]
    if bad or not gs:
        raise InputError(f"grounds: expected names from {list(GROUNDS)}, got {grounds!r}")
    _check_int("runs", runs, 1)
    _check_seconds(seconds)
    if workers is not None:
        _check_int("workers", workers, 1)
    tasks = [(g, r, seed, float(seconds), str(out), setup) for r in range(runs) for g in gs]
    n_workers = workers if workers is not None else max(1, min(len(tasks), os.cpu_count() or 1))
    done: list[Path] = []
    desc = f"simulating {len(tasks)} Puppy runs of {seconds:g} s"
    with tqdm(total=len(tasks), desc=desc, disable=None) as bar:
        if n_workers <= 1:
            for t in tasks:
                done.append(Path(_task(t)))
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=n_workers, initializer=_ignore_sigint) as pool:
                for p in pool.map(_task, tasks):
                    done.append(Path(p))
                    bar.update(1)
    return done
