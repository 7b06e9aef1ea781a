"""The explorers, driven from Python as a student would drive them in the page."""

import html
import re
import threading

import numpy as np
import pytest
import umsgpack

import cylplan
from cylplan import widgets as W
from cylplan.viz import goal_view
from cylplan.viz import camera
from cylplan.viz import meshcat_scene as ms


def scene_paths(viewer):
    """The last command per path of the compacted scene."""
    return {umsgpack.unpackb(b)["path"]: umsgpack.unpackb(b) for b in viewer.state.replay()}


def scene_objects(viewer):
    """The set_object command per path."""
    commands = (umsgpack.unpackb(b) for b in viewer.state.replay())
    return {c["path"]: c for c in commands if c["type"] == "set_object"}


@pytest.fixture(scope="module")
def six():
    scene = cylplan.Scene.example("paper-six-obstacles")
    return scene, cylplan.plan(scene)


def test_teach_pendant_poses_the_arm(six):
    scene, _ = six
    pendant = W.TeachPendant(scene)
    pendant.sliders["q1"].value = 120.0
    pendant.sliders["q3"].value = 300.0
    q = pendant.q
    assert q[0] == pytest.approx(np.radians(120.0))
    carriage = scene_paths(pendant.viewer)["/cylplan/arm/carriage"]
    np.testing.assert_allclose(carriage["matrix"], ms.link_transforms(scene.arm, q)["carriage"].T.flatten())
    assert W.common.mm(scene.arm.fk(q)) in pendant.readout.value


def test_workspace_probe_says_why(six):
    probe = W.WorkspaceProbe(six[0])
    probe.sliders["x"].value, probe.sliders["y"].value = 10.0, 10.0
    assert "inner radius" in probe.readout.value
    probe.sliders["x"].value, probe.sliders["y"].value, probe.sliders["z"].value = -300.0, 100.0, 300.0
    assert probe.verdict().startswith("reachable")
    probe.sliders["z"].value = 680.0
    assert "height" in probe.verdict()


def test_vector_explorer_opens_on_a_printed_repel_and_a_corrected_turn():
    """What 03's prose tells the reader to look at is there in the default pose, without touching a slider."""
    v = W.VectorExplorer()
    printed, corrected = v.records["paper"], v.records["corrected"]
    assert printed.repels and v.turn_deg("paper") < 1e-6
    assert corrected.repels and v.turn_deg("corrected") > 10.0
    drawn = scene_paths(v.viewer)
    assert any(p.startswith("/cylplan/vectors/repel_") for p in drawn)


def arrow_length_mm(viewer, name):
    """Drawn length of an arrow: its shaft's and its head's (unit-long parts scaled by their transforms)."""
    paths = scene_paths(viewer)
    total = 0.0
    for part in ("shaft", "head"):
        matrix = np.asarray(paths[f"/cylplan/vectors/{name}/{part}"]["matrix"], dtype=float).reshape(4, 4).T
        total += float(np.linalg.norm(matrix[:3, 1])) * 1000.0  # the part is 1 m long along its y, scaled
    return total


def test_vectors_are_drawn_at_the_chosen_scale_over_everything():
    v = W.VectorExplorer()
    assert arrow_length_mm(v.viewer, "attract") == pytest.approx(200.0)  # one unit at the default 200 mm per unit
    assert arrow_length_mm(v.viewer, "attract") >= 2 * cylplan.Arm().a3
    material = scene_objects(v.viewer)["/cylplan/vectors/attract/shaft"]["object"]["materials"][0]
    assert material["depthTest"] is False and material["transparent"] is True
    v.controls["unit"].value = 300.0
    assert arrow_length_mm(v.viewer, "attract") == pytest.approx(300.0)
    repel = next(p for p in scene_paths(v.viewer) if p.startswith("/cylplan/vectors/repel_")).split("/")[3]
    weight = np.linalg.norm(v.records["corrected"].repels[0][1])
    assert arrow_length_mm(v.viewer, repel) == pytest.approx(300.0 * weight)


