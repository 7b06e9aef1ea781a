"""Helpers for the browser tests: Debian's headless Chromium driven by Playwright, and a JupyterLab on 127.0.0.1."""

from __future__ import annotations

import contextlib
import io
import json
import os
import pathlib
import random
import shutil
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def require_chromium() -> None:
    """Skip with a reason when Chromium or Playwright is missing, except under CI, where that is a failure."""
    missing = []
    if not os.path.exists(CHROMIUM):
        missing.append("Debian's chromium (apt-get install chromium)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("playwright (pip install playwright)")
    skip_unless_ci("browser tests", missing)


def skip_unless_ci(what: str, missing: list[str]) -> None:
    """Skip, naming what is ``missing``; under CI (which must install everything) fail instead."""
    if missing:
        message = f"{what} need " + " and ".join(missing)
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must install them")
        pytest.skip(message)


@contextlib.contextmanager
def browser(width: int = 1100, height: int = 800):
    require_chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        instance = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = instance.new_page(viewport={"width": width, "height": height})
            yield page
        finally:
            instance.close()


AXE = pathlib.Path(__file__).resolve().parent.parent / ".hub-node" / "node_modules" / "axe-core" / "axe.min.js"
WCAG_21_AA = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]


def axe_violations(page, selector: str = ".jp-OutputArea-output") -> list[dict]:
    """axe-core's WCAG 2.1 A and AA violations within every element matching ``selector`` (what cylplan renders).

    Each violation: its rule, impact, help and the first few offending elements.
    """
    if not AXE.exists():
        skip_unless_ci("the accessibility checks", [f"axe-core (make {AXE.parent.parent.parent.name}/.axe-core-*)"])
    if not page.evaluate("() => typeof window.axe === 'object'"):
        page.add_script_tag(content=AXE.read_text(encoding="utf-8"))
    return page.evaluate("""async ([selector, tags]) => {
      if (!document.querySelector(selector)) return [{id: "nothing-to-check", help: selector, nodes: []}];
      const result = await axe.run(selector, {runOnly: {type: "tag", values: tags}, resultTypes: ["violations"]});
      return result.violations.map(v => ({id: v.id, impact: v.impact, help: v.help,
        nodes: v.nodes.slice(0, 3).map(n => n.html.slice(0, 200) + " :: " + (n.failureSummary || "").slice(0, 300))}));
    }""", [selector, WCAG_21_AA])


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def obstacle_red_fraction(image: np.ndarray) -> float:
    """Share of pixels in the obstacles' red (0xd62728, shaded), which nothing else in the scene uses."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return float(((r > 90) & (r > 2.4 * g) & (r > 2.4 * b)).mean())


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=-1) > 40).mean())


def lowest_ephemeral_port() -> int:
    """Where the range the kernel hands out for bind(0) and outgoing connections begins."""
    try:
        return int(pathlib.Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768


def free_port() -> int:
    """A free port on 127.0.0.1 for a server a test starts, below the ephemeral range.

    A port bind(0) gave is free only until another process's bind(0) or connection is given it: under load a
    Hub once started on the port a fake controller in another test had just been handed. Ports below the
    range are never handed out that way; one is picked at random and checked free.
    """
    low = max(lowest_ephemeral_port(), 10001)
    pick = random.SystemRandom()
    for _ in range(500):
        port = pick.randrange(10000, low)
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def jupyter_lab(root: pathlib.Path, token: str = "cylplan-test", options: tuple[str, ...] = ()):
    """JupyterLab serving ``root`` on 127.0.0.1 with a temporary config and runtime dir (and ``options``)."""
    port = free_port()
    labconfig = root / ".jupyter-config" / "labconfig"
    labconfig.mkdir(parents=True, exist_ok=True)
    (labconfig / "page_config.json").write_text(  # no "Jupyter news" toast over the page
        '{"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": true}}')
    settings = root / ".lab-settings" / "@jupyterlab" / "notebook-extension"
    settings.mkdir(parents=True, exist_ok=True)
    # Render every cell: with windowing, cells scrolled out of view leave the DOM.
    (settings / "tracker.jupyterlab-settings").write_text('{"windowingMode": "none"}')
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(root / ".jupyter-config"),
               JUPYTERLAB_SETTINGS_DIR=str(root / ".lab-settings"),
               JUPYTER_RUNTIME_DIR=str(root / ".jupyter-runtime"), CYLPLAN_RUNNING_AS_TEST="1")
    jupyter = pathlib.Path(sys.executable).with_name("jupyter")
    command = [str(jupyter), "lab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
               f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
               "--LabApp.news_url=", "--ServerApp.disable_check_xsrf=True", *options]
    if os.geteuid() == 0:
        command.append("--allow-root")
    log = open(root / "jupyter.log", "w")
    process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 180
        while time.time() < deadline:
            try:
                urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2)
                break
            except OSError:
                if process.poll() is not None:
                    raise RuntimeError("jupyter lab exited: " + (root / "jupyter.log").read_text()[-2000:]) from None
                time.sleep(0.5)
        else:
            raise RuntimeError("jupyter lab did not start in 180 s")
        yield url, token
    finally:
        end_process(process)
        log.close()


def end_process(process: subprocess.Popen, timeout: float = 20.0) -> None:
    """Ask a process to end, wait ``timeout`` seconds, then kill it; returns once it is gone."""
    process.terminate()
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def copy_without_outputs(source: pathlib.Path, target_dir: pathlib.Path) -> str:
    """Copy a notebook with its stored outputs and counts cleared, so a run is visible as new counts."""
    import nbformat

    nb = nbformat.read(source, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    nbformat.write(nb, target_dir / source.name)
    return source.name


def open_and_run(page, url: str, token: str, notebook: str, ui: str = "lab") -> None:
    """Open a notebook in JupyterLab (``ui="lab"``) or Notebook 7 (``ui="notebook"``), wait for its kernel, run all cells."""
    page.goto(f"{url}/lab/tree/{notebook}?reset&token={token}" if ui == "lab"
              else f"{url}/notebooks/{notebook}?token={token}")
    page.wait_for_selector(".jp-Notebook", timeout=SLOW_MS)
    page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=SLOW_MS)
    accept_kernel_dialog(page)
    run_all_cells(page)


def accept_kernel_dialog(page) -> None:
    """JupyterLab may ask which kernel to start: take the one it proposes."""
    try:
        page.locator(".jp-Dialog .jp-mod-accept").first.click(timeout=3_000)
    except Exception:  # noqa: BLE001 - no dialog: nothing to do
        pass


def slider_handle(page, label: str):
    """The handle of the ipywidgets slider whose description is ``label``."""
    slider = page.locator(".widget-slider", has=page.locator(".widget-label", has_text=label)).first
    return slider.locator(".noUi-handle, .ui-slider-handle").first


def click_slider(page, label: str, fraction: float) -> None:
    """Click the track of the slider labelled ``label`` at ``fraction`` of its length: the value jumps there."""
    handle = slider_handle(page, label)
    handle.scroll_into_view_if_needed()
    track = handle.locator("xpath=ancestor::*[contains(@class, 'noUi-target') or contains(@class, 'slider')][1]")
    box = track.bounding_box()
    page.mouse.click(box["x"] + fraction * box["width"], box["y"] + box["height"] / 2)


def run_all_cells(page, tries: int = 5) -> None:
    """JupyterLab's Run > Run All Cells, again until a cell shows it has started (the kernel may still be starting)."""
    started = "() => [...document.querySelectorAll('.jp-InputPrompt')].some(p => /[0-9*]/.test(p.textContent))"
    for _ in range(tries):
        if page.locator(".jp-Dialog").count():  # the kernel dialog may come late on a busy machine
            accept_kernel_dialog(page)
        try:
            page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click(timeout=10_000)
            page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click(timeout=10_000)
        except Exception:  # noqa: BLE001 - a dialog came in the way: accept it, try again
            accept_kernel_dialog(page)
            continue
        try:
            page.wait_for_function(started, timeout=30_000)  # a kernel beside two CPU hogs may take this long
            return
        except Exception:  # noqa: BLE001 - Playwright's TimeoutError: try the menu again
            accept_kernel_dialog(page)
    raise AssertionError("Run All Cells never started the notebook")


