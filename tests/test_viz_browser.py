"""Browser tests: the standalone HTML and the notebook viewer widget, rendered by headless Chromium (WebGL)."""

import os
import pathlib
import time

import nbformat
import pytest

import cylplan
from cylplan.viz.html import plan_html

from .browser import (SLOW_MS, axe_violations, browser, changed_fraction, click_slider, jupyter_lab, obstacle_red_fraction,
                      open_and_run, pixels)


@pytest.fixture(scope="module")
def six():
    scene = cylplan.Scene.example("paper-six-obstacles")
    return scene, cylplan.plan(scene)


def test_standalone_html_shows_the_scene_and_its_animation_moves(tmp_path, six):
    scene, result = six
    page_file = tmp_path / "six.html"
    plan_html(scene, result, page_file)
    assert page_file.stat().st_size < 2_000_000
    with browser(900, 650) as page:
        page.goto(page_file.as_uri())
        page.wait_for_function("window.cylplanCommandsApplied > 10")
        time.sleep(0.8)
        first = pixels(page.screenshot())
        time.sleep(2.5)
        second = pixels(page.screenshot())
        violations = axe_violations(page, "html")
        described = page.locator("#cylplan-described").inner_text()
        page.keyboard.press("Tab")  # the view is the page's one stop
        focused = page.evaluate("() => document.activeElement.id")
        page.keyboard.press("ArrowLeft")
        turns = page.locator("#meshcat-pane").get_attribute("data-key-turns")
    assert obstacle_red_fraction(first) > 0.002, "no obstacle-red pixels: the scene did not render"
    assert changed_fraction(first, second) > 0.0005, "the animation did not move"
    assert not violations, f"axe-core finds WCAG 2.1 A/AA violations in the standalone page: {violations}"
    assert f"{len(scene.obstacles)} cylinder obstacles" in described and f"{len(result.points)} points" in described
    assert focused == "meshcat-pane" and turns == "1", (focused, turns)


def test_empty_scene_has_no_obstacle_red(tmp_path):
    # The colour test can fail: a scene without obstacles shows no obstacle red.
    scene = cylplan.Scene(obstacles=[], start=(-350, 350, 380), goal=(-380, -330, 420))
    page_file = tmp_path / "empty.html"
    plan_html(scene, None, page_file)
    with browser(900, 650) as page:
        page.goto(page_file.as_uri())
        page.wait_for_function("window.cylplanCommandsApplied > 5")
        time.sleep(0.8)
        assert obstacle_red_fraction(pixels(page.screenshot())) < 0.0005


DOCS = pathlib.Path(__file__).resolve().parent.parent / "docs"

VIEWER_NOTEBOOK = [
    "import numpy as np, ipywidgets as widgets\nimport cylplan\nfrom cylplan.viz.widget import Viewer",
    "scene = cylplan.Scene.example('paper-six-obstacles')\nviewer = Viewer(scene, height=450)\n"
    "q = np.append(scene.arm.ik(scene.start), 0.0)\n"
    "slider = widgets.FloatSlider(value=float(q[0]), min=0.0, max=3.3, step=0.1, description='q1')\n"
    "def move(change):\n    q[0] = change['new']\n    viewer.pose(q)\n"
    "slider.observe(move, 'value')\ndisplay(viewer, slider)",
]


EDITOR_NOTEBOOK = ["import cylplan\nfrom cylplan.widgets import SceneEditor\n"
                   "SceneEditor(cylplan.Scene.example('paper-six-obstacles'))"]


def frames_drawn(page) -> int:
    return int(page.locator(".cylplan-viewer").first.get_attribute("data-frames-drawn") or 0)


def frames_while_idle(page, seconds: float = 1.5, tries: int = 40):
    """Frames the first view drew in ``seconds`` during which no command came and it stayed sharp (a busy machine
    may still be delivering the scene: then it waits and tries again); None if it was never idle."""
    view = page.locator(".cylplan-viewer").first

    def state():
        return view.get_attribute("data-commands-applied"), view.get_attribute("data-resolution"), frames_drawn(page)

    for _ in range(tries):
        commands, resolution, frames = state()
        time.sleep(seconds)
        commands_after, resolution_after, frames_after = state()
        if (commands_after, resolution_after) == (commands, resolution) and resolution == "full":
            return frames_after - frames
    return None


def _canvas_shot(page):
    canvas = page.locator(".cylplan-viewer canvas").first
    return pixels(canvas.screenshot())


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """One Jupyter server for both front ends (JupyterLab at /lab, Notebook 7 at /notebooks), a notebook each."""
    root = tmp_path_factory.mktemp("viewer")
    notebooks = {"viewer-lab.ipynb": VIEWER_NOTEBOOK, "viewer-notebook.ipynb": VIEWER_NOTEBOOK,
                 "editor.ipynb": EDITOR_NOTEBOOK}
    for name, cells in notebooks.items():
        nb = nbformat.v4.new_notebook()
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        nb.cells = [nbformat.v4.new_code_cell(src) for src in cells]
        nbformat.write(nb, root / name)
    with jupyter_lab(root) as (url, token):
        yield url, token


