"""The explorers, driven from Python as a student would drive them in the page."""

import numpy as np
import pytest
import umsgpack

import cylplan
from cylplan import widgets as W
from cylplan.viz import meshcat_scene as ms


def scene_paths(viewer):
    return {umsgpack.unpackb(b)["path"]: umsgpack.unpackb(b) for b in viewer.state.replay()}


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
    assert str(np.round(scene.arm.fk(q), 1).tolist()) in pendant.readout.value


def test_workspace_probe_says_why(six):
    probe = W.WorkspaceProbe(six[0])
    probe.sliders["x"].value, probe.sliders["y"].value = 10.0, 10.0
    assert "inner radius" in probe.readout.value
    probe.sliders["x"].value, probe.sliders["y"].value, probe.sliders["z"].value = -300.0, 100.0, 300.0
    assert probe.verdict().startswith("reachable")
    probe.sliders["z"].value = 680.0
    assert "height" in probe.verdict()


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
    explorer.step.value = k
    record = result.trace[k]
    assert f"{record.alpha:g} mm" in explorer.readout.value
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


def test_scene_editor_keeps_the_last_good_scene_on_bad_input(six):
    scene, _ = six
    editor = W.SceneEditor(scene)
    editor.goal["z"].value = editor.goal["z"].min  # still valid
    editor.which.value = 0
    editor.x.value, editor.y.value = 0.0, 0.0  # encloses the base axis
    assert "not a valid scene" in editor.readout.value and "base axis" in editor.readout.value
    assert editor.scene.obstacles[0].x != 0.0  # the last valid scene is kept


def test_hardware_cell_is_a_dry_run_until_the_box_is_ticked(six, tmp_path):
    scene, result = six
    log = tmp_path / "emulator.log"
    cell = W.HardwareCell(result, f"cylplan://emulator?log={log}", rate_hz=200)
    try:
        assert cell.start() is None
        assert "dry run" in cell.readout.value and cell.run is None
        assert "set " not in log.read_text()  # nothing was sent
        cell.workspace_clear.value = True
        run = cell.start(wait=True)
        assert run.status == "completed" and run.acknowledged == len(cell.sets)
        executed = [int(line.split()[1]) for line in log.read_text().splitlines() if line.startswith("set ")]
        assert executed[-len(cell.sets):] == list(range(len(cell.sets)))
        assert cell.progress.value == len(cell.sets)
        fig = cell.figure()
        assert len(fig.axes) == 4 and all(len(ax.lines) == 2 for ax in fig.axes)
    finally:
        cell.close()


def test_hardware_cell_refuses_a_set_outside_the_limits(six, tmp_path):
    scene, result = six
    bad = cylplan.Plan(result.status, result.points, result.joints.copy())
    bad.joints[5, 2] = 900.0  # q3 beyond 584.2 mm
    log = tmp_path / "emulator.log"
    cell = W.HardwareCell(bad, f"cylplan://emulator?log={log}")
    try:
        cell.workspace_clear.value = True
        assert cell.start(wait=True) is None
        assert "refused, nothing was sent" in cell.readout.value and "q3" in cell.readout.value
        assert "set " not in log.read_text()
    finally:
        cell.close()
