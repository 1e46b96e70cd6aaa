"""Running the hexapod: one location, or a course of consecutive terrain patches.

The loop is event driven: MuJoCo steps (2 ms) run in C between events, and the
Python side only acts at gait-engine frames (the controller writes all 18 goal
positions, 50 Hz) and at servo reads. Reads imitate the serial bus of the real robot:
the host polls the six front-leg servos one after another every 50 ms (20 Hz); each
read takes about 0.7 ms (instruction and status packets at 1 Mbps plus the 0.5 ms
return delay), the host's poll time jitters by a couple of milliseconds, and now and
then a status packet is lost and re-requested, delaying that read and the ones after
it. Every servo therefore has its own timestamps, strictly increasing.

A run at a location starts from its own :class:`RunPose`: where on the site it starts,
which way it walks and at which gait phase, so that two runs at one location are two
different walks over the same ground (the physics is deterministic: without the pose
two runs would differ only in read timing and potentiometer noise).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from hexfeat.io.recording import DEFAULT_UNITS, Recording
from hexfeat.sim import servo
from hexfeat.sim.gait import TripodGait
from hexfeat.sim.robot import (
    FOOT_RADIUS_M,
    FRONT_SERVOS,
    JOINTS,
    LEGS,
    PatchGeometry,
    build_mjcf,
    servo_direction,
)
from hexfeat.sim.terrain import LocationParams, heightfield

__all__ = [
    "ROBOT_NAME",
    "RunPose",
    "SimConfig",
    "Simulation",
    "simulate_course",
    "simulate_location",
]

ROBOT_NAME = "phantomx-ax-mk2-sim"
_FRONT_FEET_AHEAD_M = 0.21


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings (times in seconds, lengths in metres)."""

    timestep_s: float = 0.002
    frame_rate_hz: float = 50.0
    sample_rate_hz: float = 20.0
    read_gap_s: float = 0.0007
    jitter_std_s: float = 0.002
    retry_probability: float = 0.01
    retry_delay_s: tuple[float, float] = (0.003, 0.012)
    warmup_s: float = 2.5
    width_m: float = 1.6
    spacing_m: float = 0.01
    start_x_m: float = 0.4

    def to_meta(self) -> dict[str, Any]:
        """The settings as a JSON-ready dict."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class RunPose:
    """Where and how a run starts on its location's site.

    ``origin_m`` is the start of the run's walking line in site coordinates (m),
    ``heading_rad`` the line's direction from the site's x axis, ``gait_phase`` the
    phase (0..1 of a cycle) at which the gait engine starts. The default is the
    site's origin, walking along x, from phase 0.
    """

    origin_m: tuple[float, float] = (0.0, 0.0)
    heading_rad: float = 0.0
    gait_phase: float = 0.0

    def to_meta(self) -> dict[str, Any]:
        """The pose as a JSON-ready dict."""
        return {
            "origin_m": [float(self.origin_m[0]), float(self.origin_m[1])],
            "heading_rad": float(self.heading_rad),
            "gait_phase": float(self.gait_phase),
        }

    def to_site(self, xy: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Model-frame positions (k, 2) to site coordinates (k, 2), metres.

        The model's x axis is the run's walking line; its origin (the start of the
        terrain patch) is ``origin_m`` on the site.
        """
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        q = np.asarray(xy, dtype=np.float64)
        out = np.empty_like(q)
        out[:, 0] = self.origin_m[0] + c * q[:, 0] - s * q[:, 1]
        out[:, 1] = self.origin_m[1] + s * q[:, 0] + c * q[:, 1]
        return out