def test_show_vectors_hides_and_shows_them():
    v = W.VectorExplorer()
    v.show_vectors.value = False
    assert scene_paths(v.viewer)["/cylplan/vectors"]["value"] is False
    assert not any("attract" in row[0] for row in v.viewer.legend)
    v.show_vectors.value = True
    assert scene_paths(v.viewer)["/cylplan/vectors"]["value"] is True
    assert any("attract" in row[0] for row in v.viewer.legend)


def test_printed_and_corrected_fields_draw_different_repel_vectors():
    v = W.VectorExplorer()
    corrected = {p: d for p, d in scene_paths(v.viewer).items() if p.startswith("/cylplan/vectors/repel")}
    v.mode.value = "paper"
    printed = {p: d for p, d in scene_paths(v.viewer).items() if p.startswith("/cylplan/vectors/repel")}
    assert corrected.keys() == printed.keys()
    assert any(not np.allclose(corrected[p].get("matrix", 0), printed[p].get("matrix", 0)) for p in printed)


def test_vector_explorer_shows_the_printed_repel_cannot_turn():
    v = W.VectorExplorer(p_h=(-300, 300, 380), obstacle=(-340.0, 20.0, 50.0, 500.0))
    v.controls["rho"].value = 300.0
    assert v.records["paper"].repels and np.linalg.norm(v.records["paper"].repels[0][1]) > 10
    assert v.turn_deg("paper") < 1e-6
    assert v.turn_deg("corrected") > 1.0
    assert any(p.startswith("/cylplan/vectors/repel_") for p in scene_paths(v.viewer))
    v.mode.value = "paper"
    assert any(p.startswith("/cylplan/vectors/resultant") for p in scene_paths(v.viewer))


def test_vector_explorer_reports_an_invalid_configuration():
    v = W.VectorExplorer(p_h=(-300, 300, 380), obstacle=(-340.0, 20.0, 50.0, 500.0))
    v.controls["x_o"].value, v.controls["y_o"].value = -300.0, 300.0  # the obstacle onto the end effector
    assert "start" in v.error and "not a valid configuration" in v.readout.value


def test_step_explorer_scrubs_the_trace(six):
    scene, result = six
    explorer = W.StepExplorer(scene, result)
    k = next(i for i, r in enumerate(result.trace) if r.repels)
    record = result.trace[k]
    explorer.step.value = record.index
    assert explorer.record().index == record.index == k + 1
    assert f"{record.alpha:g} mm" in explorer.readout.value
    assert f"<td>{record.index} of {len(result.trace)}</td>" in explorer.readout.value  # slider and readout agree
    paths = scene_paths(explorer.viewer)
    assert "/cylplan/vectors/attract/shaft" in paths and f"/cylplan/vectors/repel_{record.repels[0][0]}/head" in paths
    carriage = paths["/cylplan/arm/carriage"]["matrix"]
    q = np.append(scene.arm.ik(record.point), 0.0)
    np.testing.assert_allclose(carriage, ms.link_transforms(scene.arm, q)["carriage"].T.flatten())


def test_scene_editor_replans_and_redraws(six):
    scene, result = six
    editor = W.SceneEditor(scene)
    before = editor.result.points.copy()
    blocker = next(r.repels[0][0] for r in result.trace if r.repels)  # an obstacle the path steers around
    editor.which.value = blocker
    editor.x.value = editor.x.value - 20.0
    assert editor.scene.obstacles[blocker].x == pytest.approx(scene.obstacles[blocker].x - 20.0)
    assert editor.result.status is cylplan.Status.REACHED
    assert not np.array_equal(before, editor.result.points)
    assert cylplan.verify(editor.result, editor.scene).ok
    assert "reached" in editor.readout.value
    line = scene_paths(editor.viewer)["/cylplan/path"]
    assert line["type"] == "set_object"


