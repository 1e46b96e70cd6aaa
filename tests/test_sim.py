"""The MuJoCo simulator: determinism, servo quantisation, read timing, terrain physics."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("mujoco")

from scipy.interpolate import PchipInterpolator

from hexfeat.plots import gait_phase_deg
from hexfeat.recording import Recording
from hexfeat.sim import (
    FRONT_SERVOS,
    LocationParams,
    SimConfig,
    Simulation,
    draw_location,
    servo,
    simulate_course,
    simulate_location,
)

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
