"""verify: independent of the planner's collision code, checked against brute force."""

import numpy as np

import cylplan
from cylplan import Plan, Status
from cylplan.verify import body_clearance, verify

from .conftest import random_joints


def point_cylinder_distance(p, c):
    """Distance from points (K, 3) to a solid cylinder (brute force, no shortcuts)."""
    radial = np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]) - c[2]
    vertical = np.maximum(np.maximum(p[:, 2] - c[3], -p[:, 2]), 0)
    inside = (radial <= 0) & (vertical <= 0)
    return np.where(inside, -1.0, np.hypot(np.maximum(radial, 0), vertical))


def brute_clearance(arm, q, rows, n=300):
    p_o2, p_rh, p_h = arm.body(q)
    pts = np.vstack([p_o2 + np.linspace(0, 1, n)[:, None] * (p_rh - p_o2),
                     p_h + np.linspace(0, 1, 40)[:, None] * (p_rh - p_h)])
    return min(point_cylinder_distance(pts, c).min() for c in rows)


def test_self_test_against_brute_force_sampling_on_3000_configurations(arm, rng):
    rows = np.vstack([cylplan.Scene.example(n).obstacle_array for n in cylplan.Scene.examples()])
    q = random_joints(arm, rng, 3000)
    exact = body_clearance(arm, q, rows)
    brute = np.array([brute_clearance(arm, qk, rows) for qk in q])
    assert 0.2 < (exact <= 0).mean() < 0.9
    agree = (exact <= 0) == (brute <= 0)
    # sampling can miss only grazes (within its spacing of ~2.4 mm)
    assert np.all(agree | (np.abs(exact) < 2.5))
    clear = (exact > 0) & (brute > 0)
    assert np.all(brute[clear] >= exact[clear] - 1e-9)  # the exact distance is never above a sampled one
    assert np.all(brute[clear] - exact[clear] < 2.5)


def test_a_straight_path_through_an_obstacle_is_caught_at_the_right_set(arm):
    scene = cylplan.Scene(obstacles=[cylplan.Cylinder(-300, 0, 40, 500)], start=(-450, 200, 300), goal=(-450, -200, 300))
    points = scene.start + np.linspace(0, 1, 11)[:, None] * (scene.goal - scene.start)
    joints = np.column_stack([arm.ik(points), np.zeros(11)])
    report = verify(Plan(Status.REACHED, points, joints), scene, arm)
    assert report.collision and not report.ok
    hits = [k for k in range(10) if (body_clearance(arm, np.linspace(joints[k], joints[k + 1], 400), scene.obstacle_array) <= 0).any()]
    assert report.first_collision == hits[0]
    assert report.min_clearance < 0


def test_limits_workspace_mismatch_and_jumps_are_reported(arm):
    scene = cylplan.Scene.example("paper-six-obstacles")
    joints = np.array([[1.0, 100, 300, 0], [1.0, 500, 300, 0], [1.01, 100, 300, 0]])
    points = arm.fk(joints)
    points[2, 0] += 1.0
    report = verify(Plan(Status.REACHED, points, joints), scene, arm)
    assert report.limit_violations == (1,)
    assert report.workspace_violations == (1,)
    assert report.mismatched_points == (2,)
    np.testing.assert_allclose(report.max_joint_jump, [0.01, 400, 0, 0])
    assert "joint-limit violations: 1" in report.summary()


def test_interpolation_bounds_body_motion(arm):
    from cylplan.verify import _interpolate

    joints = np.array([[0.1, 0, 0, 0], [3.0, 431.8, 584.2, 0]])
    samples, _ = _interpolate(arm, joints, 0.5)
    moves = np.linalg.norm(np.diff(arm.fk(samples), axis=0), axis=-1)
    assert moves.max() <= 0.5 + 1e-9
