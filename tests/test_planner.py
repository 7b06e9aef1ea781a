"""§6 the off-line path mode: example scenes, paper mode, statuses, determinism, random scenes."""

import collections

import numpy as np
import pytest

import cylplan
from cylplan.bench.scenes import thin_posts_scene
from cylplan import PlannerParams, Status, planner


def _safe_but_short(report):
    """What a plan that ended early walked is safe; it is not complete, and says how far short it is."""
    return report.safe and not report.complete and not report.ok and report.verdict.startswith("safe, ends")


@pytest.fixture(scope="module")
def plans():
    out = {}
    for name in cylplan.Scene.examples():
        scene = cylplan.Scene.example(name)
        out[name] = (scene, cylplan.plan(scene, seed=0))
    return out


def test_paper_six_obstacles_reaches_without_virtual_goal_and_verifies(plans):
    scene, result = plans["paper-six-obstacles"]
    assert result.status is Status.REACHED
    assert result.virtual_goals == []
    np.testing.assert_array_equal(result.points[0], scene.start)
    np.testing.assert_array_equal(result.points[-1], scene.goal)
    assert cylplan.verify(result, scene).ok


def test_paper_virtual_goal_reaches_through_exactly_one_virtual_goal(plans):
    scene, result = plans["paper-virtual-goal"]
    assert result.status is Status.REACHED
    assert len(result.virtual_goals) == 1
    assert any("virtual goal set" in e for _, e in result.events)
    assert cylplan.verify(result, scene).ok


def test_trap_near_core_ends_reached_and_clean(plans):
    scene, result = plans["trap-near-core"]
    assert result.status is Status.REACHED and result.escapes >= 1
    assert cylplan.verify(result, scene).ok


def test_trap_near_core_stalls_a_plain_field():
    scene = cylplan.Scene.example("trap-near-core")
    result = cylplan.plan(scene, params=cylplan.PlannerParams(escape=False))
    assert result.status is Status.LOCAL_MINIMUM
    assert _safe_but_short(cylplan.verify(result, scene))  # what it did walk is still clean


def test_paper_mode_collides_where_the_corrected_mode_is_clean(plans):
    scene, corrected = plans["paper-six-obstacles"]
    paper = cylplan.plan(scene, params=cylplan.PlannerParams(mode="paper"))
    report = cylplan.verify(paper, scene)
    assert report.collision and report.first_collision is not None
    assert paper.status is Status.COLLIDED
    assert cylplan.verify(corrected, scene).ok


def test_joints_are_the_exact_solve(plans):
    from cylplan.joints import exact_joint_solve

    for scene, result in plans.values():
        np.testing.assert_allclose(result.joints, exact_joint_solve(scene.arm, result.points), rtol=0, atol=1e-12)
    scene, result = plans["paper-six-obstacles"]
    np.testing.assert_allclose(scene.arm.fk(result.joints), result.points, atol=1e-9)
    assert scene.arm.within_limits(result.joints).all()


def test_same_seed_same_path_bit_for_bit():
    scene = cylplan.Scene.example("trap-near-core")
    a, b = cylplan.plan(scene, seed=5), cylplan.plan(scene, seed=np.int64(5))  # any integer type will do
    assert a.points.tobytes() == b.points.tobytes() and a.joints.tobytes() == b.joints.tobytes()


def test_trace_has_one_record_per_step_with_vectors(plans):
    scene, result = plans["paper-six-obstacles"]
    assert len(result.trace) == result.steps
    record = next(r for r in result.trace if r.repels)
    assert record.attract.shape == (3,) and record.resultant.shape == (3,)
    i, v = record.repels[0]
    assert 0 <= i < len(scene.obstacles) and v.shape == (3,)
    assert record.alpha in (2.0, 12.0)
    np.testing.assert_array_equal(result.trace[0].point, scene.start)
    assert [r.index for r in result.trace[-3:]] == [result.steps - 2, result.steps - 1, result.steps]
    np.testing.assert_allclose(record.resultant, record.attract + sum(v for _, v in record.repels))


