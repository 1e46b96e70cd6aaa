"""The adaptive pentapod gait's controller against a pure-Python fake bus (no MuJoCo).

The fake robot's body is fixed in space; the ground is a plane in its body frame. A
servo reaches each goal one frame after it was written (the tracking delay the
controller's ``lagged_goal`` assumes), unless that would put the leg's foot below the
ground: then the leg's joints stay where the foot touched (the servo is blocked), so
the goal-vs-actual error grows as the goals go on down, which is what the contact
detector feels.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hexfeat
from hexfeat.errors import ConfigError
from hexfeat.robot.mrva import (
    PENTAPOD_ORDER,
    BusReading,
    PentapodConfig,
    PentapodController,
    ServoBus,
    attitude,
)

HX = hexfeat.Hexapod()
CFG = PentapodConfig()
H = CFG.body_height_m


class FakeBus:
    """Ground ``z = a x + b y + c`` (body frame); the legs start on it below their
    neutral points (``start_feet``, else the neutral stance at ``-H``)."""

    def __init__(self, plane=(0.0, 0.0, -H), start_feet=None):
        self.plane = plane
        if start_feet is None:
            start_feet = PentapodController(self, CFG).neutral
        self.q = HX.ik(np.asarray(start_feet)).copy()
        self.pending = self.q.copy()
        self.late = self.q.copy()
        self.t = 0.0
        self.writes: list[tuple[float, np.ndarray]] = []

    def ground(self, x, y):
        a, b, c = self.plane
        return a * x + b * y + c

    def read(self):
        return BusReading(self.t, self.q.reshape(18).copy())

    def write(self, goals_rad):
        g = np.asarray(goals_rad, dtype=np.float64).reshape(6, 3)
        self.writes.append((self.t, g.copy()))
        self.late, self.pending = self.pending, g.copy()

    def wait(self, seconds):
        self.t += seconds
        feet = HX.fk(self.late)
        for i in range(6):
            if feet[i, 2] >= self.ground(feet[i, 0], feet[i, 1]) - 1e-12:
                self.q[i] = self.late[i]
        self.late = self.pending.copy()


def _feet_of_writes(bus):
    return np.array([HX.fk(g) for _, g in bus.writes])


def test_leg_order_is_the_papers_in_project_names():
    # LF-RR-LM-RF-LR-RM
    assert PENTAPOD_ORDER == ("FL", "RR", "ML", "FR", "RL", "MR")
    assert sorted(PENTAPOD_ORDER) == sorted(HX.names)
    assert isinstance(FakeBus(), ServoBus)


def test_walk_steps_one_leg_at_a_time_in_order_through_the_phases():
    bus = FakeBus()
    ctrl = PentapodController(bus, CFG)
    ctrl.stand()
    n_stand = len(bus.writes)
    recs = ctrl.walk(8)
    assert [r.leg for r in recs] == [PENTAPOD_ORDER[k % 6] for k in range(8)]
    prev_end = -math.inf
    for r in recs:
        assert r.outcome == "contact"
        assert prev_end <= r.t_lift_s < r.t_swing_s < r.t_descend_s < r.t_level_s < r.t_end_s
        prev_end = r.t_end_s
    # at every frame of the walk at most one foot is off the ground (5 mm up), and it is
    # the leg whose step spans that frame
    feet = _feet_of_writes(bus)[n_stand:]
    times = np.array([t for t, _ in bus.writes])[n_stand:]
    up = feet[:, :, 2] > -H + 0.005
    assert up.sum(axis=1).max() == 1
    for k in np.nonzero(up.any(axis=1))[0]:
        leg = HX.names[int(np.nonzero(up[k])[0][0])]
        owner = [r.leg for r in recs if r.t_lift_s <= times[k] < r.t_end_s]
        assert owner == [leg]
    # each stepped foot ends half a stride ahead of its neutral point (before leveling
    # recentres the body) and lifted lift_m above the stance plane
    r0 = recs[0]
    i0 = HX.names.index(r0.leg)
    assert r0.foothold_m[0] == pytest.approx(ctrl.neutral[i0, 0] + CFG.stride_m / 2, abs=1e-9)
    assert feet[:, i0, 2].max() == pytest.approx(-H + CFG.lift_m, abs=1e-9)


def test_descends_until_the_fake_reports_contact():
    ground = -H - 0.02
    bus = FakeBus()
    ctrl = PentapodController(bus, CFG)
    ctrl.stand()
    bus.plane = (0.0, 0.0, ground)  # the ground drops 2 cm under the stepping leg
    rec = ctrl.step_leg("FL")
    assert rec.outcome == "contact"
    # the foothold is the measured (blocked) foot: within one frame's descent of the ground
    step = CFG.descent_speed_m_s * CFG.frame_s
    assert ground - 1e-9 <= rec.foothold_m[2] <= ground + step + 1e-9
    # the descent went on below the ground only until the error exceeded the threshold
    # for `persistence` samples: an error of threshold ticks is threshold/195.4 rad of
    # femur or tibia, a few mm of foot travel, so a few frames at most
    assert ground - 8 * step < rec.lowest_target_z_m < ground
    assert rec.t_contact_s is not None and rec.t_descend_s < rec.t_contact_s < rec.t_level_s


def test_no_ground_within_reach_stops_at_the_limit_and_carries_on():
    bus = FakeBus()
    ctrl = PentapodController(bus, CFG)
    ctrl.stand()
    n0 = len(bus.writes)
    bus.plane = (0.0, 0.0, -1.0)  # a hole
    rec = ctrl.step_leg("RR")
    i = HX.names.index("RR")
    limit = -H - CFG.max_depth_m
    assert rec.outcome == "no_ground"
    assert rec.lowest_target_z_m == pytest.approx(limit, abs=1e-12)
    z = _feet_of_writes(bus)[n0:, i, 2]
    assert z.min() >= limit - 1e-9
    # the foot left in the hole is not a foothold of the leveling
    assert rec.correction is not None and "RR" not in rec.correction.feet_used
    assert len(rec.correction.feet_used) == 5
    # and the gait carries on with the next leg
    bus.plane = (0.0, 0.0, -H)
    assert ctrl.step_leg("ML").outcome == "contact"


@pytest.mark.parametrize(
    ("a", "b"), [(0.0, math.tan(math.radians(10))), (math.tan(math.radians(8)), 0.0), (0.12, -0.07)]
)
def test_relevels_to_a_known_plane(a, b):
    c = -H - 0.01
    neutral = PentapodController(FakeBus(), CFG).neutral
    feet = neutral.copy()
    feet[:, 2] = a * feet[:, 0] + b * feet[:, 1] + c
    bus = FakeBus(plane=(a, b, c), start_feet=feet)
    ctrl = PentapodController(bus, CFG)
    ctrl.hold()
    corr = ctrl.level()
    # hand-derived: R's first column is (1, 0, a)/|.|, so pitch = -atan(a) (nose up on a
    # plane rising ahead); its last row is (-a, -b, 1)/|bz| . the columns, which gives
    # tan(roll) = b / sqrt(1 + a^2)
    assert corr.pitch == pytest.approx(-math.atan(a), abs=1e-9)
    assert corr.roll == pytest.approx(math.atan(b / math.sqrt(1 + a * a)), abs=1e-9)
    np.testing.assert_allclose(corr.plane, (a, b, c), atol=1e-9)
    # the feet's centroid is (0, 0, c) (neutral xy are symmetric): the body goes to H
    # along the plane's unit normal (-a, -b, 1)/sqrt(1 + a^2 + b^2) from it
    assert corr.dz_m == pytest.approx(c + H / math.sqrt(1 + a * a + b * b), abs=1e-9)
    assert corr.feet_used == HX.names
    # the last goals put every foot H below the new body, centred under it
    last = HX.fk(bus.writes[-1][1])
    np.testing.assert_allclose(last[:, 2], -H, atol=1e-9)
    np.testing.assert_allclose(last[:, :2].mean(axis=0), 0.0, atol=1e-9)
    # the measured feet the bus was given are not modified
    np.testing.assert_allclose(HX.fk(HX.ik(feet)), feet, atol=1e-12)


def test_attitude_of_elementary_rotations():
    t = 0.3
    ry = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
    rx = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    assert attitude(ry) == pytest.approx((0.0, t))
    assert attitude(rx) == pytest.approx((t, 0.0))
    with pytest.raises(hexfeat.ShapeError, match="rotation"):
        attitude(np.eye(2))


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ConfigError, match="bus"):
        PentapodController(object())  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="stride_m"):
        PentapodConfig(stride_m=-0.1)
    with pytest.raises(ConfigError, match="descent_speed_m_s"):
        PentapodConfig(descent_speed_m_s=0.0)
    with pytest.raises(ConfigError, match="persistence"):
        PentapodConfig(persistence=0)
    ctrl = PentapodController(FakeBus(), CFG)
    with pytest.raises(hexfeat.HexfeatError, match="stand"):
        ctrl.step_leg("FL")
    with pytest.raises(ConfigError, match="steps"):
        ctrl.walk(-1)
    ctrl.stand()
    with pytest.raises(ConfigError, match="leg"):
        ctrl.step_leg("XX")


def test_config_takes_numpy_numbers_and_refuses_bools():
    cfg = PentapodConfig(stride_m=np.float32(0.05), persistence=np.int64(2))
    assert type(cfg.stride_m) is float and type(cfg.persistence) is int
    for field, bad in [("lift_m", True), ("persistence", 2.0), ("threshold_ticks", "4")]:
        with pytest.raises(ConfigError, match=field):
            PentapodConfig(**{field: bad})
    with pytest.raises(ConfigError, match="frame_s"):
        PentapodConfig(frame_s=math.inf)


def test_nothing_the_caller_passed_is_modified():
    class Scribbler(FakeBus):
        """A bus that scribbles over the goals it was handed."""

        def write(self, goals_rad):
            super().write(goals_rad)
            goals_rad[:] = 0.0

    bus = Scribbler()
    cfg = PentapodConfig()
    ctrl = PentapodController(bus, cfg)
    ctrl.stand()
    rec = ctrl.step_leg("FL")
    assert rec.outcome == "contact"
    assert cfg == PentapodConfig()
    # the controller's own goals are not the arrays the bus scribbled on: the same walk
    # on a polite bus writes the same goals
    polite = FakeBus()
    other = PentapodController(polite, PentapodConfig())
    other.stand()
    other.step_leg("FL")
    assert len(polite.writes) == len(bus.writes)
    for (_, a), (_, b) in zip(polite.writes, bus.writes, strict=True):
        np.testing.assert_array_equal(a, b)


def _centroid_x_of_last_write(bus):
    return float(HX.fk(bus.writes[-1][1])[:, 0].mean())


def test_forward_body_offset_puts_the_body_ahead_of_the_feet():
    cfg = PentapodConfig(body_offset_m=0.03)
    bus = FakeBus()
    ctrl = PentapodController(bus, cfg)
    ctrl.stand()
    ctrl.level()
    # the body stands 3 cm ahead of its feet's centre: the feet's mean x is -3 cm
    assert _centroid_x_of_last_write(bus) == pytest.approx(-0.03, abs=1e-9)
    n0 = len(bus.writes)
    rec = ctrl.step_leg("FL")
    # the swing lands half a stride ahead of the neutral point of the offset body
    i = HX.names.index("FL")
    swing = _feet_of_writes(bus)[n0:, i]
    top = swing[swing[:, 2] >= -H + cfg.lift_m - 1e-9]
    assert top[-1, 0] == pytest.approx(ctrl.neutral[i, 0] + cfg.stride_m / 2 - 0.03, abs=1e-9)
    assert rec.outcome == "contact"
    assert _centroid_x_of_last_write(bus) == pytest.approx(-0.03, abs=1e-6)
    # with no offset the feet are centred under the body
    plain = FakeBus()
    other = PentapodController(plain, PentapodConfig())
    other.stand()
    other.level()
    assert _centroid_x_of_last_write(plain) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("deg", [5.0, 10.0])
def test_automatic_offset_is_h_tan_of_the_climb(deg):
    # the robot stands on an incline rising ahead; leveling turns the body parallel to
    # it (nose up by deg), and the static-stability offset is h tan(deg) forward
    a = math.tan(math.radians(deg))
    neutral = PentapodController(FakeBus(), CFG).neutral
    feet = neutral.copy()
    feet[:, 2] = a * feet[:, 0] - H
    bus = FakeBus(plane=(a, 0.0, -H), start_feet=feet)
    cfg = PentapodConfig(auto_offset=True, max_offset_m=0.5)
    ctrl = PentapodController(bus, cfg)
    ctrl.hold()
    ctrl.level()
    assert attitude(ctrl.body_rotation)[1] == pytest.approx(-math.radians(deg), abs=1e-9)
    assert ctrl.body_offset() == pytest.approx(H * a, abs=1e-9)
    assert _centroid_x_of_last_write(bus) == pytest.approx(-H * a, abs=1e-9)
    # clipped to max_offset_m, and the fixed part adds to it
    small = PentapodController(
        FakeBus(plane=(a, 0.0, -H), start_feet=feet),
        PentapodConfig(auto_offset=True, max_offset_m=0.005),
    )
    small.hold()
    small.level()
    assert small.body_offset() == pytest.approx(0.005)
    both = PentapodController(
        FakeBus(plane=(a, 0.0, -H), start_feet=feet),
        PentapodConfig(auto_offset=True, body_offset_m=0.005),
    )
    both.hold()
    both.level()
    assert both.body_offset() == pytest.approx(min(0.06, 0.005 + H * a), abs=1e-9)


def test_descent_is_fast_until_close_to_the_expected_ground_then_slow():
    bus = FakeBus()
    ctrl = PentapodController(bus, CFG)
    ctrl.stand()
    rec = ctrl.step_leg("ML")
    i = HX.names.index("ML")
    times = np.array([t for t, _ in bus.writes])
    z = _feet_of_writes(bus)[:, i, 2]
    d = z[(times >= rec.t_descend_s - 1e-9) & (times < rec.t_contact_s)]
    steps = -np.diff(np.r_[-H + CFG.lift_m, d])
    slow = CFG.descent_speed_m_s * CFG.frame_s
    high = d > -H + CFG.approach_m - 1e-9
    # above approach_m over the (flat, at -H) expected ground the foot moves faster than
    # the slow descent on average; below it, by exactly the slow step per frame
    assert steps[: high.sum()].mean() > 2 * slow
    below = steps[~high & (steps > 1e-12)]
    np.testing.assert_allclose(below, slow, atol=1e-12)
    # so the descent takes less time than a slow descent over the whole lift
    assert rec.t_contact_s - rec.t_descend_s < CFG.lift_m / CFG.descent_speed_m_s


def test_regular_gait_keeps_fixed_trajectories_whatever_the_ground():
    from hexfeat.robot.mrva import RegularPentapodController

    bus = FakeBus()
    ctrl = RegularPentapodController(bus, CFG)
    ctrl.stand()
    bus.plane = (0.0, 0.0, -H - 0.02)  # the ground drops 2 cm: the regular gait never knows
    recs = ctrl.walk(6)
    assert [r.outcome for r in recs] == ["fixed"] * 6
    assert all(r.foothold_m[2] == pytest.approx(-H) for r in recs)
    # no leveling: zero tilt, the stance plane at -H, the body only recentred over the
    # commanded feet
    assert all(c.roll == 0.0 and c.pitch == 0.0 for c in ctrl.corrections)
    last = HX.fk(bus.writes[-1][1])
    np.testing.assert_allclose(last[:, 2], -H, atol=1e-9)
    np.testing.assert_allclose(last[:, :2].mean(axis=0), 0.0, atol=1e-9)
    # the commanded feet follow the hand rule: the stepped foot goes to its neutral
    # point plus half a stride, then every foot shifts by minus the feet's mean xy
    ref = HX.fk(HX.ik(ctrl.neutral))
    for leg in [PENTAPOD_ORDER[k % 6] for k in range(6)]:
        i = HX.names.index(leg)
        ref[i, :2] = ctrl.neutral[i, :2] + (CFG.stride_m / 2, 0.0)
        ref[:, :2] -= ref[:, :2].mean(axis=0)
    np.testing.assert_allclose(last[:, :2], ref[:, :2], atol=1e-6)


def test_offset_and_descent_settings_are_checked():
    for field, bad in [
        ("approach_speed_m_s", 0.0),
        ("approach_m", -0.01),
        ("body_offset_m", 1.5),
        ("auto_offset", "yes"),
        ("max_offset_m", -0.1),
        ("approach_hold_s", math.nan),
    ]:
        with pytest.raises(ConfigError, match=field):
            PentapodConfig(**{field: bad})
