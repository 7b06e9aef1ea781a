"""§4 collision detection (eq. 15–23) against brute force, and the printed versions' failures."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cylplan
from cylplan import collision
from cylplan import obstacles as obs

from .conftest import random_joints

coord = st.floats(-400, 400)
point = st.tuples(coord, coord, st.floats(0, 650)).map(np.array)
cylinder = st.tuples(coord, coord, st.floats(10, 100), st.floats(50, 600)).map(lambda c: np.array([c]))


def dense(p_a, p_b, n=20001):
    return p_a + np.linspace(0, 1, n)[:, None] * (p_b - p_a)


@given(point, point, cylinder, st.floats(0, 10))
def test_segment_entry_matches_dense_sampling(p_a, p_b, rows, margin):
    t, p_o, normal = collision.segment_entry(p_a, p_b, rows, margin)
    samples = dense(p_a, p_b)
    inside = obs.contains(rows, samples, margin)[:, 0]
    step = 1 / 20000
    if np.isfinite(t[0]):
        assert 0 <= t[0] <= 1
        np.testing.assert_allclose(p_o[0], p_a + t[0] * (p_b - p_a))
        assert obs.contains(rows, p_o[0], margin + 1e-6)[0]
        assert not inside[: max(0, int(t[0] / step) - 1)].any()  # nothing inside before the entry
        assert abs(np.linalg.norm(normal[0]) - 1) < 1e-9
    else:
        # a miss may only graze within the sampling step
        assert not obs.contains(rows, samples, margin - 0.05)[:, 0].any()


def test_entry_normal_is_radial_on_the_side_and_up_on_the_top():
    rows = np.array([[0.0, 300.0, 50.0, 400.0]])
    _, p_o, n = collision.segment_entry([0, 100, 200], [0, 500, 200], rows)
    np.testing.assert_allclose(p_o[0], [0, 250, 200])
    np.testing.assert_allclose(n[0], [0, -1, 0])
    _, p_o, n = collision.segment_entry([0, 300, 500], [0, 300, 300], rows)
    np.testing.assert_allclose(p_o[0], [0, 300, 400])
    np.testing.assert_allclose(n[0], [0, 0, 1])


def test_printed_foot_point_is_off_the_line_and_its_distance_negative():
    # Errata item 14, on one concrete case.
    p_h, p_g, p_ro = np.array([-350.0, 350, 380]), np.array([-380.0, -330, 420]), np.array([-360.0, 100, 0])
    printed = collision.foot_point_paper(p_h, p_g, p_ro)
    assert printed["D_Cg"] < 0
    corrected = collision.foot_point(p_h, p_g, p_ro)
    d = p_g - p_h
    assert np.linalg.norm(np.cross(corrected - p_h, d)) / np.linalg.norm(d) < 1e-9  # on the line
    assert np.linalg.norm(np.cross(printed["P_C"] - p_h, d)) / np.linalg.norm(d) > 100  # far off it
    brute = dense(p_h, p_g)
    nearest = brute[np.argmin(np.linalg.norm(brute - p_ro, axis=1))]
    np.testing.assert_allclose(corrected, nearest, atol=0.1)


def test_walk_to_contact_finds_the_entry_from_inside():
    rows = np.array([[0.0, 300.0, 50.0, 400.0]])
    inside = lambda x: bool(obs.contains(rows, x)[0])  # noqa: E731
    p_o = collision.walk_to_contact_paper([0, 300, 200], [0, 100, 200], inside)
    assert inside(p_o) and p_o[1] == pytest.approx(252, abs=2.01)
    assert collision.walk_to_contact_paper([0, 100, 200], [0, 0, 200], inside) is None


def random_hits(rng, n):
    out = []
    while len(out) < n:
        rows = np.array([[rng.uniform(-400, 400), rng.uniform(-400, 400), rng.uniform(20, 80), rng.uniform(100, 600)]])
        a, b = rng.uniform([-500, -500, 190], [500, 500, 620], size=(2, 3))
        t, _, _ = collision.segment_entry(a, b, rows)
        if np.isfinite(t[0]):
            out.append((a, b, rows))
    return out


def test_corrected_cone_never_misses_and_printed_cone_does(rng):
    hits = random_hits(rng, 3000)
    gamma = math.radians(60)
    corrected = sum(bool(collision.ee_cone_select(a, b, r, gamma)[0]) for a, b, r in hits)
    printed = sum(bool(collision.ee_cone_select_paper(a, b, r, gamma)[0]) for a, b, r in hits)
    assert corrected == 3000
    assert printed < 0.85 * 3000  # errata item 17: the printed cone drops a large share


def test_projection_t_eq23_is_dimensionless():
    assert collision.projection_t([0, 0, 0], [10, 0, 0], [5, 3, 0]) == pytest.approx(0.5)


def brute_body_hits(arm, q, rows, n=400):
    p_o2, p_rh, p_h = arm.body(q)
    arm_points = p_o2 + np.linspace(0, 1, n)[:, None] * (p_rh - p_o2)
    drop_points = p_h + np.linspace(0, 1, 60)[:, None] * (p_rh - p_h)
    return bool(obs.contains(rows, np.vstack([arm_points, drop_points])).any())


def test_body_hits_agrees_with_brute_force(arm, rng):
    scene = cylplan.Scene.example("paper-six-obstacles")
    rows = scene.obstacle_array
    q = random_joints(arm, rng, 2000)
    exact = collision.body_hits(arm, q, rows, 0.0, 0.0, 0.0).any(axis=-1)
    assert 0.1 < exact.mean() < 0.9
    mismatches = [k for k in range(len(q)) if exact[k] != brute_body_hits(arm, q[k], rows)]
    grazes = [k for k in mismatches if not collision.body_hits(arm, q[k], rows, 2.0, 2.0, 2.0).any()
              or collision.body_hits(arm, q[k], rows, -2.0, -2.0, -2.0).any()]
    assert len(grazes) == len(mismatches) == len([k for k in mismatches if exact[k]])  # sampling only misses grazes


def test_printed_arm_test_misses_arm_collisions(arm, rng):
    # Errata item 19: with z_h in place of z_rh, eq. (20) misses (nearly) every arm collision.
    scene = cylplan.Scene.example("paper-six-obstacles")
    rows = scene.obstacle_array
    found = printed = fixed_z = 0
    for q in random_joints(arm, rng, 4000):
        p_o2, p_rh, _ = arm.body(q)
        hits = obs.horizontal_segment_touches(rows, p_o2, p_rh)
        for i in np.flatnonzero(hits):
            found += 1
            printed += collision.arm_distance_paper(arm, q, rows[i], as_printed=True)["collides"]
            fixed_z += collision.arm_distance_paper(arm, q, rows[i], as_printed=False)["collides"]
    assert found > 100
    assert printed <= 0.05 * found
    assert fixed_z > printed


def test_q2_escape_clears_within_limits_and_is_seeded(arm):
    rows = np.array([[-300.0, 0.0, 40.0, 450.0]])
    q_now = np.append(arm.ik([-330, -150, 300]), 0.0)
    q_next = np.append(arm.ik([-420, 20, 300]), 0.0)
    assert not collision.body_hits(arm, q_now, rows, 10, 10, 5).any()
    assert collision.body_hits(arm, q_next, rows, 10, 10, 5).any()
    margins = (10.0, 10.0, 5.0)
    delta, i = collision.q2_escape(arm, q_now, q_next, rows, 5.0, np.random.default_rng(0), margins)
    assert delta > 0  # floor-standing cylinders can only be cleared by lifting
    lifted = q_next.copy()
    lifted[1] += delta
    assert not collision.body_hits(arm, lifted, rows, *margins).any()
    assert arm.within_limits(lifted)
    lower = q_next.copy()
    lower[1] += delta - 5.0
    assert collision.body_hits(arm, lower, rows, *margins).any()  # the smallest i that works
    again = collision.q2_escape(arm, q_now, q_next, rows, 5.0, np.random.default_rng(0), margins)
    assert again == (delta, i)
    tall = np.array([[-300.0, 0.0, 40.0, 675.0]])  # above the arm's reach plus F_z
    assert collision.q2_escape(arm, q_now, q_next, tall, 5.0, np.random.default_rng(0), margins) is None


def test_motion_hits_catches_a_sweep_whose_ends_are_clear(arm):
    rows = np.array([[-250.0, 250.0, 30.0, 600.0]])
    q0 = np.append(arm.ik([-450, 50, 300]), 0)
    q1 = np.append(arm.ik([-50, 450, 300]), 0)
    assert not collision.body_hits(arm, np.stack([q0, q1]), rows, 0, 0, 0).any()
    assert collision.motion_hits(arm, q0, q1, rows, margin=0.0)
    assert collision.first_motion_hit(arm, np.stack([q0, q0, q1]), rows, 0.0) == 1


# ------------------------------------------------ scalar twins agree with the arrays
@given(point, point, cylinder, st.floats(0, 10), st.floats(0.0, 3.0))
def test_scalar_entry_and_cone_match_the_vectorised_ones(p_a, p_b, rows, margin, gamma):
    t, _, normal = collision.segment_entry(p_a, p_b, rows, margin)
    one = collision.entry_one(tuple(p_a), tuple(p_b - p_a), tuple(rows[0]), margin, margin)
    if np.isfinite(t[0]):
        assert one is not None and one[0] == pytest.approx(t[0], abs=1e-9)
        np.testing.assert_allclose(one[1], normal[0], atol=1e-9)
    else:
        assert one is None
    assert collision.cone_one(tuple(p_a), tuple(p_b - p_a), tuple(rows[0]), gamma, margin) == \
        bool(collision.ee_cone_select(p_a, p_b, rows, gamma, margin)[0])


def test_scalar_body_checks_match_the_vectorised_ones(arm, rng):
    from cylplan.verify import body_clearance

    rows = cylplan.Scene.example("trap-near-core").obstacle_array
    for q in random_joints(arm, rng, 500):
        body = collision.body_one(arm.geometry, *q[:3])
        for margins in ((0.0, 0.0, 0.0), (10.0, 7.0, 5.0)):
            expected = collision.body_hits(arm, q, rows, *margins)
            assert [collision.body_hits_one(body, tuple(r), *margins) for r in rows] == list(expected)
        other = rng.uniform(arm.limits[:, 0], arm.limits[:, 1])
        assert collision.max_body_motion_one(arm.geometry, tuple(q[:3]), tuple(other[:3])) == \
            pytest.approx(float(collision.max_body_motion(arm, q, other)))
        gap = min(collision.body_gap_one(body, tuple(r)) for r in rows)
        assert gap == pytest.approx(max(0.0, float(body_clearance(arm, q[None], rows)[0])), abs=1e-9)


def test_every_hit_lies_within_hit_reach_of_the_obstacle(arm, rng):
    rows = cylplan.random_scene(3).obstacle_array
    q = random_joints(arm, rng, 2000)
    gaps = np.array([[collision.body_gap_one(collision.body_one(arm.geometry, *map(float, qk[:3])), tuple(map(float, r)))
                      for r in rows] for qk in q])
    for margins in ((0.0, 0.0, 0.0), (10.0, 10.0, 5.0), (3.0, 12.0, 8.0)):
        hits = collision.body_hits(arm, q, rows, *margins)
        assert hits.any()  # the property below is not vacuous
        assert (gaps[hits] <= collision.hit_reach(*margins)).all()  # what lets the planner skip far obstacles


def test_first_motion_hit_agrees_with_sampling_every_motion(arm, rng):
    scene = cylplan.random_scene(11)
    rows = scene.obstacle_array
    found = 0
    for _ in range(60):
        joints = random_joints(arm, rng, 6)
        joints[1:] = joints[:1] + 0.15 * (joints[1:] - joints[:1])  # short motions, some near obstacles
        brute = None
        for k in range(len(joints) - 1):
            samples, _ = collision.motion_samples(arm, joints[k:k + 2], 2.0)
            if collision.body_hits(arm, samples, rows, 1.5, 1.5, 1.5).any():
                brute = k
                break
        found += brute is not None
        assert collision.first_motion_hit(arm, joints, rows, margin=1.5, spacing=2.0) == brute
    assert 0 < found < 60


def test_scalar_q2_escape_is_the_vectorised_one(arm, rng):
    rows = cylplan.Scene.example("paper-six-obstacles").obstacle_array
    margins = (10.0, 10.0, 5.0)
    agreed = 0
    for seed in range(200):
        q_now = random_joints(arm, rng, 1)[0]
        q_next = q_now + np.append(rng.normal(0, [0.05, 5, 10]), 0.0)
        q_next = arm.clip(q_next)
        expected = collision.q2_escape(arm, q_now, q_next, rows, 5.0, np.random.default_rng(seed), margins)
        plain = collision.q2_escape_one(arm.geometry, tuple(q_now[:3]), tuple(q_next[:3]), [tuple(r) for r in rows], 5.0,
                                        np.random.default_rng(seed), margins)
        body_now, body_next = collision.body_one(arm.geometry, *q_now[:3]), collision.body_one(arm.geometry, *q_next[:3])
        bounded = collision.q2_escape_one(arm.geometry, tuple(q_now[:3]), tuple(q_next[:3]), [tuple(r) for r in rows], 5.0,
                                          np.random.default_rng(seed), margins,
                                          [collision.body_gap_one(body_now, tuple(r)) for r in rows],
                                          [collision.body_gap_one(body_next, tuple(r)) for r in rows])
        assert plain == expected and bounded == expected
        agreed += expected is not None and expected[1] > 0
    assert agreed > 20
