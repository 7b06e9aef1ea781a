"""What the student sees, in JupyterLab in headless Chromium: every notebook run in one Lab and one browser.

Every figure appears as a picture (no output is only the text ``<Figure size … with N Axes>``, which no
front end can draw) and each of 01–10 shows one, a 3-D view in all but 06, 08 and 10 (which plot joint
values and results); every viewer's canvas shows something; the explorers that draw vectors
change a visible share of the canvas when "show vectors" or the
printed/corrected toggle changes (more than three times what the same
arrows would cover one pixel wide); the wheel over a viewer nobody clicked
scrolls the page, and zooms the view once it has been clicked.
``CYLPLAN_SAVE_SCREENSHOTS=1`` also writes docs/screens/ (``make screens``).
"""

import os
import pathlib
import re
import time

import itertools

import pytest

from cylplan.viz import palette

from .browser import (ONE_PIXEL_PIXELS, SLOW_MS, axe_violations, browser, camera_distance, changed_fraction,
                      commands_applied, content_fraction, copy_without_outputs, jupyter_lab, pixels, run_in_open_lab,
                      scroll_parent_top, viewer_canvas, wait_for_more_commands)

ROOT = pathlib.Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
SCREENS = ROOT / "docs" / "screens"
TEXT_ONLY_FIGURE = re.compile(r"^<(Figure|Axes)[ :].*>$")


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    root = tmp_path_factory.mktemp("lab")
    for path in NOTEBOOKS:
        copy_without_outputs(path, root)
    with jupyter_lab(root) as (url, token), browser(1280, 1000) as page:
        page.goto(f"{url}/lab?reset&token={token}")  # one Lab for every notebook, as a student keeps it open
        page.locator(".jp-DirListing-itemText").first.wait_for(timeout=SLOW_MS)
        yield page, url, token


def explorer_of(page, viewer_index: int, control_text: str):
    """The explorer (a widget box) holding the viewer with that index and a control showing ``control_text``."""
    viewer = page.locator(".cylplan-viewer").nth(viewer_index)
    box = page.locator(".widget-vbox", has=viewer).filter(has=page.get_by_text(control_text, exact=True)).last
    return viewer, box


def toggled_change(page, viewer, click) -> tuple[float, float]:
    """(changed pixels, one-pixel bound of the vectors drawn before or after) when ``click`` runs."""
    before = viewer_canvas(viewer)
    bound_before = page.evaluate(ONE_PIXEL_PIXELS, viewer.element_handle())
    count = commands_applied(viewer)
    click()
    wait_for_more_commands(viewer, count)
    after = viewer_canvas(viewer)
    bound_after = page.evaluate(ONE_PIXEL_PIXELS, viewer.element_handle())
    changed = changed_fraction(before, after) * before.shape[0] * before.shape[1]
    return changed, max(bound_before, bound_after)


def check_vector_toggles(page, viewer_index: int, has_mode: bool) -> None:
    viewer, box = explorer_of(page, viewer_index, "show vectors")
    checkbox = box.locator(".widget-checkbox input").first
    changed, one_pixel = toggled_change(page, viewer, checkbox.click)
    assert one_pixel > 50, "no vectors were drawn to toggle"
    assert changed > 3 * one_pixel, f"show vectors changed {changed:.0f} px; one-pixel arrows would be {one_pixel:.0f}"
    checkbox.click()  # vectors on again
    wait_for_more_commands(viewer, commands_applied(viewer) - 1)
    if has_mode:
        printed = box.locator(".widget-toggle-button", has_text="printed").first
        changed, one_pixel = toggled_change(page, viewer, printed.click)
        assert changed > one_pixel, f"printed/corrected changed only {changed:.0f} px ({one_pixel:.0f} one-pixel)"


def check_wheel(page, viewer) -> None:
    viewer.scroll_into_view_if_needed()
    box = viewer.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    top, distance = scroll_parent_top(page, viewer), camera_distance(page, viewer)
    page.mouse.wheel(0, 240)
    time.sleep(0.6)
    assert scroll_parent_top(page, viewer) > top, "the wheel over an unclicked viewer did not scroll the page"
    assert camera_distance(page, viewer) == pytest.approx(distance), "an unclicked viewer zoomed"
    viewer.scroll_into_view_if_needed()
    time.sleep(0.8)  # the page's own scrolling settles before the click
    box = viewer.bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    assert viewer.get_attribute("data-zoom-engaged") == "1"
    top, distance = scroll_parent_top(page, viewer), camera_distance(page, viewer)
    page.mouse.wheel(0, 240)
    time.sleep(0.6)
    assert scroll_parent_top(page, viewer) == top, "a clicked viewer let the wheel scroll the page"
    assert camera_distance(page, viewer) != pytest.approx(distance), "a clicked viewer did not zoom"


