"""Servo-like signals without a simulator, for `hexfeat bench` and quick experiments.

Not physics (see :mod:`hexfeat.sim` for that): a tripod-gait goal trajectory per servo
in AX-12 ticks, an actual position that lags it and sags under a stance load, read at
~20 Hz with serial-bus jitter and quantized to whole ticks.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["servo_log", "terrain_like_logs"]

Array = npt.NDArray[np.float64]


def servo_log(
    seconds: float,
    *,
    rate_hz: float = 20.0,
    n_servos: int = 6,
    gait_period: float = 0.9,
    lag_s: float = 0.03,
    load_ticks: float = 8.0,
    noise_ticks: float = 1.0,
    jitter_s: float = 0.004,
    seed: int = 0,
) -> tuple[Array, Array, Array]:
    """``(t (n,), goal (n, S), actual (n, S))`` of a robot walking for ``seconds``.

    The reference servo 0 has one minimum of its goal per gait cycle; servos alternate
    between the two tripods (half a cycle apart).
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * rate_hz) + 1
    dt = 1.0 / rate_hz
    t: Array = np.arange(n, dtype=np.float64) * dt
    if jitter_s > 0:
        t += np.clip(rng.normal(0.0, jitter_s, n), -0.4 * dt, 0.4 * dt)
    amp = rng.uniform(70.0, 110.0, n_servos)
    second = rng.uniform(0.0, 6.0, n_servos)
    centre = 512.0 + rng.uniform(-60.0, 60.0, n_servos)
    shift = np.where(np.arange(n_servos) % 2 == 0, 0.0, 0.5)

    def trajectory(tt: Array) -> Array:
        th = 2.0 * np.pi * (tt[:, None] / gait_period + shift[None, :])
        out: Array = centre + amp * np.cos(th) + second * np.cos(2.0 * th + 0.7)
        return out

    goal = trajectory(t)
    stance = np.sin(2.0 * np.pi * (t[:, None] / gait_period + shift[None, :])) > 0.0
    actual = trajectory(t - lag_s) + load_ticks * stance + rng.normal(0.0, noise_ticks, goal.shape)
    return t, np.round(goal).astype(np.float64), np.round(actual).astype(np.float64)


def terrain_like_logs(
    n_per_class: int = 2, seconds: float = 60.0, seed: int = 0
) -> tuple[list[tuple[Array, Array, Array]], list[str]]:
    """A few recordings of five made-up 'terrains' differing in lag, load and noise."""
    kinds = {
        "concrete": (0.02, 10.0, 0.5),
        "grass": (0.04, 6.0, 1.5),
        "mulch": (0.05, 5.0, 2.5),
        "rocks": (0.03, 9.0, 4.0),
        "free": (0.01, 0.0, 0.5),
    }
    logs, labels = [], []
    k = 0
    for name, (lag, load, noise) in kinds.items():
        for _ in range(n_per_class):
            logs.append(
                servo_log(seconds, lag_s=lag, load_ticks=load, noise_ticks=noise, seed=seed + k)
            )
            labels.append(name)
            k += 1
    return logs, labels
