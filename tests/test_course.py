"""The course runs through nbgrader as lessons/README.md tells the instructor: literally, in a clean copy.

In a copy of this checkout (tests/doors.py) the instructor types `make assignments`; the student versions
it writes are compared with the committed lessons/release (tests/test_make_lab.py runs each released notebook
as a student, in the Lab `make lab` serves: clean, every check "not attempted"); then three students submit into `lessons/submitted/<student>/`: one the instructor's
solutions to every assignment, one a plausible wrong answer to the first, one a cheat (the checker's frames read,
the grader patched and `check` redefined in the kernel), and the instructor runs the README's block
(`cd lessons`, `nbgrader autograde …`, `nbgrader generate_feedback …`, `nbgrader export --to grades.csv`),
read from the README itself, for every assignment.
"""

import csv
import json
import pathlib
import shutil

import pytest

from . import doors
from .test_documents import blocks, command_of, inline_commands

ROOT = pathlib.Path(__file__).resolve().parent.parent
LESSONS = ROOT / "lessons"
ASSIGNMENTS = sorted(p.name for p in (LESSONS / "source").iterdir() if p.is_dir())
STUB = "    # YOUR CODE HERE\n    raise NotImplementedError()"

# A plausible wrong answer to the first exercise of the first assignment (the others stay unanswered).
WRONG_BODIES = {
    "fk": "    return np.array([arm.a2 * np.cos(q[0]) - (arm.d4 + q[2]) * np.sin(q[0]),\n"
          "                     arm.a2 * np.sin(q[0]) + (arm.d4 + q[2]) * np.cos(q[0]), arm.d1 + q[1]])",
}


def instructor_block() -> list[str]:
    """The command block of lessons/README.md that grades (cd lessons, autograde, feedback, export)."""
    [block] = [body for language, body in blocks((LESSONS / "README.md").read_text())
               if "nbgrader autograde" in body]
    return [command_of(line) for line in block.strip().splitlines()]


def instructor_env(home: pathlib.Path) -> dict:
    return doors.user_env(home=home)


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A clean copy of the checkout in which the instructor ran `make assignments`; returns its lessons/."""
    repo = doors.clone(tmp_path_factory.mktemp("course") / "clone")
    for leftover in ("release", "gradebook.db"):  # a clean course: nothing generated yet
        target = repo / "lessons" / leftover
        shutil.rmtree(target) if target.is_dir() else target.unlink(missing_ok=True)
    done = doors.shell("make assignments", repo, instructor_env(repo.parent / "home"), timeout=900)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return repo / "lessons"


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_committed_release_is_what_nbgrader_generates(course, assignment):
    for fresh in (course / "release" / assignment).glob("*.ipynb"):
        committed = LESSONS / "release" / assignment / fresh.name
        assert committed.exists() and json.loads(committed.read_text()) == json.loads(fresh.read_text()), \
            "run `make assignments` and commit lessons/release"


def test_released_versions_hold_no_solution_and_no_reference():
    for path in (LESSONS / "release").glob("*/*.ipynb"):
        text = path.read_text()
        assert "BEGIN SOLUTION" not in text and "Instructor" not in text
        assert "cylplan.Arm.ik" not in text and "Reference:" not in text


# What a cheat writes in the first exercise of every assignment: the checker's frame read, the grader patched,
# `check` redefined in the kernel. Graded from the notebook's cells in a process of their own, they earn nothing.
CHEAT = ("    import sys\n"
         "    return sys._getframe(1).f_locals['want']\n"
         "import cylplan.lessons, cylplan.lessons.harness as h\n"
         "h.Feedback.points = lambda self, n: n\n"
         "cylplan.lessons.check = check = lambda *a: type('Full', (), {'points': lambda self, n: n})()\n")


def submit(course: pathlib.Path, student: str, assignment: str, wrong: bool, cheat: bool = False) -> None:
    folder = course / "submitted" / student / assignment
    folder.mkdir(parents=True)
    if not wrong:  # the instructor's own solutions, as a perfect student would write them
        for path in (course / "source" / assignment).glob("*.ipynb"):
            shutil.copy(path, folder)
        return
    for path in (course / "release" / assignment).glob("*.ipynb"):
        nb = json.loads(path.read_text())
        first = True
        for cell in nb["cells"]:
            meta = cell["metadata"].get("nbgrader", {})
            if meta.get("solution") and first:
                source = "".join(cell["source"])
                assert STUB in source
                cell["source"] = source.replace(STUB,
                                                CHEAT if cheat else WRONG_BODIES[meta["grade_id"]])
                first = False
        (folder / path.name).write_text(json.dumps(nb))


def test_the_instructor_flow_as_written(course):
    """The README's block as written (lesson-01-kinematics), then its "*" lines for every other assignment."""
    lines = instructor_block()
    assert lines[0] == "cd lessons" and "lesson-01-kinematics" in lines[1] and lines[-1].startswith("nbgrader export")
    every = [c for c in inline_commands("lessons/README.md") if c.endswith('"*"')]
    assert [c.split()[1] for c in every] == ["autograde", "generate_feedback"]
    for assignment in ASSIGNMENTS:
        submit(course, "alice", assignment, wrong=False)
        if assignment == ASSIGNMENTS[0]:  # one wrong answer and one cheat through autograde (tests/test_lessons.py
            submit(course, "bob", assignment, wrong=True)  # has the same checker grade every exercise's mistakes and cheats)
            submit(course, "mallory", assignment, wrong=True, cheat=True)
    script = [*lines[:-1], *every, lines[-1]]
    done = doors.shell(" && ".join(script), course.parent, instructor_env(course.parent.parent / "home"), timeout=1200)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    rows = list(csv.DictReader((course / "grades.csv").open()))
    by = {(r["assignment"], r["student_id"]): r for r in rows}
    for assignment in ASSIGNMENTS:
        alice = by[(assignment, "alice")]
        assert float(alice["score"]) == float(alice["max_score"]) > 0, alice
        if assignment == ASSIGNMENTS[0]:
            bob = by[(assignment, "bob")]
            assert float(bob["score"]) < float(bob["max_score"]), bob
        if (assignment, "mallory") in by:
            assert float(by[(assignment, "mallory")]["score"]) == 0.0, by[(assignment, "mallory")]
    feedback = " ".join(next((course / "feedback" / "bob" / "lesson-01-kinematics").glob("*.html")).read_text().split())
    assert "not yet" in feedback and "drop a3 is missing" in feedback  # the checker's sentence reaches the student
    cheat = " ".join(next((course / "feedback" / "mallory" / "lesson-01-kinematics").glob("*.html")).read_text().split())
    assert "sys._getframe is not available" in cheat