ACTIVE_CELL = "() => [...document.querySelectorAll('.jp-Notebook .jp-Cell')].findIndex(c => c.classList.contains('jp-mod-active'))"


def check_keyboard(page, viewer) -> None:
    """The view by keyboard alone: it takes focus (Tab reaches it), the arrows turn it and + zooms, and the
    notebook's own arrow shortcuts (next cell) stay out of it."""
    viewer.scroll_into_view_if_needed()
    assert viewer.get_attribute("tabindex") == "0" and viewer.get_attribute("aria-label")
    described = page.locator(f"#{viewer.get_attribute('aria-describedby')}").inner_text()
    assert "obstacle" in described and re.search(r"\(-?\d+, -?\d+", described), described  # what, with numbers
    viewer.focus()
    cell, before, distance = page.evaluate(ACTIVE_CELL), viewer_canvas(viewer), camera_distance(page, viewer)
    for key in ("ArrowLeft", "ArrowLeft", "ArrowDown"):
        page.keyboard.press(key)
    time.sleep(0.5)
    assert viewer.get_attribute("data-key-turns") == "3", "the arrow keys did not turn the view"
    assert changed_fraction(before, viewer_canvas(viewer)) > 0.01, "the view did not turn on screen"
    assert page.evaluate(ACTIVE_CELL) == cell, "the arrow keys also moved the notebook to another cell"
    page.keyboard.press("+")
    time.sleep(0.3)
    assert camera_distance(page, viewer) < distance, "+ did not zoom in"


def check_slider_keys(page, box) -> None:
    """A slider of the explorer, by keyboard: its handle has the label's name, and an arrow moves it (the
    other arrow, if the handle is at its end)."""
    handle = box.locator('.widget-slider [role="slider"]').first
    name, value = handle.get_attribute("aria-label"), handle.get_attribute("aria-valuenow")
    assert name, "a slider's handle has no accessible name"
    handle.scroll_into_view_if_needed()
    handle.focus()
    for key in ("ArrowRight", "ArrowLeft"):
        page.keyboard.press(key)
        deadline = time.time() + 10
        while time.time() < deadline and handle.get_attribute("aria-valuenow") == value:
            time.sleep(0.1)
        if handle.get_attribute("aria-valuenow") != value:
            return
    raise AssertionError(f"neither arrow key moved the slider {name!r}")


def check_every_explorer_by_keyboard(page, stem: str) -> None:
    """Every explorer (a box holding a 3-D view and sliders) answers the keyboard: its first slider moves by
    the arrow keys. Its buttons and toggles are HTML buttons and inputs, which the keyboard reaches by Tab."""
    boxes = page.locator(".widget-vbox:has(.cylplan-viewer):has(.widget-slider)")
    explorers = [boxes.nth(k) for k in range(boxes.count())]
    innermost = [b for b in explorers if not b.locator(".widget-vbox:has(.cylplan-viewer):has(.widget-slider)").count()]
    for box in innermost:
        check_slider_keys(page, box)
    untabbable = page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output button, "
                               ".jp-OutputArea-output input')].filter(e => e.tabIndex < 0 && !e.disabled)"
                               ".map(e => e.textContent || e.type)")
    assert not untabbable, f"{stem}: controls the keyboard cannot reach: {untabbable}"


def check_typed_value(page, control_text: str, typed: str) -> None:
    """A number typed into a slider's readout (Enter) is the value the slider keeps, as typed."""
    slider = page.locator(".widget-slider", has=page.get_by_text(control_text, exact=True)).last
    readout = slider.locator(".widget-readout")
    readout.scroll_into_view_if_needed()
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(typed)
    page.keyboard.press("Enter")
    def kept() -> float:  # the readout writes a minus sign, not a hyphen
        return float(readout.inner_text().replace("\u2212", "-"))

    deadline = time.time() + 10
    while time.time() < deadline and kept() != float(typed):
        time.sleep(0.2)
    assert kept() == float(typed), f"typed {typed} into {control_text!r}, kept {readout.inner_text()}"


