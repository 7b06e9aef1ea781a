"""Arm: forward and inverse kinematics, workspace, limits (§2)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cylplan
from cylplan.symbolic import dh_matrix  # noqa: F401  (documented source of the DH convention)

from .conftest import random_joints

ARM = cylplan.Arm()
LIMITS = ARM.limits

joints = st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in LIMITS))


def numpy_dh(theta, d, a, alpha):
    ct, st_, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, d], [0, 0, 0, 1]])


def plain_product(arm, q):
    q1, q2, q3, q4 = q
    table = [(q1, arm.d1, 0, 0), (0, q2, arm.a2, -np.pi / 2), (np.pi / 2, q3, arm.a3, 0), (q4, arm.d4, 0, 0)]
    out = np.eye(4)
    for row in table:
        out = out @ numpy_dh(*row)
    return out


@given(joints)
def test_ik_inverts_fk(q):
    q = np.array(q)
    np.testing.assert_allclose(ARM.ik(ARM.fk(q)), q[:3], atol=1e-9)


@given(joints)
def test_fk_inverts_ik(q):
    p = ARM.fk(np.array(q))
    np.testing.assert_allclose(ARM.fk(ARM.ik(p)), p, atol=1e-9)


@given(joints, st.floats(100, 400), st.floats(-50, 80), st.floats(0, 200), st.floats(50, 300))
def test_fk_ik_round_trip_for_other_geometries(q, d1, a2, a3, d4):
    arm = cylplan.Arm(d1=d1, a2=a2, a3=a3, d4=d4)
    q = np.array(q)
    np.testing.assert_allclose(arm.ik(arm.fk(q)), q[:3], atol=1e-9)


def test_transform_matches_plain_numpy_product(arm, rng):
    for q in random_joints(arm, rng, 200):
        np.testing.assert_allclose(arm.transform(q), plain_product(arm, q), atol=1e-9)


def test_frame2_matches_first_two_links(arm, rng):
    for q in random_joints(arm, rng, 50):
        expected = numpy_dh(q[0], arm.d1, 0, 0) @ numpy_dh(0, q[1], arm.a2, -np.pi / 2)
        np.testing.assert_allclose(arm.frame2(q), expected, atol=1e-12)


def test_fk_is_position_column_of_transform(arm, rng):
    q = random_joints(arm, rng, 100)
    np.testing.assert_allclose(arm.fk(q), arm.transform(q)[:, :3, 3], atol=1e-12)


def test_functions_broadcast_over_leading_axes(arm, rng):
    q = random_joints(arm, rng, 24).reshape(2, 3, 4, 4)
    assert arm.fk(q).shape == (2, 3, 4, 3)
    assert arm.transform(q).shape == (2, 3, 4, 4, 4)
    assert arm.ik(arm.fk(q)).shape == (2, 3, 4, 3)
    assert arm.in_workspace(arm.fk(q)).shape == (2, 3, 4)


def test_body_points(arm):
    q = np.array([0.7, 100.0, 200.0, 0.0])
    p_o2, p_rh, p_h = arm.body(q)
    np.testing.assert_allclose(p_o2, [arm.a2 * math.cos(0.7), arm.a2 * math.sin(0.7), arm.d1 + 100])
    np.testing.assert_allclose(p_rh, p_h + [0, 0, arm.a3])
    assert p_rh[2] == pytest.approx(p_o2[2])  # the arm is level


def ik_feasible(arm, p):
    """Brute force: IK without checks, then are the joints inside the limits and does FK come back?"""
    q = arm.ik(p, check=False)
    ok = arm.within_limits(q, tolerance=1e-9) & np.isfinite(q).all(axis=-1)
    back = arm.fk(np.nan_to_num(q))
    return ok & (np.linalg.norm(back - p, axis=-1) < 1e-6)


def test_in_workspace_agrees_with_ik_feasibility_on_1e5_points(arm, rng):
    b = arm.workspace_bounds()
    n = 100_000
    p = np.column_stack([rng.uniform(-750, 750, n), rng.uniform(-750, 750, n), rng.uniform(b.z_min - 50, b.z_max + 50, n)])
    inside = arm.in_workspace(p)
    assert 0.2 < inside.mean() < 0.8  # the sample has points on both sides
    np.testing.assert_array_equal(inside, ik_feasible(arm, p))


def test_workspace_bounds_match_the_errata_figures(arm):
    b = arm.workspace_bounds()
    assert b.r_inner == pytest.approx(math.hypot(30, 120))
    assert round(b.r_inner, 1) == 123.7 and round(b.r_outer, 1) == 704.8
    assert (b.z_min, b.z_max) == (190.0, pytest.approx(621.8))


def test_sector_edges_are_tangent_half_lines_not_radial(arm):
    # A point on the q1 = 0 edge at reach L lies at polar angle atan2(L, a2), not at 0.
    for reach in (120.0, 400.0, 704.0):
        p = arm.fk([0.0, 100.0, reach - arm.d4])
        assert math.atan2(p[1], p[0]) == pytest.approx(math.atan2(reach, arm.a2))
        assert arm.in_workspace(p)
        beyond = arm.fk([-1e-3, 100.0, reach - arm.d4])
        assert not arm.in_workspace(beyond)


@pytest.mark.parametrize(
    "point, bound",
    [((10, 10, 300), "r_inner"), ((0, 800, 300), "r_outer"), ((0, 300, 100), "z_min"),
     ((0, 300, 700), "z_max"), (tuple(ARM.fk([-0.2, 100, 300])), "q1_min")],
)
def test_ik_raises_naming_the_bound(arm, point, bound):
    with pytest.raises(cylplan.OutOfWorkspace) as info:
        arm.ik(point)
    assert info.value.bound == bound
    assert "workspace" in str(info.value)


def test_ik_error_names_the_index_of_the_bad_point(arm):
    points = arm.fk(np.array([[1.0, 10, 10, 0], [1.0, 10, 10, 0]]))
    points[1, 2] = 1000
    with pytest.raises(cylplan.OutOfWorkspace) as info:
        arm.ik(points)
    assert info.value.index == (1,)


def test_q1_max_bound_named(arm):
    p = arm.fk([math.radians(195), 100, 300])
    with pytest.raises(cylplan.OutOfWorkspace) as info:
        arm.ik(p)
    assert info.value.bound == "q1_max" and "195.00 deg" in str(info.value)


def test_clip_and_within_limits(arm):
    q = np.array([[-1.0, 500.0, -3.0, 0.0]])
    assert not arm.within_limits(q)[0]
    clipped = arm.clip(q)
    assert arm.within_limits(clipped)[0]
    np.testing.assert_allclose(clipped[0, :3], [0.0, 431.8, 0.0])


@pytest.mark.parametrize("kwargs, field", [({"d4": float("nan")}, "arm.d4"), ({"d4": -10.0}, "arm.d4"),
                                           ({"q2_limits": (5.0, 1.0)}, "arm.q2_limits"),
                                           ({"q1_limits": (0.0, 7.0)}, "arm.q1_limits")])
def test_bad_geometry_raises_naming_field(kwargs, field):
    with pytest.raises(cylplan.SceneError) as info:
        cylplan.Arm(**kwargs)
    assert info.value.field == field


@given(joints)
def test_scalar_twins_match_the_array_functions(q):
    p = ARM.fk(np.array(q))
    np.testing.assert_allclose(ARM.fk_one(*q[:3]), p, atol=1e-12)
    np.testing.assert_allclose(ARM.ik_one(*p), ARM.ik(p, check=False), atol=1e-9)
    wild = np.array(q[:3]) * 3 - 100
    np.testing.assert_allclose(ARM.clip_one(*wild), ARM.clip(wild), atol=0)


def test_scalar_workspace_test_agrees_with_the_array_one(rng):
    b = ARM.workspace_bounds()
    p = rng.uniform([-b.r_outer - 20, -b.r_outer - 20, b.z_min - 20], [b.r_outer + 20, b.r_outer + 20, b.z_max + 20],
                    size=(20000, 3))
    expected = ARM.in_workspace(p)
    assert 0.2 < expected.mean() < 0.8
    assert [ARM.geometry.in_workspace_one(*map(float, x)) for x in p] == expected.tolist()
