"""The MuJoCo simulator: determinism, servo quantisation, read timing, terrain physics."""

from __future__ import annotations

import inspect
from dataclasses import replace
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("mujoco")

from scipy.interpolate import PchipInterpolator

from hexfeat.errors import InputError
from hexfeat.evaluation.plots import gait_phase_deg
from hexfeat.io.recording import Recording, read_dataset
from hexfeat.sim import (
    FRONT_SERVOS,
    SITE_RADIUS_M,
    WALKING_TERRAINS,
    LocationParams,
    RunPose,
    SimConfig,
    Simulation,
    dataset,
    draw_location,
    draw_run_pose,
    heightfield,
    servo,
    simulate_course,
    simulate_dataset,
    simulate_location,
    simulate_run,
)
from hexfeat.sim.gait import TripodGait
from hexfeat.sim.simulate import _walk_length

SECONDS = 6.0


@pytest.fixture(scope="module")
def concrete() -> LocationParams:
    return draw_location("concrete", 0, seed=5)


@pytest.fixture(scope="module")
def concrete_rec(concrete: LocationParams) -> Recording:
    return simulate_location(concrete, SECONDS, seed=11)


def test_deterministic_per_seed(concrete: LocationParams, concrete_rec: Recording) -> None:
    again = simulate_location(concrete, SECONDS, seed=11)
    np.testing.assert_array_equal(again.t, concrete_rec.t)
    np.testing.assert_array_equal(again.goal, concrete_rec.goal)
    np.testing.assert_array_equal(again.actual, concrete_rec.actual)
    other = simulate_location(concrete, SECONDS, seed=12)
    assert not np.array_equal(other.t, concrete_rec.t)
    assert draw_location("mulch", 2, seed=1) == draw_location("mulch", 2, seed=1)
    assert draw_location("mulch", 2, seed=1) != draw_location("mulch", 3, seed=1)


def test_servo_quantisation(concrete_rec: Recording) -> None:
    for a in (concrete_rec.goal, concrete_rec.actual):
        assert np.all(a == np.rint(a))
        assert a.min() >= 0 and a.max() <= 1023
    # Every servo moves: many distinct tick values.
    assert all(len(np.unique(concrete_rec.goal[:, s])) > 20 for s in range(6))
    # Tick scale: 1023 ticks over 300 degrees, 512 at the centre.
    assert servo.angle_to_ticks(0.0) == 512
    assert servo.angle_to_ticks(np.radians(150.0)) == 1023
    assert servo.angle_to_ticks(np.radians(-150.0)) == 0
    assert servo.angle_to_ticks(np.radians(10.0)) - 512 == round(10 / 300 * 1023)
    assert servo.KP_NM_PER_RAD * np.radians(32 * 300 / 1023) == pytest.approx(1.5)


def test_read_timing(concrete_rec: Recording) -> None:
    t = concrete_rec.t
    assert t.shape == (concrete_rec.n_samples, 6)
    assert concrete_rec.n_samples == pytest.approx(SECONDS * 20, abs=1)
    d = np.diff(t, axis=0)
    assert np.all(d > 0), "read times strictly increasing per servo"
    assert np.median(d) == pytest.approx(0.05, abs=0.002)
    assert 0.0005 < float(np.std(d[:, 0])) < 0.01, "serial-bus jitter present but small"
    # Servos are read one after another within a poll.
    assert np.all(np.diff(t, axis=1) > 0)
    assert float(np.median(np.diff(t, axis=1))) == pytest.approx(0.0007, abs=2e-4)
    assert concrete_rec.meta["servos"] == list(FRONT_SERVOS)