@pytest.mark.parametrize("ui", ["lab", "notebook"])
def test_viewer_widget_in_jupyterlab_renders_and_follows_a_slider(tmp_path, server, ui):
    url, token = server
    with browser(1200, 900) as page:
        open_and_run(page, url, token, f"viewer-{ui}.ipynb", ui=ui)
        page.wait_for_selector(".cylplan-viewer[data-commands-applied]", timeout=SLOW_MS)
        time.sleep(1.5)
        before = _canvas_shot(page)
        assert obstacle_red_fraction(before) > 0.002, "the viewer's canvas does not show the obstacles"
        assert frames_while_idle(page) == 0, "an idle view keeps drawing frames (it should draw only on a change)"
        idle = frames_drawn(page)
        click_slider(page, "q1", 0.8)  # q1 jumps from 48 to about 150 degrees
        time.sleep(2.0)
        after = _canvas_shot(page)
        assert changed_fraction(before, after) > 0.001, "moving the q1 slider did not move the rendered arm"
        assert frames_drawn(page) > idle, "the view drew no frame for the new pose"
        shot = page.screenshot(path=str(tmp_path / "jupyterlab-viewer.png"))
        if os.environ.get("CYLPLAN_SAVE_SCREENSHOTS") and ui == "lab":  # refreshes the README's picture
            (DOCS / "viewer-jupyterlab.png").write_bytes(shot)
        # Saved, then reloaded: the page makes a new view of the same live widget, which must
        # be sent the whole scene again (the saved notebook holds only the widget's id).
        page.keyboard.press("Control+s")
        time.sleep(1.5)
        page.reload()
        page.wait_for_selector(".cylplan-viewer[data-commands-applied]", timeout=SLOW_MS)
        time.sleep(1.5)
        again = _canvas_shot(page)
        assert obstacle_red_fraction(again) > 0.002, "after a reload the viewer was empty: no replay"
        assert changed_fraction(after, again) < 0.02, "after a reload the viewer shows another scene"


COUNT_SHADERS = """() => {
  window.__shadersCompiled = 0;
  for (const gl of [WebGLRenderingContext, WebGL2RenderingContext]) {
    const compile = gl.prototype.compileShader;
    gl.prototype.compileShader = function (shader) { window.__shadersCompiled += 1; return compile.call(this, shader); };
  }
}"""


def move_goal_and_wait_until_drawn(page, key: str) -> None:
    view = page.locator(".cylplan-viewer").first
    before = int(view.get_attribute("data-commands-applied") or 0)
    page.locator(".widget-slider", has=page.locator(".widget-label", has_text="goal y")).first \
        .locator(".noUi-handle").first.focus()
    page.keyboard.press(key)
    page.wait_for_function("""(before) => { const v = document.querySelector('.cylplan-viewer');
      const applied = Number(v.dataset.commandsApplied || 0);
      return applied > before && Number(v.dataset.commandsDrawn || 0) === applied; }""", arg=before, timeout=SLOW_MS)


def test_a_replan_compiles_no_shader_and_every_material_it_replaces_is_disposed(server):
    """meshcat disposes a replaced object's material, and three.js then deletes its shader program if no other
    material uses it: each replan's new path compiled the path's shader again (in software WebGL about 15 ms
    a frame). The view disposes replaced materials after the next frame, so a replan compiles nothing."""
    url, token = server
    with browser(1200, 900) as page:
        open_and_run(page, url, token, "editor.ipynb")
        page.wait_for_selector(".cylplan-viewer[data-commands-drawn]", timeout=SLOW_MS)
        move_goal_and_wait_until_drawn(page, "ArrowLeft")  # the first replan may meet a material kind first
        page.evaluate(COUNT_SHADERS)
        for key in ("ArrowLeft", "ArrowRight", "ArrowRight", "ArrowLeft"):
            move_goal_and_wait_until_drawn(page, key)
        compiled = page.evaluate("() => window.__shadersCompiled")
        waiting = page.evaluate("async () => (await window.__cylplanMeshCat).THREE.materialsWaitingDisposal()")
        replans = int(page.locator(".cylplan-viewer").first.get_attribute("data-commands-applied"))
    assert replans > 0
    assert compiled == 0, f"4 replans compiled {compiled} shaders: a replaced material took its program with it"
    assert waiting == 0, f"{waiting} replaced materials were never disposed"
