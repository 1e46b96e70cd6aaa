"""The simulated Puppy: gaits move as their parameters say, epochs, label only via physics."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from hexfeat.errors import InputError
from hexfeat.features.channels import cut_periods
from hexfeat.sim import puppy as P

FLAT = P.GroundParams("styrofoam", 0.9, softness_s=0.02)
FOIL = P.GroundParams("foil", 0.39)


def _run(gait: str, ground: P.GroundParams = FLAT, epochs: int = 3, seed: int = 1) -> P.PuppyRun:
    return P.simulate_puppy(ground, [gait] * epochs, seed=seed, heading_rad=0.3)


def _forward_m(r: P.PuppyRun) -> float:
    """Distance walked along the start heading after the first second."""
    d = r.body_xy_m[-1] - r.body_xy_m[50]
    h = float(r.yaw_rad[50])
    return float(d[0] * math.cos(h) + d[1] * math.sin(h))


def _yaw_deg(r: P.PuppyRun) -> float:
    return math.degrees(float(r.yaw_rad[-1] - r.yaw_rad[50]))


def test_hips_follow_the_1hz_sine_targets() -> None:
    r = _run("walk")
    # the commanded goals are the gait's sine, quantised to the servo's ticks
    want = P.hip_targets(P.GAITS["walk"], r.t)
    tick = 1.0 / P.servo.TICKS_PER_RAD
    assert np.max(np.abs(r.hip_goal - want)) <= 0.5 * tick + 1e-12
    hip = r.data["hip"][50:]
    for j in range(4):
        # the encoder follows the goal closely, and its spectrum peaks at 1 Hz
        assert np.corrcoef(hip[:, j], r.hip_goal[50:, j])[0, 1] > 0.95
        x = hip[:, j] - hip[:, j].mean()
        spec = np.abs(np.fft.rfft(x))
        f = np.fft.rfftfreq(x.size, 1.0 / P.SAMPLE_RATE_HZ)
        assert f[int(np.argmax(spec))] == pytest.approx(P.FREQUENCY_HZ, abs=0.11)
        # amplitude: half the peak-to-peak of the sine, within the servo's lag
        amp = 0.5 * (np.percentile(hip[:, j], 99) - np.percentile(hip[:, j], 1))
        assert amp == pytest.approx(P.GAITS["walk"].amplitude[j], rel=0.25)


def test_phase_lags_as_the_parameters_say() -> None:
    # bound: front pair in phase, hind pair in phase, hind a quarter cycle behind
    g = P.hip_targets(P.GAITS["bound"], np.arange(0, 2, 0.02))
    np.testing.assert_array_equal(g[:, 0], g[:, 1])
    np.testing.assert_array_equal(g[:, 2], g[:, 3])
    r = _run("bound", epochs=2)
    hip = r.data["hip"][50:]
    assert np.corrcoef(hip[:, 0], hip[:, 1])[0, 1] > 0.95
    assert np.corrcoef(hip[:, 2], hip[:, 3])[0, 1] > 0.95
    # a quarter-cycle lag: front and hind nearly uncorrelated (cos 90 deg = 0)
    assert abs(np.corrcoef(hip[:, 0], hip[:, 2])[0, 1]) < 0.3
    # pace: lateral pairs in phase, left and right in antiphase
    p = P.hip_targets(P.GAITS["pace"], np.arange(0, 2, 0.02))
    assert np.corrcoef(p[:, 0], p[:, 2])[0, 1] == pytest.approx(1.0)
    assert np.corrcoef(p[:, 0], p[:, 1])[0, 1] == pytest.approx(-1.0)


@pytest.mark.parametrize("ground", [FLAT, FOIL], ids=["styrofoam", "foil"])
def test_each_gait_moves_as_named(ground: P.GroundParams) -> None:
    for gait in ("walk", "crawl"):
        assert _forward_m(_run(gait, ground)) > 0.1, gait
    # the bound's 6-cm legs slip on the foil (friction 0.39): forward, but only by cm
    assert _forward_m(_run("bound", ground)) > (0.1 if ground is FLAT else 0.005)
    assert _forward_m(_run("trot_back", ground)) < -0.1
    assert _yaw_deg(_run("turn_left", ground)) > 5.0
    assert _yaw_deg(_run("turn_right", ground)) < -5.0
    assert _yaw_deg(_run("bound_left", ground)) > _yaw_deg(_run("bound_right", ground)) + 10.0


def test_knees_are_passive_springs() -> None:
    r = _run("bound", epochs=2)
    knee = r.data["knee"]
    # standing on the springs, the knees sit near their rest angles and swing with the gait
    assert np.all(np.sign(knee.mean(axis=0)) == np.array([-1, -1, 1, 1]))
    assert np.all(knee.std(axis=0) > 0.01)
    # the feet carry the robot's weight on average (touch sensors, N)
    weight = 9.81 * (P.BODY_MASS_KG + 4 * (P.THIGH_MASS_KG + P.SHANK_MASS_KG + 0.005))
    total = r.data["pressure"].sum(axis=1).mean()
    assert total == pytest.approx(weight, rel=0.5)
    # the accelerometer at rest reads gravity upwards
    assert r.data["acc"][:, 2].mean() == pytest.approx(9.81, rel=0.15)


def test_random_commands_are_low_passed() -> None:
    r = _run("random", epochs=2)
    assert 0.15 < float(r.hip_goal.std()) < 0.5
    # the command itself, over a long stretch: a 1 Hz second-order low-pass leaves
    # (1 + (f/1 Hz)^2)^-2 of the white noise's power, about 1 % above 3 Hz
    x = P._random_commands(20000, np.random.default_rng(0))
    assert float(x.std()) == pytest.approx(0.3)
    spec = np.abs(np.fft.rfft(x - x.mean(axis=0), axis=0)) ** 2
    f = np.fft.rfftfreq(x.shape[0], 1.0 / P.SAMPLE_RATE_HZ)
    share = spec[f > 3.0].sum(axis=0) / spec.sum(axis=0)
    assert np.all(share < 0.03)


def test_label_reaches_the_data_only_through_physics() -> None:
    sched = ["walk", "random", "bound"]
    a = P.simulate_puppy(P.GroundParams("rubber", 0.8, 0.06, 0.02, 0.02), sched, seed=3)
    b = P.simulate_puppy(P.GroundParams("foil", 0.8, 0.06, 0.02, 0.02), sched, seed=3)
    for s in P.MODALITIES:
        np.testing.assert_array_equal(a.data[s], b.data[s])
    # ...and a physical difference does change the data
    c = P.simulate_puppy(P.GroundParams("rubber", 0.39, 0.06, 0.02, 0.02), sched, seed=3)
    assert not np.array_equal(a.data["knee"], c.data["knee"])


def test_runs_of_a_ground_differ_physically() -> None:
    g0, g1 = P.draw_ground("cardboard", 0, 5), P.draw_ground("cardboard", 1, 5)
    assert g0.ridge_phase_m != g1.ridge_phase_m
    # the friction is the ground's, fixed: the skin's two directions (paper's footnote)
    for g in (g0, g1):
        assert g.friction_xy == (0.64, 1.10) and g.ridged
    assert P.draw_ground("rubber", 2, 5).friction_xy == (0.76, 0.91)
    assert P.draw_ground("styrofoam", 2, 5).friction_xy == (0.74, 1.06)
    assert P.draw_ground("foil", 3, 5).friction_xy == (0.39, 0.39)
    assert not P.draw_ground("styrofoam", 0, 5).ridged
    assert P.draw_ground("rubber", 0, 5).ridge_spacing_m > g0.ridge_spacing_m
    assert P.draw_ground("rubber", 0, 5) == P.draw_ground("rubber", 0, 5)


def test_schedule_changes_gait_every_epoch() -> None:
    s = P.draw_schedule(60.0, seed=2)
    assert len(s) == 30 and set(s) <= set(P.GAIT_NAMES)
    assert all(a != b for a, b in itertools.pairwise(s))
    assert len(set(s)) >= 6


def test_epoch_cutting_keeps_the_second_period() -> None:
    r = P.simulate_puppy(FLAT, ["walk", "bound", "crawl"], seed=4)
    seg = cut_periods(r.to_recording(), period_s=1.0, rate_hz=P.SAMPLE_RATE_HZ)
    # 3 epochs of 2 s: the second second of each, 50 samples at 50 Hz
    np.testing.assert_allclose(seg.start_times, [1.0, 3.0, 5.0])
    assert seg.labels == ["walk", "bound", "crawl"]
    np.testing.assert_array_equal(seg.lengths, [50, 50, 50])
    assert seg.channels[:5] == ["hip.FL", "hip.FR", "hip.HL", "hip.HR", "knee.FL"]
    assert len(seg.channels) == 18


def test_dataset_roundtrip(tmp_path: object) -> None:
    from pathlib import Path

    out = Path(str(tmp_path))
    dirs = P.simulate_puppy_dataset(out, 1, seed=1, seconds=4.0, grounds=["foil"], workers=1)
    assert len(dirs) == 1
    (rec,) = P.read_puppy_dataset(out)
    again = P.simulate_puppy_run("foil", 0, 1, 4.0)
    assert rec.meta["ground"] == "foil" and rec.meta["run"] == 0
    np.testing.assert_array_equal(rec.sensors[1].data, again.data["knee"])
    assert rec.label_values == again.schedule


def test_bad_input_is_refused() -> None:
    with pytest.raises(InputError, match="ground"):
        P.draw_ground("grass", 0, 0)
    with pytest.raises(InputError, match="schedule"):
        P.simulate_puppy(FLAT, ["gallop"])
    with pytest.raises(InputError, match="runs"):
        P.simulate_puppy_dataset("/nonexistent", 0)


def _model(ground: P.GroundParams) -> tuple[object, object]:
    import mujoco

    m = mujoco.MjModel.from_xml_string(P.puppy_mjcf(ground))
    d = mujoco.MjData(m)
    return m, d


def test_ridges_are_1_cm_high_by_mujoco_ray_casts() -> None:
    import mujoco

    g = P.draw_ground("cardboard", 0, 5)
    m, d = _model(g)
    mujoco.mj_forward(m, d)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "body")
    geom = np.zeros(1, dtype=np.int32)

    def height(x: float, y: float) -> float:
        pnt = np.array([x, y, 1.0])
        return 1.0 - mujoco.mj_ray(m, d, pnt, np.array([0.0, 0.0, -1.0]), None, 1, body, geom)

    # robot's body excluded; away from it at y = 1 m
    tops = [height(g.ridge_phase_m + k * g.ridge_spacing_m, 1.0) for k in range(-3, 4)]
    np.testing.assert_allclose(tops, 0.01, atol=1e-9)
    between = height(g.ridge_phase_m + 0.5 * g.ridge_spacing_m, 1.0)
    assert between == pytest.approx(0.0, abs=1e-9)
    # and the leg is 6 cm from hip to foot tip (thigh + shank + foot sphere radius)
    assert P.THIGH_M + P.SHANK_M == pytest.approx(0.06)


@pytest.mark.parametrize("name", ["cardboard", "styrofoam", "rubber"])
def test_feet_meet_the_ground_with_its_two_direction_friction(name: str) -> None:
    import mujoco

    g = P.draw_ground(name, 0, 5)
    lo, hi = P.GROUNDS[name][0]
    m, d = _model(g)
    mujoco.mj_step(m, d, nstep=500)  # fall and stand
    feet = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"foot_{leg}") for leg in P.LEGS}
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    seen = 0
    for c in d.contact[: d.ncon]:
        pair = {int(c.geom1), int(c.geom2)}
        assert pair & feet, "only the feet touch the ground"
        np.testing.assert_allclose(c.friction[:2], (lo, hi))
        if floor in pair:
            frame = np.asarray(c.frame).reshape(3, 3)
            # normal up; the first tangent (low friction) along y, the second along x
            np.testing.assert_allclose(np.abs(frame[0]), (0, 0, 1), atol=1e-9)
            np.testing.assert_allclose(np.abs(frame[1]), (0, 1, 0), atol=1e-9)
            np.testing.assert_allclose(np.abs(frame[2]), (1, 0, 0), atol=1e-9)
            seen += 1
    assert d.ncon >= 3 and (seen >= 1 or g.ridged)


# -- the paper's two setups ----------------------------------------------------------


def test_arena_walls_stand_where_the_setup_says_by_mujoco_ray_casts() -> None:
    import mujoco

    arena = P.SETUPS["real"].arena_m
    assert arena == (2.0, 1.0)
    m = mujoco.MjModel.from_xml_string(P.puppy_mjcf(FOIL, arena))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "body")
    geom = np.zeros(1, dtype=np.int32)

    def ray(p: tuple[float, float, float], v: tuple[float, float, float]) -> tuple[float, str]:
        dist = mujoco.mj_ray(m, d, np.array(p), np.array(v), None, 1, body, geom)
        return dist, str(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(geom[0])))

    # from beside the robot, 5 cm up: the walls' inner faces at x = +-1 m, y = +-0.5 m
    assert ray((0.0, 0.3, 0.05), (1.0, 0.0, 0.0)) == (pytest.approx(1.0, abs=1e-9), "wall_xp")
    assert ray((0.0, 0.3, 0.05), (-1.0, 0.0, 0.0)) == (pytest.approx(1.0, abs=1e-9), "wall_xm")
    assert ray((0.5, 0.0, 0.05), (0.0, 1.0, 0.0)) == (pytest.approx(0.5, abs=1e-9), "wall_yp")
    assert ray((0.5, 0.0, 0.05), (0.0, -1.0, 0.0)) == (pytest.approx(0.5, abs=1e-9), "wall_ym")
    # 10 cm high
    dist, name = ray((1.01, 0.0, 1.0), (0.0, 0.0, -1.0))
    assert name == "wall_xp" and dist == pytest.approx(1.0 - P.WALL_HEIGHT_M, abs=1e-9)
    # the open floor has none
    m0 = mujoco.MjModel.from_xml_string(P.puppy_mjcf(FOIL))
    names = {mujoco.mj_id2name(m0, mujoco.mjtObj.mjOBJ_GEOM, i) for i in range(m0.ngeom)}
    assert not any(str(n).startswith("wall") for n in names)


def test_distance_to_wall_by_hand() -> None:
    arena = (2.0, 1.0)
    assert P.distance_to_wall((0.0, 0.0), 0.0, arena) == pytest.approx(1.0)
    assert P.distance_to_wall((0.0, 0.0), math.pi / 2, arena) == pytest.approx(0.5)
    assert P.distance_to_wall((0.5, 0.0), math.pi, arena) == pytest.approx(1.5)
    # 45 degrees from the centre: the y wall at 0.5 / sin(45)
    assert P.distance_to_wall((0.0, 0.0), math.pi / 4, arena) == pytest.approx(0.5 * math.sqrt(2))


def test_a_robot_heading_at_a_near_wall_trots_back() -> None:
    # a 45-cm arena: the wall ahead of the start (heading 0) is 22.5 cm from the body's centre
    arena = (0.45, 0.45)
    r = P.simulate_puppy(FOIL, ["walk", "crawl"], seed=2, heading_rad=0.0, arena_m=arena)
    assert r.schedule[0] == "trot_back" and r.meta["trot_back_triggers"] >= 1
    tick = 1.0 / P.servo.TICKS_PER_RAD
    want = P.hip_targets(P.GAITS["trot_back"], r.t[:100])
    np.testing.assert_allclose(r.hip_goal[:100], want, atol=tick)
    # the recording's labels are the gaits run
    assert r.to_recording().label_values[0] == "trot_back"
    # without the trigger distance it walks as scheduled, into the wall
    r0 = P.simulate_puppy(
        FOIL, ["walk", "crawl"], seed=2, heading_rad=0.0, arena_m=arena, wall_trigger_m=0.0
    )
    assert r0.schedule == ["walk", "crawl"] and r0.meta["trot_back_triggers"] == 0
    # the walls hold the robot in
    assert np.all(np.abs(r.body_xy_m) < 0.225) and np.all(np.abs(r0.body_xy_m) < 0.225)
    with pytest.raises(InputError, match="arena_m"):
        P.simulate_puppy(FOIL, ["walk"], arena_m=(0.1, 1.0))


def test_setups_sensors_controls_and_grounds() -> None:
    real, sim = P.SETUPS["real"], P.SETUPS["sim"]
    assert real.modalities == ("knee", "pressure", "acc")
    assert sim.modalities == tuple(P.MODALITIES)
    assert "random" in real.controls and set(sim.controls) == set(P.GAITS)
    assert (real.table, sim.table) == ("Table 2", "Table 3")
    # 500 epochs per ground in both
    assert real.runs * real.seconds == sim.runs * sim.seconds == 1000.0
    r = P.simulate_puppy_run("cardboard", 0, 11, seconds=8.0, setup="sim")
    assert "random" not in r.schedule and r.meta["setup"] == "sim" and "arena_m" not in r.meta
    q = P.simulate_puppy_run("rubber", 0, 11, seconds=4.0, setup="real")
    assert q.meta["arena_m"] == [2.0, 1.0]
    # both setups run on the grounds' fixed two-direction friction
    assert q.ground.friction_xy == P.GROUNDS["rubber"][0]
    with pytest.raises(InputError, match="setup"):
        P.simulate_puppy_run("rubber", 0, 11, seconds=4.0, setup="lab")


def test_study_features_keep_the_setups_modalities(tmp_path: object) -> None:
    from pathlib import Path

    from hexfeat.cli.study import features

    out = Path(str(tmp_path))
    P.write_puppy_run(
        P.simulate_puppy_run("foil", 0, 3, seconds=6.0, setup="real"), out / "foil/run000"
    )
    X, names, grounds, gaits = features(out, P.SETUPS["real"].modalities)
    assert X.shape[1] == 11 * 19 and {n.split(".")[0] for n in names} == {"knee", "pressure", "acc"}
    assert grounds == ["foil"] * len(gaits) and len(gaits) == 3