def test_scene_editor_opens_on_the_exact_scene(six):
    """The sliders' grids pass through the scene's values, so showing the editor moves nothing."""
    scene, _ = six
    editor = W.SceneEditor(scene)
    for control, value in ((editor.x, scene.obstacles[0].x), (editor.y, scene.obstacles[0].y),
                           *zip(editor.goal.values(), scene.goal)):
        k = (value - control.min) / control.step
        assert control.value == value and abs(k - round(k)) < 1e-9, (control.description, control.min)
    for i, c in enumerate(scene.obstacles):
        editor.which.value = i
        for control, value in ((editor.x, c.x), (editor.y, c.y)):
            k = (value - control.min) / control.step
            assert control.value == value and abs(k - round(k)) < 1e-9
    assert editor.scene.obstacles == scene.obstacles and editor.replans == 1  # picking replans nothing


def test_a_typed_value_is_kept_as_typed_once_the_student_moves_a_slider():
    scene = cylplan.Scene.example("paper-virtual-goal")
    explorer = W.VirtualGoalExplorer(scene)
    x = explorer.controls["x"]
    start = x.value
    assert start != round(start) and x.min != round(x.min)  # the scene's exact value, on a grid through it
    # Typing -160 into the readout: the frontend snaps it to its grid through the scene's value and sends that.
    k = round((-160.0 - x.min) / x.step)
    x.set_state({"value": x.min + k * x.step})
    assert x.value == -160.0 and abs(x.value - explorer.goal()[0]) < 1e-12
    assert x.min == round(x.min) and x.max == round(x.max)  # whole millimetres from now on
    x.set_state({"value": -150.0})
    assert x.value == -150.0
    # Pointing it at a preset puts the grid back through that exact value, and moves nothing else.
    explorer.show_preset(next(iter(explorer.presets)))
    preset_x = explorer.presets[next(iter(explorer.presets))][0]
    assert x.value == preset_x and abs((x.value - x.min) / x.step - round((x.value - x.min) / x.step)) < 1e-9


def test_scene_editor_messages_round_their_numbers(six):
    scene, _ = six
    editor = W.SceneEditor(scene)
    c = scene.obstacles[0]
    editor.goal["x"].value, editor.goal["y"].value = c.x + 1.0 / 3.0, c.y
    text = editor.readout.value
    assert "not a valid scene" in text and "mm" in text
    assert not re.search(r"\d\.\d{3,}", text), text


class GatedEditor(W.SceneEditor):
    """A scene editor whose second plan waits at a gate, so the test can move sliders while it runs."""

    def __init__(self, *args, **kwargs):
        self.gate, self.started, self.planned = threading.Event(), threading.Event(), []
        super().__init__(*args, **kwargs)

    def _plan(self, scene):
        self.planned.append(scene.goal.copy())
        if len(self.planned) == 2:
            self.started.set()
            self.gate.wait(30)
        return super()._plan(scene)


def test_scene_editor_drops_stale_moves_and_the_latest_wins(six):
    scene, _ = six
    editor = GatedEditor(scene, background=True)
    goal_y = editor.goal["y"]
    goal_y.value = goal_y.value - 5.0          # this plan starts, and waits at the gate
    assert editor.started.wait(30)
    moves = [goal_y.value - 5.0 * k for k in range(1, 26)]
    for y in moves:                            # a drag through 25 positions while it runs
        goal_y.value = y
    editor.gate.set()
    assert editor.settle(30)
    assert len(editor.planned) == 3            # the first, the gated one, and only the latest move
    assert editor.planned[-1][1] == moves[-1] and editor.scene.goal[1] == moves[-1]
    assert editor.result.status is cylplan.Status.REACHED


def test_scene_editor_keeps_the_last_good_scene_on_bad_input(six):
    scene, _ = six
    editor = W.SceneEditor(scene)
    editor.goal["z"].value = editor.goal["z"].min  # still valid
    editor.which.value = 0
    editor.x.value, editor.y.value = 0.0, 0.0  # encloses the base axis
    assert "not a valid scene" in editor.readout.value and "base axis" in editor.readout.value
    assert editor.scene.obstacles[0].x != 0.0  # the last valid scene is kept


