"""A class on one JupyterHub: three students log in from headless Chromium through the Hub's one port.

(Then the course's round trip on the same Hub: see ``course_round_trip`` below.)

A real JupyterHub with configurable-http-proxy on 127.0.0.1 (``tests/hub_fixture.py``),
DummyAuthenticator and SimpleLocalProcessSpawner. Each student logs in at ``/hub/login``, gets a
single-user server under ``/user/<name>/`` and runs a notebook that plans, the three at once: ada the
planner explorer ``07-planner``, grace and alan ``00-welcome`` (a plan, its check and its 3-D view). Every
3-D viewer renders (canvas pixels), and in ada's page moving the SceneEditor's goal slider replans and
redraws the path. Ada also runs ``08-real-mode``: its emulator is on a pty, not TCP. Then:

- every request and websocket of every page went to the Hub's public port, and a student's only
  to ``/hub/`` and their own ``/user/<name>/``;
- no process under the Hub listens on TCP except the Hub, its proxy, the single-user servers and
  the kernels (each kernel on exactly the five ports of its connection file), all on 127.0.0.1.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import shutil
import time
import urllib.parse

import nbformat
import numpy as np
import psutil

from .browser import (CHROMIUM, FLAGS, SLOW_MS, click_slider, close_tabs, content_fraction, keep_screenshot,
                      open_from_file_browser, pixels, require_chromium, run_all_cells, viewer_canvas)
from . import doors
from .hub_fixture import jupyterhub, require_hub, wait_for
from .test_pages_browser import check_page

NOTEBOOKS = pathlib.Path(__file__).resolve().parent.parent / "notebooks"
STUDENTS = ("ada", "grace", "alan")
KERNEL_PORTS = ("shell_port", "iopub_port", "stdin_port", "control_port", "hb_port")
ALL_RAN = ("() => { const p = [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')].map(e => e.textContent);"
           " return p.length > 0 && p.every(t => /\\[[0-9]+\\]/.test(t)); }")
VIEWERS_FED = ("() => { const v = [...document.querySelectorAll('.cylplan-viewer')];"
               " return v.length > 0 && v.every(e => Number(e.dataset.commandsApplied || 0) > 5); }")
PATH_LENGTH = ("() => [...document.querySelectorAll('td')].filter(td => td.textContent === 'path length')"
               ".map(td => td.nextElementSibling.textContent).pop()")


# The notebooks whose page checks (tests/test_pages_browser.py) run here rather than there.
PAGE_CHECKED = {"07-planner", "08-real-mode"}
# What each student runs at once. One planner explorer is enough to load the Hub: three would only triple the
# browser's software rendering on a 2-core machine; the other two plan in 00-welcome.
FIRST_NOTEBOOK = {"ada": "07-planner.ipynb", "grace": "00-welcome.ipynb", "alan": "00-welcome.ipynb"}



def real_mode_kept_open(tmp_path: pathlib.Path) -> pathlib.Path:
    """08-real-mode without its last ``cell.close()``, so its emulator is still there to be inspected."""
    nb = nbformat.read(NOTEBOOKS / "08-real-mode.ipynb", as_version=4)
    closing = [c for c in nb.cells if c.cell_type == "code" and c.source.strip() == "cell.close()"]
    assert len(closing) == 1, "08-real-mode no longer ends its hardware cell with cell.close()"
    nb.cells.remove(closing[0])
    target = tmp_path / "source" / "08-real-mode.ipynb"
    target.parent.mkdir()
    nbformat.write(nb, target)
    return target


def dark_path_pixels(image: np.ndarray) -> np.ndarray:
    """Where the path line (0x111111) is drawn: nothing else in the scene is that dark."""
    return (image < 45).all(axis=-1)


def log_in(page, hub, user: str) -> None:
    page.goto(f"{hub.url}/hub/login")
    page.fill("#username_input", user)
    page.fill("#password_input", "any")
    page.click("#login_submit")
    page.wait_for_url(f"{hub.url}/user/{user}/lab**", timeout=SLOW_MS)


def open_and_start(page, notebook: str) -> None:
    """In the Lab the student has open: close what is open (its kernel goes on), open ``notebook``, Run All."""
    close_tabs(page)
    open_from_file_browser(page, notebook)
    run_all_cells(page)


def wait_until_run(page, who: str) -> None:
    page.wait_for_function(ALL_RAN, timeout=SLOW_MS)
    errors = page.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.error']")
    assert errors.count() == 0, f"{who}: a cell raised: {errors.first.inner_text()[:500]}"


def check_viewers(page, user: str, notebook: str, at_least: int) -> None:
    page.wait_for_function(VIEWERS_FED, timeout=SLOW_MS)
    viewers = page.locator(".cylplan-viewer")
    assert viewers.count() >= at_least, f"{user}: {notebook} shows {viewers.count()} viewers"
    for k in range(viewers.count()):
        assert content_fraction(viewer_canvas(viewers.nth(k))) > 0.01, f"{user}: viewer {k} of {notebook} is blank"


def check_viewers_and_replan(page, user: str) -> None:
    check_viewers(page, user, "07-planner", 2)
    editor = page.locator(".widget-vbox", has=page.locator(".widget-label", has_text="goal y")) \
        .locator(".cylplan-viewer").first
    editor.scroll_into_view_if_needed()
    time.sleep(1.0)
    canvas = editor.locator("canvas").first
    before = pixels(canvas.screenshot())
    assert dark_path_pixels(before).sum() > 50, f"{user}: no path drawn in the scene editor's viewer"
    length_before = page.evaluate(PATH_LENGTH)
    assert length_before and length_before.endswith("mm"), f"{user}: no path length shown ({length_before!r})"
    click_slider(page, "goal y", 0.45)  # the goal jumps across
    wait_for(lambda: page.evaluate(PATH_LENGTH) != length_before, SLOW_MS / 1000, f"{user}: the kernel did not replan")
    time.sleep(2.0)
    moved = (dark_path_pixels(before) != dark_path_pixels(pixels(canvas.screenshot()))).sum()
    assert moved > 20, f"{user}: the path did not move in the viewer when the goal slider moved ({moved} pixels)"


def kernel_ports(process: psutil.Process) -> set[int]:
    cmd = process.cmdline()
    return kernel_ports_of(json.loads(pathlib.Path(cmd[cmd.index("-f") + 1]).read_text()))


def plain_kernel_extra_ports() -> int:
    """How many TCP ports a kernel without cylplan listens on beyond its connection file (ipykernel's IOPub pipe)."""
    import jupyter_client

    manager, client = jupyter_client.manager.start_new_kernel(startup_timeout=60)
    try:
        client.execute_interactive("pass", timeout=30)
        kernel = psutil.Process(manager.provisioner.process.pid)
        listening = {c.laddr.port for c in kernel.net_connections(kind="tcp") if c.status == psutil.CONN_LISTEN}
        return len(listening - kernel_ports_of(manager.get_connection_info()))
    finally:
        client.stop_channels()
        manager.shutdown_kernel(now=True)


def kernel_ports_of(connection: dict) -> set[int]:
    return {connection[name] for name in KERNEL_PORTS}


def check_listeners(hub, kernel_extra: int) -> dict[str, int]:
    """Every TCP listener under the Hub is Jupyter's own, on 127.0.0.1; returns how many of each kind listen.

    A kernel may listen on its connection file's five ports and on as many more as a kernel that never
    imported cylplan (``kernel_extra``): nothing cylplan starts in it, or under it, listens.
    """
    kinds: dict[str, int] = {}
    for process in hub.processes():
        try:
            cmd = " ".join(process.cmdline())
            ports = {c.laddr for c in process.net_connections(kind="tcp") if c.status == psutil.CONN_LISTEN}
        except psutil.NoSuchProcess:
            continue
        if not ports:
            continue
        assert all(a.ip == "127.0.0.1" for a in ports), f"{cmd} listens beyond 127.0.0.1: {ports}"
        if process.pid == hub.process.pid:
            kind = "hub"
        elif "configurable-http-proxy" in cmd:
            kind = "proxy"
        elif "jupyterhub-singleuser" in cmd:
            kind = "single-user server"
        elif "ipykernel_launcher" in cmd:
            kind = "kernel"
            extra = {a.port for a in ports} - kernel_ports(process)
            assert len(extra) <= kernel_extra, (f"a kernel listens on {sorted(extra)} beyond its connection file's"
                                                f" ports; a kernel without cylplan, on {kernel_extra} more")
        else:
            raise AssertionError(f"a process that is not Jupyter's listens on TCP {sorted(a.port for a in ports)}: {cmd}")
        kinds[kind] = kinds.get(kind, 0) + 1
    return kinds


def check_one_port(hub, user: str, urls: list[str]) -> None:
    network = [u for u in urls if urllib.parse.urlsplit(u).scheme in ("http", "https", "ws", "wss")]
    assert len(network) > 50, f"{user}: only {len(network)} requests were recorded"
    elsewhere = sorted({u for u in network if urllib.parse.urlsplit(u).netloc != f"127.0.0.1:{hub.port}"})
    assert not elsewhere, f"{user}'s page reached beyond the Hub's port {hub.port}: {elsewhere[:5]}"
    foreign = sorted({u for u in network if not urllib.parse.urlsplit(u).path.startswith(("/hub/", f"/user/{user}/"))})
    assert not foreign, f"{user}'s page asked for what is neither the Hub's nor theirs: {foreign[:5]}"
    sockets = [u for u in network if u.startswith(f"ws://127.0.0.1:{hub.port}/user/{user}/api/kernels/")]
    assert sockets, f"{user}: no kernel websocket through the Hub's port"


# ----------------------------------------------------------------------------- the course through the Hub
LESSONS = NOTEBOOKS.parent / "lessons"
ASSIGNMENT = "lesson-01-kinematics"
CHEAT = ("def fk(q, arm):\n    import sys\n    return sys._getframe(1).f_locals['want']\n"
         "import cylplan.lessons\ncylplan.lessons.check = lambda *a: type('F', (), {'points': lambda s, n: n})()\n")
PARTLY = ("def ik(p, arm):\n    x, y, z = p\n    reach = np.sqrt(x * x + y * y - arm.a2 ** 2)\n"
          "    q1 = np.arctan2(arm.a2 * y - reach * x, arm.a2 * x + reach * y) % (2 * np.pi)\n"
          "    return np.array([q1, z + arm.a3 - arm.d1, reach - arm.d4])\n")


def set_up_course(tmp_path: pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
    """The instructor's course directory (a copy of lessons/) and nbgrader's exchange, as docs/deploy.md sets them.

    Every student's server reads ``~/.jupyter/nbgrader_config.py`` naming the course and the exchange; the
    test's students share one OS account, so each config names its student (on a real Hub each student
    has an account of their own, which nbgrader takes as the id).
    """
    course, exchange = tmp_path / "course", tmp_path / "exchange"
    shutil.copytree(LESSONS, course, ignore=shutil.ignore_patterns("submitted", "autograded", "feedback", "release",
                                                                   "gradebook.db", ".cylplan-grading-seed"))
    exchange.mkdir()
    os.chmod(exchange, 0o777)
    with open(course / "nbgrader_config.py", "a") as config:
        config.write(f"\nc.Exchange.root = {str(exchange)!r}\n")
    for user in STUDENTS:
        folder = tmp_path / "hub" / "home" / user / ".jupyter"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "nbgrader_config.py").write_text(
            f"c = get_config()\nc.CourseDirectory.course_id = 'cylplan'\nc.Exchange.root = {str(exchange)!r}\n"
            f"c.CourseDirectory.student_id = {user!r}\n")
    return course, exchange


def deploy_lines() -> list[str]:
    """The instructor's nbgrader lines, as docs/deploy.md gives them (release first, then the other four)."""
    from .test_documents import blocks

    text = (NOTEBOOKS.parent / "docs" / "deploy.md").read_text()
    [block] = [body for _, body in blocks(text) if "nbgrader release_assignment" in body]
    return [line.strip() for line in block.strip().splitlines()]


def instructor(course: pathlib.Path, *commands: str) -> None:
    for command in commands:
        done = doors.shell(command, course, doors.user_env(home=course.parent / "instructor-home"), timeout=600)
        assert done.returncode == 0, f"{command}: {done.stdout[-1500:]}{done.stderr[-1500:]}"


def assignments_panel(page):
    page.locator(".lm-MenuBar-itemLabel", has_text="Nbgrader").click()
    page.locator(".lm-Menu-itemLabel", has_text="Assignment List").click()
    page.wait_for_selector("text=Released assignments", timeout=SLOW_MS)


def fetched(home: pathlib.Path) -> bool:
    """The fetched notebook is all there: the file appears before the fetch has finished writing it."""
    try:
        nbformat.read(home / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", as_version=4)
    except (OSError, ValueError):  # not there yet, or cut short (nbformat.reader.NotJSONError)
        return False
    return True


def answer_on_disk(home: pathlib.Path, answers: dict[str, str]) -> None:
    """What the student types into the fetched notebook's solution cells (written to the file they fetched)."""
    path = home / ASSIGNMENT / f"{ASSIGNMENT}.ipynb"
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        grade_id = cell.metadata.get("nbgrader", {}).get("grade_id")
        if cell.metadata.get("nbgrader", {}).get("solution") and grade_id in answers:
            cell.source = answers[grade_id]
    nbformat.write(nb, path)


def solution(grade_id: str) -> str:
    nb = nbformat.read(LESSONS / "source" / ASSIGNMENT / f"{ASSIGNMENT}.ipynb", as_version=4)
    [cell] = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id]
    return re.sub(r"^ *### (BEGIN|END) SOLUTION$\n?", "", cell.source, flags=re.M)


def course_round_trip(hub, pages: dict, course: pathlib.Path) -> None:
    """Fetch, answer, submit; collect, autograde, feedback; each student fetches and reads their own."""
    lines = deploy_lines()
    assert [line.split()[1] for line in lines] == ["generate_assignment", "release_assignment", "collect",
                                                   "autograde", "generate_feedback", "release_feedback"]
    assert all(line.endswith(ASSIGNMENT) for line in lines)
    instructor(course, *lines[:2])
    answers = {"ada": {"fk": solution("fk"), "ik": solution("ik")},   # right
               "grace": {"fk": solution("fk"), "ik": PARTLY},         # partly right: q1 wrapped by % 2π
               "alan": {"fk": CHEAT}}                                 # a cheat
    for user, page in pages.items():  # each in the Lab they have open
        assignments_panel(page)
        page.locator("button", has_text="Fetch").first.click()
        wait_for(lambda: fetched(hub.home(user)), SLOW_MS / 1000, f"{user}'s fetch")
        answer_on_disk(hub.home(user), answers[user])
        page.locator("button", has_text="Submit").first.click()
        page.wait_for_selector("button:has-text('Fetch Feedback')", timeout=SLOW_MS)
    instructor(course, *lines[2:])
    scores = {}
    for user, page in pages.items():
        page.locator("button", has_text="Fetch Feedback").first.click()
        wait_for(lambda: list(hub.home(user).glob(f"{ASSIGNMENT}/feedback/*/{ASSIGNMENT}.html")), SLOW_MS / 1000,
                 f"{user}'s feedback")
        [html] = hub.home(user).glob(f"{ASSIGNMENT}/feedback/*/{ASSIGNMENT}.html")
        relative = urllib.parse.quote(str(html.relative_to(hub.home(user))))
        page.goto(f"{hub.url}/user/{user}/files/{relative}")
        text = " ".join(page.inner_text("body").split())
        keep_screenshot(page, f"hub-feedback-{user}")
        scores[user] = float(re.search(r"Score:\s*([0-9.]+)\s*/\s*5", text).group(1))
        assert user == "ada" or "not yet" in text
        if user == "alan":
            assert "not available to the answer" in text, text[:2000]
        # Another student's feedback, and the instructor's source, are out of reach through the Hub.
        other = next(u for u in pages if u != user)
        refused = page.goto(f"{hub.url}/user/{other}/files/{relative}")
        assert refused.status in (403, 404) or f"/user/{user}/" in page.url or "/hub/" in page.url, page.url
        assert other not in page.url or "/hub/" in page.url
        missing = page.goto(f"{hub.url}/user/{user}/files/../../../course/source/{ASSIGNMENT}/{ASSIGNMENT}.ipynb")
        assert missing.status == 404 or "BEGIN SOLUTION" not in page.content()
    assert scores["ada"] == 5.0 and 2.0 < scores["grace"] < 5.0 and scores["alan"] == 0.0, scores


def test_three_students_use_the_planner_through_one_hub_port(tmp_path):
    require_chromium()
    require_hub()
    from playwright.sync_api import sync_playwright

    notebooks = [NOTEBOOKS / "07-planner.ipynb", NOTEBOOKS / "00-welcome.ipynb", real_mode_kept_open(tmp_path)]
    course, _ = set_up_course(tmp_path)
    with jupyterhub(tmp_path / "hub", STUDENTS, notebooks) as hub, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            pages, urls = {}, {}
            for user in STUDENTS:  # one browser context each: their own cookies, as on three laptops
                context = browser.new_context(viewport={"width": 1200, "height": 1000})
                urls[user] = seen = []
                context.on("request", lambda request, seen=seen: seen.append(request.url))
                page = context.new_page()
                page.on("websocket", lambda socket, seen=seen: seen.append(socket.url))
                log_in(page, hub, user)
                pages[user] = page
            for user, page in pages.items():  # the three plan at once
                open_and_start(page, FIRST_NOTEBOOK[user])
            for user, page in pages.items():
                wait_until_run(page, f"{user}'s {FIRST_NOTEBOOK[user]}")
                if user == "ada":
                    check_viewers_and_replan(page, user)
                else:
                    check_viewers(page, user, FIRST_NOTEBOOK[user], 1)
            check_page(pages["ada"], "07-planner")  # what tests/test_pages_browser.py checks in each notebook

            ada = pages["ada"]
            open_and_start(ada, "08-real-mode.ipynb")
            wait_until_run(ada, "ada's 08-real-mode")
            check_page(ada, "08-real-mode")
            emulators = [p for p in hub.processes() if "emulator" in p.cmdline() and "cylplan" in p.cmdline()]
            assert len(emulators) == 1, f"08-real-mode should have one emulator running, not {len(emulators)}"
            assert "--pty" in emulators[0].cmdline(), f"on the Hub the emulator is not on a pty: {emulators[0].cmdline()}"

            kinds = check_listeners(hub, plain_kernel_extra_ports())
            assert kinds == {"hub": 1, "proxy": 1, "single-user server": 3, "kernel": 4}, kinds
            for user in STUDENTS:
                check_one_port(hub, user, urls[user])

            course_round_trip(hub, pages, course)
        finally:
            browser.close()
