"""The rough courses (geometry checked by MuJoCo's own ray casts), the simulator bus,
the contact scoring on a hand-made walk, and a short smoke walk of each gait."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")
import mujoco

from hexfeat.errors import ConfigError
from hexfeat.robot.kinematics import Hexapod
from hexfeat.robot.mrva import ServoBus, StepRecord, neutral_stance
from hexfeat.sim.robot import build_mjcf
from hexfeat.sim.rough import (
    BLOCK_STEP_M,
    OBSTACLE_X_M,
    RoughRun,
    SimBus,
    StartPose,
    block_heights,
    contact_rates,
    draw_start,
    make_course,
    score_descents,
    slip_per_step,
    slip_summary,
    walk_course,
)

STAND = Hexapod().ik(neutral_stance()).reshape(18)


def _ray_height(bus: SimBus, x: float, y: float) -> float:
    """Ground height at (x, y) by MuJoCo's ray cast from 1 m up (robot geoms excluded)."""
    geomid = np.zeros(1, dtype=np.int32)
    pnt = np.array([x, y, 1.0])
    vec = np.array([0.0, 0.0, -1.0])
    # geomgroup None, flg_static 1, bodyexclude: the robot's root body
    body = mujoco.mj_name2id(bus.model, mujoco.mjtObj.mjOBJ_BODY, "body")
    d = mujoco.mj_ray(bus.model, bus.data, pnt, vec, None, 1, body, geomid)
    return 1.0 - d


def _bus(name: str, seed: int = 0) -> SimBus:
    # robot far to the side so rays down the course do not hit it
    return SimBus(make_course(name, seed), StartPose(y_m=0.0), STAND)


@pytest.mark.parametrize("angle", [10, 20])
def test_slope_has_the_stated_angle(angle):
    bus = _bus(f"slope{angle}")
    x0 = OBSTACLE_X_M
    h1, h2 = _ray_height(bus, x0 + 0.2, 0.3), _ray_height(bus, x0 + 0.6, 0.3)
    assert math.degrees(math.atan2(h2 - h1, 0.4)) == pytest.approx(angle, abs=0.01)
    # flat before it, the level top after 0.9 m of slope surface
    assert _ray_height(bus, x0 - 0.1, 0.3) == pytest.approx(0.0, abs=1e-9)
    top = 0.9 * math.sin(math.radians(angle))
    assert _ray_height(bus, x0 + 0.9 * math.cos(math.radians(angle)) + 0.2, 0.3) == (
        pytest.approx(top, abs=1e-6)
    )
    # the course's own height function agrees with MuJoCo
    course = make_course(f"slope{angle}")
    for x in (0.1, 0.4, 0.7, 1.3):
        assert course.height_at(x, 0.3) == pytest.approx(_ray_height(bus, x, 0.3), abs=1e-6)


def test_stairs_rise_4_cm_per_12_cm_tread():
    bus = _bus("stairs")
    heights = [_ray_height(bus, OBSTACLE_X_M + 0.12 * k + 0.06, -0.3) for k in range(8)]
    np.testing.assert_allclose(np.diff([0.0, *heights]), 0.04, atol=1e-9)


def test_blocks_are_10_cm_squares_of_3_to_15_cm():
    course = make_course("blocks", seed=3)
    blocks = [b for b in course.boxes if b.name.startswith("block")]
    assert len(blocks) == 100
    heights = np.array([2 * b.half[2] for b in blocks])
    assert heights.min() >= 0.03 and heights.max() <= 0.15
    assert heights.max() - heights.min() > 0.05  # a real spread, not one height
    for b in blocks:
        assert b.half[:2] == pytest.approx((0.05, 0.05))
    bus = _bus("blocks", seed=3)
    for b in blocks[::7]:
        cx, cy, _ = b.center
        assert _ray_height(bus, cx, cy) == pytest.approx(2 * b.half[2], abs=1e-6)
    again = make_course("blocks", seed=3)
    other = make_course("blocks", seed=4)
    assert again.boxes == course.boxes and other.boxes != course.boxes


