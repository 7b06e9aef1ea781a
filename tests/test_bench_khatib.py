"""cylplan.bench.khatib: the gradient is the potential's, and the field's paths are clear."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cylplan
from cylplan import ParameterError, collision
from cylplan.bench import khatib

SCENE = cylplan.Scene.example("paper-six-obstacles")
PARAMS = khatib.KhatibParams(eta=1e6, rho0=100.0)


def finite_difference(q, h=1e-4):
    grad = np.zeros(3)
    for i, scale in enumerate((1e-5, h, h)):
        up, down = q.copy(), q.copy()
        up[i] += scale
        down[i] -= scale
        grad[i] = (khatib.potential(SCENE.arm, up, SCENE, PARAMS)
                   - khatib.potential(SCENE.arm, down, SCENE, PARAMS)) / (2 * scale)
    return grad


@settings(max_examples=80, deadline=None)
@given(st.floats(0.05, 3.25), st.floats(5.0, 425.0), st.floats(5.0, 575.0))
def test_gradient_matches_finite_differences_of_the_potential(q1, q2, q3):
    q = np.array([q1, q2, q3])
    arm_d, drop_d = khatib.clearances(SCENE.arm, q, SCENE.obstacle_array, PARAMS.margins)
    distances = np.concatenate([arm_d, drop_d])
    # Away from contact and from the kinks (ρ0, a part's edge), where the potential is smooth.
    if distances.min() < 3.0 or np.abs(distances - PARAMS.rho0).min() < 1.0:
        return
    analytic = khatib.gradient(SCENE.arm, q, SCENE, PARAMS)
    numeric = finite_difference(q)
    assert np.allclose(analytic, numeric, rtol=2e-3, atol=1e-3 * np.abs(numeric).max() + 1e-6)


def test_the_repulsive_term_pushes_away_from_a_close_obstacle():
    one = cylplan.Scene(obstacles=[cylplan.Cylinder(-300, 100, 40, 600)], start=[-200, 400, 400],
                        goal=[-200, 400, 400])
    arm = one.arm
    q = arm.ik([-300, 160, 400])  # the gripper drop 20 mm from the cylinder's side
    attract_free = khatib.KhatibParams(k_att=1e-9, eta=1e6, rho0=60.0)
    step = -khatib.gradient(arm, q, one, attract_free)
    before = khatib.clearances(arm, q, one.obstacle_array, attract_free.margins)[1][0]
    after = khatib.clearances(arm, q + 1e-4 * step / np.linalg.norm(step) / [700, 1, 1],
                              one.obstacle_array, attract_free.margins)[1][0]
    assert after > before


def test_clearance_agrees_with_body_hits():
    rng = np.random.default_rng(3)
    arm, obstacles = SCENE.arm, SCENE.obstacle_array
    for q in rng.uniform(arm.limits[:3, 0], arm.limits[:3, 1], size=(300, 3)):
        arm_d, drop_d = khatib.clearances(arm, q, obstacles, PARAMS.margins)
        hits = collision.body_hits(arm, np.append(q, 0), obstacles, *PARAMS.margins)
        touching = (arm_d <= 0) | (drop_d <= 0)
        clear_of_edge = np.minimum(np.abs(arm_d), np.abs(drop_d)) > 1e-6
        assert np.array_equal(hits[clear_of_edge], touching[clear_of_edge])


def test_every_returned_path_is_safe_and_reached_ones_end_at_the_goal():
    statuses = set()
    for seed in range(6):
        scene = cylplan.random_scene(seed, hard=True)
        result = khatib.plan_khatib(scene)
        report = cylplan.verify(result, scene)
        assert report.safe, report.verdict
        statuses.add(result.status.value)
        if result.status is khatib.KhatibStatus.REACHED:
            assert report.complete
    assert "reached" in statuses


def test_a_free_scene_is_reached_along_a_nearly_straight_line():
    scene = cylplan.Scene(obstacles=[], start=[-300, 300, 400], goal=[-400, -200, 450])
    result = khatib.plan_khatib(scene)
    assert result.status is khatib.KhatibStatus.REACHED
    length = np.linalg.norm(np.diff(result.points, axis=0), axis=1).sum()
    assert length < 1.5 * np.linalg.norm(scene.goal - scene.start)


def test_the_trap_is_a_local_minimum_for_the_classic_field():
    result = khatib.plan_khatib(cylplan.Scene.example("trap-near-core"))
    assert result.status is not khatib.KhatibStatus.REACHED


def test_tuning_ranks_the_grid_best_first():
    scenes = [cylplan.random_scene(1_000_000 + k, hard=True) for k in range(2)]
    rows = khatib.tune(scenes, etas=(1e5, 1e7), rho0s=(20.0,))
    assert len(rows) == 2 and rows[0]["reached"] >= rows[1]["reached"]
    assert {r["eta"] for r in rows} == {1e5, 1e7}


@pytest.mark.parametrize("change, field", [({"eta": -1.0}, "eta"), ({"rho0": 0.0}, "rho0"),
                                           ({"step": 9.0}, "step"), ({"max_steps": 0}, "max_steps"),
                                           ({"margins": (1, 2)}, "margins")])
def test_bad_parameters_are_refused_by_name(change, field):
    with pytest.raises(ParameterError) as raised:
        khatib.KhatibParams(**change)
    assert raised.value.field == field
