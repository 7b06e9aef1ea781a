"""The course runs through nbgrader: released versions up to date and clean, autograding and grade export.

One temporary course directory for the whole module: the student versions are generated from
lessons/source and compared with the committed lessons/release; each released notebook runs clean
and says "not attempted"; then two students submit every assignment, one with the instructor's
solutions, one with plausible wrong answers, and nbgrader autogrades, writes feedback and exports
the grades.
"""

import csv
import json
import os
import pathlib
import shutil
import subprocess
import sys

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parent.parent
LESSONS = ROOT / "lessons"
ASSIGNMENTS = sorted(p.name for p in (LESSONS / "source").iterdir() if p.is_dir())
STUB = "    # YOUR CODE HERE\n    raise NotImplementedError()"

# A plausible wrong answer for the first exercise of each assignment (the others stay unanswered).
WRONG_BODIES = {
    "fk": "    return np.array([arm.a2 * np.cos(q[0]) - (arm.d4 + q[2]) * np.sin(q[0]),\n"
          "                     arm.a2 * np.sin(q[0]) + (arm.d4 + q[2]) * np.cos(q[0]), arm.d1 + q[1]])",
    "in_workspace": "    r = np.hypot(p[0], p[1])\n"
                    "    return bool(np.hypot(arm.a2, arm.d4) <= r <= np.hypot(arm.a2, arm.d4 + 584.2))",
    "attract": "    d = np.asarray(p_h, dtype=float) - np.asarray(p_g, dtype=float)\n    return d / np.linalg.norm(d)",
    "cone_keeps": "    return True if np.hypot(cylinder[0] - p_h[0], cylinder[1] - p_h[1]) < 50 else False",
    "virtual_goal": "    return 0.5 * (np.asarray(p_h) + np.asarray(p_g))",
    "q1_by_eq28": "    return np.zeros(len(points))",
    "tune_planner": "    return {'rho': 40.0}",
    "resample": "    return np.asarray(joints, dtype=float)",
}


def nbgrader(course: pathlib.Path, *args: str) -> None:
    env = dict(os.environ, PATH=f"{pathlib.Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    done = subprocess.run([str(pathlib.Path(sys.executable).with_name("nbgrader")), *args, "--log-level=WARN"],
                          cwd=course, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    course = tmp_path_factory.mktemp("course")
    shutil.copytree(LESSONS / "source", course / "source")
    shutil.copy(LESSONS / "nbgrader_config.py", course)
    for assignment in ASSIGNMENTS:
        nbgrader(course, "generate_assignment", assignment, "--force")
    return course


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


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_each_released_notebook_runs_clean_and_says_not_attempted(assignment):
    for path in (LESSONS / "release" / assignment).glob("*.ipynb"):
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
        checks = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")]
        assert checks
        for cell in checks:
            text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")
            assert "not attempted" in text, text
            assert not any(o.output_type == "error" or o.get("name") == "stderr" for o in cell.outputs)


def submit(course: pathlib.Path, student: str, assignment: str, wrong: bool) -> None:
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
                cell["source"] = source.replace(STUB, WRONG_BODIES[meta["grade_id"]])
                first = False
        (folder / path.name).write_text(json.dumps(nb))


def test_autograde_gives_solutions_full_marks_and_wrong_answers_less(course):
    for assignment in ASSIGNMENTS:
        submit(course, "alice", assignment, wrong=False)
        submit(course, "bob", assignment, wrong=True)
        nbgrader(course, "autograde", assignment, "--force")
        nbgrader(course, "generate_feedback", assignment, "--force")
    nbgrader(course, "export", "--to", str(course / "grades.csv"))
    rows = list(csv.DictReader((course / "grades.csv").open()))
    by = {(r["assignment"], r["student_id"]): r for r in rows}
    for assignment in ASSIGNMENTS:
        alice, bob = by[(assignment, "alice")], by[(assignment, "bob")]
        assert float(alice["score"]) == float(alice["max_score"]) > 0, alice
        assert float(bob["score"]) < float(bob["max_score"]), bob
    feedback = next((course / "feedback" / "bob" / "lesson-01-kinematics").glob("*.html")).read_text()
    assert "not yet" in feedback and "drop a3 is missing" in feedback  # the checker's sentence reaches the student


def test_make_lab_serves_the_notebooks_and_released_lessons_only():
    import urllib.request

    from .browser import jupyter_lab

    subprocess.run(["make", "-s", "classroom"], cwd=ROOT, check=True, timeout=60)
    classroom = ROOT / "classroom"
    with jupyter_lab(classroom) as (url, token):
        def listing(path):
            with urllib.request.urlopen(f"{url}/api/contents/{path}?token={token}", timeout=10) as reply:
                return {item["name"] for item in json.loads(reply.read())["content"]}
        top = listing("")
        assert {"notebooks", "lessons"} <= top and not top & {"cylplan", "tools", "tests", "source"}
        assert listing("lessons") == set(ASSIGNMENTS)
        assert "00-welcome.ipynb" in listing("notebooks")
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(f"{url}/api/contents/lessons/../../lessons/source?token={token}", timeout=10)
