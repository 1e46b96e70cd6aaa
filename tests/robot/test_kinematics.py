"""Leg kinematics against rotation matrices in NumPy, MuJoCo's own forward kinematics
of the simulator model, and the simulator gait's inverse kinematics; batch leveling
against a NumPy implementation of docs/math.md §4."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import ref_level_body

import hexfeat
from hexfeat.sim.robot import COXA_M, FEMUR_M, FOOT_RADIUS_M, LEGS, TIBIA_M

LIMITS = np.array([[-1.4, 1.4], [-1.75, 1.75], [-2.5, 0.45]])


# --- independent reference: homogeneous transforms along the chain ----------------------


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _r_about(axis: np.ndarray, a: float) -> np.ndarray:
    """Rodrigues' rotation about a unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * (k @ k)


def _t(r: np.ndarray, p) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = p
    return m


def ref_fk(mount, yaw, q, coxa=COXA_M, femur=FEMUR_M, tibia=TIBIA_M) -> np.ndarray:
    minus_y = np.array([0.0, -1.0, 0.0])
    chain = (
        _t(_rz(yaw), mount)
        @ _t(_rz(q[0]), [0, 0, 0])
        @ _t(_r_about(minus_y, q[1]), [coxa, 0, 0])
        @ _t(_r_about(minus_y, q[2]), [femur, 0, 0])
    )
    return (chain @ np.array([0.0, 0.0, -tibia, 1.0]))[:3]


ANGLES = st.tuples(
    st.floats(-1.4, 1.4),
    st.floats(-1.75, 1.75),
    st.floats(-2.5, 0.45),
)


def test_phantomx_default_matches_the_simulator_figures():
    robot = hexfeat.Hexapod()
    assert robot.names == tuple(leg.name for leg in LEGS)
    for geo, leg in zip(robot.legs, LEGS, strict=True):
        assert geo.mount_xyz == (leg.x, leg.y, 0.0)
        assert geo.mount_yaw == pytest.approx(leg.yaw, abs=1e-15)
        assert (geo.coxa_m, geo.femur_m, geo.tibia_m) == (COXA_M, FEMUR_M, TIBIA_M)
        np.testing.assert_array_equal(geo.limits, LIMITS)


@settings(max_examples=80)
@given(q=st.lists(ANGLES, min_size=6, max_size=6))
def test_fk_against_rotation_matrices(q):
    robot = hexfeat.Hexapod()
    angles = np.array(q)
    feet = robot.fk(angles)
    want = np.array([ref_fk((g.x, g.y, 0.0), g.yaw, a) for g, a in zip(LEGS, angles, strict=True)])
    np.testing.assert_allclose(feet, want, atol=1e-14)
    for i, leg in enumerate(LEGS):
        np.testing.assert_allclose(hexfeat.leg_fk(angles[i], leg=leg.name), want[i], atol=1e-14)


def test_fk_of_a_custom_leg_against_rotation_matrices():
    leg = hexfeat.LegGeometry("X", (0.01, -0.02, 0.03), 0.7, 0.04, 0.08, 0.11)
    robot = hexfeat.Hexapod([leg])
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.0, 1.0, (50, 3))
    want = np.array([ref_fk(leg.mount_xyz, 0.7, a, 0.04, 0.08, 0.11) for a in q])
    np.testing.assert_allclose(robot.leg_fk("X", q), want, atol=1e-14)
    np.testing.assert_allclose(robot.fk(q[:, None, :])[:, 0], want, atol=1e-14)


@settings(max_examples=120)
@given(q=st.lists(ANGLES, min_size=6, max_size=6))
def test_fk_then_ik_recovers_the_foot_over_the_joint_ranges(q):
    robot = hexfeat.Hexapod()
    angles = np.array(q)
    feet = robot.fk(angles)
    for i, leg in enumerate(robot.names):
        try:
            back = robot.leg_ik(leg, feet[i])
        except hexfeat.ConfigError:
            # only a knee-down pose (|tibia| > pi/2) may have no knee-up twin in the limits
            assert math.cos(angles[i, 2]) < 1e-9
            continue
        np.testing.assert_allclose(robot.leg_fk(leg, back), feet[i], atol=1e-12)
        assert np.all(back >= LIMITS[:, 0] - 1e-9) and np.all(back <= LIMITS[:, 1] + 1e-9)
        assert math.cos(back[2]) >= -1e-12, "knee up"


