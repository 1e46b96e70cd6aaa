"""The streaming ground-contact detector on hand-derived sequences and, as a property,
against a direct re-statement of its rule in plain Python."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hexfeat


def _feed(det: hexfeat.ContactDetector, errors, dt: float = 0.05, t0: float = 0.0):
    """Push one-servo samples with goal 500 and actual 500 + error; return the outcomes."""
    return [det.push(t0 + i * dt, 500.0, 500.0 + e) for i, e in enumerate(errors)]


def test_contact_fires_exactly_when_the_threshold_is_crossed():
    det = hexfeat.ContactDetector(10.0, n_servos=1)
    out = _feed(det, [0, 3, -4, 10, 11, 2])
    # 10 is not over a threshold of 10 (strictly greater); 11 is, at t = 0.2
    assert [o.state for o in out] == ["searching"] * 4 + ["contact"] * 2
    assert out[4] == hexfeat.ContactOutcome("contact", pytest.approx(0.2), pytest.approx(0.2))
    assert out[4].contact and not out[3].contact
    # negative errors count by magnitude
    det.reset()
    assert _feed(det, [0, -12])[1].contact


def test_persistence_suppresses_single_sample_spikes():
    det = hexfeat.ContactDetector(5.0, persistence=3, n_servos=1)
    errors = [0, 9, 0, 9, 9, 0, 9, 9, 9, 9]
    out = _feed(det, errors, dt=0.1)
    states = [o.state for o in out]
    # runs: [1], [3, 4], [6, 7, 8, ...]: the third sample of the third run (index 8) fires
    assert states.index("contact") == 8
    assert out[8].t_s == pytest.approx(0.8) and out[8].onset_s == pytest.approx(0.6)


def test_persistence_in_seconds():
    det = hexfeat.ContactDetector(5.0, persistence=1, persistence_s=0.25, n_servos=1)
    # samples 0.125 s apart: a run must span 0.25 s, i.e. three samples
    out = _feed(det, [9, 9, 0, 9, 9, 9], dt=0.125)
    assert [o.state for o in out].index("contact") == 5
    assert out[5].onset_s == 0.375 and out[5].t_s == 0.625


def test_baseline_of_the_free_swing_is_subtracted():
    # the swinging leg lags by ~ +20 ticks; contact adds 15 more
    det = hexfeat.ContactDetector(10.0, n_servos=1, baseline_samples=4)
    out = _feed(det, [19, 21, 20, 20, 25, 29, 36])
    np.testing.assert_allclose(det.baseline, [20.0])
    # without the baseline the very first sample would already be "contact"
    assert [o.state for o in out].index("contact") == 6
    plain = hexfeat.ContactDetector(10.0, n_servos=1)
    assert _feed(plain, [19])[0].contact


def test_two_servos_any_over_counts_and_baseline_is_per_servo():
    det = hexfeat.ContactDetector(8.0, persistence=2, baseline_samples=2)
    goal = np.array([300.0, 700.0])
    seq = [(0.0, [2, -30]), (0.1, [4, -30]), (0.2, [3, -21]), (0.3, [12, -30]), (0.4, [3, -40])]
    out = [det.push(t, goal, goal + e) for t, e in seq]
    np.testing.assert_allclose(det.baseline, [3.0, -30.0])
    # t = 0.2: |0| and |9| -> over; t = 0.3: |9| over; fires at 0.3 with onset 0.2
    assert out[3] == ("contact", pytest.approx(0.3), pytest.approx(0.2))
    assert out[4] == out[3], "the outcome is kept"


def test_no_ground_within_reach_and_reset():
    det = hexfeat.ContactDetector(10.0, persistence=2, n_servos=1)
    _feed(det, [0, 12, 0, 1])
    assert det.outcome.state == "searching"
    end = det.end_descent(0.2)
    assert end == ("no_ground", 0.2, None)
    assert _feed(det, [50, 50], t0=0.3)[1] == end, "samples after the end are ignored"
    det.reset()
    assert det.outcome == ("searching", None, None)
    # a fresh descent may start again at t = 0
    assert _feed(det, [50, 50])[1].contact
    assert det.end_descent(1.0).contact, "contact is kept at the end of the descent"


def test_bad_input_raises_named_errors():
    with pytest.raises(hexfeat.ConfigError, match="threshold"):
        hexfeat.ContactDetector(0.0)
    with pytest.raises(hexfeat.ConfigError, match="threshold"):
        hexfeat.ContactDetector(float("nan"))
    with pytest.raises(hexfeat.ConfigError, match="persistence"):
        hexfeat.ContactDetector(1.0, persistence=0)
    with pytest.raises(hexfeat.ConfigError, match="persistence"):
        hexfeat.ContactDetector(1.0, persistence=1.5)  # type: ignore[arg-type]
    with pytest.raises(hexfeat.ConfigError, match="persistence_s"):
        hexfeat.ContactDetector(1.0, persistence_s=-1.0)
    with pytest.raises(hexfeat.ConfigError, match="baseline_samples"):
        hexfeat.ContactDetector(1.0, baseline_samples=-1)
    with pytest.raises(hexfeat.ConfigError, match="n_servos"):
        hexfeat.ContactDetector(1.0, n_servos=0)
    det = hexfeat.ContactDetector(1.0)
    with pytest.raises(hexfeat.ShapeError, match="goal: expected 2 values"):
        det.push(0.0, [1.0], [1.0, 2.0])
    with pytest.raises(hexfeat.ShapeError, match="actual"):
        det.push(0.0, [1.0, 2.0], "ab")
    with pytest.raises(hexfeat.NonFiniteError, match="actual"):
        det.push(0.0, [1.0, 2.0], [1.0, np.nan])
    with pytest.raises(hexfeat.NonFiniteError, match="t"):
        det.push(float("inf"), [1.0, 2.0], [1.0, 2.0])
    det.push(1.0, [1.0, 2.0], [1.0, 2.0])
    with pytest.raises(hexfeat.TimestampError, match="strictly increasing"):
        det.push(1.0, [1.0, 2.0], [1.0, 2.0])
    goal = np.array([1.0, 2.0])
    det.push(2.0, goal, goal)
    np.testing.assert_array_equal(goal, [1.0, 2.0])


def _reference(errors, threshold, persistence, baseline_k):
    """Index at which contact fires, or None: the module docs' rule, restated."""
    if baseline_k:
        b = np.mean(errors[:baseline_k], axis=0)
    else:
        b = np.zeros(len(errors[0]))
    run = 0
    for i in range(baseline_k, len(errors)):
        if np.max(np.abs(np.asarray(errors[i]) - b)) > threshold:
            run += 1
            if run >= persistence:
                return i
        else:
            run = 0
    return None


@settings(max_examples=150)
@given(
    errors=st.lists(
        st.lists(st.integers(-40, 40), min_size=2, max_size=2), min_size=1, max_size=40
    ),
    threshold=st.floats(0.5, 30.0),
    persistence=st.integers(1, 5),
    baseline_k=st.integers(0, 4),
)
def test_fires_where_the_rule_says(errors, threshold, persistence, baseline_k):
    det = hexfeat.ContactDetector(threshold, persistence, baseline_samples=baseline_k)
    goal = np.array([512.0, 400.0])
    states = [
        det.push(0.02 * i, goal, goal + np.array(e, dtype=float)).state
        for i, e in enumerate(errors)
    ]
    want = _reference(errors, threshold, persistence, baseline_k) if len(errors) else None
    if baseline_k >= len(errors):
        want = None
    got = states.index("contact") if "contact" in states else None
    assert got == want
    if got is not None:
        assert set(states[got:]) == {"contact"}, "contact is latched"
        assert set(states[:got]) <= {"searching"}