class Simulation:
    """A compiled model with its terrain, ready to run.

    ``locations`` is the list of consecutive patches along x (one for a location run,
    several for a course) with their lengths ``lengths_m``; ``free=True`` holds the
    robot in the air with no terrain. ``pose`` places the walk on the sites: the
    patches are the sites' ground along the line that starts at ``pose.origin_m`` in
    the direction ``pose.heading_rad`` (the model's x axis), and the gait starts at
    ``pose.gait_phase``.

    After :meth:`run` with ``trace=True``, :attr:`trace` holds, at every gait-engine
    frame (50 Hz, physics time from the start), ``t_s`` (k,), ``body_xy_m`` (k, 2) the
    body's position in the model frame and ``foot_force_n`` (k, 6) each foot's normal
    contact force with the ground (N, legs in :data:`~hexfeat.sim.robot.LEGS` order).
    """

    def __init__(
        self,
        locations: Sequence[LocationParams],
        lengths_m: Sequence[float],
        *,
        free: bool,
        config: SimConfig,
        gait: TripodGait | None = None,
        pose: RunPose | None = None,
    ) -> None:
        self.config = config
        self.gait = gait or TripodGait()
        self.free = free
        self.pose = pose or RunPose()
        self.trace: dict[str, npt.NDArray[np.float64]] = {}
        c, s = math.cos(self.pose.heading_rad), math.sin(self.pose.heading_rad)
        self.patches: list[PatchGeometry] = []
        x0 = 0.0
        if not free:
            for i, (loc, length) in enumerate(zip(locations, lengths_m, strict=True)):
                origin = (self.pose.origin_m[0] + c * x0, self.pose.origin_m[1] + s * x0)
                h = heightfield(
                    loc,
                    length,
                    config.width_m,
                    config.spacing_m,
                    origin_m=origin,
                    heading_rad=self.pose.heading_rad,
                )
                self.patches.append(
                    PatchGeometry(
                        name=f"patch{i}",
                        x0_m=x0,
                        length_m=length,
                        width_m=config.width_m,
                        heights_m=h,
                        z_offset_m=self._z_offset(h),
                        friction=loc.friction,
                        solref=loc.solref,
                        solimp=loc.solimp,
                    )
                )
                x0 += length
        xml = build_mjcf(
            self.patches,
            free=free,
            body_height_m=0.3,
            timestep_s=config.timestep_s,
        )
        self.model = mujoco.MjModel.from_xml_string(xml)
        for i, p in enumerate(self.patches):
            adr = int(self.model.hfield_adr[i])
            n = p.heights_m.size
            elev = float(self.model.hfield_size[i][2])
            self.model.hfield_data[adr : adr + n] = (p.heights_m / elev).ravel()
        self.data = mujoco.MjData(self.model)
        self._qadr = np.array(
            [
                self.model.jnt_qposadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                for j in JOINTS
            ]
        )
        self._front = np.arange(len(FRONT_SERVOS))
        self._dir = servo_direction()
        self._feet = np.array(
            [
                mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"{leg.name}_foot")
                for leg in LEGS
            ]
        )

    def _z_offset(self, heights_m: npt.NDArray[np.float64]) -> float:
        """Height of a new patch's zero level: the first patch is centred on z = 0; a
        later one starts at the level where the previous one ends (mean over the 5 cm
        next to the seam), so that a course has no step between patches (a sloped patch
        rises by up to 10 cm over 4 m, a wall the open-loop gait cannot climb)."""
        if not self.patches:
            return -float(np.median(heights_m))
        prev = self.patches[-1]
        edge = float(prev.heights_m[:, -5:].mean()) + prev.z_offset_m
        return edge - float(heights_m[:, :5].mean())

    def _ground_height(self, x: float) -> float:
        for p in self.patches:
            if p.x0_m <= x <= p.x0_m + p.length_m:
                col = int((x - p.x0_m) / self.config.spacing_m)
                band = p.heights_m[:, max(0, col - 30) : col + 30]
                return float(band.max()) + p.z_offset_m
        return 0.0

    def reset(self) -> None:
        """Place the robot standing above the start of the terrain."""
        mujoco.mj_resetData(self.model, self.data)
        q0 = self.gait.joint_goals(0.0, amplitude=0.0)
        self.data.qpos[self._qadr] = q0
        if not self.free:
            x = self.config.start_x_m
            z = self._ground_height(x) + self.gait.body_height_m + FOOT_RADIUS_M + 0.01
            self.data.qpos[0:3] = (x, 0.0, z)
            self.data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        self.data.ctrl[:] = q0
        mujoco.mj_forward(self.model, self.data)

    def run(
        self,
        seconds: float,
        seed: int,
        progress: Callable[[float], None] | None = None,
        *,
        trace: bool = False,
    ) -> tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
    ]:
        """Walk for ``seconds`` of recording after the warm-up.

        Returns ``t`` (n, 6) read times in seconds from the start of the recording,
        ``goal`` and ``actual`` (n, 6) in ticks, and ``body_x`` (n,) the body's x position
        (m) at each sample. ``progress`` is called with the fraction done; ``trace``
        fills :attr:`trace`. The read model (:func:`hexfeat.sim.servo.read_ticks`) is
        the same on every terrain: the ground reaches ``actual`` only through the
        joint angles MuJoCo computes.
        """
        cfg = self.config
        rng = np.random.default_rng(seed)
        self.reset()
        dt = cfg.timestep_s
        period = self.gait.period_s
        gait_t0 = (self.pose.gait_phase % 1.0) * period
        stand_s = 0.5
        rec0 = cfg.warmup_s + float(rng.uniform(0.0, period))
        n = math.floor(seconds * cfg.sample_rate_hz)
        s_count = len(FRONT_SERVOS)
        # Read times: poll time with jitter, servos one after another, occasional retries.
        poll = (
            rec0
            + np.arange(n) / cfg.sample_rate_hz
            + np.clip(
                rng.normal(0.0, cfg.jitter_std_s, n), -3 * cfg.jitter_std_s, 3 * cfg.jitter_std_s
            )
        )
        gaps = np.full((n, s_count), cfg.read_gap_s)
        gaps[:, 0] = 0.0
        retry = rng.random((n, s_count)) < cfg.retry_probability
        gaps += retry * rng.uniform(*cfg.retry_delay_s, size=(n, s_count))
        read_t = poll[:, None] + np.cumsum(gaps, axis=1)
        pot_noise = rng.normal(0.0, servo.POT_NOISE_TICKS, (n, s_count))
        end_s = float(read_t[-1, -1]) + dt if n else rec0
        goal_ticks = servo.angle_to_ticks(self.gait.joint_goals(0.0, amplitude=0.0), self._dir)
        goal_out = np.empty((n, s_count))
        actual_out = np.empty((n, s_count))
        body_x = np.empty(n)
        frame_dt = 1.0 / cfg.frame_rate_hz
        frame_steps = max(1, round(frame_dt / dt))
        read_steps = np.ceil(read_t / dt - 1e-9).astype(np.int64)
        order = np.argsort(read_steps, axis=None, kind="stable")
        flat_steps = read_steps.ravel()[order]
        total_steps = math.ceil(end_s / dt)
        step = 0
        ri = 0
        next_frame = 0
        frames: list[tuple[float, float, float, npt.NDArray[np.float64]]] = []
        while step < total_steps:
            if step >= next_frame:
                t = step * dt
                g = max(0.0, t - stand_s)
                amp = min(1.0, g / period)
                turn = 0.0 if self.free else self._steer()
                goals = self.gait.joint_goals(gait_t0 + g, turn_rad_s=turn, amplitude=amp)
                if trace:
                    xy = self.data.qpos[0:2] if not self.free else np.zeros(2)
                    frames.append((t, float(xy[0]), float(xy[1]), self._foot_forces()))
                goal_ticks = servo.angle_to_ticks(goals, self._dir)
                self.data.ctrl[:] = servo.ticks_to_angle(goal_ticks, self._dir)
                next_frame += frame_steps
            while ri < flat_steps.size and flat_steps[ri] <= step:
                k, s = divmod(int(order[ri]), s_count)
                q = float(self.data.qpos[self._qadr[s]])
                actual_out[k, s] = servo.read_ticks(q, float(self._dir[s]), float(pot_noise[k, s]))
                goal_out[k, s] = float(goal_ticks[s])
                if s == 0:
                    body_x[k] = float(self.data.qpos[0]) if not self.free else 0.0
                ri += 1
            nxt = next_frame
            if ri < flat_steps.size:
                nxt = min(nxt, int(flat_steps[ri]))
            nxt = min(max(nxt, step + 1), total_steps)
            mujoco.mj_step(self.model, self.data, nstep=nxt - step)
            step = nxt
            if progress is not None and step % 2500 < (nxt - step + 1):
                progress(min(1.0, step / total_steps))
        if progress is not None:
            progress(1.0)
        if trace:
            self.trace = {
                "t_s": np.array([f[0] for f in frames]),
                "body_xy_m": np.array([(f[1], f[2]) for f in frames]).reshape(-1, 2),
                "foot_force_n": np.array([f[3] for f in frames]).reshape(-1, len(LEGS)),
            }
        return read_t - rec0, goal_out, actual_out, body_x

    def _foot_forces(self) -> npt.NDArray[np.float64]:
        """Normal contact force (N) on each foot now, legs in ``LEGS`` order."""
        out = np.zeros(len(LEGS))
        wrench = np.zeros(6)
        for i in range(int(self.data.ncon)):
            con = self.data.contact[i]
            for g in (int(con.geom1), int(con.geom2)):
                hit = np.nonzero(self._feet == g)[0]
                if hit.size:
                    mujoco.mj_contactForce(self.model, self.data, i, wrench)
                    out[int(hit[0])] += abs(float(wrench[0]))
        return out

    def _steer(self) -> float:
        """Operator's heading correction (rad/s): back to yaw 0 and the centre line."""
        w, x, y, z = (float(v) for v in self.data.qpos[3:7])
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        lateral = float(self.data.qpos[1])
        return max(-0.35, min(0.35, -1.5 * yaw - 1.5 * lateral))


