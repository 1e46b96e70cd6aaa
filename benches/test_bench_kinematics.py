"""Leg kinematics and body leveling (Mrva 2015; docs/math.md §4): hexfeat against NumPy baselines.

Baselines: ``np_level`` (the tests' docs/math.md §4 reference, ``np.linalg.lstsq``, one stance),
``np_level_batch`` (the same, vectorised over stances through the 3x3 normal equations
of the centred feet), ``np_ik`` (the knee-up IK of ``hexfeat.robot.kinematics``, vectorised
over legs and stances). Each baseline is checked against hexfeat once, outside timing.

Cases:

4a. one leveling of six feet. Target: median <= 3 us through Python (<= 1 us in the
    core: ``cargo bench -p hexfeat-core --bench kinematics``).
4b. 100 000 stances of six feet leveled. Target: >= 1 M stances/s.
4c. IK of one stance (18 joints). Target: <= 1 us in the core; through Python for context.
4d. IK of 100 000 stances (1.8 M joints), for the rate.
"""

from __future__ import annotations

import numpy as np
import pytest
from bench_meta import tag

# the one-stance baseline is the tests' NumPy reference of docs/math.md §4
from reference import ref_level_body as np_level

import hexfeat

N_BATCH = 100_000

COXA, FEMUR, TIBIA = 0.052, 0.066, 0.133


