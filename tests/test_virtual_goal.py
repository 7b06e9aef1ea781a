"""§4-4 virtual goal (eq. 24–27)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import cylplan
from cylplan import virtual_goal as vg

ARM = cylplan.Arm()
MARGINS = (10.0, 10.0, 5.0)


def test_midpoint_eq24():
    np.testing.assert_allclose(vg.midpoint([0, 0, 0], [2, 4, 6]), [1, 2, 3])


@given(st.floats(0.05, 0.95))
def test_printed_eq27_stays_on_the_ray_through_the_midpoint(n_d):
    p_h, p_g = np.array([-100.0, 400, 300]), np.array([-150.0, -380, 350])
    m = vg.midpoint(p_h, p_g)
    printed = vg.moved_midpoint_paper(p_h, p_g, n_d)
    assert abs(m[0] * printed[1] - m[1] * printed[0]) < 1e-6  # same top-view direction: same search line
    corrected = vg.moved_midpoint(p_h, p_g, n_d)
    np.testing.assert_allclose(corrected, p_h + n_d * (p_g - p_h))


def test_printed_line_test_misses_a_core_crossing_between_samples():
    # A chord passing 1 mm inside r_ib, between the t = 0.1 samples (errata item 22).
    r_in = ARM.workspace_bounds().r_inner
    p_h = np.array([-(r_in - 1.0), 630.0, 300.0])
    p_g = np.array([-(r_in - 1.0), -570.0, 300.0])
    assert not vg.leaves_workspace_paper(ARM, p_h, p_g)
    assert not vg.segment_in_workspace(ARM, p_h, p_g)


@given(st.tuples(*(st.floats(-700, 700),) * 2, st.floats(190, 620)), st.tuples(*(st.floats(-700, 700),) * 2, st.floats(190, 620)))
def test_segment_in_workspace_never_passes_a_segment_dense_sampling_rejects(a, b):
    a, b = np.array(a), np.array(b)
    dense = ARM.in_workspace(vg.line_points(a, b, np.linspace(0, 1, 4001))).all()
    assert vg.segment_in_workspace(ARM, a, b) <= dense


def test_segment_in_workspace_agrees_with_dense_sampling_on_random_segments(rng):
    q = rng.uniform(ARM.limits[:3, 0], ARM.limits[:3, 1], size=(400, 2, 3))
    ends = ARM.fk(q)
    verdicts = [(vg.segment_in_workspace(ARM, a, b), ARM.in_workspace(vg.line_points(a, b, np.linspace(0, 1, 4001))).all())
                for a, b in ends]
    assert 0.2 < np.mean([d for _, d in verdicts]) < 0.95
    assert np.mean([e == d for e, d in verdicts]) > 0.99


ARMS = [ARM, cylplan.Arm(a2=-30.0), cylplan.Arm(a2=0.0), cylplan.Arm(q1_limits=(-1.0, 1.0)),
        cylplan.Arm(a2=45.0, q1_limits=(0.0, float(np.radians(359.5)))), cylplan.Arm(q1_limits=(-3.1, 3.1))]


@given(st.sampled_from(range(len(ARMS))), st.tuples(*(st.floats(-1, 1),) * 6))
def test_exact_segment_test_agrees_with_dense_sampling_for_any_arm(k, u):
    # Ends anywhere in the joint limits of six arms (a2 < 0, a2 = 0, sectors of 115°, 190°, 355° and 359.5°):
    # the exact test passes a segment exactly when 20,001 samples along it are all in W.
    arm = ARMS[k]
    q = arm.limits[:3, 0] + (np.array(u).reshape(2, 3) + 1) / 2 * (arm.limits[:3, 1] - arm.limits[:3, 0])
    a_end, b_end = arm.fk(q)
    inside = arm.in_workspace(vg.line_points(a_end, b_end, np.linspace(0, 1, 20001))).all()
    assert vg.segment_in_workspace(arm, a_end, b_end) == inside


def test_exact_segment_test_sees_a_sliver_of_the_gap_samples_step_over():
    arm = cylplan.Arm(q1_limits=(0.0, float(np.radians(359.9))))  # a gap of 0.1° in q1
    g = arm.geometry
    p = g.fk_one(float(np.radians(359.95)), 200.0, 50.0)  # in the gap, 0.16 mm from either edge at this reach
    assert not arm.in_workspace(np.array(p))
    # A chord through p, across the gap, its ends 20 mm away on either side: 2 mm samples step over the gap.
    e = np.array([p[0], p[1]]) / np.hypot(p[0], p[1])
    across = np.array([-e[1], e[0], 0.0])
    a_end, b_end = np.array(p) - 20 * across, np.array(p) + 20 * across
    assert arm.in_workspace(a_end) and arm.in_workspace(b_end)
    samples = vg.line_points(a_end, b_end, np.linspace(0, 1, 20))  # about 2 mm apart, none in the gap
    assert arm.in_workspace(samples).all()
    assert not vg.segment_in_workspace(arm, a_end, b_end)


def test_virtual_goal_found_for_the_paper_scene_is_proper():
    scene = cylplan.Scene.example("paper-virtual-goal")
    rows = scene.obstacle_array
    assert not vg.segment_in_workspace(ARM, scene.start, scene.goal)
    v = vg.find_virtual_goal(ARM, rows, scene.start, scene.goal, np.random.default_rng(0), MARGINS)
    assert v is not None
    assert vg.is_proper(ARM, rows, scene.start, scene.goal, v, MARGINS)
    assert vg.segment_in_workspace(ARM, scene.start, v) and vg.segment_in_workspace(ARM, v, scene.goal)


def test_boundary_point_is_on_the_outer_circle():
    b = vg.boundary_point(ARM, [-200.0, 50.0, 300.0], [-1.0, 0.0, 0.0])
    assert abs(np.hypot(b[0], b[1]) - ARM.workspace_bounds().r_outer) < 1e-9
    assert b[1] == 50.0 and b[0] < -200 and b[2] == 300.0


def test_vectorised_core_test_is_a_necessary_condition(rng):
    q = rng.uniform(ARM.limits[:3, 0], ARM.limits[:3, 1], size=(300, 2, 3))
    ends = ARM.fk(q)
    fast = vg.clears_core(ARM, ends[:, 0], ends[:, 1])
    exact = np.array([vg.segment_in_workspace(ARM, a, b) for a, b in ends])
    assert not np.any(exact & ~fast)  # whatever the exact test passes, the fast one passes
    assert (~fast).sum() > 20  # and it does reject core crossings



def test_first_proper_is_the_first_point_of_the_search_lines_is_proper_accepts():
    scene = cylplan.Scene.example("paper-virtual-goal")
    rows = scene.obstacle_array
    rng = np.random.default_rng(9)
    b = ARM.workspace_bounds()
    g = ARM.geometry
    t_values = np.arange(0.05, 1.0 + 1e-9, 0.05).tolist()
    skipped = found_some = 0
    for _ in range(60):
        m = tuple(rng.uniform([-b.r_outer, -b.r_outer, b.z_min], [b.r_outer, b.r_outer, b.z_max]).tolist())
        directions = [tuple(d) for d in rng.normal(size=(4, 2)).tolist()]
        candidates = vg.search_candidates(g.r_outer, m, directions, t_values)
        proper = [vg.is_proper(ARM, rows, scene.start, scene.goal, np.array(c), MARGINS) for c in candidates]
        found = vg.first_proper(g, [tuple(r) for r in rows.tolist()], tuple(scene.start), tuple(scene.goal), m,
                                directions, t_values, MARGINS)
        expected = next((c for c, ok in zip(candidates, proper) if ok), None)
        assert found == expected
        skipped += proper.index(True) if True in proper else len(proper)
        found_some += found is not None
    assert skipped > 30 and found_some > 5  # improper points came first, often: the order is tested, not only the first