def _walk_length(seconds: float, config: SimConfig, gait: TripodGait) -> float:
    return config.start_x_m + gait.speed_m_s * (config.warmup_s + 1.0 + seconds) + 1.0


def simulate_location(
    params: LocationParams,
    seconds: float,
    *,
    seed: int = 0,
    config: SimConfig | None = None,
    progress: Callable[[float], None] | None = None,
    pose: RunPose | None = None,
) -> Recording:
    """Record ``seconds`` of walking (or, for ``free``, swinging in the air) at one location.

    ``pose`` is where on the site the run starts, its heading and its starting gait
    phase (default :class:`RunPose`); ``seed`` draws the read timing and noise.
    ``meta["run_pose"]`` records the pose.
    """
    cfg = config or SimConfig()
    gait = TripodGait()
    free = params.terrain == "free"
    run_pose = pose or RunPose()
    sim = Simulation(
        [params],
        [_walk_length(seconds, cfg, gait)],
        free=free,
        config=cfg,
        gait=gait,
        pose=run_pose,
    )
    t, goal, actual, body_x = sim.run(seconds, seed, progress)
    meta: dict[str, Any] = {
        "robot": ROBOT_NAME,
        "seed": seed,
        "servos": list(FRONT_SERVOS),
        "units": dict(DEFAULT_UNITS),
        "location_params": params.to_meta(),
        "run_pose": run_pose.to_meta(),
        "sim_config": cfg.to_meta(),
        "distance_m": float(body_x[-1] - body_x[0]) if body_x.size and not free else 0.0,
    }
    return Recording(
        t=t, goal=goal, actual=actual, terrain=params.terrain, location=params.location, meta=meta
    )