def _side_steps(h):
    """Height differences (m) of every pair of blocks sharing a side, and of the first
    row with the floor before it."""
    return np.concatenate(
        [np.abs(np.diff(h, axis=0)).ravel(), np.abs(np.diff(h, axis=1)).ravel(), h[0]]
    )


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_paper_rule_blocks_differ_by_at_most_the_legs_reach_from_their_neighbours(seed):
    course = make_course("blocks", seed)
    bus = _bus("blocks", seed)
    # heights as MuJoCo sees them: a ray down the centre of every block
    h = np.array(
        [
            [
                _ray_height(bus, OBSTACLE_X_M + (i + 0.5) * 0.1, (j + 0.5 - 5) * 0.1)
                for j in range(10)
            ]
            for i in range(10)
        ]
    )
    assert h.min() >= 0.03 - 1e-9 and h.max() <= 0.15 + 1e-9
    assert _side_steps(h).max() <= BLOCK_STEP_M + 1e-6
    assert h.max() - h.min() > 0.05  # a real field, not one height
    assert course.params["neighbour_step_max_m"] == BLOCK_STEP_M == 0.04
    # the course beyond the paper keeps independent draws: neighbours 12 cm apart happen
    beyond = block_heights(seed, rule=False)
    assert _side_steps(beyond).max() > 0.08
    assert make_course("blocks_beyond", seed).name == "blocks_beyond"
    np.testing.assert_allclose(
        sorted(2 * b.half[2] for b in make_course("blocks_beyond", seed).boxes[1:]),
        np.sort(beyond.ravel()),
    )


def test_slip_per_step_by_hand():
    force = np.zeros((100, 6))
    force[:, :] = 5.0
    force[:, 4] = 0.0  # RL never on the ground: not measured
    feet = np.zeros((100, 6, 3))
    # during FL's step (t 0.2 .. 1.0) FR slides 6 mm back and ML 4 mm sideways
    feet[30:, 1, 0] = -0.006
    feet[30:, 2, 1] = 0.004
    rec = StepRecord("FL", 0.2, t_descend_s=0.5, t_level_s=0.8, t_end_s=1.0)
    run = _fake_run([rec], force)
    run.log["foot_xyz_m"] = feet
    (s,) = slip_per_step(run)
    # measured feet: FR, ML, MR, RR (FL is stepping, RL in the air)
    assert s["feet"] == 4
    assert s["slip_x_m"] == pytest.approx(-0.006 / 4)
    assert s["slip_m"] == pytest.approx((0.006 + 0.004) / 4)
    summ = slip_summary([s])
    assert summ["slip_x_mm_mean"] == pytest.approx(-1.5) and summ[
        "slip_mm_median"
    ] == pytest.approx(2.5)


def test_sim_bus_logs_the_feet_where_mujoco_puts_them():
    bus = _bus("flat")
    bus.write(STAND)
    bus.wait(0.3)
    feet = bus.log_arrays()["foot_xyz_m"]
    assert feet.shape == (15, 6, 3)
    fid = mujoco.mj_name2id(bus.model, mujoco.mjtObj.mjOBJ_GEOM, "MR_foot")
    np.testing.assert_allclose(feet[-1, 3], bus.data.geom_xpos[fid])
    # standing: every foot sphere rests on the floor (its centre one radius up)
    radius = bus.model.geom_size[fid, 0]
    np.testing.assert_allclose(feet[-1, :, 2], radius, atol=2e-3)


def test_regular_pentapod_smoke_walk_on_flat_ground_moves_forward_without_feeling():
    run = walk_course(make_course("flat"), "regular", StartPose(), seconds=6.0)
    assert [r.leg for r in run.records[:6]] == ["FL", "RR", "ML", "FR", "RL", "MR"]
    assert {r.outcome for r in run.records} == {"fixed"}
    assert run.progress_m > 0.05
    assert all(c.pitch == 0.0 for r in run.records if (c := r.correction) is not None)


