"""The proof that no path exists (cylplan.reachability), held to brute force and to paths that do exist."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import cylplan
from cylplan import Cylinder, PlannerParams, Scene, bridge, collision, reachability
from cylplan.bench import scenes as bench_scenes

MARGINS = PlannerParams().margins
ARM = cylplan.Arm()
G = ARM.geometry

posts = st.tuples(st.floats(-450, 450), st.floats(-450, 450), st.floats(3, 60), st.floats(100, 1200))


def rows_of(scene: Scene) -> list:
    return [tuple(float(v) for v in row) for row in scene.obstacle_array]


def joints_of(scene: Scene, point) -> tuple:
    return tuple(float(v) for v in scene.arm.ik(point)[:3])


def hits(q, rows, margins=MARGINS) -> bool:
    body = collision.body_one(G, q[0], q[1], q[2])
    return any(collision.body_hits_one(body, row, *margins) for row in rows)


@settings(max_examples=200, deadline=None)
@given(row=posts, angle=st.floats(0.0, 3.3), half_width=st.floats(1e-4, 0.05), u=st.floats(-1, 1),
       v=st.floats(0, 1), margins=st.tuples(st.floats(0, 30), st.floats(0, 30), st.floats(0, 30)))
def test_every_pose_of_a_certainly_blocked_interval_hits_by_the_planners_own_test(row, angle, half_width, u, v,
                                                                                   margins):
    """The proof's one lemma, against eq. (18)-(20) as the planner tests them: blocked means blocked at every angle."""
    for low, high, k in reachability.blocked_q3(G, [row], margins, angle, half_width):
        assert k == 0
        low, high = max(low, G.q3_low), min(high, G.q3_high)
        if low > high:
            continue
        q = (angle + u * half_width, G.q2_high, low + v * (high - low))
        assert hits(q, [row], margins), (row, angle, half_width, q)


@settings(max_examples=300, deadline=None)
@given(row=posts, q1=st.floats(0.0, 3.3), q2=st.floats(0, 431.8), q3=st.floats(0, 584.2), lift=st.floats(0, 1))
def test_raising_the_arm_never_brings_it_nearer_an_obstacle(row, q1, q2, q3, lift):
    """Why the top height decides: a pose that keeps the margins keeps them higher up, q1 and q3 unchanged."""
    if not hits((q1, q2, q3), [row]):
        assert not hits((q1, q2 + lift * (G.q2_high - q2), q3), [row])


@settings(max_examples=200, deadline=None)
@given(intervals=st.lists(st.tuples(st.floats(-100, 700), st.floats(0, 300)), max_size=6), probe=st.floats(0, 584.2))
def test_the_free_intervals_are_exactly_what_no_blocked_interval_covers(intervals, probe):
    blocked = [(a, a + w, k) for k, (a, w) in enumerate(intervals)]
    free = reachability.free_q3(blocked, G.q3_low, G.q3_high)
    inside_blocked = any(a < probe < b for a, b, _ in blocked)
    inside_free = any(a <= probe <= b for a, b, _, _ in free)
    assert inside_blocked != inside_free or any(math.isclose(probe, e) for a, b, _ in blocked for e in (a, b))
    assert all(G.q3_low <= a <= b <= G.q3_high for a, b, _, _ in free)


def test_a_ring_of_posts_taller_than_the_arm_cuts_q1_into_rooms():
    ring = [Cylinder(150 * math.cos(t), 150 * math.sin(t), 25, 900) for t in np.arange(4) * math.pi / 2]
    scene = Scene(obstacles=ring, start=ARM.fk([0.8, 200, 300]), goal=ARM.fk([2.4, 200, 300]))
    proof = reachability.separation(G, rows_of(scene), MARGINS, joints_of(scene, scene.start),
                                    joints_of(scene, scene.goal))
    assert proof is not None and proof.margins == MARGINS and proof.resolution == reachability.RESOLUTIONS_MM[0]
    assert proof.walls == [1, 2]  # the posts at q1 = 0 (+y) and q1 = 90° (-x), either side of the start
    same_room = scene.replace(goal=ARM.fk([1.1, 50, 100]))
    assert reachability.separation(G, rows_of(same_room), MARGINS, joints_of(scene, scene.start),
                                   joints_of(same_room, same_room.goal)) is None


