"""Helpers for the browser tests: Debian's headless Chromium driven by Playwright, and a JupyterLab on 127.0.0.1."""

from __future__ import annotations

import contextlib
import io
import os
import pathlib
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
    if missing:
        message = "browser tests need " + " and ".join(missing)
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


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def obstacle_red_fraction(image: np.ndarray) -> float:
    """Share of pixels in the obstacles' red (0xd62728, shaded), which nothing else in the scene uses."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return float(((r > 90) & (r > 2.4 * g) & (r > 2.4 * b)).mean())


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=-1) > 40).mean())


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def jupyter_lab(root: pathlib.Path, token: str = "cylplan-test"):
    """JupyterLab serving ``root`` on 127.0.0.1 with a temporary config and runtime dir."""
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
               "--LabApp.news_url=", "--ServerApp.disable_check_xsrf=True"]
    if os.geteuid() == 0:
        command.append("--allow-root")
    log = open(root / "jupyter.log", "w")
    process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 60
        while time.time() < deadline:
            try:
                urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2)
                break
            except OSError:
                if process.poll() is not None:
                    raise RuntimeError("jupyter lab exited: " + (root / "jupyter.log").read_text()[-2000:]) from None
                time.sleep(0.5)
        else:
            raise RuntimeError("jupyter lab did not start in 60 s")
        yield url, token
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
        log.close()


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
    page.wait_for_selector(".jp-Notebook", timeout=60_000)
    page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=60_000)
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
        page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
        page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
        try:
            page.wait_for_function(started, timeout=10_000)
            return
        except Exception:  # noqa: BLE001 - Playwright's TimeoutError: try the menu again
            accept_kernel_dialog(page)
    raise AssertionError("Run All Cells never started the notebook")
