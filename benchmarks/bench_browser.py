"""The SceneEditor as a student drags it: JupyterLab in headless Chromium.

Two sections.

The kernel round trip from the page: a widget message to the kernel and its
reply, as every explorer's move makes. Baseline: the same Lab with cylplan's
server extension turned off (``cylplan_lab_server``: without it the server's
websocket waits for Nagle's algorithm, 40 ms behind the browser's delayed
acknowledgement).

The drag. Baseline: one slider move, from the key press to the frame that
shows its replan. Measured: a drag through 25 positions (a key press every
20 ms); the view must settle within 100 ms of the last move, because a move
that arrives while a replan runs cancels it and only the latest is planned.
"Settled" is the end of the task that drew the frame showing the last batch
of commands (``data-commands-drawn``, set once the frame's commit is done);
the time the last batch arrived is shown beside it. Twice: on
``paper-six-obstacles``, and on it with four posts taller than the arm round
the base, where no position of the drag has a way (each is proven
``NO_PATH`` at once). Once more with three.js's own disposal of replaced
materials (``window.cylplanDisposeMaterialsAtOnce``: each replan then compiles
the path's shader again). Without a GPU the view draws a drag at half
resolution and sharpens 0.25 s after the last batch; the run checks that it
is sharp again afterwards.
"""

from __future__ import annotations

import pathlib
import statistics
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

WITHOUT_EXTENSION = "--ServerApp.jpserver_extensions=cylplan_lab_server=False"

PING = '''import anywidget

class Ping(anywidget.AnyWidget):
    """Answers each message from the page at once: the page times the round trips."""
    _esm = """
    export default { render({ model, el }) {
      el.textContent = "ping";
      window.cylplanPing = (count) => new Promise((resolve) => {
        const took = []; let sent = 0;
        const send = () => { sent = performance.now(); model.send({ n: took.length }); };
        model.on("msg:custom", () => {
          took.push(performance.now() - sent);
          if (took.length < count) setTimeout(send, 20); else resolve(took);
        });
        send();
      });
    } };"""

ping = Ping()
ping.on_msg(lambda widget, content, buffers: widget.send(content))
ping'''

WATCH = """() => {
  const frame = document.querySelector('.cylplan-viewer');
  window.__marks = { keys: [], applied: [], drawn: [] };
  if (window.__watching) return;  // one set of listeners, whatever the number of drags
  window.__watching = true;
  document.addEventListener('keydown', () => window.__marks.keys.push(performance.now()), true);
  new MutationObserver(() => window.__marks.applied.push(performance.now()))
    .observe(frame, { attributes: true, attributeFilter: ['data-commands-applied'] });
  new MutationObserver(() => window.__marks.drawn.push(performance.now()))
    .observe(frame, { attributes: true, attributeFilter: ['data-commands-drawn'] });
}"""


def notebook(root: pathlib.Path, name: str, cells: list[str]) -> None:
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_code_cell(c) for c in cells]
    nbformat.write(nb, root / name)


def pinged_ms(page) -> float:
    """Median round trip of a widget message from the page to the kernel and back (the PING cell has run)."""
    page.wait_for_function("() => typeof window.cylplanPing === 'function'", timeout=300_000)
    time.sleep(1.0)
    return statistics.median(page.evaluate("(n) => window.cylplanPing(n)", sized(40, 5)))


def round_trip_without_extension_ms() -> float:
    root = pathlib.Path(tempfile.mkdtemp())
    notebook(root, "ping.ipynb", [PING])
    with jupyter_lab(root, options=(WITHOUT_EXTENSION,)) as (url, token), browser(1200, 1000) as page:
        open_and_run(page, url, token, "ping.ipynb")
        return pinged_ms(page)


SETTLED = """() => [document.querySelector('.cylplan-viewer').dataset.resolution, window.__marks.applied.length]"""


def settled(page, quiet: float = 1.0, patience: float = 120.0) -> None:
    """Wait until the view is sharp again and no batch of commands has arrived for ``quiet`` s.

    The view sharpens 0.25 s after the last batch; on a busy machine the kernel may still send the replan of
    the drag's last position after that, so a batch seen during the quiet time starts the wait again.
    """
    deadline = time.monotonic() + patience
    before = None
    while time.monotonic() < deadline:
        time.sleep(quiet)
        resolution, batches = page.evaluate(SETTLED)
        if resolution == "full" and batches == before:
            return
        before = batches
    raise RuntimeError(f"the view had not settled {patience:g} s after the drag: it was at {resolution} "
                       f"resolution, {batches} batches of commands")