# The hardware cell's tests are in test_hardware_cell.py (a state machine against the emulator).


def test_collision_explorer_opens_where_the_printed_tests_fail():
    from cylplan import collision, obstacles as obs

    explorer = W.CollisionExplorer()
    k = explorer.case
    assert k.ee_hit and not k.pc_printed_inside          # the motion hits; eq. (16)'s P_C test misses it
    assert k.arm_exact and not k.arm_printed             # the arm hits at z_h + a3; eq. (20) at z_h misses it
    row = k.row[None, :]
    # The exact entry lies on the grown cylinder, and the motion is outside it before the entry.
    before = k.p_h + np.linspace(0, k.entry_t, 200, endpoint=False)[:, None] * (k.p_g - k.p_h)
    assert not obs.contains(row, before, k.ee_margin).any()
    assert obs.contains(row, k.entry + 1e-6 * (k.p_g - k.p_h), k.ee_margin)[0]
    lifted = k.q + [0.0, k.escape[0], 0.0, 0.0]          # the q2 escape clears the arm within q2's limits
    assert not collision.body_hits(explorer.arm, lifted, row, 10.0, 10.0, 5.0).any()
    assert explorer.arm.q2_limits[0] <= lifted[1] <= explorer.arm.q2_limits[1]
    assert "disagrees with the exact" in explorer.readout.value
    assert explorer.image.value.startswith('<img src="data:image/png;base64,iVBORw0KGgo') and 'alt="Figure' in \
        explorer.image.value
    paths = scene_paths(explorer.viewer)
    assert {"/cylplan/markers/entry", "/cylplan/markers/pc_printed", "/cylplan/escape", "/cylplan/grown"} <= set(paths)


def test_collision_explorer_verdicts_follow_the_obstacle():
    explorer = W.CollisionExplorer()
    explorer.controls["x_o"].value, explorer.controls["y_o"].value = -150.0, -450.0  # far from the motion and arm
    k = explorer.case
    assert not k.ee_hit and not k.arm_exact and k.escape is None
    assert "/cylplan/markers/entry" not in scene_paths(explorer.viewer)
    explorer.controls["h_o"].value = 100.0   # a short post under the arm: clear again
    assert not explorer.case.arm_exact


def test_virtual_goal_explorer_shows_the_search_and_a_proper_virtual_goal():
    from cylplan import virtual_goal as vg

    scene = cylplan.Scene.example("paper-virtual-goal")
    explorer = W.VirtualGoalExplorer(scene)
    k = explorer.case
    assert k.leaves_exact and k.core_interval is not None and k.v_g is not None
    margins = (10.0, 10.0, 5.0)
    assert vg.is_proper(scene.arm, scene.obstacle_array, k.p_h, k.p_g, k.v_g, margins)
    assert len(k.search_lines) > len(k.printed_search_lines) == 1
    explorer.controls["n_d"].value = 0.7
    k = explorer.case
    on_segment = k.p_h + 0.7 * (k.p_g - k.p_h)
    np.testing.assert_allclose(k.moved_corrected, on_segment)
    np.testing.assert_allclose(np.cross(k.moved_printed, k.midpoint), 0.0, atol=1e-6)  # on the ray from the base


def test_virtual_goal_explorer_reports_when_the_samples_miss_the_core():
    """A goal whose line grazes the core between the paper's 0.1 samples: the verdicts disagree, and the page says so."""
    scene = cylplan.Scene.example("paper-virtual-goal")
    arm = scene.arm
    found = None
    for x in np.arange(-170.0, -100.0, 0.5):
        for y in (-420.0, -400.0, -380.0, -350.0):
            goal = np.array([x, y, scene.goal[2]])
            if not arm.in_workspace(goal):
                continue
            try:
                scene.replace(goal=tuple(goal))
            except cylplan.SceneError:
                continue
            case = goal_view.goal_case(scene, goal)
            if case.leaves_exact and not case.leaves_printed:
                found = goal
                break
        if found is not None:
            break
    assert found is not None
    explorer = W.VirtualGoalExplorer(scene, goal=found)
    assert explorer.case.leaves_exact and not explorer.case.leaves_printed
    assert "DISAGREE" in explorer.readout.value