def simulate_course(
    locations: Sequence[LocationParams],
    patch_length_m: float = 4.0,
    *,
    seed: int = 0,
    config: SimConfig | None = None,
    progress: Callable[[float], None] | None = None,
) -> Recording:
    """Walk across consecutive patches, one per location (e.g. grass → rocks → mulch).

    The recording's terrain is ``"course"``; ``meta["patches"]`` lists each patch's
    terrain, location, x extent and the times ``t_start_s``/``t_end_s`` at which the
    front feet were on it (the front feet are about 0.21 m ahead of the body centre).
    """
    if any(loc.terrain == "free" for loc in locations):
        raise ValueError("a course cannot contain the 'free' terrain")
    cfg = replace(config or SimConfig(), start_x_m=0.4)
    gait = TripodGait()
    lengths = [patch_length_m] * len(locations)
    # Record until the front feet are 0.3 m from the end; the warm-up already walks
    # from 0.5 s on (half a cycle lost to the ramp).
    walk = sum(lengths) - cfg.start_x_m - _FRONT_FEET_AHEAD_M - 0.3
    seconds = max(1.0, walk / gait.speed_m_s - (cfg.warmup_s - 0.5 - gait.period_s / 2))
    sim = Simulation(locations, lengths, free=False, config=cfg, gait=gait)
    t, goal, actual, body_x = sim.run(seconds, seed, progress)
    front_x = body_x + _FRONT_FEET_AHEAD_M
    patches = []
    x0 = 0.0
    for loc, length in zip(locations, lengths, strict=True):
        on = np.nonzero((front_x >= x0) & (front_x < x0 + length))[0]
        patches.append(
            {
                "terrain": loc.terrain,
                "location": loc.location,
                "x0_m": x0,
                "x1_m": x0 + length,
                "t_start_s": float(t[on[0], 0]) if on.size else None,
                "t_end_s": float(t[on[-1], 0]) if on.size else None,
                "params": loc.to_meta(),
            }
        )
        x0 += length
    meta: dict[str, Any] = {
        "robot": ROBOT_NAME,
        "seed": seed,
        "servos": list(FRONT_SERVOS),
        "units": dict(DEFAULT_UNITS),
        "patches": patches,
        "sim_config": cfg.to_meta(),
    }
    return Recording(t=t, goal=goal, actual=actual, terrain="course", location="course", meta=meta)