def test_the_terrain_demos_model_is_unchanged_without_course_geoms():
    assert build_mjcf([], free=False, body_height_m=0.3) == build_mjcf(
        [], free=False, body_height_m=0.3, course_geoms=()
    )
    assert "ramp" in build_mjcf(
        [], free=False, body_height_m=0.3, course_geoms=[make_course("slope10").boxes[1].xml()]
    )


def test_sim_bus_is_a_servo_bus_and_reads_back_its_goals():
    bus = _bus("flat")
    assert isinstance(bus, ServoBus)
    bus.write(STAND)
    bus.wait(0.5)
    reading = bus.read()
    assert reading.t_s == pytest.approx(0.5)
    # standing still: every servo within a few ticks (0.29° each) of its goal (the load
    # sags the femur and tibia by ~3: the compliance slope, 32 ticks at stall torque)
    assert np.abs(reading.positions_rad - bus.goals).max() < math.radians(5 * 0.29)
    log = bus.log_arrays()
    assert log["t_s"].shape == (25,) and log["leg_force_n"].shape == (25, 6)
    # all six feet carry the robot's ~2 kg at the end
    assert log["leg_force_n"][-1].sum() == pytest.approx(2.02 * 9.81, rel=0.1)


def _fake_run(records, force):
    t = np.arange(force.shape[0]) * 0.02
    log = {
        "t_s": t,
        "body_xyz_m": np.zeros((t.size, 3)),
        "roll": np.zeros(t.size),
        "pitch": np.zeros(t.size),
        "yaw": np.zeros(t.size),
        "leg_force_n": force,
        "belly_force_n": np.zeros(t.size),
        "foot_xyz_m": np.zeros((t.size, 6, 3)),
    }
    return RoughRun("flat", "adaptive", 0, StartPose(), False, 0.0, 0.0, 4, log, records)


def test_descents_are_scored_against_true_contacts_by_hand():
    force = np.zeros((200, 6))
    force[20:, 0] = 5.0  # FL touches at t = 0.40
    force[70:, 5] = 5.0  # RR touches at t = 1.40
    force[150:, 3] = 5.0  # MR touches at t = 3.00, after its descent ended
    recs = [
        StepRecord("FL", 0.0, t_descend_s=0.2, t_level_s=0.8, outcome="contact", t_contact_s=0.5),
        StepRecord("RR", 1.0, t_descend_s=1.2, t_level_s=1.8, outcome="contact", t_contact_s=1.3),
        StepRecord("ML", 2.0, t_descend_s=2.2, t_level_s=2.8, outcome="no_ground"),
        StepRecord("MR", 2.0, t_descend_s=2.2, t_level_s=3.2, outcome="no_ground"),
    ]
    scored = score_descents(_fake_run(recs, force))
    assert [s["verdict"] for s in scored] == ["hit", "false", "no_ground", "missed"]
    assert scored[0]["error_s"] == pytest.approx(0.1)
    rates = contact_rates(scored)
    assert rates["false_rate"] == pytest.approx(1 / 2)  # one of two detections
    assert rates["missed_rate"] == pytest.approx(1 / 2)  # one of two true contacts
    assert rates["timing_median_s"] == pytest.approx(0.1)


def test_bad_course_and_gait_names():
    with pytest.raises(ConfigError, match="course"):
        make_course("ice")
    with pytest.raises(ConfigError, match="gait"):
        walk_course(make_course("flat"), "wave", StartPose(), seconds=1.0)


def test_starts_are_small_random_offsets():
    poses = [draw_start(0, k) for k in range(20)]
    assert all(abs(p.x_m) <= 0.03 and abs(p.y_m) <= 0.05 for p in poses)
    assert all(abs(p.yaw_rad) <= math.radians(5) and 0 <= p.gait_phase < 1 for p in poses)
    assert draw_start(0, 1) == draw_start(0, 1) != draw_start(0, 2)