def np_level_batch(p: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """Spec §4 over (n, k, 3) feet: plane from the centred 2x2 normal equations."""
    mean = p.mean(axis=1)
    d = p - mean[:, None, :]
    sxx = np.einsum("nk,nk->n", d[..., 0], d[..., 0])
    sxy = np.einsum("nk,nk->n", d[..., 0], d[..., 1])
    syy = np.einsum("nk,nk->n", d[..., 1], d[..., 1])
    sxz = np.einsum("nk,nk->n", d[..., 0], d[..., 2])
    syz = np.einsum("nk,nk->n", d[..., 1], d[..., 2])
    det = sxx * syy - sxy * sxy
    a = (syy * sxz - sxy * syz) / det
    b = (sxx * syz - sxy * sxz) / det
    c = mean[:, 2] - a * mean[:, 0] - b * mean[:, 1]
    one, zero = np.ones_like(a), np.zeros_like(a)
    bx = np.stack([one, zero, a], axis=-1)
    by = np.stack([-a * b, a * a + 1, b], axis=-1)
    bz = np.stack([-a, -b, one], axis=-1)
    nx, ny, nz = (np.linalg.norm(v, axis=-1) for v in (bx, by, bz))
    rot = np.stack([bx / nx[:, None], by / ny[:, None], bz / nz[:, None]], axis=-1)
    k = p.shape[1]
    s = p.sum(axis=1)
    t = np.stack(
        [
            (s[:, 0] + a * s[:, 2]) / (k * nx),
            (-a * b * s[:, 0] + (a * a + 1) * s[:, 1] + b * s[:, 2]) / (k * ny),
            c / nz + h,
        ],
        axis=-1,
    )
    leveled = np.einsum("nki,nij->nkj", p, rot) - t[:, None, :]
    return rot, t, leveled, np.stack([a, b, c], axis=-1)


def np_ik(robot: hexfeat.Hexapod, p: np.ndarray) -> np.ndarray:
    """Knee-up IK of (..., 6, 3) targets, vectorised (no limit checks)."""
    m = np.array([g.mount_xyz for g in robot.legs])
    yaw = np.array([g.mount_yaw for g in robot.legs])
    d = p - m
    c, s = np.cos(yaw), np.sin(yaw)
    lx = c * d[..., 0] + s * d[..., 1]
    ly = c * d[..., 1] - s * d[..., 0]
    q1 = np.arctan2(ly, lx)
    r = np.hypot(lx, ly) - COXA
    dz = d[..., 2]
    d2 = r * r + dz * dz
    dist = np.sqrt(d2)
    cos_beta = np.clip((FEMUR**2 + d2 - TIBIA**2) / (2 * FEMUR * dist), -1, 1)
    cos_knee = np.clip((FEMUR**2 + TIBIA**2 - d2) / (2 * FEMUR * TIBIA), -1, 1)
    q2 = np.arctan2(dz, r) + np.arccos(cos_beta)
    q3 = -np.arcsin(cos_knee)
    return np.stack([q1, q2, q3], axis=-1)


@pytest.fixture(scope="module")
def robot() -> hexfeat.Hexapod:
    return hexfeat.Hexapod()


@pytest.fixture(scope="module")
def stances(robot: hexfeat.Hexapod) -> tuple[np.ndarray, np.ndarray]:
    """(angles, feet) of N_BATCH reachable knee-up stances, checked against the baselines."""
    rng = np.random.default_rng(0)
    q = np.stack(
        [
            rng.uniform(-0.5, 0.5, (N_BATCH, 6)),
            rng.uniform(-0.2, 0.6, (N_BATCH, 6)),
            rng.uniform(-0.6, 0.3, (N_BATCH, 6)),
        ],
        axis=-1,
    )
    feet = robot.fk(q)
    np.testing.assert_allclose(robot.ik(feet), q, atol=1e-9)
    np.testing.assert_allclose(np_ik(robot, feet[:1000]), q[:1000], atol=1e-9)
    r = hexfeat.level_body_batch(feet[:1000])
    want = np_level_batch(feet[:1000], 0.1)
    for got, ref in zip(r, want, strict=True):
        np.testing.assert_allclose(got, ref, atol=1e-10)
    one = np_level(feet[0], 0.1)
    for got, ref in zip(hexfeat.level_body(feet[0]), one, strict=True):
        np.testing.assert_allclose(got, ref, atol=1e-12)
    return q, feet


# --- 4a: one leveling ---------------------------------------------------------------------

LEVEL_ONE = dict(group="4a level_body_1", min_time=0.0002, warmup=True)
LEVEL_ONE_CASE = "level_body: one stance of 6 feet"


def _tag_level_one(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        LEVEL_ONE_CASE,
        impl,
        unit="stance",
        target="median ≤ 3 µs (Python)",
        target_max_median_s=3e-6,
        label=label,
    )


@pytest.mark.benchmark(**LEVEL_ONE)
def test_level_one_hexfeat(benchmark, stances):
    _tag_level_one(benchmark, "hexfeat", "hexfeat.level_body")
    feet = np.ascontiguousarray(stances[1][0])
    benchmark(hexfeat.level_body, feet, 0.1)


@pytest.mark.benchmark(**LEVEL_ONE)
def test_level_one_baseline(benchmark, stances):
    _tag_level_one(benchmark, "baseline", "np_level (np.linalg.lstsq)")
    feet = np.ascontiguousarray(stances[1][0])
    benchmark(np_level, feet, 0.1)


# --- 4b: batch leveling -------------------------------------------------------------------

LEVEL_BATCH = dict(group="4b level_body_batch_100k", warmup=True)
LEVEL_BATCH_CASE = "level_body_batch: 100 000 stances of 6 feet"


def _tag_level_batch(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        LEVEL_BATCH_CASE,
        impl,
        items=N_BATCH,
        unit="stance",
        target="≥ 1 M stances/s",
        target_min_rate=1e6,
        label=label,
    )


@pytest.mark.benchmark(**LEVEL_BATCH)
def test_level_batch_hexfeat(benchmark, stances):
    _tag_level_batch(benchmark, "hexfeat", "hexfeat.level_body_batch")
    out = benchmark(hexfeat.level_body_batch, stances[1], 0.1)
    assert out.rotation.shape == (N_BATCH, 3, 3)


@pytest.mark.benchmark(**LEVEL_BATCH)
def test_level_batch_baseline(benchmark, stances):
    _tag_level_batch(benchmark, "baseline", "np_level_batch (vectorised normal equations)")
    out = benchmark(np_level_batch, stances[1], 0.1)
    assert out[0].shape == (N_BATCH, 3, 3)


# --- 4c: IK of one stance -----------------------------------------------------------------

IK_ONE = dict(group="4c ik_18_joints", min_time=0.0002, warmup=True)
IK_ONE_CASE = "Hexapod.ik: one stance (18 joints)"


def _tag_ik_one(benchmark, impl: str, label: str) -> None:
    tag(
        benchmark,
        IK_ONE_CASE,
        impl,
        unit="stance",
        target="median ≤ 1 µs (core; Python for context)",
        label=label,
    )


@pytest.mark.benchmark(**IK_ONE)
def test_ik_one_hexfeat(benchmark, robot, stances):
    _tag_ik_one(benchmark, "hexfeat", "hexfeat.Hexapod.ik")
    feet = np.ascontiguousarray(stances[1][0])
    benchmark(robot.ik, feet)


@pytest.mark.benchmark(**IK_ONE)
def test_ik_one_baseline(benchmark, robot, stances):
    _tag_ik_one(benchmark, "baseline", "np_ik (vectorised over legs)")
    feet = np.ascontiguousarray(stances[1][0])
    benchmark(np_ik, robot, feet)


# --- 4d: IK of 100 000 stances ------------------------------------------------------------

IK_BATCH = dict(group="4d ik_100k_stances", warmup=True)
IK_BATCH_CASE = "Hexapod.ik: 100 000 stances (1.8 M joints)"


def _tag_ik_batch(benchmark, impl: str, label: str) -> None:
    tag(benchmark, IK_BATCH_CASE, impl, items=N_BATCH, unit="stance", label=label)


@pytest.mark.benchmark(**IK_BATCH)
def test_ik_batch_hexfeat(benchmark, robot, stances):
    _tag_ik_batch(benchmark, "hexfeat", "hexfeat.Hexapod.ik")
    out = benchmark(robot.ik, stances[1])
    assert out.shape == (N_BATCH, 6, 3)


@pytest.mark.benchmark(**IK_BATCH)
def test_ik_batch_baseline(benchmark, robot, stances):
    _tag_ik_batch(benchmark, "baseline", "np_ik (vectorised)")
    out = benchmark(np_ik, robot, stances[1])
    assert out.shape == (N_BATCH, 6, 3)