# Every pair of shown labels of one viewer, and each label with the legend, whose boxes intersect (1 px slack),
# and every label that covers the point it names.
LABEL_OVERLAPS = """() => {
  const out = [];
  const cut = (a, b) => a.left < b.right - 1 && b.left < a.right - 1 && a.top < b.bottom - 1 && b.top < a.bottom - 1;
  document.querySelectorAll('.cylplan-viewer').forEach((frame, k) => {
    const spans = [...frame.querySelectorAll('.cylplan-labels span')].filter(s => s.style.display !== 'none');
    const legend = frame.querySelector('.cylplan-legend');
    const boxes = spans.map(s => [s.textContent, s.getBoundingClientRect()]);
    if (legend && legend.style.display !== 'none') boxes.push(['(legend)', legend.getBoundingClientRect()]);
    for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++)
      if (cut(boxes[i][1], boxes[j][1])) out.push(`viewer ${k}: ${boxes[i][0]} / ${boxes[j][0]}`);
    spans.filter(s => s.dataset.point).forEach(s => {  // nor the point it names (3 px round it)
      const [x, y] = s.dataset.point.split(',').map(Number), origin = s.offsetParent.getBoundingClientRect();
      const point = {left: origin.left + x - 3, right: origin.left + x + 3, top: origin.top + y - 3, bottom: origin.top + y + 3};
      if (cut(s.getBoundingClientRect(), point)) out.push(`viewer ${k}: ${s.textContent} covers its point`);
    });
  });
  return out;
}"""


# How much of each viewer's width and height the scene fills on screen: every vertex of every shown object but
# the floor, projected by the viewer's own camera (three.js), its box over the canvas (1: edge to edge).
SCENE_FILL = """async () => {
  const frames = [...document.querySelectorAll('.cylplan-viewer')];
  if (!frames.length) return [];
  const THREE = (await window.__cylplanMeshCat).THREE;
  return frames.map(frame => {
    const viewer = frame.cylplanViewer;
    if (!viewer) return null;
    viewer.scene.updateMatrixWorld(true);
    viewer.camera.updateMatrixWorld();
    const shown = (o) => { for (let a = o; a; a = a.parent) if (!a.visible || a.name === 'floor') return false; return true; };
    const low = [Infinity, Infinity], high = [-Infinity, -Infinity], p = new THREE.Vector3();
    viewer.scene.traverse(o => {
      const at = o.geometry && o.geometry.attributes && o.geometry.attributes.position;
      if (!at || !(o.isMesh || o.isLine || o.isPoints) || !shown(o)) return;
      for (let i = 0; i < at.count; i++) {
        p.fromBufferAttribute(at, i).applyMatrix4(o.matrixWorld).project(viewer.camera);
        if (p.z < -1 || p.z > 1) continue;
        low[0] = Math.min(low[0], p.x); low[1] = Math.min(low[1], p.y);
        high[0] = Math.max(high[0], p.x); high[1] = Math.max(high[1], p.y);
      }
    });
    return [(high[0] - low[0]) / 2, (high[1] - low[1]) / 2];
  });
}"""

#: The least share of a viewer's width or height the scene fills at its opening view (issue #23).
MIN_SCENE_FILL = 0.6


LEGEND_SWATCHES = """(k) => {
  const legend = [...document.querySelectorAll('.cylplan-viewer .cylplan-legend')]
    .filter(l => l.style.display !== 'none')[k];
  if (!legend) return null;
  legend.scrollIntoView({block: 'center'});
  return [...legend.querySelectorAll('span')].map(s => { const r = s.getBoundingClientRect();
    return [s.parentElement.textContent, r.x + r.width / 2, r.y + r.height / 2]; });
}"""


def check_legends_seen_with_colour_blindness(page, stem: str) -> None:
    """Every viewer's legend, as screenshotted, with deuteranopia and protanopia simulated: its swatches stay apart."""
    k = 0
    while (rows := page.evaluate(LEGEND_SWATCHES, k)) is not None:
        k += 1
        image = pixels(page.screenshot())
        seen = [(label, "#%02x%02x%02x" % tuple(int(c) for c in image[int(y), int(x)])) for label, x, y in rows]
        for (a, x), (b, y) in itertools.combinations(seen, 2):
            for vision in palette.VISIONS:
                assert palette.delta_e(x, y, vision) >= palette.MIN_DELTA_E, (stem, a, x, b, y, vision)


ANIMATIONS_PLAYING = ("() => [...document.querySelectorAll('.cylplan-viewer')].map(f => f.cylplanViewer.animator)"
                      ".filter(a => a.duration > 0).map(a => a.playing)")


def check_animation_ends(page) -> None:
    """A played plan (05 plays one, once) is drawn frame by frame until it ends: a view that stopped asking for
    frames while it plays would leave it playing for ever."""
    assert page.evaluate(ANIMATIONS_PLAYING), "no view plays an animation"
    try:
        page.wait_for_function(f"() => ({ANIMATIONS_PLAYING})().every(playing => !playing)", timeout=SLOW_MS)
    except Exception as error:  # noqa: BLE001 - Playwright's TimeoutError, said in words
        raise AssertionError(f"a played plan never ended in {SLOW_MS / 1000:.0f} s: its view stopped drawing "
                             "frames while it played") from error


