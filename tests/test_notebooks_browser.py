"""The planner notebook in a real JupyterLab: run it, move a scene-editor slider in the page, see the path move."""

import pathlib
import time

import numpy as np

from .browser import browser, click_slider, copy_without_outputs, jupyter_lab, open_and_run, pixels

NOTEBOOKS = pathlib.Path(__file__).resolve().parent.parent / "notebooks"


def dark_path_pixels(image: np.ndarray) -> np.ndarray:
    """Where the path line (0x111111) is drawn: nothing else in the scene is that dark."""
    return (image < 45).all(axis=-1)


def test_planner_notebook_scene_editor_replans_in_the_page(tmp_path):
    name = copy_without_outputs(NOTEBOOKS / "07-planner.ipynb", tmp_path)
    with jupyter_lab(tmp_path) as (url, token), browser(1200, 1000) as page:
        open_and_run(page, url, token, name)
        editor_viewer = page.locator(".widget-vbox", has=page.locator(".widget-label", has_text="goal y")) \
            .locator(".cylplan-viewer").first
        editor_viewer.wait_for(state="attached", timeout=120_000)
        page.wait_for_function("() => [...document.querySelectorAll('.cylplan-viewer')]"
                               ".some(e => Number(e.dataset.commandsApplied || 0) > 20)", timeout=120_000)
        editor_viewer.scroll_into_view_if_needed()
        time.sleep(1.5)
        page.screenshot(path=str(tmp_path / "editor.png"))
        canvas = editor_viewer.locator("canvas").first
        before = pixels(canvas.screenshot(path=str(tmp_path / "before.png")))
        assert dark_path_pixels(before).sum() > 50, "no path drawn in the scene editor's viewer"
        path_length = ("() => [...document.querySelectorAll('td')].filter(td => td.textContent === 'path length')"
                       ".map(td => td.nextElementSibling.textContent).pop()")
        length_before = page.evaluate(path_length)
        assert length_before and length_before.endswith("mm")
        click_slider(page, "goal y", 0.45)  # the goal jumps across
        time.sleep(3.0)
        after_png = canvas.screenshot(path=str(tmp_path / "after.png"))
        after = pixels(after_png)
        assert page.evaluate(path_length) != length_before, "the kernel did not replan"
        moved = (dark_path_pixels(before) != dark_path_pixels(after)).sum()
        assert moved > 20, f"the path in the viewer did not change when the goal slider moved ({moved} pixels)"
