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



def test_first_proper_is_the_first_candidate_is_proper_accepts():
    scene = cylplan.Scene.example("paper-virtual-goal")
    rows = scene.obstacle_array
    rng = np.random.default_rng(9)
    b = ARM.workspace_bounds()
    skipped = 0
    for _ in range(30):
        candidates = rng.uniform([-b.r_outer, -b.r_outer, b.z_min], [b.r_outer, b.r_outer, b.z_max], size=(40, 3))
        proper = [vg.is_proper(ARM, rows, scene.start, scene.goal, c, MARGINS) for c in candidates]
        found = vg.first_proper(ARM.geometry, [tuple(r) for r in rows.tolist()], tuple(scene.start),
                                tuple(scene.goal), candidates.tolist(), MARGINS)
        expected = next((tuple(c) for c, ok in zip(candidates, proper) if ok), None)
        assert found == expected
        skipped += proper.index(True) if True in proper else len(proper)
    assert skipped > 30  # improper candidates came first, often: the order is tested, not only the first