def test_arm_collisions_are_avoided_with_q2_and_logged():
    # A tall, thin obstacle between the column and the path: the arm must rise over it.
    scene = cylplan.Scene(obstacles=[cylplan.Cylinder(-200, 0, 25, 420)], start=(-450, 250, 300), goal=(-450, -250, 300))
    result = cylplan.plan(scene)
    assert result.status is Status.REACHED
    assert any("arm collision with obstacle 0: q2 +" in e for _, e in result.events)
    assert result.joints[:, 1].max() + scene.arm.d1 > 420  # the arm went over the top
    assert cylplan.verify(result, scene).ok


def test_start_equal_to_goal_is_reached_at_once():
    scene = cylplan.Scene(obstacles=[], start=(-300, 100, 300), goal=(-300, 100, 300))
    for mode in ("corrected", "paper"):
        result = cylplan.plan(scene, params=cylplan.PlannerParams(mode=mode))
        assert result.status is Status.REACHED and len(result.points) == 1 and result.steps == 0


def test_other_geometries_plan_clean_paths():
    rng = np.random.default_rng(5)
    for k in range(40):
        arm = cylplan.Arm(d1=float(rng.uniform(150, 400)), a2=float(rng.uniform(-60, 60)),
                          a3=float(rng.uniform(0, 150)), d4=float(rng.uniform(60, 250)))
        scene = cylplan.random_scene(k, hard=bool(k % 2), arm=arm)
        result = cylplan.plan(scene, seed=k)
        report = cylplan.verify(result, scene)
        assert not report.collision, (k, result.status)
        assert result.status is not Status.COLLIDED


def test_step_limit_status():
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene, params=cylplan.PlannerParams(max_steps=5))
    assert result.status is Status.STEP_LIMIT and result.steps == 5
    assert _safe_but_short(cylplan.verify(result, scene))


def test_no_virtual_goal_status():
    # A thin annulus (q3 travels 5 mm): no point sees both ends, 90 degrees apart, in straight lines inside W.
    arm = cylplan.Arm(q3_limits=(0.0, 5.0))
    start = arm.fk([0.2, 100, 2.5])
    goal = arm.fk([1.8, 100, 2.5])
    scene = cylplan.Scene(obstacles=[], start=start, goal=goal, arm=arm)
    field = cylplan.plan(scene, params=cylplan.PlannerParams(vg_random_tries=3, escape=False))
    assert field.status is Status.NO_VIRTUAL_GOAL
    assert len(field.points) == 1 and cylplan.verify(field, scene).safe


def test_the_bridge_goes_where_no_virtual_goal_can():
    # The same thin annulus: the joint-space bridge needs no virtual goal, since joint motions stay in W.
    arm = cylplan.Arm(q3_limits=(0.0, 5.0))
    scene = cylplan.Scene(obstacles=[], start=arm.fk([0.2, 100, 2.5]), goal=arm.fk([1.8, 100, 2.5]), arm=arm)
    result = cylplan.plan(scene, params=cylplan.PlannerParams(vg_random_tries=3))
    assert result.status is Status.REACHED and "bridge" in result.message
    assert cylplan.verify(result, scene).ok


def test_arm_blocked_status():
    # A wall taller than the arm can rise, right across the way, with no room around it.
    scene = cylplan.Scene(obstacles=[cylplan.Cylinder(-330, 0, 40, 700)], start=(-450, 150, 300), goal=(-450, -150, 300))
    result = cylplan.plan(scene, params=cylplan.PlannerParams(escape=False))
    assert result.status in (Status.ARM_BLOCKED, Status.LOCAL_MINIMUM)
    assert _safe_but_short(cylplan.verify(result, scene))


@pytest.mark.parametrize("field, value", [("rho", -1.0), ("alpha_far", float("nan")), ("mode", "fast"),
                                          ("sweep_margin", 0.5), ("alpha_near", 50.0), ("rho", "60"),
                                          ("max_steps", 100.5), ("escape", "no"), ("q2_step", np.float32(5))])
def test_bad_params_name_the_field(field, value):
    with pytest.raises(cylplan.ParameterError) as info:
        cylplan.PlannerParams(**{field: value})
    assert info.value.field == field and str(info.value).startswith(field)