def test_scene_editor_replan_moves_markers_instead_of_replacing_them(six):
    """A drag redraws the path and moves the rest: no floor, arm or marker is sent again."""
    scene, _ = six
    editor = W.SceneEditor(scene)
    objects = {p: c for p, c in scene_objects(editor.viewer).items()}
    sent = editor.viewer.sent_commands
    editor.goal["y"].value = editor.goal["y"].value - 10.0
    after = scene_objects(editor.viewer)
    assert after["/cylplan/markers/goal"] == objects["/cylplan/markers/goal"]       # the same sphere, moved
    assert after["/cylplan/floor/disc"] == objects["/cylplan/floor/disc"]
    assert after["/cylplan/path"] != objects["/cylplan/path"]
    assert editor.viewer.sent_commands - sent < 15
    goal = scene_paths(editor.viewer)["/cylplan/markers/goal"]["matrix"]
    np.testing.assert_allclose(np.array(goal).reshape(4, 4).T[:3, 3], editor.scene.goal / 1000.0)


def test_scene_editor_replan_is_one_message_and_one_change_of_the_words(six):
    """Without a GPU every message costs the page a frame: a replan's scene, marker and path changes go in one
    message, and its description changes once."""
    scene, _ = six
    editor = W.SceneEditor(scene, background=False)
    messages, described = [], []
    editor.viewer.send = lambda content, buffers=None: messages.append(content)
    editor.viewer.observe(lambda change: described.append(change["new"]), "description")
    editor.x.value = editor.x.value + 5.0  # an obstacle moves: the scene changes as well as the path
    assert [m["type"] for m in messages] == ["commands"] and len(described) == 1
    assert "planned path" in described[0].lower()


@pytest.mark.parametrize("notebook", [f"{k:02d}" for k in range(1, 10)])
def test_each_notebook_quiz_says_right_and_wrong(notebook):
    from cylplan.widgets.quiz import quiz

    q = quiz(notebook)
    assert len(q.questions) >= 2
    for k, question in enumerate(q.questions):
        assert "right." in q.answer(k, question.answer)
        if question.options:
            wrong = next(o for o in question.options if o != question.answer)
        else:
            wrong = float(question.answer) + 10 * max(question.tolerance, 1.0)
            assert "type a number" in q.answer(k, "twelve")
        assert "not quite" in q.answer(k, wrong) and html.escape(question.why)[:20] in q.feedback[k].value


def test_step_explorer_moves_its_arrows_instead_of_replacing_them(six):
    """Scrubbing redraws by transforms: the arrows' objects stay (no shader recompiles in the page)."""
    scene, result = six
    explorer = W.StepExplorer(scene, result)
    k = next(r.index for r in result.trace if r.repels)
    explorer.step.value = k
    before = scene_objects(explorer.viewer)
    explorer.step.value = k + 1
    after = scene_objects(explorer.viewer)
    assert after["/cylplan/vectors/attract/shaft"] == before["/cylplan/vectors/attract/shaft"]
    record = explorer.record()
    assert arrow_length_mm(explorer.viewer, "attract") == pytest.approx(explorer.unit.value)
    assert all(f"/cylplan/vectors/repel_{i}/head" in after for i, _ in record.repels)


def test_scene_editor_gives_each_replan_a_small_time_budget_unless_told_otherwise():
    from cylplan.widgets.explorers import EDITOR_TIME_BUDGET
    scene = cylplan.Scene.example("paper-six-obstacles")
    editor = W.SceneEditor(scene, background=False)
    assert editor.params.time_budget == EDITOR_TIME_BUDGET < cylplan.PlannerParams().time_budget
    assert W.SceneEditor(scene, params=cylplan.PlannerParams(), background=False).params.time_budget == 0.5


