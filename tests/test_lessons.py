"""Every checker accepts the instructor's solution and rejects plausible wrong answers, naming the mistake.

The right answers are the solutions in the nbgrader sources (lessons/source), run here as the
autograder would; the wrong ones are what students write.
"""

import json
import math
import pathlib
import sys

import numpy as np
import pytest

import cylplan
from cylplan.lessons import check, describe, exercises

ROOT = pathlib.Path(__file__).resolve().parent.parent


def solutions() -> dict:
    """Each exercise's solution function, from the instructor's source notebooks."""
    found = {}
    for path in sorted((ROOT / "lessons" / "source").glob("*/*.ipynb")):
        namespace = {}
        for cell in json.loads(path.read_text())["cells"]:
            meta = cell["metadata"].get("nbgrader", {})
            if cell["cell_type"] == "code" and (meta.get("solution") or meta.get("locked")) and not meta.get("grade"):
                exec("".join(cell["source"]), namespace)
                if meta.get("solution"):
                    found[meta["grade_id"]] = namespace[meta["grade_id"]]
    return found


SOLUTIONS = solutions()


def test_there_is_an_exercise_for_every_step_of_the_method():
    assert len(exercises()) >= 16
    assert set(SOLUTIONS) == set(exercises())
    for name in exercises():
        assert "(" in describe(name)


@pytest.mark.parametrize("name", exercises())
def test_the_instructors_solution_passes(name):
    feedback = check(name, SOLUTIONS[name])
    assert feedback.passed and feedback.score == 1.0, feedback.message


def fk_ok(q, arm):
    return SOLUTIONS["fk"](q, arm)


# name -> [(wrong answer, words its feedback must contain)]
WRONG = {
    "fk": [
        (lambda q, arm: fk_ok(q, arm) + [0, 0, arm.a3], "drop a3"),
        (lambda q, arm: fk_ok([math.radians(q[0]), *q[1:]], arm), "degrees"),
        (lambda q, arm: fk_ok(q, arm)[[1, 0, 2]], "swapped"),
        (lambda q, arm: fk_ok(q, cylplan.Arm()), "default arm"),
    ],
    "ik": [
        (lambda p, arm: np.array([np.arctan2(p[1], p[0]), *SOLUTIONS["ik"](p, arm)[1:]]), "offset a2"),
        (lambda p, arm: SOLUTIONS["ik"](p, arm) - [2 * np.pi, 0, 0], "wrapped"),
        (lambda p, arm: SOLUTIONS["ik"](p, arm)[[0, 2, 1]], "swapped"),
    ],
    "in_workspace": [
        (lambda p, arm: 123.7 <= math.hypot(p[0], p[1]) <= 704.8 and 190 <= p[2] <= 621.8, ""),
        (lambda p, arm: np.hypot(arm.a2, arm.d4) <= math.hypot(p[0], p[1]) <= np.hypot(arm.a2, arm.d4 + 584.2)
         and arm.d1 - arm.a3 <= p[2] <= arm.d1 - arm.a3 + 431.8, "sector is missing"),
    ],
    "line_in_workspace": [
        (lambda a, b, arm: bool(arm.in_workspace(a) and arm.in_workspace(b)), "two ends"),
        (lambda a, b, arm: all(SOLUTIONS["in_workspace"](np.asarray(a) + t * (np.asarray(b) - a), arm)
                               for t in np.linspace(0, 1, 11)), "t = 0, 0.1"),
        (lambda a, b, arm: bool(arm.in_workspace(np.asarray(a) + np.linspace(0, 1, 1001)[:, None]
                                                 * (np.asarray(b) - a)).all()), "graze"),
    ],
    "attract": [
        (lambda h, g: (np.asarray(h) - g) / np.linalg.norm(np.asarray(h) - g), "flipped"),
        (lambda h, g: np.asarray(g) - h, "normalised"),
    ],
    "repel_printed": [
        (lambda h, o, rho: np.asarray(o) - h if np.linalg.norm(np.asarray(o) - h) <= rho else np.zeros(3), "flipped"),
        (lambda h, o, rho: np.asarray(h) - o, "gate"),
        (lambda h, o, rho: (np.asarray(h) - o) if np.linalg.norm(np.asarray(h) - o) < rho else np.zeros(3), "strict"),
    ],
    "repel_corrected": [
        (lambda n, d, rho, k: np.asarray(n) * k * (rho - d) if d <= rho else np.zeros(3), "linear"),
        (lambda n, d, rho, k: np.asarray(n) * k * (rho / d - 1), "gate"),
    ],
    "field_step": [
        (lambda h, g, rs, a: a * (SOLUTIONS["field_step"](h, g, rs, a) - h) / a, "+ P_h"),
        (lambda h, g, rs, a: np.asarray(h) + a * ((np.asarray(g) - h) + sum(rs, np.zeros(3)))
         / np.linalg.norm((np.asarray(g) - h) + sum(rs, np.zeros(3))), "not normalised"),
    ],
    "cone_keeps": [
        (lambda h, g, c, gamma, m: _printed_cone(h, g, c, gamma), "printed eq. (22)"),
        (lambda h, g, c, gamma, m: _centre_only(h, g, c, gamma), "angular radius"),
    ],
    "segment_entry": [
        (lambda h, g, c, m: _sampled_entry(h, g, c, m), "sampled"),
        (lambda h, g, c, m: None if (r := SOLUTIONS["segment_entry"](h, g, c, m)) is None else (r[0], -r[1]),
         "inward"),
    ],
    "arm_hits": [
        (lambda q, arm, c: SOLUTIONS["arm_hits"](np.asarray(q) - [0, arm.a3, 0, 0], arm, c), "z_h"),
        (lambda q, arm, c: _bar_only(q, arm, c), "gripper drop"),
    ],
    "q2_escape": [
        (lambda q, arm, c, u: _lift(q, arm, c, u, limit=1e9), "upper limit"),
        (lambda q, arm, c, u: _lift(q, arm, c, u, steps=500), "m = 500"),
    ],
    "virtual_goal": [
        (lambda h, g, arm, cs: 0.5 * (np.asarray(h) + g), "midpoint"),
        (lambda h, g, arm, cs: None, "exists"),
    ],
    "q1_by_eq28": [
        (lambda pts, arm: _unsigned(pts, arm), "unsigned"),
        (lambda pts, arm: np.degrees(SOLUTIONS["q1_by_eq28"](pts, arm)), ""),
    ],
    "tune_planner": [
        (lambda: {}, "random-hard"),
        (lambda: {"rho": 40.0}, "random-hard"),
        (lambda: {"stall_window": 120}, "random-hard"),
    ],
    "resample": [
        (lambda q, s, r: np.asarray(q), "moves"),
        (lambda q, s, r: SOLUTIONS["resample"](q, np.full(4, s[0]), r), "q1's speed"),
    ],
    "frame": [
        (lambda seq, kind, fields: SOLUTIONS["frame"](seq, kind, fields).replace(
            SOLUTIONS["frame"](seq, kind, fields)[-5:-1], SOLUTIONS["frame"](seq, kind, fields)[-5:-1].lower()),
         "lower-case"),
        (lambda seq, kind, fields: SOLUTIONS["frame"](seq, kind, fields)[:-1], "line ending"),
    ],
}