def _phase_profile(rec: Recording, servo_index: int, bins: int = 16) -> npt.NDArray[np.float64]:
    fs = 100.0
    tr, ts = rec.t[:, 0], rec.t[:, servo_index]
    grid = np.arange(max(tr[0], ts[0]), min(tr[-1], ts[-1]), 1 / fs)
    phi = gait_phase_deg(PchipInterpolator(tr, rec.goal[:, 0])(grid), fs)
    err = PchipInterpolator(ts, rec.actual[:, servo_index] - rec.goal[:, servo_index])(grid)
    ok = np.isfinite(phi)
    b = np.minimum((phi[ok] * bins / 360).astype(int), bins - 1)
    return np.array([err[ok][b == k].mean() for k in range(bins)])


def test_gait_reference_one_minimum_per_cycle(concrete_rec: Recording) -> None:
    fs = 100.0
    t = concrete_rec.t[:, 0]
    grid = np.arange(t[0], t[-1], 1 / fs)
    g = PchipInterpolator(t, concrete_rec.goal[:, 0])(grid)
    phi = gait_phase_deg(g, fs)
    wraps = int(np.sum(np.diff(phi[np.isfinite(phi)]) < -180))
    cycles = (grid[-1] - grid[0]) / 0.9
    assert abs(wraps - cycles) <= 1.5
    # The walk covers about 25 cm/s.
    assert concrete_rec.meta["distance_m"] / concrete_rec.duration_s == pytest.approx(0.25, rel=0.2)


def test_terrain_parameters_reach_the_model() -> None:
    cfg = SimConfig()
    a = draw_location("concrete", 0, seed=1)
    b = draw_location("grass", 0, seed=1)
    sim = Simulation([a, b], [2.0, 2.0], free=False, config=cfg)
    m = sim.model
    gid = [m.geom("patch0").id, m.geom("patch1").id]
    for g, p in zip(gid, (a, b), strict=True):
        assert m.geom_friction[g][0] == pytest.approx(p.friction, rel=1e-5)
        np.testing.assert_allclose(m.geom_solref[g], p.solref, rtol=1e-5)
        np.testing.assert_allclose(m.geom_solimp[g][:3], p.solimp, rtol=1e-5)
        assert m.geom_priority[g] > m.geom_priority[m.geom("FL_foot").id]
    assert m.geom_solref[gid[1]][0] > 5 * m.geom_solref[gid[0]][0]
    # The heightfield holds the generated ground (rocks: centimetre stones).
    r = draw_location("rocks", 0, seed=1)
    sim_r = Simulation([r], [2.0], free=False, config=cfg)
    elev = float(sim_r.model.hfield_size[0][2])
    data = np.asarray(sim_r.model.hfield_data) * elev
    np.testing.assert_allclose(
        data.reshape(sim_r.patches[0].heights_m.shape), sim_r.patches[0].heights_m, atol=1e-6
    )
    assert np.ptp(data) > 0.02


def test_soft_ground_changes_servo_error() -> None:
    """Compliant ground shifts the coxa servos' mean error (the stance feet sink and
    push sideways differently); two runs at one concrete site agree far better."""
    soft = LocationParams(
        "grass", "soft-test", seed=3, friction=0.9, solref=(0.05, 0.4), solimp=(0.5, 0.95, 0.015)
    )
    concrete = draw_location("concrete", 0, seed=5)
    base = simulate_location(concrete, 12.0, seed=11)
    same = simulate_location(concrete, 12.0, seed=21)
    soft_rec = simulate_location(soft, 12.0, seed=11)
    coxas = [0, 3]

    def mean_err(r: Recording) -> npt.NDArray[np.float64]:
        return np.asarray((r.actual - r.goal)[:, coxas].mean(axis=0), dtype=np.float64)

    within = float(np.abs(mean_err(same) - mean_err(base)).sum())
    between = float(np.abs(mean_err(soft_rec) - mean_err(base)).sum())
    assert between > 3 * within + 0.5, (between, within)


def test_free_robot_is_held(concrete_rec: Recording) -> None:
    rec = simulate_location(draw_location("free", 0, seed=1), 3.0, seed=1)
    assert rec.terrain == "free" and rec.meta["distance_m"] == 0.0
    # With no ground load the femur error profile differs from walking.
    assert np.abs(_phase_profile(rec, 1) - _phase_profile(concrete_rec, 1)).mean() > 1.0