def four_posts(scene):
    """Posts taller than the arm rises all round the base: the goal cannot be reached, the bridge searches in vain."""
    return scene.replace(obstacles=[cylplan.Cylinder(x, y, 25, 900) for x, y in [(150, 0), (0, 150), (-150, 0),
                                                                                  (0, -150)]])


def test_a_replan_out_of_time_says_no_path_within_the_budget_and_shows_the_path_so_far():
    scene = cylplan.Scene.example("paper-six-obstacles")
    slow = cylplan.PlannerParams(alpha_near=0.05, alpha_far=0.05, stall_window=100_000, max_steps=100_000,
                                 time_budget=0.01)
    editor = W.SceneEditor(scene, params=slow, background=False)
    assert editor.result.status is cylplan.Status.TIME_LIMIT, editor.result.message
    assert "no path within 0.01 s" in editor.readout.value and len(editor.result.points) > 1
    assert cylplan.verify(editor.result, editor.scene).safe


def test_a_replan_where_no_path_exists_says_so_and_shows_the_fields_path():
    editor = W.SceneEditor(four_posts(cylplan.Scene.example("paper-six-obstacles")), background=False)
    assert editor.result.status is cylplan.Status.NO_PATH, editor.result.message
    assert "no path exists" in editor.readout.value and "wall the start in" in editor.readout.value
    assert len(editor.result.points) > 1 and cylplan.verify(editor.result, editor.scene).safe


def test_a_replan_that_takes_a_while_says_searching_and_a_quick_one_does_not():
    scene = cylplan.Scene.example("trap-near-core")
    editor = W.SceneEditor(scene, params=cylplan.PlannerParams(time_budget=600.0), background=True)
    assert editor.settle(30) and "searching" not in editor.readout.value
    quick, seen = editor.params, []
    # Caught in the trap's local minimum, with no escape and no stall detection, in steps of 0.05 mm: a replan
    # that steps 100,000 times (over a second of CPU) unless the next move cancels it. (On the way to the goal
    # of paper-six-obstacles the same steps took 0.1 s, and a busy machine's move came after it had ended.)
    editor.params = quick.replace(escape=False, alpha_near=0.05, alpha_far=0.05, stall_window=100_000,
                                  max_steps=100_000)
    editor.goal["y"].value = editor.goal["y"].value + 5.0
    for _ in range(1000):
        if "searching…" in editor.readout.value:
            seen.append(editor.readout.value)
            break
        threading.Event().wait(0.01)
    editor.params = quick
    editor.goal["y"].value = editor.goal["y"].value - 5.0
    assert editor.settle(60) and seen and "<table" in seen[0]  # the last result stays below, marked stale
    assert "searching" not in editor.readout.value and "reached" in editor.readout.value
    assert editor.cancelled == 1


def test_a_drags_replans_share_one_worker_thread_which_ends_when_left_alone(monkeypatch):
    from cylplan.widgets import explorers
    monkeypatch.setattr(explorers, "WORKER_LINGERS", 0.5)
    editor = W.SceneEditor(cylplan.Scene.example("paper-six-obstacles"), background=True)
    threads = []
    real_plan = editor._plan

    def plan_noting_the_thread(s):
        threads.append(threading.current_thread())
        return real_plan(s)

    editor._plan = plan_noting_the_thread
    y = editor.goal["y"].value
    for step in range(1, 6):
        editor.goal["y"].value = y - 5.0 * step
        threading.Event().wait(0.02)
    assert editor.settle(30) and editor.scene.goal[1] == pytest.approx(y - 25.0)
    assert len(threads) >= 2 and len(set(threads)) == 1 and threads[0] is not threading.main_thread()
    threads[0].join(10)
    assert not threads[0].is_alive() and editor._worker is None
    editor.goal["y"].value = y  # a new worker for the next drag
    assert editor.settle(30) and editor.scene.goal[1] == pytest.approx(y) and threads[-1] is not threads[0]