def test_posts_the_arm_can_rise_over_cut_nothing():
    low = [Cylinder(150 * math.cos(t), 150 * math.sin(t), 25, 600) for t in np.arange(4) * math.pi / 2]
    scene = Scene(obstacles=low, start=ARM.fk([0.8, 200, 300]), goal=ARM.fk([2.4, 200, 300]))
    # the drop hangs a3 = 60 mm below the arm's top (682 mm): 622 mm clears a 600 mm post by more than F_ee
    assert reachability.separation(G, rows_of(scene), MARGINS, joints_of(scene, scene.start),
                                   joints_of(scene, scene.goal)) is None
    assert cylplan.plan(scene).status is cylplan.Status.REACHED


def test_a_start_nearer_than_the_margins_is_proven_at_the_share_it_keeps():
    for seed in (4, 12, 124):  # rings whose start or goal lies 2-10 mm from a post
        scene = bench_scenes.adversarial_scene(seed)
        proof = reachability.separation(G, rows_of(scene), MARGINS, joints_of(scene, scene.start),
                                        joints_of(scene, scene.goal))
        assert proof is not None and all(p < m for p, m in zip(proof.margins, MARGINS)), (seed, proof)
        start, goal = joints_of(scene, scene.start), joints_of(scene, scene.goal)
        assert not hits(start, rows_of(scene), proof.margins) and not hits(goal, rows_of(scene), proof.margins)
        result = cylplan.plan(scene)
        assert result.status is cylplan.Status.NO_PATH and "keep only" in result.message, result.message


def test_an_arm_that_can_go_below_the_floor_gets_no_proof():
    """Below z = 0 eq. (18)-(20) test nothing, so raising the arm would no longer only free it."""
    ring = [(150 * math.cos(t), 150 * math.sin(t), 25.0, 900.0) for t in np.arange(4) * math.pi / 2]
    assert reachability.separation(G, ring, MARGINS, (0.8, 200.0, 300.0), (2.4, 200.0, 300.0)) is not None
    low_arm = cylplan.Arm(d1=-10.0).geometry
    assert reachability.separation(low_arm, ring, MARGINS, (0.8, 200.0, 300.0), (2.4, 200.0, 300.0)) is None


def _keeps_the_margins_all_the_way(scene: Scene, result) -> bool:
    dense = bridge.densify(scene.arm, result.joints[:, :3], 0.25)
    return not any(hits(tuple(q), rows_of(scene)) for q in dense.tolist())


@pytest.mark.parametrize("builder, seeds", [(bench_scenes.thin_posts_scene, range(40)),
                                            (bench_scenes.dense_scene, range(15)),
                                            (lambda s: cylplan.random_scene(s, hard=True), range(15))])
def test_no_proof_where_a_path_keeps_the_margins_all_the_way(builder, seeds):
    """Soundness on scenes it was not built for: wherever a path exists, the proof must not say there is none."""
    checked = 0
    for seed in seeds:
        scene = builder(seed)
        result = cylplan.plan(scene)
        if result.status is not cylplan.Status.REACHED or not _keeps_the_margins_all_the_way(scene, result):
            continue
        checked += 1
        assert reachability.separation(scene.arm.geometry, rows_of(scene), MARGINS, joints_of(scene, scene.start),
                                       joints_of(scene, scene.goal)) is None, scene.name
    assert checked >= len(seeds) // 4  # many paths come nearer than the margins between poses (motions keep sweep_margin)


def test_the_thin_posts_no_search_solves_are_proven_and_keep_the_field_path():
    for seed in (10, 224, 327):  # RRT-Connect fails them too (3 seeds x 5 s each, the bench's completeness check)
        scene = bench_scenes.thin_posts_scene(seed)
        result = cylplan.plan(scene)
        assert result.status is cylplan.Status.NO_PATH and result.bridge_poses == 0, (seed, result.message)
        assert cylplan.verify(result, scene).safe and len(result.points) > 1
