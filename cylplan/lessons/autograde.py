"""nbgrader's autograde, with every check cell graded from the notebook's source in a process of its own.

nbgrader runs a submission top to bottom in one kernel and reads each check
cell's output, so an earlier cell could redefine ``check``, patch the library
or read the expected values from the checker's frames. ``GradeChecks`` takes
the place of nbgrader's ``Execute`` step (``lessons/nbgrader_config.py``): for
each check cell it runs the code cells above it, in order, in a locked-down
process (``cylplan.lessons.sandbox``), takes the function the check names, and
grades it here, in nbgrader's process, which never runs student code. It then
writes the check cell's outputs as the kernel would have: the sentence, and the
points as the cell's value (nbgrader's partial credit). A cell that hangs costs
only the exercises that need it; a crash costs only its own exercise.
"""

from __future__ import annotations

import os
import re
import secrets

from nbformat.v4 import new_output
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Unicode

from . import sandbox
from .exercises import REGISTRY
from .harness import Feedback, run

CHECK_CALL = re.compile(r"""check\(\s*["'](\w+)["']\s*,\s*(\w+)\s*\)""")
POINTS_CALL = re.compile(r"""\.points\(\s*([0-9.]+)\s*\)""")


def check_cell(cell) -> tuple[str, str, float] | None:
    """(exercise, function name, points) of an autograded check cell, or None for any other cell."""
    meta = cell.get("metadata", {}).get("nbgrader", {})
    if cell.get("cell_type") != "code" or not meta.get("grade") or meta.get("solution"):
        return None
    call = CHECK_CALL.search(cell.get("source", ""))
    if call is None or call.group(1) not in REGISTRY:
        return None
    points = POINTS_CALL.search(cell["source"])
    return call.group(1), call.group(2), float(points.group(1)) if points else float(meta.get("points", 0))


SEED_FILE = ".cylplan-grading-seed"


def course_seed(course_dir: str) -> int:
    """The course's grading seed: made at random the first time, then kept in the course directory.

    Students never see it (the sandbox hides the course directory, and a Hub
    keeps it in the instructor's account), so no table of expected values made
    from the public case generators fits the cases that grade; kept, it makes a
    second autograde give the same grades.
    """
    path = os.path.join(course_dir, SEED_FILE)
    if not os.path.exists(path):
        with open(path + ".partial", "w") as f:
            f.write(f"{secrets.randbelow(2 ** 31)}\n")
        os.replace(path + ".partial", path)
    with open(path) as f:
        return int(f.read().strip())


def grade_notebook(nb, seed: int = 0) -> list[tuple[int, Feedback, float]]:
    """Grade every check cell of a notebook: (cell index, feedback, points out of its maximum)."""
    graded = []
    for index, cell in enumerate(nb.cells):
        found = check_cell(cell)
        if found is None:
            continue
        name, function, points = found
        above = [(n, c.source) for n, c in enumerate(nb.cells[:index])
                 if c.cell_type == "code" and check_cell(c) is None]
        feedback = run(REGISTRY[name], sandbox.from_cells(above, function), seed)
        graded.append((index, feedback, feedback.points(points)))
    return graded


class GradeChecks(NbGraderPreprocessor):
    """nbgrader preprocessor: grade the check cells in sandboxes instead of running the notebook in a kernel."""

    course_dir = Unicode("", help="where the course's grading seed is kept (default: the course root)").tag(config=True)

    def preprocess(self, nb, resources):
        root = self.course_dir or os.getcwd()  # nbgrader runs in the course directory
        for index, feedback, points in grade_notebook(nb, course_seed(root)):
            nb.cells[index].outputs = [
                new_output("stream", name="stdout", text=str(feedback) + "\n"),
                new_output("execute_result", data={"text/plain": repr(points)}, execution_count=None),
            ]
        return nb, resources