def test_a_new_drag_cancels_the_stale_replan_and_the_last_position_wins():
    scene = cylplan.Scene.example("paper-six-obstacles")
    editor = W.SceneEditor(scene, params=cylplan.PlannerParams(time_budget=600.0), background=True)
    started = threading.Event()
    real_plan = editor._plan

    def plan_slowly(s):
        started.set()
        return real_plan(s)

    assert editor.settle(60)
    quick = editor.params
    editor._plan = plan_slowly
    # Steps of 0.05 mm and no stall: a replan that would step for a long while (100,000 steps, 600 s of budget).
    editor.params = quick.replace(alpha_near=0.05, alpha_far=0.05, stall_window=100_000, max_steps=100_000)
    editor.goal["y"].value = editor.goal["y"].value + 5.0
    assert started.wait(30)
    editor.params = quick  # the positions that follow plan quickly
    editor.goal["y"].value = editor.goal["y"].value + 5.0  # the user moves on: that replan is stale
    editor.goal["y"].value = editor.goal["y"].value + 5.0
    assert editor.settle(600)
    assert editor.cancelled >= 1 and editor.scene.goal[1] == pytest.approx(editor.goal["y"].value)
    assert editor.result.status is cylplan.Status.REACHED and "searching" not in editor.readout.value


def test_a_replan_that_raises_leaves_the_editor_working():
    scene = cylplan.Scene.example("paper-six-obstacles")
    editor = W.SceneEditor(scene, background=True)
    assert editor.settle(10)
    failing = {"left": 1}
    real_plan = editor._plan

    def plan_failing_once(s):
        if failing["left"]:
            failing["left"] -= 1
            raise RuntimeError("the planner broke")
        return real_plan(s)

    editor._plan = plan_failing_once
    editor.goal["y"].value = editor.goal["y"].value + 5.0
    assert editor.settle(10) and "replan failed" in editor.readout.value and "the planner broke" in editor.readout.value
    before = editor.replans
    editor.goal["y"].value = editor.goal["y"].value + 5.0
    assert editor.settle(10) and editor.replans == before + 1 and "reached" in editor.readout.value


def test_step_explorer_draws_the_field_s_steps_where_the_path_is_not_theirs():
    scene = cylplan.Scene.example("paper-six-obstacles")
    shortened = cylplan.plan(scene)
    explorer = W.StepExplorer(scene, shortened)
    field_label = ms.LEGEND["field_path"]
    assert "/cylplan/field_path" in scene_paths(explorer.viewer)
    assert field_label in [row[0] for row in explorer.viewer.legend]
    explorer.step.value = 5  # scrubbing keeps the row
    assert field_label in [row[0] for row in explorer.viewer.legend]
    plain = W.StepExplorer(scene, cylplan.plan(scene, params=cylplan.PlannerParams(shortcut=False)))
    assert "/cylplan/field_path" not in scene_paths(plain.viewer)
    assert field_label not in [row[0] for row in plain.viewer.legend]


def test_a_refused_goal_is_told_once_with_its_point_named_once():
    """A goal moved into the core: the readout says why, and names the point once (not again as "got …")."""
    explorer = W.VirtualGoalExplorer(cylplan.Scene.example("paper-virtual-goal"))
    explorer.controls["x"].value, explorer.controls["y"].value = 0.0, 0.0
    said = html.unescape(re.sub(r"<[^>]+>", "", explorer.readout.value))
    z = explorer.controls["z"].value
    assert said.startswith("not a valid goal:") and "inner radius" in said, said
    assert said.count(f"(0.0, 0.0, {z:.1f})") == 1, said
    assert "(got" not in said, said