def test_plan_json_round_trip(tmp_path, plans):
    _, result = plans["paper-virtual-goal"]
    path = result.save(tmp_path / "plan.json")
    again = cylplan.Plan.load(path)
    assert again.status is result.status
    np.testing.assert_allclose(again.points, result.points, atol=1e-6)
    np.testing.assert_allclose(again.joints, result.joints, atol=1e-8)
    assert len(again.virtual_goals) == 1


@pytest.mark.slow
@pytest.mark.parametrize("hard", [False, True])
def test_300_random_scenes(hard):
    counts = collections.Counter()
    for seed in range(300):
        scene = cylplan.random_scene(seed, hard=hard)
        result = cylplan.plan(scene, seed=seed)
        counts[result.status] += 1
        assert isinstance(result.status, Status)
        if result.reached:
            report = cylplan.verify(result, scene)
            assert report.ok, (seed, report.summary())
        else:
            assert result.message
            assert result.status is not Status.COLLIDED
    assert counts[Status.REACHED] >= (297 if hard else 290), counts


def test_near_step_when_an_obstacle_is_close_even_without_a_predicted_contact():
    # Errata item 11: eq. (12) looks only at D_a; moving away from a close obstacle still takes the near step.
    scene = cylplan.Scene(obstacles=[cylplan.Cylinder(-300, 0, 40, 500)], start=(-300, 80, 380), goal=(-300, 500, 380))
    record = cylplan.field_at(scene, scene.start)
    assert not record.repels  # the motion goes away: no contact is predicted
    assert record.alpha == cylplan.PlannerParams().alpha_near
    far = cylplan.field_at(scene.replace(start=(-300, 250, 380)), (-300, 250, 380))
    assert far.alpha == cylplan.PlannerParams().alpha_far


def test_distance_bounds_rule_out_only_what_the_exact_tests_would_pass():
    """The planner skips tests that distance bounds decide; computing every one gives the same plan, bit for bit."""
    from cylplan.planner import _plan

    scenes = [cylplan.random_scene(seed, hard=True) for seed in range(25)]
    scenes += [cylplan.Scene.example(name) for name in cylplan.Scene.examples()]
    params = cylplan.PlannerParams()
    lifts = 0
    for k, scene in enumerate(scenes):
        fast = _plan(scene, scene.arm, params, k, cull=True)
        full = _plan(scene, scene.arm, params, k, cull=False)
        assert fast.status is full.status and fast.steps == full.steps
        np.testing.assert_array_equal(fast.points, full.points)
        assert fast.events == full.events
        lifts += sum("arm collision" in e for _, e in fast.events)
    assert lifts > 10  # the q2 lifts, where bounds are carried through a lift, were exercised


def test_scenes_and_plans_survive_pickle_and_deepcopy(plans):
    import copy
    import pickle

    scene, result = plans["paper-virtual-goal"]
    for clone in (pickle.loads(pickle.dumps((scene, result))), copy.deepcopy((scene, result))):
        scene2, result2 = clone
        assert scene2.arm == scene.arm and scene2.arm.geometry.a2 == scene.arm.a2
        np.testing.assert_array_equal(result2.points, result.points)
        assert len(result2.trace) == len(result.trace) and result2.trace[5].alpha == result.trace[5].alpha
        np.testing.assert_array_equal(cylplan.plan(scene2).points, result.points)


# --------------------------------------------------- beyond the paper: completion
def long_way_round_scene():
    """The long-way arm (q1 in [-20°, 250°]): from 224° to -13°, where the straight line crosses the core."""
    from cylplan.bench.scenes import LONG_WAY_ARM as arm
    base = cylplan.random_scene(0, arm=arm)
    return base.replace(start=arm.fk([3.9096, 161.2487, 403.2548]), goal=arm.fk([-0.2252, 56.5828, 24.6013]))


def test_the_paper_mode_ends_left_workspace_and_keeps_its_path():
    scene = long_way_round_scene()
    result = cylplan.plan(scene, params=PlannerParams(mode="paper"))
    assert result.status is Status.LEFT_WORKSPACE and "left the workspace at point" in result.message
    report = cylplan.verify(result, scene)
    assert report.limit_violations and report.status_agrees  # kept whole, for study: verify shows where
    assert len(result.points) == len(result.joints) > report.limit_violations[0] + 1


