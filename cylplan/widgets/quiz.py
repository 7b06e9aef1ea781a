"""The self-check quiz that closes each notebook 01–09: ungraded, immediate feedback, answers from the library.

A numeric answer is computed when the quiz is built, by the same library
functions the notebook used, so an improved planner never leaves a quiz
behind. ``quiz("03")`` builds notebook 03's quiz; ``Quiz.answer(k, value)``
answers question k from Python (the tests do), as a click in the page does.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import ipywidgets as widgets
import numpy as np


@dataclass(frozen=True)
class Question:
    text: str
    answer: object               #: the right option (text) or number
    options: tuple = ()          #: multiple choice when given, else a number
    tolerance: float = 0.0       #: for a number
    unit: str = ""
    why: str = ""                #: said after any answer, right or wrong


class Quiz(widgets.VBox):
    """A few questions, each answered in place with a sentence of feedback."""

    def __init__(self, title: str, questions: list[Question]):
        self.questions = list(questions)
        self.inputs, self.feedback = [], []
        rows = [widgets.HTML(f"<h3>{html.escape(title)}</h3>")]
        for k, q in enumerate(self.questions):
            if q.options:
                field = widgets.RadioButtons(options=list(q.options), value=None, layout=widgets.Layout(width="auto"))
            else:
                field = widgets.Text(value="", placeholder="a number", description=q.unit or "answer",
                                     continuous_update=False, layout=widgets.Layout(width="18em"))
            note = widgets.HTML()
            field.observe(lambda change, k=k: self._judge(k), "value")
            self.inputs.append(field)
            self.feedback.append(note)
            rows += [widgets.HTML(f"<b>{k + 1}.</b> {html.escape(q.text)}"), field, note]
        super().__init__(rows)

    def is_right(self, k: int) -> bool | None:
        q, value = self.questions[k], self.inputs[k].value
        if value is None or value == "":
            return None
        if q.options:
            return value == q.answer
        number = _number(value)
        return number is not None and abs(number - float(q.answer)) <= q.tolerance

    def answer(self, k: int, value) -> str:
        """Answer question k; returns the feedback shown."""
        self.inputs[k].value = value if self.questions[k].options else str(value)
        return self.feedback[k].value

    def _judge(self, k: int) -> None:
        right = self.is_right(k)
        q = self.questions[k]
        if right is None:
            self.feedback[k].value = ""
            return
        if not q.options and _number(self.inputs[k].value) is None:
            self.feedback[k].value = "<span style='color:#b00020'>type a number (a dot for decimals).</span>"
            return
        shown = q.answer if q.options else f"{float(q.answer):g}{(' ' + q.unit) if q.unit else ''}"
        verdict = "<span style='color:#1a7f1a'>right.</span>" if right else \
            f"<span style='color:#b00020'>not quite: the answer is {html.escape(str(shown))}.</span>"
        self.feedback[k].value = f"{verdict} {html.escape(q.why)}"


def _number(text) -> float | None:
    try:
        number = float(str(text).replace(",", ".").strip())
    except ValueError:
        return None
    return number if math.isfinite(number) else None


def _fk_x():
    from ..arm import Arm

    return float(Arm().fk([math.pi / 2, 100.0, 200.0])[0])


def _samples_in_core():
    from ..scene import Scene
    from ..viz.goal_view import goal_case

    scene = Scene.example("paper-virtual-goal")
    return int(goal_case(scene, scene.goal).samples_in_core.sum())


def _drift_deg():
    from ..joints import paper_solve_error
    from ..planner import plan
    from ..scene import Scene

    scene = Scene.example("paper-virtual-goal")
    return round(paper_solve_error(scene.arm, plan(scene, seed=0).points).max_q1_error_deg, 1)


def _steps():
    from ..planner import plan
    from ..scene import Scene

    return plan(Scene.example("paper-six-obstacles"), seed=0).steps


def _paper_status():
    from ..planner import PlannerParams, plan
    from ..scene import Scene

    return plan(Scene.example("paper-six-obstacles"), params=PlannerParams(mode="paper")).status.value


def questions(notebook: str) -> list[Question]:
    """The questions of notebook ``notebook`` ("01" … "09"), numbers computed now."""
    from ..arm import Arm
    from ..vectors import repel_weight

    arm = Arm()
    b = arm.workspace_bounds()
    term = math.sqrt(arm.a3 * (2 * 400.0 + arm.a3))
    table = {
        "01": [Question("With the default arm and q = [90°, 100 mm, 200 mm, 0], what is x of P_h?", round(_fk_x(), 1),
                        tolerance=0.5, unit="mm", why="x = a2·C1 − (d4 + q3)·S1 = 0 − 320 mm."),
               Question("Which joint moves the end effector straight up?", "q2",
                        ("q1", "q2", "q3", "q4"), why="q2 slides the carriage along the column (eq. 29: z = d1 + q2 − a3).")],
        "02": [Question("What is the inner radius of W for the default arm?", round(b.r_inner, 1), tolerance=0.2, unit="mm",
                        why="√(a2² + d4²): q3 = 0 still leaves the arm d4 long, offset by a2."),
               Question("For the default arm, a straight line between two points of W leaves W through…",
                        "the core around the column",
                        ("the core around the column", "the outer radius", "the height band", "the tangent sector edges"),
                        why="The outer radius and the height band are convex, and a 190° sector's gap is only reached "
                            "through the core.")],
        "03": [Question("The printed repel vector X_h − X_o points…", "straight back along the attract vector",
                        ("straight back along the attract vector", "along the obstacle's surface normal",
                         "across the line of motion"),
                        why="P_o lies on the line P_h→P_g, so the printed field cannot steer (errata item 7)."),
               Question("The corrected repel weight at D_a = 30 mm with ρ = 60 mm and k_rep = 1 is…",
                        float(repel_weight(np.array([30.0]), 60.0, 1.0)[0]), tolerance=1e-6,
                        why="k_rep·(ρ/D_a − 1) = 60/30 − 1.")],
        "04": [Question("At z_h = 400 mm, how large is the term the printed eq. (20) adds in quadrature, "
                        "√(a3·(2z_h + a3))?", round(term, 1), tolerance=0.5, unit="mm",
                        why="So D_real is far too large and the printed arm test almost never fires (item 19)."),
               Question("Why can lowering q2 never clear a cylinder that stands on the floor?",
                        "the obstacle fills every height below its top",
                        ("the obstacle fills every height below its top", "q2 cannot move down",
                         "the gripper would leave W"),
                        why="Blocked heights are closed downward: only a lift clears it.")],
        "05": [Question("Eq. (27) as printed moves m…", "along the ray from the base through the midpoint",
                        ("along the ray from the base through the midpoint", "along the segment P_h→P_g",
                         "to a random point of W"),
                        why="(X_h + X_g)·n_d only rescales the midpoint: the same radial search line again (item 25)."),
               Question("How many of the paper's 11 samples fall inside the core on paper-virtual-goal's line?",
                        _samples_in_core(), tolerance=0.0,
                        why="Few samples catch a crossing; a short chord falls between them (item 22).")],
        "06": [Question("Largest q1 error of eq. (28)–(30), with signed increments, along paper-virtual-goal's "
                        "planned path, in degrees (to 0.1)?", _drift_deg(), tolerance=0.15, unit="deg",
                        why="Δq1 = Δφ − Δatan2(L, a2): it drifts whenever the reach changes (item 26)."),
               Question("Eq. (28)'s increments are exact when…", "a2 = 0 or the reach is constant",
                        ("a2 = 0 or the reach is constant", "always", "q1 stays below 90°"),
                        why="Then the polar angle and q1 differ by a constant.")],
        "07": [Question("How many steps does the corrected planner take on paper-six-obstacles (seed 0)?", _steps(),
                        tolerance=0.0, why="StepExplorer's slider runs from 1 to this number."),
               Question("A plain field (escape=False) ends LOCAL_MINIMUM when…",
                        "the end effector stops getting closer to its target",
                        ("the end effector stops getting closer to its target", "it hits an obstacle",
                         "it leaves the workspace"),
                        why="The paper's \"no local minima\" is not true; cylplan escapes through waypoints.")],
        "08": [Question("At 50 Hz with a q2 speed limit of 100 mm/s, how far may q2 move from one set to the next?",
                        2.0, tolerance=1e-6, unit="mm", why="max_speed / rate_hz = 100 / 50."),
               Question("After an E-stop, what must happen before the arm streams again?",
                        "Clear e-stop, tick the box again, then Resume (or Stream to start over)",
                        ("Clear e-stop, tick the box again, then Resume (or Stream to start over)",
                         "press Stream at once", "nothing: it resumes by itself"),
                        why="The cell never clears an e-stop or the confirmation by itself.")],
        "09": [Question("Which printed error leaves the field unable to steer at all?",
                        "item 7: the repel vector is antiparallel to the attract vector",
                        ("item 7: the repel vector is antiparallel to the attract vector",
                         "item 10: eq. (11) drops + P_h", "item 28: eq. (31) lacks the floor"),
                        why="Its resultant keeps the attract vector's direction."),
               Question("How does the printed pipeline end on paper-six-obstacles?", _paper_status(),
                        ("reached", "collided", "local_minimum", "arm_blocked"),
                        why="Its path runs through an obstacle; the corrected planner's is verified clean.")],
    }
    return table[notebook]


def quiz(notebook: str) -> Quiz:
    """Notebook ``notebook``'s self-check quiz (ungraded)."""
    return Quiz(f"Self-check ({notebook}): answer in place, nothing is recorded", questions(notebook))
