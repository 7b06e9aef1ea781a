"""The course through the real Hub: fetch, answer, submit; autograde; each student reads their own feedback.

A JupyterHub as in ``tests/test_hub_browser.py`` (``tests/hub_fixture.py``), with nbgrader's exchange set
up as ``docs/deploy.md`` says. Three students in headless Chromium fetch ``lesson-01-kinematics`` from
JupyterLab's Nbgrader → Assignment List panel, answer it (one right, one partly right, one with a
cheat), and submit from the panel; the instructor's nbgrader lines are read from ``docs/deploy.md``
and run; each student fetches their feedback from the panel and reads, in the page, their own score
and sentences; another student's files and the course directory are out of reach through the Hub.
"""

from __future__ import annotations

import os
import pathlib
import re
import shutil
import urllib.parse

import nbformat

from . import doors
from .browser import CHROMIUM, FLAGS, keep_screenshot, require_chromium
from .hub_fixture import jupyterhub, require_hub, wait_for
from .test_hub_browser import NOTEBOOKS, STUDENTS, log_in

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
    page.wait_for_selector("text=Released assignments", timeout=60_000)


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
        wait_for(lambda: (hub.home(user) / ASSIGNMENT / f"{ASSIGNMENT}.ipynb").exists(), 60, f"{user}'s fetch")
        answer_on_disk(hub.home(user), answers[user])
        page.locator("button", has_text="Submit").first.click()
        page.wait_for_selector("button:has-text('Fetch Feedback')", timeout=60_000)
    instructor(course, *lines[2:])
    scores = {}
    for user, page in pages.items():
        page.locator("button", has_text="Fetch Feedback").first.click()
        wait_for(lambda: list(hub.home(user).glob(f"{ASSIGNMENT}/feedback/*/{ASSIGNMENT}.html")), 60,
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




def test_the_course_round_trip_through_the_hub(tmp_path):
    require_chromium()
    require_hub()
    from playwright.sync_api import sync_playwright

    course, _ = set_up_course(tmp_path)
    with jupyterhub(tmp_path / "hub", STUDENTS, []) as hub, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            pages = {}
            for user in STUDENTS:  # one browser context each: their own cookies
                page = browser.new_context(viewport={"width": 1200, "height": 1000}).new_page()
                log_in(page, hub, user)
                pages[user] = page
            course_round_trip(hub, pages, course)
        finally:
            browser.close()
