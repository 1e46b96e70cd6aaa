"""Body leveling (docs/math.md §4) against NumPy's least squares and hand-derived geometry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hexfeat

XY = np.array([[0.2, 0.15], [0.0, 0.2], [-0.2, 0.15], [0.2, -0.15], [0.0, -0.2], [-0.2, -0.15]])


def _feet(a, b, c, noise=None):
    z = a * XY[:, 0] + b * XY[:, 1] + c
    if noise is not None:
        z = z + noise
    return np.column_stack([XY, z])


def test_level_ground_keeps_the_body_still():
    feet = _feet(0.0, 0.0, -0.1)
    r = hexfeat.level_body(feet, height_m=0.1)
    np.testing.assert_allclose(r.rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r.translation, 0.0, atol=1e-12)
    np.testing.assert_allclose(r.feet, feet, atol=1e-12)


@settings(max_examples=settings().max_examples)
@given(
    a=st.floats(-0.6, 0.6),
    b=st.floats(-0.6, 0.6),
    c=st.floats(-0.3, 0.0),
    h=st.floats(0.02, 0.3),
    seed=st.integers(0, 2**31 - 1),
)
def test_against_numpy_lstsq_and_the_spec_geometry(a, b, c, h, seed):
    noise = np.random.default_rng(seed).normal(0, 0.005, len(XY))
    feet = _feet(a, b, c, noise)
    before = feet.copy()
    r = hexfeat.level_body(feet, height_m=h)
    np.testing.assert_array_equal(feet, before)  # input untouched
    design = np.column_stack([feet[:, 0], feet[:, 1], np.ones(len(feet))])
    plane, *_ = np.linalg.lstsq(design, feet[:, 2], rcond=None)
    np.testing.assert_allclose(r.plane, plane, rtol=1e-9, atol=1e-12)
    ra, rb, rc = plane
    bx, by, bz = np.array([1, 0, ra]), np.array([-ra * rb, ra**2 + 1, rb]), np.array([-ra, -rb, 1])
    R = np.column_stack([v / np.linalg.norm(v) for v in (bx, by, bz)])
    np.testing.assert_allclose(r.rotation, R, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(r.rotation) == pytest.approx(1.0, abs=1e-12)
    # leveled feet: zero mean xy; a foot exactly on the plane sits at z = -h
    np.testing.assert_allclose(r.feet[:, :2].mean(axis=0), 0.0, atol=1e-12)
    on_plane = np.array([0.05, -0.03, ra * 0.05 + rb * -0.03 + rc])
    z_on = (R.T @ on_plane - r.translation)[2]
    assert z_on == pytest.approx(-h, abs=1e-12)
    np.testing.assert_allclose(r.feet, (R.T @ feet.T).T - r.translation, atol=1e-12)


def test_bad_feet():
    line = np.array([[0.0, 0.0, -0.1], [0.1, 0.1, -0.1], [0.2, 0.2, -0.12]])
    with pytest.raises(hexfeat.InputError, match="collinear"):  # the shape is fine
        hexfeat.level_body(line)
    with pytest.raises(hexfeat.ShapeError, match="feet"):
        hexfeat.level_body(line[:2])
    with pytest.raises(hexfeat.ShapeError, match="feet"):
        hexfeat.level_body(line[:, :2])
    bad = _feet(0, 0, -0.1)
    bad[0, 0] = np.nan
    with pytest.raises(hexfeat.NonFiniteError, match="feet"):
        hexfeat.level_body(bad)
    with pytest.raises(hexfeat.InputError, match="height_m"):
        hexfeat.level_body(_feet(0, 0, -0.1), height_m=float("inf"))


def test_any_layout_gives_the_c_order_result_and_leaves_the_input_alone():
    """The in-place fast path takes only C-ordered float64: Fortran order, strides,
    read-only arrays, float32, lists and subclasses give the same result (planes
    against NumPy's least squares), and nothing passed in is modified."""
    feet = _feet(0.1, -0.2, -0.12, np.random.default_rng(5).normal(0, 0.003, len(XY)))
    want = hexfeat.level_body(feet, 0.1)
    A = np.column_stack([XY, np.ones(len(XY))])
    np.testing.assert_allclose(
        want.plane, np.linalg.lstsq(A, feet[:, 2], rcond=None)[0], atol=1e-12
    )
    ro = feet.copy()
    ro.flags.writeable = False
    fortran = np.asfortranarray(feet)
    strided = np.repeat(feet, 2, axis=0)[::2]
    for other in (ro, fortran, strided, feet.tolist(), feet.view(np.matrix)):
        before = np.array(other, copy=True)
        got = hexfeat.level_body(other, 0.1)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
        np.testing.assert_array_equal(np.asarray(other), before)
    f32 = feet.astype(np.float32)
    got = hexfeat.level_body(f32, 0.1)
    np.testing.assert_array_equal(got.plane, hexfeat.level_body(f32.astype(float), 0.1).plane)
    with pytest.raises(hexfeat.ShapeError, match="feet"):
        hexfeat.level_body(np.asfortranarray(np.zeros((6, 4))), 0.1)
    with pytest.raises(hexfeat.ShapeError, match="height_m"):
        hexfeat.level_body(feet, "high")