def test_course_patches() -> None:
    locs = [draw_location("grass", 0, 2), draw_location("rocks", 0, 2)]
    rec = simulate_course(locs, patch_length_m=2.5, seed=4)
    assert rec.terrain == "course"
    p = rec.meta["patches"]
    assert [q["terrain"] for q in p] == ["grass", "rocks"]
    assert p[0]["t_end_s"] < p[1]["t_start_s"] < p[1]["t_end_s"]
    with pytest.raises(ValueError):
        simulate_course([draw_location("free", 0, 1)])


# --- Runs at one location are different walks over the same ground -----------------

WALK_S = 3.0


def _walk(
    loc: LocationParams, pose: RunPose, seed: int, seconds: float = WALK_S
) -> tuple[Recording, dict[str, npt.NDArray[np.float64]]]:
    cfg = SimConfig()
    sim = Simulation(
        [loc], [_walk_length(seconds, cfg, TripodGait())], free=False, config=cfg, pose=pose
    )
    t, goal, actual, _ = sim.run(seconds, seed, trace=True)
    rec = Recording(t=t, goal=goal, actual=actual, terrain=loc.terrain, location=loc.location)
    return rec, sim.trace


@pytest.fixture(scope="module")
def rocks_site() -> LocationParams:
    return draw_location("rocks", 1, seed=5)


def test_site_ground_is_one_field(rocks_site: LocationParams) -> None:
    """Patches are regions of one site: overlapping regions hold the same ground."""
    a = heightfield(rocks_site, 3.0, 1.6)
    # The same line walked the other way: every cell is the same site point.
    back = heightfield(rocks_site, 3.0, 1.6, origin_m=(3.0, 0.0), heading_rad=np.pi)
    np.testing.assert_allclose(a, back[::-1, ::-1], atol=1e-9)
    # Shifted 0.5 m along x: the overlap agrees up to the patch's own zero level.
    shifted = heightfield(rocks_site, 3.0, 1.6, origin_m=(0.5, 0.0))
    d = a[:, 50:] - shifted[:, :-50]
    assert np.ptp(d) < 1e-9
    # Elsewhere on the site the ground is different, with the same statistics.
    far = heightfield(rocks_site, 3.0, 1.6, origin_m=(-4.0, 6.0), heading_rad=1.0)
    assert abs(float(np.corrcoef(a.ravel(), far.ravel())[0, 1])) < 0.3
    assert float(np.ptp(far)) == pytest.approx(float(np.ptp(a)), rel=0.5)


def test_unevenness_has_the_drawn_std() -> None:
    """The smooth unevenness is a field of standard deviation ``unevenness_m``."""
    p = LocationParams("grass", "g", seed=3, unevenness_m=0.005, unevenness_scale_m=0.05)
    stds = [float(heightfield(p, 4.0, 4.0, seed=k).std()) for k in range(6)]
    assert float(np.mean(stds)) == pytest.approx(0.005, rel=0.15)


def test_runs_at_one_location_are_different_walks(rocks_site: LocationParams) -> None:
    pose0 = draw_run_pose(rocks_site, 0, seed=5)
    pose1 = draw_run_pose(rocks_site, 1, seed=5)
    assert pose0 != pose1
    assert draw_run_pose(rocks_site, 0, seed=5) == pose0  # deterministic
    for p in (pose0, pose1):
        assert np.hypot(*p.origin_m) <= SITE_RADIUS_M and 0.0 <= p.gait_phase < 1.0
    _, tr0 = _walk(rocks_site, pose0, seed=1)
    _, tr0b = _walk(rocks_site, pose0, seed=2)
    _, tr1 = _walk(rocks_site, pose1, seed=2)
    n = min(len(tr0["t_s"]), len(tr0b["t_s"]), len(tr1["t_s"]))
    f0, f0b, f1 = (tr["foot_force_n"][:n] for tr in (tr0, tr0b, tr1))
    assert f0.mean() > 2.0, "the feet carry the robot"
    # Same pose, other read seed: the physics is the same walk, contact for contact.
    np.testing.assert_array_equal(f0, f0b)
    # Another run: other contacts (feet down at other times, other loads).
    assert float(np.abs(f0 - f1).mean()) > 0.5 * float(f0.mean())
    assert float(np.mean((f0 > 0.5) != (f1 > 0.5))) > 0.1
    # And another path over the site: starts metres apart, walks another way.
    xy0 = pose0.to_site(tr0["body_xy_m"][:n])
    xy1 = pose1.to_site(tr1["body_xy_m"][:n])
    assert float(np.min(np.linalg.norm(xy0 - xy1, axis=1))) > 0.5
    for xy in (xy0, xy1):
        assert float(np.linalg.norm(xy[-1] - xy[0])) > 0.5, "each run walks"


