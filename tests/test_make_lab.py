"""`make lab`, the README's first command, run for real in a copy of this checkout, and a student's day in it.

The test types `make lab PORT=<free port>` in a copy of the checkout (tests/doors.py), as a student with a
new home folder and no test switch; waits for the URL it prints; opens that URL in headless Chromium;
sees `00-welcome` rendered; runs it; checks the server shows only the classroom; then runs `04-collisions`,
saves it, shuts its kernel down and opens it again (the next day, with a new kernel): no "Error displaying
widget", and the 3-D view says in words to run its cell again. It opens every released lesson from the file
browser and runs it (the checks' sentences and points, axe-core on the outputs). Finally it stops `make lab`
as Ctrl-C in its terminal would and checks that nothing it started is left.
"""

from __future__ import annotations

import json
import re
import subprocess
import threading
import time
import urllib.error
import urllib.request

import pytest

from . import doors
from .browser import (SLOW_MS, accept_kernel_dialog, axe_violations, browser, close_tabs, free_port, keep_screenshot,
                      open_folder, open_from_file_browser, require_chromium, run_all_cells, shut_down_kernels)
from .sockets import sends_at_once, server_connections
from .test_pages_browser import TEXT_ONLY_FIGURE, check_page

pytestmark = pytest.mark.integration

# The notebooks whose page checks (tests/test_pages_browser.py) run here, in the Lab `make lab` serves.
PAGE_CHECKED = {"00-welcome", "04-collisions"}

ALL_RAN = ("() => { const p = [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')].map(e => e.textContent);"
           " return p.length > 0 && p.every(t => /\\[[0-9]+\\]/.test(t)); }")


class MakeLab:
    """`make lab PORT=…` running in a copy of the checkout; ``url`` is the address it printed."""

    def __init__(self, tmp_path):
        self.repo = doors.clone(tmp_path / "clone")
        self.port = free_port()
        env = doors.user_env(home=tmp_path / "home", BROWSER="true")  # no desktop browser to open here
        self.process = subprocess.Popen(["make", "lab", f"PORT={self.port}"], cwd=self.repo, env=env,
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                        start_new_session=True)
        self.output: list[str] = []
        self.found = threading.Event()
        self.url = None
        threading.Thread(target=self._read, daemon=True).start()
        if not self.found.wait(180) or self.url is None:
            self.stop()
            raise AssertionError("make lab printed no URL:\n" + "".join(self.output[-40:]))

    def _read(self) -> None:
        pattern = re.compile(rf"(http://127\.0\.0\.1:{self.port}/\S+\?token=\w+)")
        for line in self.process.stdout:
            self.output.append(line)
            match = pattern.search(line)
            if match and self.url is None:
                self.url = match.group(1)
                self.found.set()
        self.found.set()

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def token(self) -> str:
        return self.url.rsplit("token=", 1)[1]

    def api(self, path: str, method: str = "GET"):
        request = urllib.request.Request(f"{self.base}/api/{path}", method=method,
                                         headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=30) as reply:
            body = reply.read()
            return json.loads(body) if body else None

    def stop(self) -> list:
        return doors.end_group(self.process)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    require_chromium()
    served = MakeLab(tmp_path_factory.mktemp("make-lab"))
    try:
        with browser(1280, 900) as page:
            yield served, page
    finally:
        left = served.stop()
        assert not left, f"make lab left processes behind: {[p.pid for p in left]}"


def go_on_in_the_lab(page, served) -> None:
    """Close the Lab's open notebooks and end their kernels, in the page already open (a new Lab page if the
    previous test left none): loading JupyterLab again costs Chromium about 7 s of CPU."""
    if not page.url.startswith(f"{served.base}/lab"):
        page.goto(f"{served.base}/lab/tree/notebooks?token={served.token}")
    close_tabs(page)
    shut_down_kernels(served.base, served.token)


def wait_until_run(page, timeout_ms: int = SLOW_MS) -> None:
    page.wait_for_function(ALL_RAN, timeout=timeout_ms)
    page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=timeout_ms)


def errors_in_page(page) -> list[str]:
    return page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output')]"
                         ".map(e => e.innerText).filter(t => /Traceback|Error displaying widget/.test(t))")