def check_page(page, stem: str) -> None:
    """What a student must see once notebook ``stem`` ran in the page: no figure shown only as text, a
    picture (a 3-D view in all but 06, 08 and 10), every viewer's canvas showing something, and the vector
    toggles of 03, 04 and 07 (and the wheel of 03) doing what the prose says."""
    viewers = page.locator(".cylplan-viewer")
    texts = page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output')].map(e => e.innerText.trim())")
    assert not [t for t in texts if TEXT_ONLY_FIGURE.match(t)], f"{stem} has a figure shown only as text"
    if stem[:2] != "00":
        images = page.locator(".jp-OutputArea-output img").count()
        assert images + viewers.count() >= 1, f"{stem} shows no picture"
        assert viewers.count() >= 1 or stem.startswith(("06", "08", "10")), f"{stem} shows no 3-D view"
    for k in range(viewers.count()):
        image = viewer_canvas(viewers.nth(k))
        assert content_fraction(image) > 0.01, f"viewer {k} of {stem} is blank"
    violations = axe_violations(page)
    assert not violations, f"axe-core finds WCAG 2.1 A/AA violations in {stem}'s outputs: {violations}"
    cut = page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output .widget-slider .widget-label')]"
                        ".filter(l => l.scrollWidth > l.clientWidth + 1).map(l => l.textContent)")
    assert not cut, f"{stem}: slider labels cut off: {cut}"
    blurred = page.evaluate("() => [...document.querySelectorAll('.cylplan-viewer')]"
                            ".filter(f => f.dataset.resolution !== 'full').length")
    assert not blurred, f"{stem}: {blurred} view(s) still at the half resolution of a drag, long after it"
    fills = page.evaluate(SCENE_FILL)
    small = [(k, fill) for k, fill in enumerate(fills) if fill is not None and max(fill) < MIN_SCENE_FILL]
    assert not small, f"{stem}: the scene fills less than {MIN_SCENE_FILL:.0%} of a view's width or height: {small}"
    overlapping = page.evaluate(LABEL_OVERLAPS)
    assert not overlapping, f"{stem}: 3-D labels overlap one another, the legend or their points: {overlapping}"
    check_legends_seen_with_colour_blindness(page, stem)
    alts = page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output img')].map(i => i.alt || i.title)")
    assert all(len(alt) > 40 for alt in alts), f"{stem}: a figure without a text alternative: {alts}"
    if os.environ.get("CYLPLAN_SAVE_SCREENSHOTS"):
        SCREENS.mkdir(parents=True, exist_ok=True)
        target = viewers.first if viewers.count() else page.locator(".jp-OutputArea-output img").first
        target.scroll_into_view_if_needed()
        page.evaluate("(e) => e.scrollIntoView({block: 'start'})", target.element_handle())
        time.sleep(0.8)
        page.screenshot(path=str(SCREENS / f"{stem}.png"))
    if viewers.count():
        check_keyboard(page, viewers.first)
    if stem[:2] == "03":
        check_vector_toggles(page, viewers.count() - 1, has_mode=True)
        check_wheel(page, viewers.nth(viewers.count() - 1))
    elif stem[:2] == "04":
        check_vector_toggles(page, 0, has_mode=False)
    elif stem[:2] == "05":
        check_typed_value(page, "goal x (mm)", "-160")
        check_animation_ends(page)
    elif stem[:2] == "07":
        index = next(k for k in range(viewers.count())
                     if page.locator(".widget-vbox", has=viewers.nth(k)).filter(
                         has=page.get_by_text("show vectors", exact=True)).count())
        check_vector_toggles(page, index, has_mode=False)
    check_every_explorer_by_keyboard(page, stem)  # last: it moves a slider of every explorer


# The notebooks another browser test already runs in full get these checks there, in the same kind of page:
# 00-welcome and 04-collisions in the Lab `make lab` serves (tests/test_make_lab.py), 07-planner and
# 08-real-mode in each student's Lab on the Hub (tests/test_hub_browser.py). Running them here again would
# only repeat them.
CHECKED_ELSEWHERE = {"00-welcome", "04-collisions", "07-planner", "08-real-mode"}


def test_every_notebook_is_checked_in_a_browser_here_or_elsewhere():
    from . import test_hub_browser, test_make_lab

    assert {p.stem for p in NOTEBOOKS} >= CHECKED_ELSEWHERE
    assert test_make_lab.PAGE_CHECKED | test_hub_browser.PAGE_CHECKED == CHECKED_ELSEWHERE


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if p.stem not in CHECKED_ELSEWHERE], ids=lambda p: p.stem)
def test_every_viewer_shows_its_scene(lab, path):
    page, url, token = lab
    run_in_open_lab(page, url, token, path.name)
    check_page(page, path.stem)