def test_where_one_virtual_goal_is_not_enough_the_corrected_planner_still_arrives():
    scene = long_way_round_scene()
    assert cylplan.plan(scene, params=PlannerParams(escape=False)).status is Status.NO_VIRTUAL_GOAL
    result = cylplan.plan(scene)
    assert result.status is Status.REACHED and result.bridge_poses > 0
    assert cylplan.verify(result, scene).ok


def test_thin_posts_that_stall_the_field_are_bridged():
    from cylplan.bench.scenes import thin_posts_scene
    bridged = 0
    for seed in range(8):  # seed 4 stalls the field and its escapes: the bridge threads the posts
        scene = thin_posts_scene(seed)
        result = cylplan.plan(scene, seed=seed)
        assert result.status is Status.REACHED, (seed, result.message)
        assert cylplan.verify(result, scene).ok
        bridged += result.bridge_poses > 0
    assert bridged  # the set does need the bridge somewhere


def test_escapes_that_bring_the_arm_no_nearer_the_goal_give_way_to_the_bridge():
    scene = thin_posts_scene(4)  # the field dead-ends behind the posts, escape after escape, no nearer the goal
    result = cylplan.plan(scene, seed=4)
    assert result.status is Status.REACHED and result.bridge_poses > 0
    assert f"the last {planner.FUTILE_ESCAPES} no nearer the goal" in result.message
    assert result.escapes < PlannerParams().max_escapes
    assert cylplan.verify(result, scene).ok
    events = [e for step in result.trace for e in step.events]
    assert f"{planner.FUTILE_ESCAPES} escapes brought the arm less than 12 mm nearer the goal" in events
    # Without a bridge to hand over to, the field keeps its escapes to the last one.
    field_only = cylplan.plan(scene, params=PlannerParams(bridge_iterations=0), seed=4)
    assert field_only.escapes == PlannerParams().max_escapes and "no nearer" not in field_only.message


def test_escapes_are_futile_only_after_enough_of_them_made_no_progress():
    k = planner.FUTILE_ESCAPES
    stuck = [100.0] * (k + 1)
    assert planner.escapes_futile(stuck, 12.0)
    assert not planner.escapes_futile(stuck[:k], 12.0)  # too few escapes yet to judge
    improving = [100.0 - 13.0 * j for j in range(k + 1)]
    assert not planner.escapes_futile(improving, 12.0)  # each escape gained more than the step
    assert planner.escapes_futile([100.0] + [95.0] * k, 12.0)  # 5 mm over k escapes is not progress


def test_the_shortcut_pass_shortens_and_keeps_the_field_s_steps():
    from cylplan.bench.metrics import vertical_reversals
    scene = cylplan.Scene.example("paper-six-obstacles")
    raw = cylplan.plan(scene, params=PlannerParams(shortcut=False))
    short = cylplan.plan(scene)
    assert raw.steps == short.steps and len(raw.trace) == len(short.trace)  # the same field, then the pass
    assert short.length < raw.length and cylplan.verify(short, scene).ok
    assert vertical_reversals(raw.points) > 6 >= vertical_reversals(short.points)  # no q2 chatter left
    assert any("shortcut pass" in e for _, e in short.events)


def test_shortcuts_on_hard_scenes_are_safe_and_never_longer():
    for seed in range(25):
        scene = cylplan.random_scene(seed, hard=True)
        raw = cylplan.plan(scene, params=PlannerParams(shortcut=False), seed=seed)
        short = cylplan.plan(scene, seed=seed)
        assert short.status is raw.status
        assert short.length <= raw.length + 1e-6
        assert cylplan.verify(short, scene).ok == cylplan.verify(raw, scene).ok


