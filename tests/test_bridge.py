"""The joint-space RRT-Connect bridge: proven-clear paths, one per seed, and an honest None."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import cylplan
from cylplan import Cylinder, PlannerParams, Scene, bridge, collision

PROOF = bridge.Proof(PlannerParams().margins, PlannerParams().sweep_margin, PlannerParams().sweep_spacing)


def walled_scene() -> Scene:
    """A wall of posts taller than the arm rises, across q1's whole sector: no path from one side to the other."""
    arm = cylplan.Arm()
    b = arm.workspace_bounds()
    wall = [Cylinder(0.0, r, 12, 2000) for r in np.arange(b.r_inner - 30, b.r_outer + 40, 20)]
    return Scene(obstacles=wall, start=arm.fk([0.5, 200, 300]), goal=arm.fk([2.6, 200, 300]))


def bridged(scene: Scene, seed: int, iterations: int = 4000):
    arm = scene.arm
    return bridge.rrt_connect(arm, scene.obstacle_array, arm.ik(scene.start)[None, :], arm.ik(scene.goal), PROOF,
                              np.random.default_rng(seed), iterations)


def as_plan(scene: Scene, path: np.ndarray) -> cylplan.Plan:
    joints = np.zeros((len(path), 4))
    joints[:, :3] = path
    return cylplan.Plan(status=cylplan.Status.REACHED, points=scene.arm.fk(joints), joints=joints)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000))
def test_a_bridge_is_safe_by_verify_and_keeps_the_margins(seed):
    scene = cylplan.random_scene(seed, hard=True)
    path = bridged(scene, seed)
    assert path is not None  # random hard scenes always have a way
    dense = bridge.densify(scene.arm, path, 12.0)
    report = cylplan.verify(as_plan(scene, dense), scene)
    assert report.ok, report.verdict
    inner = np.concatenate([dense[1:-1], np.zeros((len(dense) - 2, 1))], axis=1)
    assert not collision.body_hits(scene.arm, inner, scene.obstacle_array, *PROOF.margins).any()


def test_the_same_seed_gives_the_same_bridge():
    scene = cylplan.Scene.example("trap-near-core")
    first, again = bridged(scene, 7), bridged(scene, 7)
    assert first is not None and len(first) > 2 and np.array_equal(first, again)  # the trees grew


def test_no_path_gives_none_within_the_budget():
    scene = walled_scene()
    assert bridged(scene, 0, iterations=300) is None
    result = cylplan.plan(scene, params=PlannerParams(bridge_iterations=300))
    assert result.status is not cylplan.Status.REACHED and result.bridge_poses == 0
    assert cylplan.verify(result, scene).safe


def test_the_bridge_leaves_from_the_field_path_and_keeps_its_prefix():
    scene = cylplan.Scene.example("trap-near-core")
    arm = scene.arm
    field = cylplan.plan(scene, params=PlannerParams(escape=False))
    chain = field.joints[:, :3]
    path = bridge.rrt_connect(arm, scene.obstacle_array, chain, arm.ik(scene.goal), PROOF,
                              np.random.default_rng(1), 4000)
    assert path is not None
    kept = next(k for k in range(min(len(path), len(chain))) if not np.array_equal(path[k], chain[k])) \
        if not np.array_equal(path[: len(chain)], chain[: len(path)]) else min(len(path), len(chain))
    assert kept >= 1 and np.array_equal(path[:kept], chain[:kept])
    assert cylplan.verify(as_plan(scene, bridge.densify(arm, path, 12.0)), scene).ok


def test_a_joint_shortcut_never_lengthens_and_stays_clear():
    scene = cylplan.random_scene(3, hard=True)
    path = bridged(scene, 3)
    short = bridge.shortcut_joint_path(scene.arm, path, scene.obstacle_array, PROOF, np.random.default_rng(0), 60)
    scale = bridge.joint_scale(scene.arm)

    def length(p):
        return float(np.linalg.norm(np.diff(p * scale, axis=0), axis=1).sum())

    assert length(short) <= length(path) + 1e-9
    assert np.array_equal(short[0], path[0]) and np.array_equal(short[-1], path[-1])
    assert cylplan.verify(as_plan(scene, bridge.densify(scene.arm, short, 12.0)), scene).ok


def test_densify_bounds_every_body_motion():
    arm = cylplan.Arm()
    path = np.array([[0.1, 0.0, 0.0], [3.0, 400.0, 500.0], [0.5, 100.0, 20.0]])
    dense = bridge.densify(arm, path, 12.0)
    q = np.concatenate([dense, np.zeros((len(dense), 1))], axis=1)
    assert collision.max_body_motion(arm, q[:-1], q[1:]).max() <= 12.0 + 1e-9
    assert np.array_equal(dense[0], path[0]) and np.array_equal(dense[-1], path[-1])
    assert all(any(np.array_equal(p, d) for d in dense) for p in path)


def test_joint_scale_turns_q1_into_millimetres_at_the_outer_reach():
    arm = cylplan.Arm()
    assert bridge.joint_scale(arm)[0] == pytest.approx(math.hypot(arm.a2, arm.d4 + arm.q3_limits[1]))


def brute_force_prefix(arm, rows, poses, exempt_last):
    """``_Checks.clear_prefix`` over every obstacle and every motion, no bound used."""
    usable = len(poses)
    for k in range(1, len(poses)):
        if k == len(poses) - 1 and exempt_last:
            break
        body = collision.body_one(arm.geometry, *poses[k])
        if any(collision.body_hits_one(body, row, *PROOF.margins) for row in rows):
            usable = k
            break
    if usable < 2:
        return 1
    for k in range(usable - 1):
        if collision.motion_meets(arm.geometry, poses[k], poses[k + 1], rows, PROOF.sweep_margin, PROOF.sweep_spacing):
            return k + 1
    return usable


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000))
def test_the_bridge_tests_only_the_obstacles_in_reach_and_decides_as_if_it_tested_all(seed):
    scene = cylplan.random_scene(seed, hard=True)
    arm, rng = scene.arm, np.random.default_rng(seed)
    checks = bridge._Checks(arm, scene.obstacle_array, PROOF)
    rows = [tuple(float(v) for v in r) for r in scene.obstacle_array]
    low, high = arm.limits[:3, 0], arm.limits[:3, 1]
    for _ in range(20):
        a, b = (tuple(float(v) for v in rng.uniform(low, high)) for _ in range(2))
        poses = checks.segment(a, b, 12.0)
        for exempt in (False, True):
            assert checks.clear_prefix(poses, exempt) == brute_force_prefix(arm, rows, poses, exempt)
