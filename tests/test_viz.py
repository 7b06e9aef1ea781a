"""The viz layer from Python: meshcat commands, the compacted scene, the widget's replay, HTML, figures, the classic server."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import umsgpack
from matplotlib.figure import Figure
from meshcat.commands import Delete, SetTransform
from meshcat.path import Path

import cylplan
from cylplan.viz import display, figures
from cylplan.viz import camera
from cylplan.viz import meshcat_scene as ms
from cylplan.viz.html import plan_html
from cylplan.viz.state import SceneState
from cylplan.viz.widget import Viewer


@pytest.fixture(scope="module")
def six():
    scene = cylplan.Scene.example("paper-six-obstacles")
    return scene, cylplan.plan(scene)


def apply_point(t, p):
    return (t @ np.append(p, 1.0))[:3]


def test_obstacles_stand_upright_on_the_floor(six):
    scene, _ = six
    c = scene.obstacles[0]
    t = ms.obstacle_transform(c.x, c.y, c.height)
    # meshcat's cylinder runs from y = -h/2 to +h/2 in its own frame
    np.testing.assert_allclose(apply_point(t, [0, -c.height / 2000, 0]), [c.x / 1000, c.y / 1000, 0], atol=1e-12)
    np.testing.assert_allclose(apply_point(t, [0, c.height / 2000, 0]), [c.x / 1000, c.y / 1000, c.height / 1000], atol=1e-12)


def test_arm_links_follow_the_kinematics(arm, rng):
    for q in rng.uniform(arm.limits[:, 0], arm.limits[:, 1], size=(20, 4)):
        p_o2, p_rh, p_h = arm.body(q)
        links = ms.link_transforms(arm, q)
        np.testing.assert_allclose(links["carriage"][:3, 3], p_o2 / 1000, atol=1e-12)
        np.testing.assert_allclose(apply_point(links["arm"], [0, 0, 0.5]), p_rh / 1000, atol=1e-9)  # far end of the bar
        np.testing.assert_allclose(apply_point(links["arm"], [0, 0, -0.5]), p_o2 / 1000, atol=1e-9)
        np.testing.assert_allclose(links["drop"][:3, 3], (p_h + [0, 0, arm.a3 / 2]) / 1000, atol=1e-12)


def test_arrow_points_along_its_vector():
    commands = ms.arrow_commands("a", [100, 200, 300], [0, 0, -50], 0xFF0000)
    shaft, head = commands[2].matrix, commands[3].matrix
    assert head[2, 3] < shaft[2, 3] < 0.3  # pointing down from the origin
    np.testing.assert_allclose(head[:3, 1] / np.linalg.norm(head[:3, 1]), [0, 0, -1], atol=1e-12)
    lengths = {c.path.lower(): np.linalg.norm(c.matrix[:3, 1]) for c in commands[2:]}
    assert sum(lengths.values()) == pytest.approx(0.050)  # the unit-long parts scaled to the vector's 50 mm


def test_scene_state_compacts_and_deletes_subtrees():
    state = SceneState()
    p = Path(("cylplan", "arm", "carriage"))
    state.apply(SetTransform(np.eye(4), p))
    second = np.eye(4)
    second[0, 3] = 1.0
    state.apply(SetTransform(second, p))
    replay = [umsgpack.unpackb(b) for b in state.replay()]
    assert len(replay) == 1 and replay[0]["matrix"][12] == 1.0
    state.apply(SetTransform(np.eye(4), Path(("cylplan", "obstacles", "0"))))
    state.apply(Delete(Path(("cylplan", "arm"))))
    assert [umsgpack.unpackb(b)["path"] for b in state.replay()] == ["/cylplan/obstacles/0"]


class RecordingViewer(Viewer):
    """The widget with its comm replaced by a list: what would be sent to the browser."""

    def __init__(self, *args, **kwargs):
        self.outbox = []
        super().__init__(*args, **kwargs)

    def send(self, content, buffers=None):
        self.outbox.append((content, list(buffers or [])))


def test_viewer_replays_the_whole_scene_to_a_new_view(six):
    scene, result = six
    v = RecordingViewer(scene, result)
    v.pose(result.joints[-1])
    v.outbox.clear()
    v._on_message(v, {"type": "ready"}, [])
    content, buffers = v.outbox[-1]
    assert content == {"type": "commands"}
    assert buffers == v.state.replay()
    poses = [umsgpack.unpackb(b) for b in buffers if umsgpack.unpackb(b)["path"] == "/cylplan/arm/carriage"]
    expected = ms.link_transforms(scene.arm, result.joints[-1])["carriage"]
    np.testing.assert_allclose(poses[-1]["matrix"], expected.T.flatten())


def test_viewer_sends_the_bundle_only_on_request_and_never_as_a_trait(six):
    v = RecordingViewer(six[0])
    assert all(c.get("type") != "bundle" for c, _ in v.outbox)
    v._on_message(v, {"type": "need-bundle"}, [])
    content, buffers = v.outbox[-1]
    assert content["type"] == "bundle" and len(buffers[0]) > 500_000
    state = v.get_state()
    assert len(json.dumps({k: val for k, val in state.items() if k not in ("_esm", "_css")}, default=str)) < 5_000


def test_viewer_moves_obstacles_and_draws_paths(six):
    scene, result = six
    v = RecordingViewer(scene)
    v.move_obstacle(2, -100.0, 300.0)
    (content, buffers) = v.outbox[-1]
    cmd = umsgpack.unpackb(buffers[0])
    assert cmd["path"] == "/cylplan/obstacles/2" and cmd["matrix"][12:14] == pytest.approx([-0.1, 0.3])
    v.draw_path(result.points)
    assert umsgpack.unpackb(v.outbox[-1][1][0])["type"] == "set_object"
    with pytest.raises(RuntimeError, match="show_scene"):
        RecordingViewer().pose([0, 0, 0, 0])


def test_animation_has_at_most_max_frames_and_a_scale_track(six):
    scene, result = six
    joints = np.repeat(result.joints, -(-1000 // len(result.joints)), axis=0)  # more sets than frames
    data = ms.animation_command(scene.arm, joints, max_frames=500).lower()
    arm_clip = next(a["clip"] for a in data["animations"] if a["path"] == "/cylplan/arm/arm")
    tracks = {t["name"]: t for t in arm_clip["tracks"]}
    assert set(tracks) == {".position", ".quaternion", ".scale"}
    assert len(tracks[".position"]["keys"]) == 500


def test_standalone_html_of_a_500_frame_animation_is_under_2mb(tmp_path, six):
    scene, result = six
    long_plan = cylplan.Plan(result.status, np.repeat(result.points, 3, axis=0), np.repeat(result.joints, 3, axis=0))
    page = plan_html(scene, long_plan, tmp_path / "p.html", max_frames=500)
    assert (tmp_path / "p.html").stat().st_size < 2_000_000
    assert "MeshCat.Viewer" in page and "<script" in page


def test_figures_draw_without_choosing_a_backend(six):
    import matplotlib

    backend = matplotlib.get_backend()
    scene, result = six
    ax = figures.top_view(scene, result)
    assert len(ax.patches) == len(scene.obstacles)
    assert isinstance(figures.workspace_figure(scene.arm, samples=2000), Figure)
    figures.heights_figure(scene, result)
    assert len(figures.joints_figure(result).axes) == 4
    record = next(r for r in result.trace if r.repels)
    figures.vectors_figure(scene, record)
    assert matplotlib.get_backend() == backend
    source = open(figures.__file__).read() + open(ms.__file__).read()
    assert "matplotlib.use(" not in source and "import matplotlib.pyplot" not in source


def test_pyplot_free_figures_and_axes_have_a_picture_in_ipython(six, tmp_path):
    """A shell's display formatter turns them into PNG (what nbconvert and every front end show)."""
    from IPython.core.interactiveshell import InteractiveShell

    shell = InteractiveShell.instance()
    assert display.register_display(shell)
    scene, result = six
    fig = figures.workspace_figure(scene.arm, samples=500)
    data, _ = shell.display_formatter.format(fig)
    assert data["image/png"][:4] == b"\x89PNG"
    data, _ = shell.display_formatter.format(figures.top_view(scene, result))
    assert data["image/png"][:4] == b"\x89PNG"
    for suffix in ("svg", "png", "pdf"):
        assert figures.save(fig, tmp_path / f"fig2.{suffix}").stat().st_size > 1000
    with pytest.raises(cylplan.ParameterError, match="must end in .svg, .png or .pdf"):
        figures.save(fig, tmp_path / "fig2.jpeg")