def test_make_lab_opens_the_welcome_notebook_at_the_url_it_prints_and_it_runs(lab):
    served, page = lab
    assert served.url == f"{served.base}/lab/tree/notebooks/00-welcome.ipynb?token={served.token}"
    page.goto(served.url)
    page.wait_for_selector(".jp-Notebook", timeout=SLOW_MS)
    page.get_by_role("heading", name="Welcome to cylplan").first.wait_for(timeout=SLOW_MS)
    page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=SLOW_MS)
    accept_kernel_dialog(page)
    run_all_cells(page)
    wait_until_run(page)
    page.wait_for_function("() => [...document.querySelectorAll('.cylplan-viewer')]"
                           ".some(e => Number(e.dataset.commandsApplied || 0) > 5)", timeout=SLOW_MS)
    time.sleep(1.0)
    keep_screenshot(page, "make-lab-welcome")
    assert errors_in_page(page) == []
    # The page's kernel websocket sends at once (cylplan_lab_server, which make enables): no Nagle delay.
    pid, connections = server_connections(served.port)
    assert any(sends_at_once(pid, fd) for fd in connections.values()), \
        "no connection of make lab's server sends at once: cylplan_lab_server is not loaded"
    check_page(page, "00-welcome")


def test_make_lab_serves_the_notebooks_and_released_lessons_only(lab):
    served, _ = lab

    def listing(path):
        return {item["name"] for item in served.api(f"contents/{path}")["content"]}

    assert listing("") == {"notebooks", "lessons"}
    assert listing("lessons") == {p.name for p in (doors.ROOT / "lessons" / "release").iterdir() if p.is_dir()}
    assert "00-welcome.ipynb" in listing("notebooks")
    for outside in ("lessons/../../lessons/source", "..", "../tools"):
        with pytest.raises(urllib.error.HTTPError):
            served.api(f"contents/{outside}")
    # Copies, not links: a kernel started in classroom/notebooks finds no ../lessons/source.
    classroom = served.repo / "classroom"
    assert not [p for p in classroom.rglob("*") if p.is_symlink()]
    assert (classroom / "notebooks" / "00-welcome.ipynb").is_file()
    assert not (classroom / "lessons" / "source").exists()


def test_a_notebook_saved_and_reopened_with_a_new_kernel_shows_no_widget_error(lab):
    served, page = lab
    go_on_in_the_lab(page, served)  # the student closes the welcome notebook and opens 04-collisions
    open_from_file_browser(page, "04-collisions.ipynb")
    run_all_cells(page)
    wait_until_run(page)
    page.wait_for_function("() => document.querySelectorAll('.cylplan-viewer').length > 0", timeout=SLOW_MS)
    page.wait_for_function("() => [...document.querySelectorAll('.cylplan-viewer')]"
                           ".every(e => Number(e.dataset.commandsApplied || 0) > 5)", timeout=SLOW_MS)
    time.sleep(1.0)
    check_page(page, "04-collisions")
    page.locator(".jp-Notebook").first.click(position={"x": 5, "y": 5})
    page.keyboard.press("Control+s")
    saved = served.repo / "classroom" / "notebooks" / "04-collisions.ipynb"
    deadline = time.monotonic() + 60
    while "application/vnd.jupyter.widget-state+json" not in saved.read_text() and time.monotonic() < deadline:
        time.sleep(0.5)
    state = json.loads(saved.read_text())["metadata"].get("widgets", {})
    assert "application/vnd.jupyter.widget-state+json" in state, "the Lab `make lab` serves saves no widget state"

    # The student closes the tab first, then the kernel ends (an open Lab that saw its kernel die could
    # autosave the notebook without the widgets' state, which is not what this test is about).
    page.goto("about:blank")
    for session in served.api("sessions"):
        served.api(f"sessions/{session['id']}", method="DELETE")
    models = json.loads(saved.read_text())["metadata"]["widgets"]["application/vnd.jupyter.widget-state+json"]
    assert any("cylplan-viewer" in json.dumps(m.get("state", {})) for m in models["state"].values()), \
        "the saved notebook holds no state for the 3-D view"
    page.goto(f"{served.base}/lab/tree/notebooks/04-collisions.ipynb?reset&token={served.token}")  # the next day
    page.wait_for_selector(".jp-Notebook-ExecutionIndicator[data-status='idle']", timeout=SLOW_MS)
    stale = page.locator(".cylplan-stale").first
    deadline = time.monotonic() + 180  # a busy machine renders the saved views late, and may ask for a kernel late
    while time.monotonic() < deadline and not (stale.count() and stale.is_visible()):
        accept_kernel_dialog(page)
        viewer = page.locator(".cylplan-viewer").first
        if viewer.count():
            viewer.scroll_into_view_if_needed()
        time.sleep(1.0)
    if not (stale.count() and stale.is_visible()):
        keep_screenshot(page, "make-lab-reopened-failed")
        outputs = page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output')]"
                                ".map(e => e.innerText.slice(0, 200))")
        raise AssertionError(f"the reopened view never said to run its cell; viewers: "
                             f"{page.locator('.cylplan-viewer').count()}, outputs: {outputs[:8]}")
    assert "run this cell" in stale.inner_text()
    stale.scroll_into_view_if_needed()
    keep_screenshot(page, "make-lab-reopened")
    assert page.locator(".widget-slider").count() > 0  # the explorer's controls are there, from the saved state
    assert errors_in_page(page) == []