def test_the_smoothing_step_cuts_corners_only_shortens_and_every_chord_is_proven():
    from cylplan import postpass
    from cylplan.bench.metrics import path_length
    from cylplan.planner import field_loop
    from cylplan.run_state import RunState
    cuts = 0
    for seed in range(12):
        scene = cylplan.random_scene(seed, hard=True)
        run = RunState(scene, scene.arm, PlannerParams(), seed, True, None)
        if field_loop(run)[0] is not Status.REACHED:
            continue
        postpass.shortcut(run)
        before = path_length(np.array(run.points))
        made = postpass.smooth(run)
        cuts += made
        points = np.array(run.points)
        assert path_length(points) <= before + 1e-9
        joints = np.zeros((len(points), 4))
        joints[:, :3] = run.q
        smoothed = cylplan.Plan(status=Status.REACHED, points=points, joints=joints)
        assert cylplan.verify(smoothed, scene).ok, seed  # every chord is clear, inside W, joined end to end
        if made:
            assert path_length(points) < before
    assert cuts > 0


def test_completed_plans_are_deterministic_per_seed():
    scene = long_way_round_scene()
    first, again = cylplan.plan(scene, seed=5), cylplan.plan(scene, seed=5)
    assert np.array_equal(first.points, again.points) and first.message == again.message
    assert cylplan.plan(scene, seed=2**128 - 1).status is Status.REACHED


def test_shortcut_must_be_a_bool():
    with pytest.raises(cylplan.ParameterError, match="shortcut"):
        PlannerParams(shortcut=1)
    with pytest.raises(cylplan.ParameterError, match="bridge_iterations"):
        PlannerParams(bridge_iterations=2.5)


def test_a_goal_too_close_for_any_proven_motion_is_reported_at_once():
    # Valid for the scene (clear of the obstacle), but within sweep_margin of it: no motion can be proven to end there.
    scene = cylplan.Scene.example("trap-near-core")
    far = scene.replace(goal=(-271.84785909387233, -382.5496880699899, 474.0))
    result = cylplan.plan(far)
    assert result.status is Status.GOAL_BLOCKED and result.steps == 0 and len(result.points) == 1
    assert "within sweep_margin = 1.5 mm of obstacle" in result.message and "move the goal" in result.message
    assert cylplan.verify(result, far).status_agrees
    assert "sweep_margin" not in cylplan.plan(scene).message


def test_margins_no_pose_can_keep_are_reported_at_once_not_searched():
    # The cases: every margin at 1000 mm, or sweep_margin alone (the goal lies within it).
    scene = cylplan.Scene.example("paper-six-obstacles")
    for params in (PlannerParams(sweep_margin=1000.0),
                   PlannerParams(ee_margin=1000.0, arm_margin=1000.0, arm_margin_z=1000.0, sweep_margin=1000.0)):
        result = cylplan.plan(scene, params=params)
        assert result.status is Status.GOAL_BLOCKED and result.steps == 0, result.message


def boxed_in_start():
    """A post taller than the arm rises, 0.5 mm beside the arm at the start: no q2 height keeps the 10 mm margin."""
    arm = cylplan.Arm()
    q = np.array([1.0, 200.0, 300.0, 0.0])
    carriage, hand, _ = (p[:2] for p in arm.body(q))  # P_o2 and P_rh seen from above: the horizontal arm
    mid = (carriage + hand) / 2
    across = np.array([-(hand[1] - carriage[1]), hand[0] - carriage[0]])
    across /= np.linalg.norm(across)
    x, y = mid + across * (20.0 + 0.5)
    return cylplan.Scene(obstacles=[cylplan.Cylinder(float(x), float(y), 20.0, 2000.0)], start=arm.fk(q),
                         goal=arm.fk([2.5, 200.0, 300.0]))


def test_a_start_boxed_in_by_its_margins_is_reported_at_once():
    scene = boxed_in_start()
    result = cylplan.plan(scene)
    assert result.status is Status.START_BLOCKED and result.steps == 0 and len(result.points) == 1, result.message
    assert "the arm at the start is within sweep_margin" in result.message
    # With margins a q2 lift can keep (none), the same start is searched, not refused.
    relaxed = cylplan.plan(scene, params=PlannerParams(arm_margin=0.0, arm_margin_z=0.0, ee_margin=0.0))
    assert relaxed.status is not Status.START_BLOCKED