def test_a_foot_behind_the_coxa_axis():
    # FR with the tibia folded back: the foot ends up on the body side of the coxa axis
    q = np.array([0.3, 0.0, -1.5])
    foot = hexfeat.leg_fk(q, leg="FR")
    np.testing.assert_allclose(hexfeat.leg_ik(foot, leg="FR"), q, atol=1e-9)


def knee_up_angles(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) joint angles inside the limits whose foot IK gives back: knee up
    (|tibia| < pi/2, the femur above the femur-foot line) and the foot in front of the
    coxa axis (else the coxa would have to turn by pi)."""
    out = np.empty((0, 3))
    while len(out) < n:
        q = rng.uniform([-1.4, -1.75, -1.55], [1.4, 1.75, 0.45], (4 * n, 3))
        radial = COXA_M + FEMUR_M * np.cos(q[:, 1]) + TIBIA_M * np.sin(q[:, 1] + q[:, 2])
        out = np.vstack([out, q[radial > 1e-3]])
    return out[:n]


def test_fk_then_ik_recovers_knee_up_angles():
    rng = np.random.default_rng(0)
    for leg in LEGS:
        q = knee_up_angles(rng, 300)
        feet = hexfeat.leg_fk(q, leg=leg.name)
        np.testing.assert_allclose(hexfeat.leg_ik(feet, leg=leg.name), q, atol=1e-8)


@settings(max_examples=80)
@given(
    r=st.floats(0.03, 0.19),
    elevation=st.floats(-1.2, 0.6),
    heading=st.floats(-1.3, 1.3),
    leg=st.sampled_from(LEGS),
)
def test_ik_then_fk_over_the_workspace(r, elevation, heading, leg):
    # A target at distance r from the femur joint, in the leg plane turned by `heading`.
    radial = COXA_M + r * math.cos(elevation)
    a = leg.yaw + heading
    target = np.array(
        [leg.x + radial * math.cos(a), leg.y + radial * math.sin(a), r * math.sin(elevation)]
    )
    try:
        q = hexfeat.leg_ik(target, leg=leg.name)
    except hexfeat.ConfigError as exc:
        assert "outside the joint limits" in str(exc) or "too close" in str(exc)
        return
    np.testing.assert_allclose(ref_fk((leg.x, leg.y, 0.0), leg.yaw, q), target, atol=1e-12)
    assert q[0] == pytest.approx(heading, abs=1e-12)
    # knee up: the knee lies above the femur-joint-to-foot line
    femur_dir = np.array([math.cos(q[1]), math.sin(q[1])])
    foot = np.array([r * math.cos(elevation), r * math.sin(elevation)])
    assert femur_dir[0] * foot[1] - femur_dir[1] * foot[0] <= 1e-12


def test_standing_pose_is_reachable_everywhere():
    robot = hexfeat.Hexapod()
    feet = np.array(
        [[g.x + 0.135 * math.cos(g.yaw), g.y + 0.135 * math.sin(g.yaw), -0.105] for g in LEGS]
    )
    q = robot.ik(feet)
    np.testing.assert_allclose(robot.fk(q), feet, atol=1e-12)
    np.testing.assert_allclose(q[:, 0], 0.0, atol=1e-12)


def test_ik_matches_the_simulator_gait():
    """The gait's own IK aims the foot centre (tibia minus the foot radius) knee up:
    with that tibia length, hexfeat's IK of the foot centres returns the gait's goals.
    (The gait's goals briefly exceed the tibia's 0.45 rad limit, which MuJoCo enforces;
    hence wide limits here.)"""
    WIDE = ((-3.0, 3.0), (-3.0, 3.0), (-3.0, 3.0))
    from hexfeat.sim.gait import TripodGait

    legs = [
        hexfeat.LegGeometry(
            g.name, (g.x, g.y, 0.0), g.yaw, tibia_m=TIBIA_M - FOOT_RADIUS_M, limits=WIDE
        )
        for g in LEGS
    ]
    robot = hexfeat.Hexapod(legs)
    gait = TripodGait()
    goals = np.array([gait.joint_goals(t, turn_rad_s=0.1) for t in np.linspace(0, 0.9, 37)])
    goals = goals.reshape(-1, 6, 3)
    centres = robot.fk(goals)
    np.testing.assert_allclose(robot.ik(centres), goals, atol=1e-9)
    # and the centres are where the gait put them: body height below the femur axes
    stance = centres[..., 2] < -gait.body_height_m + 1e-9
    assert stance.sum() >= goals.shape[0] * 3


def test_mujoco_forward_kinematics_agrees():
    mujoco = pytest.importorskip("mujoco")
    from hexfeat.sim.robot import build_mjcf

    model = mujoco.MjModel.from_xml_string(build_mjcf([], free=True, body_height_m=0.1))
    data = mujoco.MjData(model)
    robot = hexfeat.Hexapod()
    rng = np.random.default_rng(7)
    body = model.body("body").id
    for _ in range(40):
        q = rng.uniform(LIMITS[:, 0], LIMITS[:, 1], (6, 3))
        for i, leg in enumerate(LEGS):
            for j, part in enumerate(("coxa", "femur", "tibia")):
                data.qpos[model.jnt_qposadr[model.joint(f"{leg.name}_{part}").id]] = q[i, j]
        mujoco.mj_forward(model, data)
        r_body = data.xmat[body].reshape(3, 3)
        tips = []
        for leg in LEGS:
            g = model.geom(f"{leg.name}_foot").id
            # foot tip = sphere centre + radius along the tibia's -z
            tip = data.geom_xpos[g] + data.geom_xmat[g].reshape(3, 3) @ [0, 0, -FOOT_RADIUS_M]
            tips.append(r_body.T @ (tip - data.xpos[body]))
        # the MJCF prints its numbers with 6 significant digits (mount quaternions,
        # lengths), hence micrometres
        np.testing.assert_allclose(robot.fk(q), np.array(tips), atol=2e-6)


def test_batches_match_single_stances():
    robot = hexfeat.Hexapod()
    q = knee_up_angles(np.random.default_rng(1), 5000 * 6).reshape(5000, 6, 3)
    feet = robot.fk(q)
    assert feet.shape == (5000, 6, 3)
    for s in (0, 1234, 4999):
        np.testing.assert_array_equal(feet[s], robot.fk(q[s]))
        np.testing.assert_array_equal(feet[s, 2], robot.leg_fk("ML", q[s, 2]))
    back = robot.ik(feet)
    np.testing.assert_allclose(back, q, atol=1e-8)


def test_unreachable_targets_name_the_leg_and_the_target():
    robot = hexfeat.Hexapod()
    with pytest.raises(hexfeat.ConfigError, match=r"leg MR.*out of reach.*\(0\.5, 0\.5, 0\) m"):
        hexfeat.leg_ik([0.5, 0.5, 0.0], leg="MR")
    # within reach of the femur and tibia, but the coxa would have to turn past 1.4 rad
    with pytest.raises(hexfeat.ConfigError, match=r"leg FL.*coxa angle.*outside \[-1\.4, 1\.4\]"):
        hexfeat.leg_ik([0.12, 0.06 - 0.15, -0.1], leg="FL")
    # a batch names the first bad target: stance 1, leg RR = targets[11]
    feet = np.repeat(robot.fk(np.zeros((6, 3)))[None], 3, axis=0)
    feet[1, 5] = [-2.0, -2.0, 0.0]
    feet[2, 0] = [2.0, 2.0, 0.0]
    with pytest.raises(hexfeat.ConfigError, match=r"targets\[11\] \(leg RR\)"):
        robot.ik(feet)
    with pytest.raises(hexfeat.ConfigError, match="too close"):
        hexfeat.leg_ik([0.12 + 0.052 * math.cos(0.785398), 0.06 + 0.052 * 0.7071, 0.0])
    with pytest.raises(hexfeat.ConfigError, match="not a finite position"):
        hexfeat.leg_ik([np.nan, 0.0, 0.0])
    assert isinstance(hexfeat.ConfigError("x"), ValueError)


def test_bad_arguments():
    robot = hexfeat.Hexapod()
    with pytest.raises(hexfeat.ShapeError, match=r"angles: expected shape \(6, 3\)"):
        robot.fk(np.zeros((5, 3)))
    with pytest.raises(hexfeat.ShapeError, match="targets"):
        robot.ik(np.zeros(18))
    with pytest.raises(hexfeat.NonFiniteError, match="angles"):
        robot.fk(np.full((6, 3), np.inf))
    with pytest.raises(hexfeat.ShapeError, match=r"angles: expected shape \(3,\)"):
        hexfeat.leg_fk([0.0, 0.0])
    with pytest.raises(hexfeat.ConfigError, match="unknown leg 'XX'"):
        hexfeat.leg_fk([0.0, 0.0, 0.0], leg="XX")
    with pytest.raises(hexfeat.ConfigError, match="leg: index 6"):
        hexfeat.leg_fk([0.0, 0.0, 0.0], leg=6)
    with pytest.raises(hexfeat.ConfigError, match="femur"):
        hexfeat.Hexapod([hexfeat.LegGeometry("A", (0, 0, 0), 0.0, femur_m=0.0)])
    with pytest.raises(hexfeat.ConfigError, match="tibia limits"):
        hexfeat.Hexapod(
            [hexfeat.LegGeometry("A", (0, 0, 0), 0.0, limits=((-1, 1), (-1, 1), (1, -1)))]
        )
    with pytest.raises(hexfeat.ConfigError, match="unique"):
        leg = hexfeat.LegGeometry("A", (0, 0, 0), 0.0)
        hexfeat.Hexapod([leg, leg])
    with pytest.raises(hexfeat.ConfigError, match="hexapod"):
        hexfeat.leg_fk([0.0, 0.0, 0.0], hexapod="phantomx")  # type: ignore[arg-type]


def test_inputs_are_not_modified():
    robot = hexfeat.Hexapod()
    q = np.full((4, 6, 3), 0.1)
    q.flags.writeable = False
    feet = robot.fk(q)
    feet_copy = feet.copy()
    robot.ik(feet)
    np.testing.assert_array_equal(feet, feet_copy)
    np.testing.assert_array_equal(q, 0.1)
    # non-contiguous and integer input are accepted (copied)
    np.testing.assert_allclose(robot.fk(np.zeros((6, 6))[:, ::2]), robot.fk(np.zeros((6, 3))))
    np.testing.assert_allclose(hexfeat.leg_fk([0, 0, 0]), hexfeat.leg_fk([0.0, 0.0, 0.0]))


# --- batch leveling ------------------------------------------------------------------------


def test_level_body_batch_against_numpy():
    robot = hexfeat.Hexapod()
    rng = np.random.default_rng(5)
    n = 500
    q = np.stack(
        [
            rng.uniform(-0.4, 0.4, (n, 6)),
            rng.uniform(-0.3, 0.5, (n, 6)),
            rng.uniform(-1.0, 0.2, (n, 6)),
        ],
        axis=-1,
    )
    feet = robot.fk(q)
    r = hexfeat.level_body_batch(feet, height_m=0.12)
    assert r.rotation.shape == (n, 3, 3) and r.feet.shape == (n, 6, 3)
    for s in range(0, n, 37):
        rot, t, lev, plane = ref_level_body(feet[s], 0.12)
        np.testing.assert_allclose(r.rotation[s], rot, atol=1e-12)
        np.testing.assert_allclose(r.translation[s], t, atol=1e-12)
        np.testing.assert_allclose(r.feet[s], lev, atol=1e-12)
        np.testing.assert_allclose(r.plane[s], plane, atol=1e-12)
    # and with the single-stance function
    one = hexfeat.level_body(feet[3], height_m=0.12)
    np.testing.assert_allclose(r.rotation[3], one.rotation, atol=1e-15)


def test_level_body_batch_errors_name_the_stance():
    feet = np.zeros((4, 6, 3))
    feet[..., 0] = [0.2, 0.0, -0.2, 0.2, 0.0, -0.2]
    feet[..., 1] = [0.15, 0.2, 0.15, -0.15, -0.2, -0.15]
    feet[..., 2] = -0.1
    feet_before = feet.copy()
    assert hexfeat.level_body_batch(feet).feet.shape == (4, 6, 3)
    np.testing.assert_array_equal(feet, feet_before)
    bad = feet.copy()
    bad[2, 1, 2] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match=r"feet\[2\]"):
        hexfeat.level_body_batch(bad)
    line = feet.copy()
    line[1, :, 1] = 0.0
    with pytest.raises(hexfeat.InputError, match=r"feet\[1\].*collinear"):
        hexfeat.level_body_batch(line)
    with pytest.raises(hexfeat.ShapeError, match="at least 3 feet"):
        hexfeat.level_body_batch(feet[:, :2])
    with pytest.raises(hexfeat.ShapeError, match=r"feet: expected a 3-D array"):
        hexfeat.level_body_batch(feet[0])
    with pytest.raises(hexfeat.NonFiniteError, match="height_m"):
        hexfeat.level_body_batch(feet, height_m=float("nan"))
    assert hexfeat.level_body_batch(np.zeros((0, 6, 3))).rotation.shape == (0, 3, 3)