def _printed_cone(h, g, c, gamma):
    """Eq. (22) as printed: the 3-D angle between the motion and the direction to the base point (x, y, 0)."""
    v, to_ref = np.asarray(g) - h, np.array([c[0], c[1], 0.0]) - h
    return math.acos(np.clip(v @ to_ref / np.linalg.norm(v) / np.linalg.norm(to_ref), -1, 1)) <= gamma


def _centre_only(h, g, c, gamma):
    v, to_axis = (np.asarray(g) - h)[:2], np.asarray(c[:2]) - np.asarray(h)[:2]
    return math.acos(np.clip(v @ to_axis / np.linalg.norm(v) / np.linalg.norm(to_axis), -1, 1)) <= gamma


def _sampled_entry(h, g, c, m):
    points = np.asarray(h) + np.linspace(0, 1, 1001)[:, None] * (np.asarray(g) - h)
    inside = cylplan.obstacles.contains(np.array([c]), points, m)
    if not inside.any():
        return None
    right = SOLUTIONS["segment_entry"](h, g, c, m)
    return points[int(np.argmax(inside))], right[1] if right else np.array([1.0, 0, 0])


def _bar_only(q, arm, c):
    p_o2, p_rh, _ = arm.body(np.asarray(q, dtype=float))
    return bool(cylplan.obstacles.horizontal_segment_touches(np.array([c]), p_o2, p_rh)[0])


def _lift(q, arm, c, u, limit=None, steps=None):
    top = arm.q2_limits[1] if limit is None else limit
    i = 1
    while q[1] + i * u <= top and (steps is None or i <= steps):
        lifted = np.array(q, dtype=float)
        lifted[1] += i * u
        if not SOLUTIONS["arm_hits"](lifted, arm, c):
            return i * u
        i += 1
    return None