def settle_ms(page, presses: int, interval_ms: int, key: str) -> tuple[float, float]:
    """Press ``key`` ``presses`` times on the goal-y slider; ms from the last press to the last batch of commands
    arriving, and to the end of the frame that drew it."""
    page.evaluate(WATCH)
    handle = page.locator(".widget-slider", has=page.locator(".widget-label", has_text="goal y")).first \
        .locator(".noUi-handle").first
    handle.focus()
    for _ in range(presses):
        page.keyboard.press(key)
        page.wait_for_timeout(interval_ms)
    settled(page)
    marks = page.evaluate("() => window.__marks")
    last_key = marks["keys"][-1]
    applied = [t for t in marks["applied"] if t >= last_key]
    drawn = [t for t in marks["drawn"] if t >= last_key]
    if not applied or not drawn:
        raise RuntimeError("the view never drew the last move's replan")
    return applied[-1] - last_key, drawn[-1] - last_key


def drags(page, presses: int) -> list[tuple[float, float]]:
    # Back and forth, so the goal stays where the scene is valid (every move is replanned and drawn).
    return [settle_ms(page, presses, 20, key) for key in ("ArrowLeft", "ArrowRight") * sized(2, 1)]


def main() -> dict:
    require = None
    try:
        require_chromium()
    except BaseException as reason:  # noqa: BLE001 - pytest's skip outside pytest: say why and go on
        require = str(reason)
    print("SceneEditor in JupyterLab, headless Chromium:")
    if require:
        print(f"  skipped: {require}")
        return {}
    out = {"round_trip_without_extension_ms": round_trip_without_extension_ms()}
    presses = sized(25, 5)
    for name, scene in list(SCENES.items())[:sized(len(SCENES), 1)]:
        root = pathlib.Path(tempfile.mkdtemp())
        notebook(root, "editor.ipynb", ["import cylplan\nfrom cylplan.widgets import SceneEditor", f"SceneEditor({scene})",
                                        PING])
        with jupyter_lab(root) as (url, token), browser(1200, 1000) as page:
            open_and_run(page, url, token, "editor.ipynb")
            wait_until_run_and_shown(page)
            if "round_trip_ms" not in out:  # the same Lab as the editor's, with cylplan_lab_server
                out["round_trip_ms"] = pinged_ms(page)
                without, with_extension = out["round_trip_without_extension_ms"], out["round_trip_ms"]
                print(f"  kernel round trip from the page, median, server without cylplan_lab_server [baseline] "
                      f"{without:7.1f} ms")
                print(f"  kernel round trip from the page, median, with it (messages sent at once)       "
                      f"{with_extension:7.1f} ms  {with_extension / without:6.2f}x baseline")
            page.locator(".cylplan-viewer").first.scroll_into_view_if_needed()
            single = min(drawn for _, drawn in drags(page, 1))
            dragged = drags(page, presses)
            page.evaluate("() => { window.cylplanDisposeMaterialsAtOnce = true; }")
            recompiled = drags(page, presses)
            page.evaluate("() => { window.cylplanDisposeMaterialsAtOnce = false; }")
        arrived, drag = max(a for a, _ in dragged), max(d for _, d in dragged)
        drag_recompiled = max(d for _, d in recompiled)
        print(f"  {name}: one move, key press to its frame drawn [baseline]          {single:8.1f} ms")
        print(f"  {name}: {presses}-position drag, last move to last redraw         {drag:8.1f} ms  "
              f"{drag / single:6.2f}x baseline  (worst of {len(dragged)}, target: under 100 ms; its commands "
              f"arrived after {arrived:.1f} ms)")
        print(f"  {name}: the same drag, each replan compiling the path's shader again  {drag_recompiled:8.1f} ms  "
              f"{drag_recompiled / single:6.2f}x baseline")
        key = "editor" if name == "paper-six-obstacles" else "editor_no_way"
        out |= {f"{key}_single_move_ms": single, f"{key}_drag_settle_ms": drag,
                f"{key}_drag_commands_arrived_ms": arrived, f"{key}_drag_recompiling_ms": drag_recompiled}
    return out