def test_a_refusal_whose_rule_does_not_name_the_value_still_shows_it():
    from cylplan.errors import FieldError
    from cylplan.widgets.common import describe

    said = describe(FieldError("obstacle 2 radius", -5.0, "must be > 0 mm"))
    assert said == "obstacle 2 radius must be > 0 mm (got -5.0 mm)", said


def _view_across_the_arm_deg(explorer) -> float:
    """Angle in top view between the camera's direction and the arm plane's normal (0: across it, 90: end-on)."""
    q = np.append(explorer.scene.arm.ik(explorer.record().point), 0.0)
    normal = camera.arm_plane_normal(explorer.scene.arm, q)[:2]
    target = np.array(explorer.viewer.camera_target)  # y-up local frame: world (x, y, z) is (x, z, -y)
    towards = np.array(explorer.viewer.camera_position[:2]) - np.array([target[0], -target[2]])
    cosine = abs(float(normal @ towards)) / float(np.linalg.norm(towards))
    return float(np.degrees(np.arccos(min(1.0, cosine))))


def test_the_step_explorers_camera_follows_the_arm_round_unless_told_not_to():
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene)
    explorer = W.StepExplorer(scene, result)
    explorer.step.value = explorer.step.max
    assert _view_across_the_arm_deg(explorer) < 30  # it came round with the arm
    still = W.StepExplorer(scene, result)
    still.follow.value = False  # back to the whole scene, and the camera stays there
    still.step.value = still.step.max
    assert _view_across_the_arm_deg(still) > 60  # the camera of step 1 sees the last step's arm nearly end-on


def test_the_vector_explorer_opens_with_a_unit_attract_vector_over_120_px():
    """Legible at the opening view: the camera frames P_h's arrows, so the unit attract vector is long on screen."""
    explorer = W.VectorExplorer()
    r = explorer.records["corrected"]
    tip = r.point + explorer.controls["unit"].value * r.attract / np.linalg.norm(r.attract)
    length = camera.on_screen_px(explorer.viewer.camera_position, explorer.viewer.camera_target, r.point, tip,
                             explorer.viewer.height)
    assert length >= 120, length


def test_the_virtual_goal_explorer_reaches_disagree_in_one_labelled_click():
    """What the prose promises is one click away: a goal whose line crosses the core between two samples."""
    explorer = W.VirtualGoalExplorer(cylplan.Scene.example("paper-virtual-goal"))
    names = [b.description for b in explorer.preset_buttons]
    assert names[0] == "the scene's goal" and "the samples miss the core" in names
    explorer.preset_buttons[names.index("the samples miss the core")].click()
    verdicts = dict(explorer.verdicts())
    assert verdicts["verdicts"].startswith("DISAGREE"), verdicts
    assert explorer.case.leaves_exact and not explorer.case.leaves_printed
    assert np.allclose(explorer.goal(), explorer.presets["the samples miss the core"])  # exactly, not snapped
    explorer.preset_buttons[0].click()
    assert np.allclose(explorer.goal(), explorer.scene.goal)


def test_the_collision_explorer_shows_a_printed_p_c_under_the_floor_where_it_can_be_seen():
    explorer = W.CollisionExplorer()
    z = float(explorer.case.pc_printed[2])
    assert z < 0  # the opening case: eq. (16) as printed puts P_C under the floor
    label = next(l for l in explorer.viewer.labels if l["text"].startswith("printed P_C"))
    assert f"{-z:.0f} mm under the floor" in label["text"] and label["position"][2] > 0


def test_the_step_explorer_opens_with_a_unit_attract_vector_over_120_px():
    scene = cylplan.Scene.example("paper-six-obstacles")
    explorer = W.StepExplorer(scene, cylplan.plan(scene))
    r = explorer.record()
    tip = r.point + explorer.unit.value * r.attract / np.linalg.norm(r.attract)
    length = camera.on_screen_px(explorer.viewer.camera_position, explorer.viewer.camera_target, r.point, tip,
                             explorer.viewer.height)
    assert length >= 120, length