def test_a_start_a_lift_can_leave_is_searched_not_refused():
    # The arm 0.5 mm over a short post's top: within sweep_margin, but a q2 lift clears it, so the field may go.
    arm = cylplan.Arm()
    q = np.array([1.0, 200.0, 300.0, 0.0])
    p_h = arm.body(q)[2]  # the gripper's tip, the body's lowest point
    post = cylplan.Cylinder(float(p_h[0]), float(p_h[1]), 15.0, float(p_h[2]) - 0.5)
    scene = cylplan.Scene(obstacles=[post], start=arm.fk(q), goal=arm.fk([2.5, 200.0, 300.0]))
    result = cylplan.plan(scene)
    assert result.status is not Status.START_BLOCKED and result.steps > 0, result.message
    assert cylplan.verify(result, scene).safe


def test_a_spent_time_budget_ends_the_plan_with_the_proven_path_so_far():
    scene = cylplan.Scene.example("trap-near-core")
    params = PlannerParams(alpha_near=0.05, alpha_far=0.05, stall_window=100_000, max_steps=100_000,
                           time_budget=0.001)
    result = cylplan.plan(scene, params=params)
    assert result.status is Status.TIME_LIMIT and 0 < result.steps < 100_000, result.message
    assert "time budget (0.001 s of CPU) ran out at step" in result.message
    report = cylplan.verify(result, scene)
    assert report.safe and report.status_agrees and report.starts_at_start


def test_a_bridge_out_of_time_says_so_and_keeps_the_field_path():
    # Thin posts the bare field (no escapes) stalls on in about a millisecond; the bridge needs some 25 ms of CPU.
    scene = thin_posts_scene(215)
    params = PlannerParams(max_escapes=0)
    assert cylplan.plan(scene, params=params).bridge_poses > 0  # with time to spare, the bridge does get there
    result = cylplan.plan(scene, params=params.replace(bridge_iterations=100_000, time_budget=0.008))
    assert result.status is Status.TIME_LIMIT and "in the joint-space bridge" in result.message, result.message
    assert result.bridge_poses == 0 and len(result.points) > 1 and cylplan.verify(result, scene).safe


def test_a_scene_cut_in_two_ends_no_path_at_once_with_the_obstacles_that_cut_it():
    # Four posts taller than the arm round the base: each quarter of q1 a closed room. The bridge used to search
    # for 7 s of CPU (100,000 iterations) to end blocked; the proof (cylplan.reachability) takes a millisecond.
    scene = cylplan.Scene.example("paper-six-obstacles").replace(
        obstacles=[cylplan.Cylinder(x, y, 25, 900) for x, y in [(150, 0), (0, 150), (-150, 0), (0, -150)]])
    result = cylplan.plan(scene, params=PlannerParams(bridge_iterations=100_000))
    assert result.status is Status.NO_PATH and result.bridge_poses == 0, result.message
    assert result.message.startswith("no path exists: no motion from the start to the goal keeps the margins "
                                     "(F = 10, F_z = 10, F_ee = 5 mm)"), result.message
    assert "obstacles 1 and 2 wall the start in" in result.message and "the field ended" in result.message
    report = cylplan.verify(result, scene)
    assert report.safe and report.status_agrees and len(result.points) > 1  # the field's path, kept
    assert [e for _, e in result.events if "no path exists" in e]  # said once the field ended, with no search


def test_a_cancelled_plan_ends_cancelled_and_safe():
    import threading
    cancel = threading.Event()
    cancel.set()
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene, cancel=cancel)
    assert result.status is Status.CANCELLED and result.steps < 8 and "cancelled by the caller" in result.message
    assert cylplan.verify(result, scene).safe
    with pytest.raises(cylplan.ParameterError, match="cancel"):
        cylplan.plan(scene, cancel=True)


def test_the_time_budget_is_bounded_like_every_parameter():
    for bad in (0.0, -1.0, float("inf"), 1e9, "0.5"):
        with pytest.raises(cylplan.ParameterError, match="time_budget"):
            PlannerParams(time_budget=bad)
    assert cylplan.plan(cylplan.Scene.example("paper-six-obstacles")).cpu_seconds > 0