def _unsigned(pts, arm):
    pts = np.asarray(pts, dtype=float)
    q1 = [float(arm.ik(pts[0], check=False)[0])]
    for a, b in zip(pts[:-1], pts[1:]):
        cos = a[:2] @ b[:2] / np.linalg.norm(a[:2]) / np.linalg.norm(b[:2])
        q1.append(q1[-1] + math.acos(np.clip(cos, -1, 1)))
    return np.array(q1)


@pytest.mark.parametrize("name", exercises())
def test_plausible_wrong_answers_fail_with_a_sentence(name):
    assert len(WRONG[name]) >= 2
    for wrong, words in WRONG[name]:
        feedback = check(name, wrong)
        assert not feedback.passed and feedback.attempted and feedback.score < 1.0, (name, feedback.message)
        assert words.lower() in feedback.message.lower(), (name, words, feedback.message)
        assert "Traceback" not in feedback.message


def test_a_correct_answer_that_edits_its_inputs_is_not_punished():
    def step_in_place(p_h, p_g, repels, alpha):
        p_h = np.asarray(p_h)
        r = SOLUTIONS["attract"](p_h, p_g) + sum(repels, np.zeros(3))
        p_h += alpha * r / np.linalg.norm(r)   # edits the caller's array
        return p_h
    assert check("field_step", step_in_place).passed

    def ik_in_place(p, arm):
        p[0], p[1] = p[1], p[0]                 # scribbles on its input, then answers from a copy
        p[0], p[1] = p[1], p[0]
        return SOLUTIONS["ik"](p, arm)
    assert check("ik", ik_in_place).passed


def test_what_a_function_returns_or_raises_becomes_a_sentence():
    assert "the text" in check("fk", lambda q, arm: "x, y, z").message
    assert "shape (4,)" in check("fk", lambda q, arm: np.zeros(4)).message
    assert "forget to return" in check("fk", lambda q, arm: None).message
    assert "raised ZeroDivisionError" in check("fk", lambda q, arm: 1 / 0).message
    assert "raised SystemExit" in check("fk", lambda q, arm: sys.exit(1)).message  # the autograder's kernel survives
    assert "True or False" in check("in_workspace", lambda p, arm: "yes").message
    not_yet = check("fk", lambda q, arm: (_ for _ in ()).throw(NotImplementedError()))
    assert not not_yet.attempted and "not attempted" in str(not_yet)
    assert not check("fk", 3).attempted


def test_an_answer_that_calls_the_library_is_refused():
    feedback = check("fk", lambda q, arm: arm.fk(q))
    assert not feedback.passed and "calls fk" in feedback.message
    feedback = check("line_in_workspace", lambda a, b, arm: cylplan.virtual_goal.segment_in_workspace(arm, a, b))
    assert not feedback.passed and "segment_in_workspace" in feedback.message
    from cylplan.hardware.protocol import encode
    feedback = check("frame", lambda seq, kind, fields: encode(seq, kind, *fields))
    assert "calls encode" in feedback.message


def test_partial_credit_is_the_share_of_cases_right():
    feedback = check("fk", lambda q, arm: fk_ok(q, cylplan.Arm()))  # right on the default arm only
    assert 0.2 < feedback.score < 0.5 and feedback.points(2) == pytest.approx(2 * feedback.score, abs=1e-3)


def test_a_students_own_helper_may_share_a_library_name():
    ik = SOLUTIONS["ik"]  # the student's own ik from lesson 01, not cylplan's

    def in_workspace(p, arm):
        if p[0] ** 2 + p[1] ** 2 < arm.a2 ** 2:
            return False
        q = ik(p, arm)
        limits = (arm.q1_limits, arm.q2_limits, arm.q3_limits)
        return bool(all(low <= v <= high for v, (low, high) in zip(q, limits)))
    assert check("in_workspace", in_workspace).passed
    assert "calls ik" in check("in_workspace", lambda p, arm: bool(arm.in_workspace(p)) and arm.ik(p) is not None).message


def test_reviewers_findings_stay_fixed():
    frame = SOLUTIONS["frame"]
    assert "as bytes" in check("frame", lambda s, k, f: frame(s, k, f).decode()).message
    no_margin = check("cone_keeps", lambda h, g, c, gamma, m: SOLUTIONS["cone_keeps"](h, g, c, gamma, 0.0))
    assert not no_margin.passed and "margin is left out" in no_margin.message
    from cylplan.lessons.exercises import REGISTRY
    labels = [c.label for c in REGISTRY["in_workspace"].cases()]
    assert "1 mm inside a tangent sector edge" in labels and "1 mm outside a tangent sector edge" in labels