# ------------------------------------------------------------ notebooks in the page
# A loaded machine (the suite beside a test, or CPU hogs) renders late: waits are long, never a measure.
SLOW_MS = 300_000


def open_from_file_browser(page, name: str, timeout_ms: int = SLOW_MS) -> None:
    """Open notebook ``name`` in the Lab this page shows, as a student does: double-click it in the file browser.

    No page load: loading JupyterLab again costs Chromium about 7 s of CPU on these machines, more than
    running most notebooks. (Its kernel starts as the notebook opens, as in any Lab.)
    """
    browser_panel = page.locator("#filebrowser")
    browser_panel.wait_for(state="attached", timeout=timeout_ms)
    if not browser_panel.is_visible():  # the side bar was closed: open the file browser again
        page.locator(".jp-SideBar .lm-TabBar-tab[data-id='filebrowser']").first.click()
    page.locator(".jp-DirListing-itemText", has_text=name).first.dblclick(timeout=timeout_ms)
    page.wait_for_function("(n) => document.querySelector('.jp-mod-current .lm-TabBar-tabLabel')?.textContent === n",
                           arg=name, timeout=timeout_ms)
    page.locator(".jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook-ExecutionIndicator[data-status='idle']") \
        .first.wait_for(timeout=timeout_ms)
    accept_kernel_dialog(page)


