"""The SceneEditor as a student drags it: JupyterLab in headless Chromium.

Baseline: one slider move, from the key press to the last redraw in the page.
Measured: a drag through 25 positions (a key press every 20 ms); the view
must settle within 100 ms of the last move, because a move that arrives while
a replan runs cancels it and only the latest is planned. Twice: on
``paper-six-obstacles``, and on it with four posts taller than the arm round
the base, where no position of the drag has a way (each replan searches until
its 0.2 s budget, or until the next move cancels it; now it is proven impossible
at once, ``NO_PATH``). Without a GPU the view draws a drag at half resolution and
sharpens 0.25 s after the last batch of commands; the settle is to the last
batch drawn, and the run checks that the view is sharp again afterwards.
"""

from __future__ import annotations

import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from common import sized  # noqa: E402
from tests.browser import browser, jupyter_lab, open_and_run, require_chromium, wait_until_run_and_shown  # noqa: E402

SCENES = {"paper-six-obstacles": "cylplan.Scene.example('paper-six-obstacles')",
          "four posts round the base (no way)": "cylplan.Scene.example('paper-six-obstacles').replace(obstacles=["
          "cylplan.Cylinder(x, y, 25, 900) for x, y in [(150, 0), (0, 150), (-150, 0), (0, -150)]])"}

WATCH = """() => {
  const frame = document.querySelector('.cylplan-viewer');
  window.__marks = { keys: [], redraws: [] };
  document.addEventListener('keydown', () => window.__marks.keys.push(performance.now()), true);
  new MutationObserver(() => window.__marks.redraws.push(performance.now()))
    .observe(frame, { attributes: true, attributeFilter: ['data-commands-applied'] });
}"""


def settle_ms(page, presses: int, interval_ms: int, key: str) -> float:
    """Press ``key`` ``presses`` times on the goal-y slider; ms from the last press to the last redraw."""
    page.evaluate(WATCH)
    handle = page.locator(".widget-slider", has=page.locator(".widget-label", has_text="goal y")).first \
        .locator(".noUi-handle").first
    handle.focus()
    for _ in range(presses):
        page.keyboard.press(key)
        page.wait_for_timeout(interval_ms)
    time.sleep(2.5)
    if page.evaluate("() => document.querySelector('.cylplan-viewer').dataset.resolution") != "full":
        raise RuntimeError("the view stayed at the half resolution it draws a drag with")
    marks = page.evaluate("() => window.__marks")
    last_key = marks["keys"][-1]
    after = [t for t in marks["redraws"] if t >= last_key]
    if not after:
        raise RuntimeError("the view never redrew after the last move")
    return after[-1] - last_key


def main() -> dict:
    import nbformat

    require = None
    try:
        require_chromium()
    except BaseException as reason:  # noqa: BLE001 - pytest's skip outside pytest: say why and go on
        require = str(reason)
    print("SceneEditor in JupyterLab, headless Chromium:")
    if require:
        print(f"  skipped: {require}")
        return {}
    out = {}
    for name, scene in list(SCENES.items())[:sized(len(SCENES), 1)]:
        root = pathlib.Path(tempfile.mkdtemp())
        nb = nbformat.v4.new_notebook()
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        nb.cells = [nbformat.v4.new_code_cell(c) for c in ("import cylplan\nfrom cylplan.widgets import SceneEditor",
                                                          f"SceneEditor({scene})")]
        nbformat.write(nb, root / "editor.ipynb")
        with jupyter_lab(root) as (url, token), browser(1200, 1000) as page:
            open_and_run(page, url, token, "editor.ipynb")
            wait_until_run_and_shown(page)
            page.locator(".cylplan-viewer").first.scroll_into_view_if_needed()
            # Back and forth, so the goal stays where the scene is valid (every move is replanned and drawn).
            single = min(settle_ms(page, 1, 0, key) for key in ("ArrowLeft", "ArrowRight") * sized(2, 1))
            drags = [settle_ms(page, sized(25, 5), 20, key) for key in ("ArrowLeft", "ArrowRight") * sized(2, 1)]
            drag = max(drags)
        print(f"  {name}: one move, key press to last redraw [baseline]    {single:8.1f} ms")
        print(f"  {name}: {sized(25, 5)}-position drag, last move to last redraw        {drag:8.1f} ms  "
              f"{drag / single:6.2f}x baseline  (target: under 100 ms)")
        key = "editor" if name == "paper-six-obstacles" else "editor_no_way"
        out |= {f"{key}_single_move_ms": single, f"{key}_drag_settle_ms": drag}
    return out