def test_tripod_smoke_walk_on_flat_ground_moves_forward():
    run = walk_course(make_course("flat"), "tripod", StartPose(), seconds=2.0)
    # 0.25 m/s nominal, ramped in over the first 0.9-s cycle
    assert run.progress_m > 0.2
    assert run.summary()["belly_contact_share"] == 0.0


def test_adaptive_smoke_walk_on_flat_ground_moves_forward():
    run = walk_course(make_course("flat"), "adaptive", StartPose(), seconds=8.0)
    assert run.steps >= 6
    assert [r.leg for r in run.records[:6]] == ["FL", "RR", "ML", "FR", "RL", "MR"]
    # a sixth of the 6-cm stride per step, less what the feet lose
    assert run.progress_m > 0.02
    assert run.summary()["belly_contact_share"] == 0.0
    scored = score_descents(run)
    assert sum(s["verdict"] == "hit" for s in scored) >= len(scored) - 1


def test_experiment_table_and_json_on_a_tiny_run():
    from hexfeat.sim.rough_experiment import format_table, run_experiment, run_json, table_rows

    runs = run_experiment(
        1, 0, courses=("flat",), adaptive_s=3.0, regular_s=3.0, tripod_s=1.5, show=False
    )
    assert [(r.course, r.gait, r.start) for r in runs] == [
        ("flat", "tripod", 0),
        ("flat", "regular", 0),
        ("flat", "adaptive", 0),
    ]
    rows = table_rows(runs)
    assert [(r["gait"], r["starts"]) for r in rows] == [
        ("tripod", 1),
        ("regular", 1),
        ("adaptive", 1),
    ]
    # the row's figures are the run's own
    assert rows[0]["progress_m_mean"] == runs[0].progress_m
    assert rows[2]["steps_mean"] == len(runs[2].records)
    assert rows[2]["slip_mm_median"] == runs[2].summary()["slip_mm_median"]
    assert rows[0]["slip_mm_median"] is None  # no pentapod steps to measure
    text = format_table(rows)
    assert text.count("\n") == 4 and "| flat | adaptive | 0/1 |" in text
    js = run_json(runs[2])
    assert js["outcomes"]["contact"] + js["outcomes"]["no_ground"] == len(runs[2].records)
    assert len(js["slip_per_step"]) == len(runs[2].records)
    assert run_json(runs[1])["outcomes"]["fixed"] == len(runs[1].records)
    assert len(js["track"]["t_s"]) == len(js["track"]["pitch_deg"]) > 10
    with pytest.raises(ConfigError, match="starts"):
        run_experiment(0, 0)
    with pytest.raises(ConfigError, match="gaits"):
        run_experiment(1, 0, gaits=("wave",))


def test_rough_terrain_usage_errors_are_one_line(capsys):
    from hexfeat.cli import main

    assert main(["rough-terrain", "--starts", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hexfeat rough-terrain:") and "--starts" in err
    assert err.count("\n") == 1
    assert main(["rough-terrain", "--seed", "-1"]) == 2


def test_a_walk_stops_when_the_robot_leaves_the_course_or_mujoco_flags_instability():
    # started beside the 2-m-wide course, the robot drops below the floor's top
    run = walk_course(make_course("flat"), "tripod", StartPose(y_m=1.3), seconds=3.0)
    assert run.fell and not run.crossed and not run.unstable
    assert run.time_s < 1.0 and run.summary()["fell"]
    # MuJoCo's own warning for bad velocities is what marks a walk unstable
    bus = _bus("flat")
    bus.write(STAND)
    bus.wait(0.1)
    assert not bus.unstable()
    bus.data.qvel[:] = 1e20
    bus.wait(0.02)
    assert bus.unstable()
