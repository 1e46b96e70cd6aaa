"""hexfeat.pchip against scipy.interpolate.PchipInterpolator (the spec's reference)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import names_arg
from hypothesis import given
from hypothesis import strategies as st
from reference import ref_pchip

import hexfeat


def check(x, y, xq):
    x = np.asarray(x)
    y = np.asarray(y)
    xq = np.asarray(xq)
    copies = (x.copy(), y.copy(), xq.copy())
    got = hexfeat.pchip(x, y, xq)
    for a, c in zip((x, y, xq), copies, strict=True):
        np.testing.assert_array_equal(a, c)  # caller arrays are never modified
        assert a.dtype == c.dtype
    ref = ref_pchip(x, y, xq)
    assert isinstance(got, np.ndarray)
    assert got.dtype == np.float64 and got.ndim == 1 and got.shape == ref.shape
    # relative 1e-9; the absolute part (1e-9 * max|y|) covers values that are ~0 by
    # cancellation (sign changes), where rounding noise is relative to |y|, not to the value
    scale = max(1.0, float(np.max(np.abs(np.asarray(y, dtype=np.float64)))))
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9 * scale)
    return got


@pytest.mark.parametrize("seed", range(10))
def test_random(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 60))
    x = np.cumsum(rng.uniform(0.01, 2.0, n))
    y = rng.normal(0, 100, n)
    check(x, y, rng.uniform(x[0], x[-1], 500))


def test_monotone_data_gives_monotone_interpolant():
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.uniform(0.1, 1.0, 30))
    y = np.cumsum(rng.exponential(1.0, 30))
    xq = np.linspace(x[0], x[-1], 2001)
    got = check(x, y, xq)
    assert np.all(np.diff(got) >= 0)
    got = check(x, -y, xq)
    assert np.all(np.diff(got) <= 0)


def test_plateaus_are_flat():
    x = np.arange(10.0)
    y = np.array([0, 1, 1, 1, 3, 3, 2, 2, 2, 5], dtype=float)
    xq = np.linspace(0, 9, 181)
    got = check(x, y, xq)
    # on a flat segment both end slopes are 0 (zero secant): the interpolant is the
    # constant itself; the gait-phase rule compares grid values for equality, so
    # this must hold exactly, not just to rounding
    for lo, hi, v in [(1, 3, 1.0), (4, 5, 3.0), (6, 8, 2.0)]:
        sel = (xq >= lo) & (xq <= hi)
        assert np.all(got[sel] == v), (lo, hi, got[sel] - v)


def test_sign_changes():
    x = np.arange(12.0)
    y = np.array([1, -1, 2, -2, 3, -3, 0, 0, 4, -4, 1, 1], dtype=float)
    check(x, y, np.linspace(0, 11, 333))


def test_two_points_straight_line():
    x = np.array([0.5, 2.0])
    y = np.array([-3.0, 9.0])
    xq = np.linspace(0.5, 2.0, 31)
    got = check(x, y, xq)
    np.testing.assert_allclose(got, -3.0 + 8.0 * (xq - 0.5), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize(
    "y",
    [
        [0.0, 1.0, 3.0],
        [0.0, 3.0, 1.0],
        [1.0, 1.0, 2.0],
        [2.0, 0.0, 2.0],
        [0.0, 10.0, 10.5],
        [5.0, 5.0, 5.0],
    ],
)
def test_three_points(y):
    # three points exercise the three-point end rule on both ends with one interior slope
    x = np.array([0.0, 1.0, 3.5])
    check(x, np.array(y), np.linspace(0.0, 3.5, 71))


def test_end_rule_clamps():
    # the end formula gives the wrong sign -> 0, and |d| > 3|m0| with a sign change -> 3 m0
    x = np.array([0.0, 0.1, 3.0, 3.1])
    for y in ([0.0, 1.0, 1.1, 0.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.1, 5.0, 5.2]):
        check(x, np.array(y), np.linspace(0, 3.1, 125))


def test_jittered_x():
    rng = np.random.default_rng(5)
    x = np.arange(200) * 0.05 + rng.normal(0, 0.005, 200)
    y = 512 + 100 * np.cos(2 * np.pi * x / 0.9)
    check(x, y, 0.1 + np.arange(900) / 100)


def test_integer_ticks():
    rng = np.random.default_rng(6)
    x = np.arange(100) * 0.05
    y = np.round(512 + 100 * np.sin(2 * np.pi * x / 0.9) + rng.normal(0, 2, 100)).astype(np.int64)
    check(x, y, np.linspace(0, x[-1], 497))
    check(x, y.astype(np.int32), np.linspace(0, x[-1], 97))


def test_float32_input():
    x = np.arange(20, dtype=np.float32) * np.float32(0.05)
    y = np.cos(x * 7).astype(np.float32)
    xq = np.linspace(0, float(x[-1]), 55).astype(np.float32)
    check(x, y, xq)


def test_exact_knots_and_endpoints():
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.uniform(0.1, 1.0, 25))
    y = rng.normal(0, 50, 25)
    got = check(x, y, x)
    np.testing.assert_allclose(got, y, rtol=1e-12, atol=1e-12 * np.abs(y).max())
    got = check(x, y, np.array([x[-1], x[0], x[-1]]))
    np.testing.assert_allclose(got, [y[-1], y[0], y[-1]], rtol=1e-12, atol=1e-12 * np.abs(y).max())


def test_unsorted_and_repeated_xq():
    rng = np.random.default_rng(8)
    x = np.cumsum(rng.uniform(0.1, 1.0, 15))
    y = rng.normal(0, 5, 15)
    xq = rng.uniform(x[0], x[-1], 40)
    xq = np.concatenate([xq, xq[::-1], xq[:5]])
    check(x, y, xq)


def test_empty_xq():
    got = hexfeat.pchip(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]), np.zeros(0))
    assert got.shape == (0,) and got.dtype == np.float64


def test_noncontiguous_input():
    rng = np.random.default_rng(9)
    xx = np.cumsum(rng.uniform(0.1, 1.0, 40))
    yy = rng.normal(0, 5, (40, 3))
    x = xx[::2]
    y = yy[::2, 1]  # strided view
    xq = np.linspace(x[0], x[-1], 60)[::3]
    assert not y.flags.c_contiguous
    check(x, y, xq)


@pytest.mark.parametrize("delta", [1e-9, 1e-3, 1.0])
def test_out_of_span_raises(delta):
    x = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([0.0, 1.0, 4.0, 9.0])
    for xq in (np.array([1.0, 3.0 + delta]), np.array([-delta, 1.0])):
        with pytest.raises(hexfeat.InputError) as ei:
            hexfeat.pchip(x, y, xq)
        assert isinstance(ei.value, ValueError)
        assert names_arg(ei, "xq"), str(ei.value)


# ---------------------------------------------------------------------------
# hypothesis
# ---------------------------------------------------------------------------


@st.composite
def pchip_data(draw):
    n = draw(st.integers(2, 30))
    steps = draw(st.lists(st.floats(1e-3, 10.0), min_size=n - 1, max_size=n - 1))
    x0 = draw(st.floats(-100.0, 100.0))
    x = x0 + np.concatenate([[0.0], np.cumsum(steps)])
    if np.any(np.diff(x) <= 0):  # cumulative sum rounding could collapse tiny steps
        x = x0 + np.arange(n, dtype=float)
    kind = draw(st.sampled_from(["float", "ticks"]))
    if kind == "float":
        y = np.array(draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n)))
    else:  # few distinct values: many plateaus and equal neighbours
        y = np.array(draw(st.lists(st.integers(-3, 3), min_size=n, max_size=n)), dtype=float)
    u = np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=50)))
    xq = np.clip(x[0] + u * (x[-1] - x[0]), x[0], x[-1])
    return x, y, xq


# SciPy's weighted harmonic mean overflows to inf (slope 0) for subnormal secants;
# hexfeat only has to agree within the absolute tolerance there
@pytest.mark.filterwarnings("ignore:overflow encountered in divide:RuntimeWarning")
@given(pchip_data())
def test_hypothesis_vs_scipy(data):
    check(*data)
