"""The SceneEditor as a student drags it: JupyterLab in headless Chromium, paper-six-obstacles.

Baseline: one slider move, from the key press to the last redraw in the page.
Measured: a drag through 25 positions (a key press every 20 ms); the view
must settle within 100 ms of the last move, because moves that arrive while a
replan runs are dropped and only the latest is planned.
"""

from __future__ import annotations

import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.browser import browser, jupyter_lab, require_chromium, run_notebook  # noqa: E402

NOTEBOOK = ["import cylplan\nfrom cylplan.widgets import SceneEditor",
            "SceneEditor(cylplan.Scene.example('paper-six-obstacles'))"]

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
    print("SceneEditor in JupyterLab, headless Chromium (paper-six-obstacles):")
    if require:
        print(f"  skipped: {require}")
        return {}
    root = pathlib.Path(tempfile.mkdtemp())
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_code_cell(c) for c in NOTEBOOK]
    nbformat.write(nb, root / "editor.ipynb")
    with jupyter_lab(root) as (url, token), browser(1200, 1000) as page:
        run_notebook(page, url, token, "editor.ipynb")
        page.locator(".cylplan-viewer").first.scroll_into_view_if_needed()
        # Back and forth, so the goal stays where the scene is valid (every move is replanned and drawn).
        single = min(settle_ms(page, 1, 0, key) for key in ("ArrowLeft", "ArrowRight") * 2)
        drags = [settle_ms(page, 25, 20, key) for key in ("ArrowLeft", "ArrowRight") * 2]
        drag = max(drags)
    print(f"  one move, key press to last redraw [baseline]    {single:8.1f} ms")
    print(f"  25-position drag, last move to last redraw        {drag:8.1f} ms  {drag / single:6.2f}x baseline"
          f"  (target: under 100 ms)")
    return {"editor_single_move_ms": single, "editor_drag_settle_ms": drag}


if __name__ == "__main__":
    main()