#: The folder the file browser shows: its last breadcrumb ("" at the served root).
SHOWN_FOLDER = """() => {
  const crumbs = [...document.querySelectorAll('#filebrowser .jp-BreadCrumbs-item')]
    .filter((e) => !e.matches('.jp-BreadCrumbs-home, .jp-BreadCrumbs-ellipsis')).map((e) => e.textContent.trim());
  return crumbs.length ? crumbs[crumbs.length - 1] : '';
}"""


def open_folder(page, path: str, timeout_ms: int = SLOW_MS) -> None:
    """Show folder ``path`` (from the served root) in the Lab's file browser, as a student does: the home
    breadcrumb, then a double-click on each folder on the way. Each step waits until the file browser shows
    where it went (the breadcrumbs still name the folder left while it moves); a double-click a busy page
    took for two clicks is made again."""
    page.locator("#filebrowser .jp-BreadCrumbs-home").first.click(timeout=timeout_ms)
    page.wait_for_function(f"() => ({SHOWN_FOLDER})() === ''", timeout=timeout_ms)
    for part in path.strip("/").split("/"):
        deadline = time.monotonic() + timeout_ms / 1000
        while True:
            page.locator(".jp-DirListing-itemText", has_text=part).first.dblclick(timeout=timeout_ms)
            try:
                page.wait_for_function(f"(p) => ({SHOWN_FOLDER})() === p", arg=part, timeout=20_000)
                break
            except Exception:  # noqa: BLE001 - Playwright's TimeoutError: the double-click was lost
                if time.monotonic() > deadline:
                    raise


def close_tabs(page) -> None:
    """Close every document tab of the Lab, discarding changes: a notebook that ran is not saved by the tests."""
    icons = page.locator(".lm-DockPanel-tabBar .lm-TabBar-tab .lm-TabBar-tabCloseIcon")  # a lone Launcher has none
    dialog = page.locator(".jp-Dialog")
    for _ in range(50):
        open_tabs = icons.count()
        if not open_tabs:
            return
        icons.first.click(timeout=SLOW_MS)
        deadline = time.monotonic() + SLOW_MS / 1000  # a busy page asks "save your work?" late, or closes late
        while icons.count() >= open_tabs and time.monotonic() < deadline:
            if dialog.count():
                page.locator(".jp-Dialog button", has_text="Discard").first.click(timeout=SLOW_MS)
                dialog.first.wait_for(state="detached", timeout=SLOW_MS)
            time.sleep(0.1)
    raise AssertionError(f"the Lab's tabs would not close: {icons.count()} left")


def shut_down_kernels(url: str, token: str) -> None:
    """End every session of the server at ``url`` (and so its kernel), through its REST API."""
    headers = {"Authorization": f"token {token}"}
    with urllib.request.urlopen(urllib.request.Request(f"{url}/api/sessions", headers=headers), timeout=60) as reply:
        sessions = json.loads(reply.read())
    for session in sessions:
        request = urllib.request.Request(f"{url}/api/sessions/{session['id']}", method="DELETE", headers=headers)
        urllib.request.urlopen(request, timeout=60).close()