def test_every_committed_notebook_opens_without_a_widget_error(lab):
    """Each committed notebook, opened in the served Lab without running it. (The released lessons store no
    outputs at all, and every stored output is plain text: tests/test_notebooks.py checks both.)"""
    served, page = lab
    committed = [f"notebooks/{p.name}" for p in sorted((served.repo / "notebooks").glob("*.ipynb"))]
    assert len(committed) == 11
    go_on_in_the_lab(page, served)  # the file browser of the Lab they have open, as a student
    for path in committed:
        name = path.rsplit("/", 1)[1]
        page.locator(".jp-DirListing-itemText", has_text=name).first.dblclick()
        page.locator(".jp-NotebookPanel:visible .jp-Cell").first.wait_for(timeout=SLOW_MS)
        page.wait_for_function("(n) => document.querySelector('.jp-mod-current .lm-TabBar-tabLabel')"
                               "?.textContent === n", arg=name, timeout=SLOW_MS)
        time.sleep(1.0)
        body = page.inner_text("body")
        assert "Error displaying widget" not in body and "model not found" not in body, path
        page.keyboard.press("Alt+w")  # close the tab, without saving (the Lab may have touched its metadata)
        discard = page.locator(".jp-Dialog button", has_text="Discard")
        try:
            discard.first.click(timeout=3_000)
        except Exception:  # noqa: BLE001 - no dialog: the tab closed
            pass
        for session in served.api("sessions"):
            served.api(f"sessions/{session['id']}", method="DELETE")


def test_every_released_lesson_run_all_as_a_student_meets_wcag_21_aa(lab):
    """Each released lesson, as a student meets it before writing anything: opened from the file browser of
    the Lab `make lab` serves, Run All. Every check says "not attempted" once (no traceback, nothing on
    stderr, no figure shown only as text), its points read
    "0 of N points" (nbgrader reads the same output's plain text, 0.0), and axe-core finds no WCAG 2.1 A/AA
    violation in the output areas."""
    served, page = lab
    lessons = sorted(p.name for p in (served.repo / "classroom" / "lessons").iterdir() if p.is_dir())
    assert len(lessons) == 8, lessons
    if not page.url.startswith(f"{served.base}/lab"):
        page.goto(f"{served.base}/lab/tree/lessons?token={served.token}")
    for lesson in lessons:
        close_tabs(page)
        shut_down_kernels(served.base, served.token)
        open_folder(page, f"lessons/{lesson}")
        open_from_file_browser(page, f"{lesson}.ipynb")
        run_all_cells(page)
        wait_until_run(page)
        outputs = page.evaluate("() => [...document.querySelectorAll('.jp-OutputArea-output')].map(e => e.innerText)")
        assert not [t for t in outputs if "Traceback" in t or "Error" in t.split(":")[0]], (lesson, outputs)
        stderr = page.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']")
        assert not stderr.count(), (lesson, stderr.all_inner_texts())
        assert not [t for t in outputs if TEXT_ONLY_FIGURE.match(t.strip())], f"{lesson} has a figure shown as text"
        checks = json.loads((served.repo / "classroom" / "lessons" / lesson / f"{lesson}.ipynb").read_text())
        expected = sum("check(" in "".join(c["source"]) for c in checks["cells"] if c["cell_type"] == "code")
        said = [t for t in outputs if re.match(r"\[[\w-]+\] not attempted: ", t)]
        assert len(said) == expected and not [t for t in said if t.count("not attempted") > 1], (lesson, said)
        worded = [t for t in outputs if re.fullmatch(r"0 of [0-9.]+ points", t.strip())]  # not a bare 0.0
        assert len(worded) == expected, (lesson, outputs)
        keep_screenshot(page, f"make-lab-{lesson}")
        violations = axe_violations(page)
        assert not violations, f"axe-core finds WCAG 2.1 A/AA violations in {lesson}'s outputs: {violations}"