@pytest.mark.integration  # a fresh interpreter: this one has imported matplotlib already
def test_importing_the_explorers_in_ipython_imports_no_matplotlib_until_a_figure_is_shown():
    """Registered by name (cylplan.viz.display): a notebook that draws no figure does not pay for matplotlib."""
    code = ("import sys\n"
            "from IPython.core.interactiveshell import InteractiveShell\n"
            "shell = InteractiveShell.instance()\n"
            "import cylplan.widgets\n"
            "print('matplotlib' in sys.modules)\n"
            "from cylplan.viz.figures import top_view\n"
            "import cylplan\n"
            "data, _ = shell.display_formatter.format(top_view(cylplan.Scene.example('paper-six-obstacles')))\n"
            "print(data['image/png'][:4] == b'\\x89PNG', 'alt=' in data['text/html'])\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["False", "True", "True"], done.stdout + done.stderr[-2000:]


def test_tube_mesh_follows_the_path_at_its_radius():
    points = np.array([[0.0, 0, 300], [100, 0, 300], [100, 100, 320], [100, 100, 500]])
    vertices, faces = ms.tube_mesh(points, 4.0, sides=8)
    assert vertices.shape == (4 * 8, 3) and faces.max() < len(vertices)
    ring = vertices[8:16] - points[1]
    np.testing.assert_allclose(np.linalg.norm(ring, axis=1), 4.0)


def test_camera_frames_the_scene_across_the_arms_plane(six):
    """Within 30 degrees of the arm plane's normal, and every scene point inside the field of view."""
    scene, result = six
    q = result.joints[0]
    position, target = camera.camera_for(scene, q)
    view = (np.asarray(position) - np.asarray(target)) / np.linalg.norm(np.asarray(position) - target)
    normal = camera.arm_plane_normal(scene.arm, q)
    assert np.degrees(np.arccos(abs(view @ normal))) <= 30.0
    # Project every outline point with the camera and check it lands inside the frame.
    right = np.cross([0.0, 0.0, 1.0], view)
    right /= np.linalg.norm(right)
    up = np.cross(view, right)
    rel = camera.scene_points(scene) / 1000.0 - np.asarray(position)
    depth = -(rel @ view)
    tan_v = np.tan(np.radians(camera.VERTICAL_FOV_DEG) / 2)
    assert (depth > 0).all()
    assert (np.abs(rel @ up) / depth <= tan_v).all() and (np.abs(rel @ right) / depth <= tan_v * camera.ASPECT).all()
    # ... and the scene fills a fair part of it (not the middle third under a large sky).
    assert (np.abs(rel @ up) / depth).max() > 0.8 * tan_v


def test_paper_workspace_curves_lie_on_the_boundary(arm):
    for curve in figures.paper_workspace_curves(arm):
        assert arm.in_workspace(curve).all()


@pytest.mark.integration
def test_demo_writes_viewers_and_figures(tmp_path):
    done = subprocess.run([sys.executable, "-m", "cylplan", "demo", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    names = {p.name for p in tmp_path.iterdir()}
    assert {"paper-six-obstacles.html", "paper-virtual-goal.html", "workspace.png",
            "paper-virtual-goal-top.png"} <= names
    assert "paper-virtual-goal: reached, 1 virtual goal(s), verify clean" in done.stdout


def listening_addresses(pid):
    import psutil

    return {c.laddr for c in psutil.Process(pid).net_connections(kind="tcp") if c.status == "LISTEN"}


@pytest.mark.integration
def test_classic_server_binds_loopback_only_and_dies_with_its_parent():
    import psutil

    script = ("import time, cylplan.viz.classic as c\n"
              "s = c.Server()\nprint(s.process.pid, s.web_url, flush=True)\ntime.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        pid_text, web_url = parent.stdout.readline().split()
        server = int(pid_text)
        assert web_url.startswith("http://127.0.0.1:")
        deadline = time.time() + 10
        while time.time() < deadline and len(listening_addresses(server)) < 2:
            time.sleep(0.1)
        addresses = listening_addresses(server)
        assert len(addresses) >= 2 and all(a.ip == "127.0.0.1" for a in addresses), addresses
        os.kill(parent.pid, signal.SIGKILL)  # what nbval does to a kernel
        parent.wait()
        deadline = time.time() + 10
        while time.time() < deadline and psutil.pid_exists(server) and psutil.Process(server).status() != "zombie":
            time.sleep(0.1)
        assert not psutil.pid_exists(server) or psutil.Process(server).status() == "zombie"
    finally:
        if parent.poll() is None:
            parent.kill()


def test_every_viewer_says_what_it_shows_and_the_words_follow_the_scene():
    """The text alternative (WCAG 1.1.1): the scene's obstacles, start and goal, the pose, the path, a step."""
    from cylplan.planner import plan
    from cylplan.scene import Scene
    from cylplan.viz.widget import Viewer

    scene = Scene.example("paper-six-obstacles")
    result = plan(scene, seed=0)
    viewer = Viewer(scene, result)
    said = viewer.description
    first = scene.obstacles[0]
    assert f"{len(scene.obstacles)} cylinder obstacles" in said and f"({first.x:.0f}, {first.y:.0f}) mm" in said
    assert f"goal ({scene.goal[0]:.0f}, {scene.goal[1]:.0f}, {scene.goal[2]:.0f}) mm" in said
    assert f"{len(result.points)} points" in said and result.status.value in said
    assert "q1" in said and viewer.title
    viewer.pose([1.0, 100.0, 200.0, 0.0])
    assert "q1 57°, q2 100 mm, q3 200 mm" in viewer.description
    record = result.trace[3]
    viewer.show_step(record, visible=True)
    assert f"Step {record.index} at P_h" in viewer.description and "attract length 1.00" in viewer.description
    viewer.show_vectors(False)
    assert f"Step {record.index}" not in viewer.description  # hidden vectors are not described
    viewer.show_vectors(True)
    assert f"Step {record.index} at P_h" in viewer.description


@pytest.mark.parametrize("name", cylplan.Scene.examples())
def test_the_scene_fills_at_least_60_percent_of_the_opening_view(name):
    """What check_page measures in Chromium, here in the kernel: the drawn scene's on-screen box at the opening view."""
    scene = cylplan.Scene.example(name)
    viewer = Viewer(scene, cylplan.plan(scene))
    width, height = camera.screen_fill(viewer.camera_position, viewer.camera_target, camera.scene_points(scene),
                                       camera.ASPECT * viewer.height, viewer.height)
    assert max(width, height) >= 0.6 and max(width, height) <= 1.0, (name, width, height)  # all of it in view, too


@pytest.mark.parametrize("name", cylplan.Scene.examples())
def test_the_path_is_at_least_4_px_wide_at_the_opening_view(name):
    """Legible at the opening view: the path's tube, projected as three.js does, is 4 px wide or more."""
    scene = cylplan.Scene.example(name)
    result = cylplan.plan(scene)
    viewer = Viewer(scene, result)
    x, y, z = viewer.camera_target
    ahead = np.array([x, -z, y]) - np.array(viewer.camera_position)
    across = np.cross(ahead, [0.0, 0.0, 1.0])
    across *= 2 * ms.PATH_RADIUS / np.linalg.norm(across)
    widths = [camera.on_screen_px(viewer.camera_position, viewer.camera_target, p, p + across, viewer.height)
              for p in result.points]
    assert min(widths) >= 4.0, (name, min(widths))