def wait_until_run_and_shown(page, timeout_ms: int = SLOW_MS) -> None:
    """Every code cell ran (a count in its prompt) and every 3-D viewer got its scene."""
    page.wait_for_function(
        "() => { const p = [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')].map(e => e.textContent);"
        " return p.length > 0 && p.every(t => /\\[[0-9]+\\]/.test(t)); }", timeout=timeout_ms)
    page.wait_for_function(
        "() => [...document.querySelectorAll('.cylplan-viewer')].every(e => Number(e.dataset.commandsApplied || 0) > 5)",
        timeout=timeout_ms)
    time.sleep(1.0)


def run_in_open_lab(page, url: str, token: str, name: str) -> None:
    """As a student going on to the next notebook: close the open ones, end their kernels, open ``name`` from
    the file browser, Run All, and wait until every cell ran and every viewer got its scene."""
    close_tabs(page)
    shut_down_kernels(url, token)
    open_from_file_browser(page, name)
    run_all_cells(page)
    wait_until_run_and_shown(page)


def viewer_canvas(viewer) -> np.ndarray:
    """Pixels of one viewer's canvas, scrolled into view and left a moment to render."""
    viewer.scroll_into_view_if_needed()
    time.sleep(0.6)
    return pixels(viewer.locator("canvas").first.screenshot())


def content_fraction(image: np.ndarray) -> float:
    """Share of pixels that are coloured or dark: the pale sky and floor are neither, a blank canvas has none."""
    spread = image.max(axis=-1) - image.min(axis=-1)
    return float(((spread > 60) | (image.max(axis=-1) < 90)).mean())


def commands_applied(viewer) -> int:
    return int(viewer.get_attribute("data-commands-applied") or 0)


def wait_for_more_commands(viewer, before: int, timeout: float = 120.0) -> None:
    deadline = time.time() + timeout
    while commands_applied(viewer) <= before and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(0.8)


ONE_PIXEL_PIXELS = """(frame) => {
  // How many pixels the vectors would cover if they were one pixel wide: the screen length of every part.
  const v = frame.cylplanViewer, camera = v.camera, w = frame.clientWidth, h = frame.clientHeight;
  let total = 0;
  v.scene.traverse((o) => {
    let inVectors = false;
    for (let p = o; p; p = p.parent) if (p.name === "vectors") inVectors = true;
    if (!inVectors || !o.isMesh || !o.visible) return;
    o.geometry.computeBoundingBox();
    const box = o.geometry.boundingBox, corners = [];
    for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y]) for (const z of [box.min.z, box.max.z]) {
      const c = camera.position.clone().set(x, y, z).applyMatrix4(o.matrixWorld).project(camera);
      corners.push([(c.x + 1) / 2 * w, (1 - c.y) / 2 * h]);
    }
    let longest = 0;
    for (const a of corners) for (const b of corners) longest = Math.max(longest, Math.hypot(a[0] - b[0], a[1] - b[1]));
    total += longest;
  });
  return total;
}"""


def scroll_parent_top(page, element) -> float:
    """scrollTop of the element's nearest scrolling ancestor (JupyterLab's notebook panel)."""
    return page.evaluate("""(e) => { let p = e.parentElement;
      while (p && !(p.scrollHeight > p.clientHeight && /(auto|scroll)/.test(getComputedStyle(p).overflowY))) p = p.parentElement;
      return p ? p.scrollTop : -1; }""", element.element_handle())


def camera_distance(page, viewer) -> float:
    return page.evaluate("(f) => f.cylplanViewer.camera.position.distanceTo(f.cylplanViewer.controls.target)",
                         viewer.element_handle())


def keep_screenshot(page, name: str) -> None:
    """Where CYLPLAN_SHOTS_DIR is set, keep what the student saw (for a person to look at)."""
    folder = os.environ.get("CYLPLAN_SHOTS_DIR")
    if folder:
        page.screenshot(path=str(pathlib.Path(folder) / f"{name}.png"), full_page=True)