def test_same_heading_other_place_other_contacts(rocks_site: LocationParams) -> None:
    """Half a metre to the side, same heading and gait phase: the difference in the
    contacts comes from the ground alone."""
    pose0 = draw_run_pose(rocks_site, 0, seed=5)
    side = RunPose(
        origin_m=(
            pose0.origin_m[0] - 0.5 * np.sin(pose0.heading_rad),
            pose0.origin_m[1] + 0.5 * np.cos(pose0.heading_rad),
        ),
        heading_rad=pose0.heading_rad,
        gait_phase=pose0.gait_phase,
    )
    _, tr0 = _walk(rocks_site, pose0, seed=1)
    _, tr1 = _walk(rocks_site, side, seed=1)
    n = min(len(tr0["t_s"]), len(tr1["t_s"]))
    f0, f1 = tr0["foot_force_n"][:n], tr1["foot_force_n"][:n]
    assert float(np.abs(f0 - f1).mean()) > 0.3 * float(f0.mean())


def test_redrawn_run_is_physically_different(
    rocks_site: LocationParams, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Call every run a stall, so the policy re-draws once.
    monkeypatch.setattr(dataset, "MIN_SPEED_SHARE", 100.0)
    rec = simulate_run(rocks_site, WALK_S, run=0, seed=5, max_redraws=1)
    assert rec.meta["redraws"] == 1 and rec.meta["run"] == 0
    pose0 = draw_run_pose(rocks_site, 0, seed=5)
    redrawn = RunPose(
        origin_m=tuple(rec.meta["run_pose"]["origin_m"]),  # type: ignore[arg-type]
        heading_rad=rec.meta["run_pose"]["heading_rad"],
        gait_phase=rec.meta["run_pose"]["gait_phase"],
    )
    assert redrawn == draw_run_pose(rocks_site, 0, seed=5, attempt=1) != pose0
    # With the read noise held fixed, the re-drawn pose walks another walk.
    seed = int(rec.meta["seed"])
    a, tr_a = _walk(rocks_site, pose0, seed=seed)
    b, tr_b = _walk(rocks_site, redrawn, seed=seed)
    np.testing.assert_array_equal(b.actual, rec.actual)
    n = min(len(tr_a["t_s"]), len(tr_b["t_s"]))
    fa, fb = tr_a["foot_force_n"][:n], tr_b["foot_force_n"][:n]
    assert float(np.abs(fa - fb).mean()) > 0.5 * float(fa.mean())
    assert float(np.abs(a.actual - b.actual).mean()) > 1.0
    # Without a stall nothing is re-drawn.
    monkeypatch.setattr(dataset, "MIN_SPEED_SHARE", 0.0)
    assert "redraws" not in simulate_run(rocks_site, 1.0, run=0, seed=5).meta


def test_terrain_reaches_actual_only_through_physics(rocks_site: LocationParams) -> None:
    """Same physical site, another class label or site name: the recording is the same
    bit for bit, so no noise, gain or offset on the way to ``actual`` is keyed on the
    class. (Changing a physical parameter does change it.)"""
    assert "terrain" not in str(inspect.signature(servo.read_ticks))
    pose = draw_run_pose(rocks_site, 2, seed=5)
    ref = simulate_location(rocks_site, 2.0, seed=7, pose=pose)
    for label in WALKING_TERRAINS:
        relabelled = replace(rocks_site, terrain=label, location=f"{label}-99")
        rec = simulate_location(relabelled, 2.0, seed=7, pose=pose)
        assert rec.terrain == label
        np.testing.assert_array_equal(rec.t, ref.t)
        np.testing.assert_array_equal(rec.goal, ref.goal)
        np.testing.assert_array_equal(rec.actual, ref.actual)
    softer = replace(rocks_site, solref=(0.03, 1.0))
    assert not np.array_equal(simulate_location(softer, 2.0, seed=7, pose=pose).actual, ref.actual)


def test_read_ticks_by_hand() -> None:
    # 10 degrees at +1 direction: 512 + 10/300*1023 = 546.1 -> 546; noise shifts it.
    assert servo.read_ticks(np.radians(10.0), 1.0, 0.0) == 546.0
    assert servo.read_ticks(np.radians(10.0), -1.0, 0.0) == 478.0
    assert servo.read_ticks(np.radians(10.0), 1.0, 0.5) == 547.0
    assert servo.read_ticks(4.0, 1.0, 0.0) == 1023.0 and servo.read_ticks(-4.0, 1.0, 0.0) == 0.0


def test_simulate_dataset_runs_have_own_poses(tmp_path: Path) -> None:
    paths = simulate_dataset(
        1, 2.0, tmp_path / "ds", seed=3, runs=2, terrains=["concrete", "free"], workers=1
    )
    names = sorted(p.relative_to(tmp_path / "ds").as_posix() for p in paths)
    assert names == [
        "concrete/concrete-00-2.csv",
        "concrete/concrete-00.csv",
        "free/free-00-2.csv",
        "free/free-00.csv",
    ]
    recs = read_dataset(tmp_path / "ds")
    by_loc: dict[str, list[Recording]] = {}
    for r in recs:
        by_loc.setdefault(r.location, []).append(r)
    for runs in by_loc.values():
        assert sorted(r.meta["run"] for r in runs) == [0, 1]
        assert runs[0].meta["run_pose"] != runs[1].meta["run_pose"]
        assert runs[0].meta["location_params"] == runs[1].meta["location_params"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_locations": 0}, "n_locations"),
        ({"runs": 0}, "runs"),
        ({"seconds": float("nan")}, "seconds"),
        ({"terrains": ["lava"]}, "terrains"),
        ({"workers": 0}, "workers"),
    ],
)
def test_simulate_dataset_bad_input(tmp_path: Path, kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {"n_locations": 1, "seconds": 1.0, "out": tmp_path / "x"}
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        simulate_dataset(**args)  # type: ignore[arg-type]
    assert not (tmp_path / "x").exists()


def test_course_has_no_step_between_patches() -> None:
    """Two downhill patches (-1.5 deg over 3 m): centring each on its own median would
    leave an 8 cm wall at the seam, where the gait jams (the body stays at x = 2.8 m);
    the second patch starts where the first ends, and the robot walks on across it."""
    locs = [
        LocationParams(
            "concrete",
            f"down-{i}",
            seed=i,
            friction=0.9,
            solref=(0.005, 1.0),
            solimp=(0.95, 0.99, 0.001),
            slope_deg=-1.5,
        )
        for i in range(2)
    ]
    sim = Simulation(locs, [3.0, 3.0], free=False, config=SimConfig())
    a, b = sim.patches
    seam_a = float(a.heights_m[:, -1].mean()) + a.z_offset_m
    seam_b = float(b.heights_m[:, 0].mean()) + b.z_offset_m
    assert abs(seam_a - seam_b) < 0.005
    _, _, _, body_x = sim.run(16.0, seed=1)
    assert body_x[-1] > 4.0, "walked a metre past the seam at 3 m"
