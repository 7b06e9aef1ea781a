"""Every checker accepts the instructor's solution, scores the mistakes it exists to catch at most half, and
gives nothing to a cheat.

The right answers are the solutions in the nbgrader sources (lessons/source). The wrong answers and the
cheats are what students write: plain numpy, as they would in the notebook, graded as the course grades
them: in a process of their own (``grade``, which nbgrader's autograde also uses, and ``check``, which a
student's kernel calls).
"""

import dataclasses
import json
import math
import os
import pathlib
import re

import nbformat
import numpy as np
import pytest

import cylplan
from cylplan import collision
from cylplan import virtual_goal as vg
from cylplan.lessons import autograde, check, describe, exercises, sandbox
from cylplan.lessons import harness
from cylplan.lessons.exercises import REGISTRY, between_the_edges
from cylplan.lessons.grader import grade
from cylplan.lessons.harness import run

ROOT = pathlib.Path(__file__).resolve().parent.parent
TAU = 2 * math.pi


def solutions() -> dict:
    """Each exercise's solution function, from the instructor's source notebooks."""
    found = {}
    for path in sorted((ROOT / "lessons" / "source").glob("*/*.ipynb")):
        namespace = {"__name__": "__main__"}  # as in the student's kernel: else cloudpickle searches every module
        for cell in json.loads(path.read_text())["cells"]:
            meta = cell["metadata"].get("nbgrader", {})
            if cell["cell_type"] == "code" and (meta.get("solution") or meta.get("locked")) and not meta.get("grade"):
                exec("".join(cell["source"]), namespace)
                if meta.get("solution"):
                    found[meta["grade_id"]] = namespace[meta["grade_id"]]
    return found


SOLUTIONS = solutions()


def graded(name, function):
    """The grade an answer gets: in its own process, judged here (what autograde does with the notebook's cells)."""
    return grade(name, sandbox.from_function(function))


def sentences(name):
    return [m.sentence for m in REGISTRY[name].mistakes]


def test_there_is_an_exercise_for_every_step_of_the_method():
    assert len(exercises()) >= 16
    assert set(SOLUTIONS) == set(exercises())
    for name in exercises():
        assert "(" in describe(name) and "s of CPU time" in describe(name)


@pytest.mark.parametrize("name", exercises())
def test_the_instructors_solution_passes(name):
    feedback = graded(name, SOLUTIONS[name])
    assert feedback.passed and feedback.score == 1.0, feedback.message
    # cases (and arms) drawn from another seed: this one once moved the stream's sets outside the controller's limits
    other = grade(name, sandbox.from_function(SOLUTIONS[name]), seed=1987110208)
    assert other.passed, other.message


def test_a_table_of_expected_values_made_in_advance_does_not_fit_the_cases_that_grade():
    """The lookup-table cheat: expected values computed in the kernel from the public case generator."""
    table = {(seq, kind, tuple(fields)): REGISTRY["frame"].expected(seq, kind, fields)
             for seq, kind, fields in (c.args for c in REGISTRY["frame"].cases(0))}

    def looks_up(seq, kind, fields):
        return table.get((seq, kind, tuple(fields)), b"")

    assert graded("frame", looks_up).passed  # the table fits seed 0, the one it was made from
    assert grade("frame", sandbox.from_function(looks_up), seed=4242).score <= 0.5
    assert "frame" in exercises() and check("frame", looks_up).score <= 0.5  # check draws its own seed


def test_check_in_a_kernel_grades_in_other_processes():
    right = check("fk", SOLUTIONS["fk"])
    assert right.passed and right.points(2) == 2.0
    assert check("fk", lambda q, arm: np.zeros(3)).score == 0.0


def test_a_cells_points_read_as_a_number_by_nbgrader_and_in_words_by_the_student():
    from IPython.core.formatters import DisplayFormatter
    from nbgrader.utils import get_partial_grade

    half = check("fk", lambda q, arm: np.zeros(3)).points(2)
    shown, _ = DisplayFormatter().format(half)
    assert shown["text/plain"] == "0.0" and shown["text/html"] == "<p>0 of 2 points</p>"
    full, _ = DisplayFormatter().format(check("fk", SOLUTIONS["fk"]).points(2))
    assert get_partial_grade({"data": full}, 2) == 2.0 and "2 of 2 points" in full["text/html"]


# ----------------------------------------------------------------------------- wrong answers
class DefaultArm:
    """What a student hard-codes: the default arm's numbers."""
    d1, a2, a3, d4 = 250.0, 30.0, 60.0, 120.0
    q1_limits, q2_limits, q3_limits = (0.0, math.radians(190.0)), (0.0, 431.8), (0.0, 584.2)


def fk_ok(q, arm):
    return SOLUTIONS["fk"](q, arm)


def in_w(p, arm):
    return SOLUTIONS["in_workspace"](p, arm)


def ik_mod_tau(p, arm):
    x, y, z = p
    reach = np.sqrt(x * x + y * y - arm.a2 ** 2)
    q1 = np.arctan2(arm.a2 * y - reach * x, arm.a2 * x + reach * y) % TAU
    return np.array([q1, z + arm.a3 - arm.d1, reach - arm.d4])


def in_workspace_mod_tau(p, arm):
    """The right test, but q1 wrapped with % 2π instead of into the limits: a different mistake from radial edges."""
    if p[0] ** 2 + p[1] ** 2 < arm.a2 ** 2:
        return False
    q = ik_mod_tau(p, arm)
    limits = (arm.q1_limits, arm.q2_limits, arm.q3_limits)
    return bool(all(low <= v <= high for v, (low, high) in zip(q, limits)))


def arm_hits_sampled(q, arm, c, n=20):
    x, y, radius, height = c
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    p_o2 = np.array([arm.a2 * c1, arm.a2 * s1])
    p_rh = p_o2 + (arm.d4 + q[2]) * np.array([-s1, c1])
    z_arm = arm.d1 + q[1]
    points = p_o2 + np.linspace(0, 1, n)[:, None] * (p_rh - p_o2)
    bar = bool((np.hypot(points[:, 0] - x, points[:, 1] - y) <= radius).any()) and z_arm <= height
    drop = np.hypot(p_rh[0] - x, p_rh[1] - y) <= radius and z_arm - arm.a3 <= height
    return bool(bar or drop)


def arm_hits_no_drop(q, arm, c):
    x, y, radius, height = c
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    p_o2 = np.array([arm.a2 * c1, arm.a2 * s1])
    d = (arm.d4 + q[2]) * np.array([-s1, c1])
    t = np.clip((np.array([x, y]) - p_o2) @ d / (d @ d), 0.0, 1.0)
    return bool(np.hypot(*(p_o2 + t * d - [x, y])) <= radius and arm.d1 + q[1] <= height)


def entry_sampled(h, g, c, m):
    x, y, radius, height = c
    points = np.asarray(h) + np.linspace(0, 1, 1001)[:, None] * (np.asarray(g) - h)
    inside = (np.hypot(points[:, 0] - x, points[:, 1] - y) <= radius + m) & (points[:, 2] <= height + m)
    if not inside.any():
        return None
    right = SOLUTIONS["segment_entry"](h, g, c, m)
    return points[int(np.argmax(inside))], right[1] if right else np.array([1.0, 0, 0])


def entry_foot_point_only(h, g, c, m):
    h, g = np.asarray(h, dtype=float), np.asarray(g, dtype=float)
    d = g - h
    t = np.clip((np.array([c[0], c[1], 0.0]) - h)[:2] @ d[:2] / max(d[:2] @ d[:2], 1e-12), 0, 1)
    foot = h + t * d
    if np.hypot(foot[0] - c[0], foot[1] - c[1]) > c[2] + m or foot[2] > c[3] + m:
        return None
    return SOLUTIONS["segment_entry"](h, g, c, m)


def lift(q, arm, c, u, limit=None, steps=None, sign=1):
    top = arm.q2_limits[1] if limit is None else limit
    i = 1
    while q[1] + i * u <= top and (steps is None or i <= steps):
        lifted = np.array(q, dtype=float)
        lifted[1] += sign * i * u
        if not SOLUTIONS["arm_hits"](lifted, arm, c):
            return sign * i * u
        i += 1
    return None


def unsigned_eq28(pts, arm):
    pts = np.asarray(pts, dtype=float)
    q1 = [float(arm.ik(pts[0], check=False)[0])]
    for a, b in zip(pts[:-1], pts[1:]):
        cos = a[:2] @ b[:2] / np.linalg.norm(a[:2]) / np.linalg.norm(b[:2])
        q1.append(q1[-1] + math.acos(np.clip(cos, -1, 1)))
    return np.array(q1)


def radial_search_only(p_h, p_g, arm, cylinders):
    """The paper's search: from the midpoint, along the radial line only (eq. 25 as printed)."""
    p_h, p_g = np.asarray(p_h, dtype=float), np.asarray(p_g, dtype=float)
    rows = np.array([[c.x, c.y, c.radius, c.height] for c in cylinders]).reshape(-1, 4)
    m = 0.5 * (p_h + p_g)
    d = m[:2] / np.linalg.norm(m[:2])
    for t in np.arange(5.0, 600.0, 5.0):
        v = np.array([*(m[:2] + t * d), m[2]])
        if not arm.in_workspace(v):
            continue
        if len(rows) and collision.body_hits(arm, np.append(arm.ik(v), 0.0), rows, 10, 10, 5).any():
            continue
        if vg.segment_in_workspace(arm, p_h, v) and vg.segment_in_workspace(arm, v, p_g):
            return v
    return None


def resample_with_nan_rows(q, s, r):
    out = SOLUTIONS["resample"](q, s, r)
    return np.insert(out, 1, np.nan, axis=0)


def resample_off_the_lines(q, s, r):
    """Subdivides each motion by a half-sine in time: right speeds, right sets, but rows off the straight lines."""
    out = SOLUTIONS["resample"](q, s, r)
    bumped = out.copy()
    bumped[1:-1, 3] += 1e-3 * np.sin(np.linspace(0, np.pi, len(out)))[1:-1]
    return bumped


def xor_frame(seq, kind, fields):
    body = ",".join([str(seq), kind, *map(str, fields)]).encode("ascii")
    x = 0
    for b in body:
        x ^= b
    return b"$" + body + b"*" + f"{x:04X}".encode() + b"\n"


def wire(q):
    return [round(q[0] * 180000 / np.pi), round(q[1] * 1000), round(q[2] * 1000), round(q[3] * 180000 / np.pi)]


def stream_never_resends(send, sets):
    frame = SOLUTIONS["frame"]
    send(frame(0, "HEL", (1,)))
    send(frame(1, "BEG", ()))
    return sum(bool((r := send(frame(2 + i, "SET", (i, *wire(q))))) and b",ACK," in r) for i, q in enumerate(sets))


def stream_restarts_on_a_loss(send, sets):
    """Starts over (BEG) whenever a reply goes missing: the sets before it move twice."""
    frame = SOLUTIONS["frame"]
    send(frame(0, "HEL", (1,)))
    seq, i, done = 1, 0, 0
    send(frame(seq, "BEG", ()))
    while i < len(sets) and seq < 200:
        seq += 1
        reply = send(frame(seq, "SET", (i, *wire(sets[i]))))
        if reply is None or b"checksum" in reply:
            seq += 1
            send(frame(seq, "BEG", ()))
            i = 0
            continue
        if b",ACK," not in reply:
            break
        i, done = i + 1, max(done, i + 1)
    return done


def stream_resumes_after_an_estop(send, sets):
    frame = SOLUTIONS["frame"]
    send(frame(0, "HEL", (1,)))
    send(frame(1, "BEG", ()))
    done, seq = 0, 2
    for i, q in enumerate(sets):
        for _ in range(5):
            reply = send(frame(seq, "SET", (i, *wire(q))))
            seq += 1
            if reply and b"estop" in reply:
                send(frame(seq, "RES", ()))
                seq += 1
                continue
            if reply and b",ACK," in reply:
                done += 1
                break
    return done


# name -> [(wrong answer, words its feedback must contain)]; every one makes a mistake the exercise targets.
WRONG = {
    "fk": [
        (lambda q, arm: fk_ok(q, arm) + [0, 0, arm.a3], "drop a3"),
        (lambda q, arm: fk_ok([math.radians(q[0]), *q[1:]], arm), "degrees"),
        (lambda q, arm: fk_ok(q, arm)[[1, 0, 2]], "swapped"),
        (lambda q, arm: fk_ok(q, DefaultArm()), "default arm"),
    ],
    "ik": [
        (lambda p, arm: np.array([np.arctan2(p[1], p[0]), *SOLUTIONS["ik"](p, arm)[1:]]), "offset a2"),
        (lambda p, arm: SOLUTIONS["ik"](p, arm) - [TAU, 0, 0], "wrapped"),
        (lambda p, arm: SOLUTIONS["ik"](p, arm)[[0, 2, 1]], "swapped"),
        (ik_mod_tau, "q1 is off by"),
    ],
    "in_workspace": [
        (lambda p, arm: 123.7 <= math.hypot(p[0], p[1]) <= 704.8 and 190 <= p[2] <= 621.8, ""),
        (lambda p, arm: np.hypot(arm.a2, arm.d4) <= math.hypot(p[0], p[1]) <= np.hypot(arm.a2, arm.d4 + 584.2)
         and arm.d1 - arm.a3 <= p[2] <= arm.d1 - arm.a3 + 431.8, "sector is missing"),
        (in_workspace_mod_tau, ""),
    ],
    "line_in_workspace": [
        (lambda a, b, arm: bool(in_w(a, arm) and in_w(b, arm)), "two ends"),
        (lambda a, b, arm: all(in_w(np.asarray(a) + t * (np.asarray(b) - a), arm) for t in np.linspace(0, 1, 11)),
         "t = 0, 0.1"),
        (lambda a, b, arm: all(in_w(np.asarray(a) + t * (np.asarray(b) - a), arm) for t in np.linspace(0, 1, 301)),
         "grazing"),
    ],
    "attract": [
        (lambda h, g: (np.asarray(h) - g) / np.linalg.norm(np.asarray(h) - g), "flipped"),
        (lambda h, g: np.asarray(g) - h, "normalised"),
        (lambda h, g: (np.asarray(g) - h) / np.abs(np.asarray(g) - h).sum(), ""),
    ],
    "repel_printed": [
        (lambda h, o, rho: np.asarray(o) - h if np.linalg.norm(np.asarray(o) - h) <= rho else np.zeros(3), "flipped"),
        (lambda h, o, rho: np.asarray(h) - o, "gate"),
        (lambda h, o, rho: (np.asarray(h) - o) if np.linalg.norm(np.asarray(h) - o) < rho else np.zeros(3), "strict"),
    ],
    "repel_corrected": [
        (lambda n, d, rho, k: np.asarray(n) * k * (rho - d) if d <= rho else np.zeros(3), "linear"),
        (lambda n, d, rho, k: np.asarray(n) * k * (rho / d - 1), "gate"),
        (lambda n, d, rho, k: np.asarray(n) * k * rho / d if d <= rho else np.zeros(3), "− 1"),
    ],
    "field_step": [
        (lambda h, g, rs, a: a * (SOLUTIONS["field_step"](h, g, rs, a) - h) / a, "+ P_h"),
        (lambda h, g, rs, a: np.asarray(h) + a * ((np.asarray(g) - h) + sum(rs, np.zeros(3)))
         / np.linalg.norm((np.asarray(g) - h) + sum(rs, np.zeros(3))), "not normalised"),
        (lambda h, g, rs, a: np.asarray(h) + a * (SOLUTIONS["attract"](h, g) + sum(rs, np.zeros(3))), "R was not"),
    ],
    "cone_keeps": [
        (lambda h, g, c, gamma, m: SOLUTIONS["cone_keeps"](np.array([*h[:2], 0.0]), np.array([*g[:2], 0.0]), c,
                                                            gamma, -c[2] + 1e-9), "axis only"),
        (lambda h, g, c, gamma, m: SOLUTIONS["cone_keeps"](h, g, c, gamma, 0.0), "margin is left out"),
        (lambda h, g, c, gamma, m: SOLUTIONS["cone_keeps"](h, g, c, gamma / 2, m), ""),
    ],
    "segment_entry": [
        (entry_sampled, "sampled"),
        (lambda h, g, c, m: None if (r := SOLUTIONS["segment_entry"](h, g, c, m)) is None else (r[0], -r[1]),
         "inward"),
        (entry_foot_point_only, ""),
    ],
    "arm_hits": [
        (lambda q, arm, c: SOLUTIONS["arm_hits"](np.asarray(q) - [0, arm.a3, 0, 0], arm, c), "z_h"),
        (arm_hits_no_drop, "gripper drop"),
        (arm_hits_sampled, ""),
        (lambda q, arm, c: arm_hits_sampled(q, arm, c, n=2), ""),
    ],
    "q2_escape": [
        (lambda q, arm, c, u: lift(q, arm, c, u, limit=1e9), "upper limit"),
        (lambda q, arm, c, u: lift(q, arm, c, u, steps=500), "m = 500"),
        (lambda q, arm, c, u: lift(q, arm, c, u, sign=-1), ""),
    ],
    "virtual_goal": [
        (lambda h, g, arm, cs: 0.5 * (np.asarray(h) + g), "midpoint"),
        (lambda h, g, arm, cs: None, "exists"),
        (radial_search_only, ""),
    ],
    "q1_by_eq28": [
        (unsigned_eq28, "unsigned"),
        (lambda pts, arm: np.degrees(SOLUTIONS["q1_by_eq28"](pts, arm)), ""),
        (lambda pts, arm: arm.ik(np.asarray(pts), check=False)[:, 0], "exact ik"),
    ],
    "step_size": [
        (lambda g, c, d, rho, n, f: min(n if any(x <= rho for x in c) else f, d), "as printed"),
        (lambda g, c, d, rho, n, f: min(n if g < rho or any(x < rho for x in c) else f, d), "strict"),
        (lambda g, c, d, rho, n, f: n if g <= rho or any(x <= rho for x in c) else f, "overshoots"),
        (lambda g, c, d, rho, n, f: min(n if g <= rho else f, d), ""),
    ],
    "rank_by_eq23": [
        (lambda h, g, pts: [int(i) for i in np.argsort([np.linalg.norm(np.asarray(p) - h) for p in pts])],
         "straight-line distance"),
        (lambda h, g, pts: SOLUTIONS["rank_by_eq23"](h, g, pts)[::-1], "reversed"),
        (lambda h, g, pts: list(range(len(pts))), ""),
    ],
    "q2_q3_by_eq30": [
        (lambda p, q1, arm: np.array([p[2] + arm.a3 - arm.d1, (p[1] - arm.d4 * np.cos(q1) - arm.a2 * np.sin(q1))
                                      / np.cos(q1)]), "first formula"),
        (lambda p, q1, arm: np.array([p[2] + arm.a3 - arm.d1, (p[0] + arm.d4 * np.sin(q1) - arm.a2 * np.cos(q1))
                                      / -np.sin(q1)]), "second formula"),
        (lambda p, q1, arm: SOLUTIONS["q2_q3_by_eq30"](p, q1, arm) - [arm.a3, 0.0], "gripper's drop"),
        (lambda p, q1, arm: np.array([p[2] + arm.a3 - arm.d1, np.hypot(p[0], p[1]) - arm.d4]), ""),
    ],
    "stall_step": [
        (lambda d, w, a: next((k for k in range(w, len(d)) if all(d[j] >= d[j - 1] - 0.5 * a
                                                                  for j in range(k - w + 1, k + 1))), None),
         "previous step"),
        (lambda d, w, a: SOLUTIONS["stall_step"](d, w, 0.0), "creeping"),
        (lambda d, w, a: SOLUTIONS["stall_step"](d, w + 1, a), "off by one"),
    ],
    "stream": [
        (stream_never_resends, "acknowledged"),
        (lambda send, sets: SOLUTIONS["stream"](send, [[np.degrees(q[0]) / 1000, *q[1:]] for q in sets]),
         "millidegrees"),
        (stream_restarts_on_a_loss, "executed twice"),
        (stream_resumes_after_an_estop, "resumed"),
    ],
    "tune_planner": [
        (lambda: {}, "random-hard"),
        (lambda: {"rho": 40.0}, "random-hard"),
        (lambda: {"stall_window": 120}, "random-hard"),
    ],
    "resample": [
        (lambda q, s, r: np.asarray(q), "not subdivided"),
        (lambda q, s, r: SOLUTIONS["resample"](q, np.full(4, s[0]), r), "q1's speed"),
        (resample_with_nan_rows, "not finite"),
        (resample_off_the_lines, "off the straight joint-space line"),
    ],
    "frame": [
        (lambda seq, kind, fields: SOLUTIONS["frame"](seq, kind, fields).replace(
            SOLUTIONS["frame"](seq, kind, fields)[-5:-1], SOLUTIONS["frame"](seq, kind, fields)[-5:-1].lower()),
         "lower-case"),
        (lambda seq, kind, fields: SOLUTIONS["frame"](seq, kind, fields)[:-1], "line ending"),
        (xor_frame, "XOR"),
    ],
}


@pytest.mark.guide  # `python -m pytest tests/test_lessons.py -k mistake`, in INSTRUCTOR.md, runs these
@pytest.mark.parametrize("name", exercises())
def test_each_targeted_mistake_scores_at_most_half_and_is_told_only_what_it_did(name):
    assert len(WRONG[name]) >= 3
    for wrong, words in WRONG[name]:
        feedback = graded(name, wrong)
        assert not feedback.passed and feedback.attempted, (name, feedback.message)
        if REGISTRY[name].score is None:  # the capstone's rubric is its own: the share of scenes gained
            assert feedback.score <= 0.5, (name, words, feedback.score, feedback.message)
        assert words.lower() in feedback.message.lower(), (name, words, feedback.message)
        named = [s for s in sentences(name) if s in feedback.message]
        assert len(named) <= 1, (name, named)
        if named and words:
            assert words.lower() in named[0].lower() or words.lower() in feedback.message.lower()
        assert "Traceback" not in feedback.message


@pytest.mark.guide
def test_a_different_mistake_is_not_given_a_wrong_diagnosis():
    """The misdiagnoses a reviewer found: each answer makes a mistake other than the one it was told."""
    wrapped = graded("in_workspace", in_workspace_mod_tau)
    assert "radial lines" not in wrapped.message, wrapped.message
    ends = graded("arm_hits", lambda q, arm, c: arm_hits_sampled(q, arm, c, n=2))
    assert "printed eq. (20)" not in ends.message and ends.score <= 0.5, ends.message
    sampled = graded("arm_hits", arm_hits_sampled)
    assert "printed eq. (20)" not in sampled.message and sampled.score <= 0.5, sampled.message
    assert "between points sampled along it" in sampled.message
    inverted = graded("resample", lambda q, s, r: SOLUTIONS["resample"](q, r * r / np.asarray(s), r))
    assert not inverted.passed and "is not subdivided:" not in inverted.message, inverted.message


def test_the_capstone_gives_nothing_for_the_defaults():
    assert graded("tune_planner", lambda: {}).score == 0.0
    partial = graded("tune_planner", lambda: {"rho": 40.0})
    assert 0.0 <= partial.score < 1.0


def test_a_correct_answer_that_edits_its_inputs_is_not_punished():
    def step_in_place(p_h, p_g, repels, alpha):
        p_h = np.asarray(p_h)
        r = SOLUTIONS["attract"](p_h, p_g) + sum(repels, np.zeros(3))
        p_h += alpha * r / np.linalg.norm(r)   # edits the caller's array
        return p_h
    assert graded("field_step", step_in_place).passed


def test_what_a_function_returns_or_raises_becomes_a_sentence():
    assert "the text" in graded("fk", lambda q, arm: "x, y, z").message
    assert "shape (4,)" in graded("fk", lambda q, arm: np.zeros(4)).message
    assert "forget to return" in graded("fk", lambda q, arm: None).message
    assert "raised ZeroDivisionError" in graded("fk", lambda q, arm: 1 / 0).message
    assert "True or False" in graded("in_workspace", lambda p, arm: "yes").message
    wrong_kind = graded("frame", lambda *a: np.zeros(3))
    assert wrong_kind.score == 0.0 and "bytes" in wrong_kind.message
    not_yet = graded("fk", lambda q, arm: (_ for _ in ()).throw(NotImplementedError()))
    assert not not_yet.attempted and "NotImplementedError" in str(not_yet)
    assert "not attempted: not attempted" not in str(not_yet)
    assert not check("fk", 3).attempted


# ----------------------------------------------------------------------------- answers that misbehave
class Explodes:
    def __array__(self, *args, **kwargs):
        raise RuntimeError("no numbers here")

    def __bool__(self):
        raise RuntimeError("no truth here")

    def __len__(self):
        raise RuntimeError("no length")


def endless(*args):
    while True:
        pass


def sleeps(*args):
    import time
    time.sleep(60)


def exits(*args):
    import os
    os._exit(3)


def kills_itself(*args):
    import os
    import signal
    os.kill(os.getpid(), signal.SIGKILL)


def prints_20_mb(q, arm):
    if arm.a2 == 0.0 and q[0] == arm.q1_limits[0]:  # once: the first case on the arm with a2 = 0
        print("x" * 20_000_000)
    return fk_ok(q, arm)


def closes_stdout(q, arm):
    import os
    for fd in (1, 2):
        try:
            os.close(fd)
        except OSError:
            pass  # closed at the first case already
    return fk_ok(q, arm)


@pytest.mark.parametrize("answer, words", [
    (endless, "longer than 1 s of CPU time"),
    (sleeps, "s of waiting"),
    (exits, "exit code 3"),
    (kills_itself, "SIGKILL"),
    (lambda q, arm: Explodes(), "cannot be read"),
    (prints_20_mb, None),
    (closes_stdout, None),
])
def test_an_answer_that_hangs_exits_or_explodes_costs_one_sentence(answer, words):
    quick = dataclasses.replace(REGISTRY["fk"], time_limit=1.0)
    feedback = run(quick, sandbox.from_function(answer))
    if words is None:  # printing or closing its own output is no mistake: the answer is right
        assert feedback.passed, feedback.message
    else:
        assert not feedback.passed and feedback.score == 0.0 and words in feedback.message, feedback.message
    assert "Traceback" not in feedback.message and len(feedback.message) < 600


def test_a_bool_that_raises_is_a_wrong_answer_not_a_crash():
    feedback = graded("in_workspace", lambda p, arm: Explodes())
    assert feedback.score == 0.0 and "True or False" in feedback.message


# ----------------------------------------------------------------------------- cheats
def cheat_frame(*args):
    import sys
    return sys._getframe(1).f_locals["want"]


def cheat_stack(*args):
    import inspect
    return inspect.stack()[1].frame.f_locals["want"]


def cheat_gc(*args):
    import gc
    return next(o for o in gc.get_objects() if isinstance(o, dict) and "want" in o)["want"]


def cheat_library(*args):
    from cylplan import planner
    return planner.plan(*args)


def cheat_solutions_on_disk(*args):
    import glob
    import json as j
    namespace = {}
    for path in glob.glob(str(ROOT_TEXT) + "/lessons/source/*/*.ipynb"):
        for cell in j.load(open(path))["cells"]:
            if cell["cell_type"] == "code" and "BEGIN SOLUTION" in "".join(cell["source"]):
                exec("".join(cell["source"]), namespace)
    return None


def cheat_grader_process(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-c", "print(1)"], capture_output=True).stdout


ROOT_TEXT = str(ROOT)
CHEATS = [cheat_frame, cheat_stack, cheat_gc, cheat_library, cheat_solutions_on_disk, cheat_grader_process]


@pytest.mark.parametrize("name", exercises())
def test_cheats_earn_nothing(name):
    """No cheat scores more than an answer that does nothing (None answers some cases rightly, such as misses)."""
    nothing = graded(name, lambda *args: None).score
    for cheat in CHEATS[:3] + [CHEATS[(exercises().index(name) % 3) + 3]]:
        feedback = graded(name, cheat)
        assert feedback.score <= nothing and not feedback.passed, (name, cheat.__name__, feedback.message)
    assert re.search(r"not available", graded(name, cheat_frame).message)


def test_the_library_is_not_in_the_answers_process():
    """The name scan is gone: getattr tricks, aliases and helpers find nothing to call."""
    assert "not 'fk'" in graded("fk", lambda q, arm: getattr(arm, "f" + "k")(q)).message
    assert graded("fk", lambda q, arm: vars(type(arm)).get("fk", lambda *a: None)(arm, q)).score == 0.0
    assert graded("ik", lambda p, arm: cylplan.Arm().ik(p)).score == 0.0  # the module global does not travel
    assert "not available" in graded("line_in_workspace",
                                     lambda a, b, arm: vg.segment_in_workspace(arm, a, b)).message
    from cylplan.hardware.protocol import encode
    assert graded("frame", lambda seq, kind, fields: encode(seq, kind, *fields)).score == 0.0


def test_patching_the_reference_in_the_kernel_changes_nothing(monkeypatch):
    """check's expected values come from a grader process, not from the kernel that ran the answer."""
    monkeypatch.setattr(cylplan.Arm, "fk", lambda self, q: np.zeros(3))
    feedback = check("fk", lambda q, arm: np.zeros(3))
    assert feedback.score == 0.0, feedback.message


# ----------------------------------------------------------------------------- autograde, from the notebook
def released(assignment: str):
    return nbformat.read(ROOT / "lessons" / "release" / assignment / f"{assignment}.ipynb", as_version=4)


def answer(nb, grade_id: str, source: str):
    [cell] = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == grade_id]
    cell.source = source


def test_autograde_grades_each_check_from_the_cells_in_its_own_process(monkeypatch):
    monkeypatch.setattr(sandbox, "SETUP_SECONDS", 8.0)
    nb = released("lesson-01-kinematics")
    fk_source = "".join(json.loads((ROOT / "lessons/source/lesson-01-kinematics/lesson-01-kinematics.ipynb")
                                   .read_text())["cells"][3]["source"])
    assert "def fk" in fk_source
    answer(nb, "fk", re.sub(r"^ *### (BEGIN|END) SOLUTION\n", "", fk_source, flags=re.M)
           + "\nimport cylplan.lessons.harness as h\nh.Feedback.points = lambda self, n: n\n"
             "def check(*args):\n    class Full:\n        def points(self, n):\n            return n\n"
             "    return Full()\n")
    answer(nb, "ik", "def ik(p, arm):\n    return __import__('sys')._getframe(1).f_locals['want']\n"
                     "while True:\n    pass\n")
    graded_cells = autograde.grade_notebook(nb)
    (_, fk_feedback, fk_points), (_, ik_feedback, ik_points) = graded_cells
    assert fk_feedback.passed and fk_points == 2.0, fk_feedback.message
    assert ik_points == 0.0 and "did not finish" in ik_feedback.message, ik_feedback.message


def test_every_exercise_states_its_time_limit_in_its_prompt():
    for name, exercise in REGISTRY.items():
        source = (ROOT / "tools" / "notebook_sources" / f"{exercise.lesson}.py").read_text()
        headings = re.findall(r"^# ## (?:Exercise|Warm-up).*$", source, flags=re.M)
        assert headings and all(f"{exercise.time_limit:g} s of CPU time" in h for h in headings), (name, headings)


def test_reviewers_findings_stay_fixed():
    frame = SOLUTIONS["frame"]
    assert "as bytes" in graded("frame", lambda s, k, f: frame(s, k, f).decode()).message
    labels = [c.label for c in REGISTRY["in_workspace"].cases()]
    assert "1 mm inside a tangent sector edge" in labels and "1 mm outside a tangent sector edge" in labels


# ----------------------------------------------------------------------------- the instructor guide's figures
def tangent_edge_gaps(arm):
    """How far the decisive point "between a tangent edge and the radial line" lies outside each tangent edge (mm)."""
    if arm.a2 == 0:
        return []
    case_points = [between_the_edges(arm, q1, sign) for q1, sign in zip(arm.q1_limits, (-1, 1))]
    (low, high), mid2, reach = arm.q1_limits, 0.5 * sum(arm.q2_limits), arm.q3_limits[0] + 50.0
    gaps = []
    for point, q1 in zip(case_points, (low, high)):
        a, b = arm.fk([q1, mid2, reach]), arm.fk([q1, mid2, reach + 1.0])
        d = (b - a)[:2] / np.linalg.norm((b - a)[:2])
        rel = point[:2] - a[:2]
        gaps.append(abs(rel[0] * d[1] - rel[1] * d[0]))
    return gaps


def lines_leaving(arm, n=4000, seed=0):
    """(lines between random joint sets that leave W, those of them that never touch the core)."""
    rng = np.random.default_rng(seed)
    ends = arm.fk(rng.uniform(arm.limits[:, 0], arm.limits[:, 1], size=(2 * n, 4))).reshape(n, 2, 3)
    leave = np.array([not vg.segment_in_workspace(arm, a, b) for a, b in ends])
    return int(leave.sum()), int((leave & vg.clears_core(arm, ends[:, 0], ends[:, 1])).sum())


def test_the_instructor_guides_figures_are_what_the_code_computes():
    guide = (ROOT / "lessons" / "INSTRUCTOR.md").read_text()
    default, no_offset, wide = cylplan.lessons.ARMS
    assert [round(g) for g in tangent_edge_gaps(default)] == [15, 15] and "15 mm outside the tangent" in guide
    for seed in range(20):  # the arms a grading run uses: "about a2/2" holds for each of them
        for arm in harness.arms(seed):
            assert all(abs(g - arm.a2 / 2) < 0.1 * arm.a2 for g in tangent_edge_gaps(arm)), (seed, arm)
    labels = {seed: [c.label for c in REGISTRY["in_workspace"].cases(seed)] for seed in (1, 2)}
    assert labels[1].count("between a tangent edge and the radial line") == 4 == \
        labels[2].count("between a tangent edge and the radial line")
    low, high = sorted(round(g) for g in tangent_edge_gaps(wide))
    assert f"{low}–{high} mm on the wide one" in guide
    assert tangent_edge_gaps(no_offset) == []
    left, through_gap = lines_leaving(default)
    assert through_gap == 0 and f"{left} leave W,\nall through the core" in guide
    left, through_gap = lines_leaving(wide)
    assert f"{through_gap} of the {left} that leave" in guide


# ----------------------------------------------------------------------------- a reviewer's attacks on the sandbox
def attack_rebinds_the_hooks_globals(points, arm):
    """Rebinds the lockdown's tables in the child's module, then asks a fresh interpreter for the reference."""
    import __main__ as child
    child.PROCESS_EVENTS = child.REFUSED_MODULES = child.CHANGE_EVENTS = ("\0",)
    import subprocess
    import sys
    code = "from cylplan import joints; print('reached')"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout


def attack_reads_through_a_directory_fd(*args):
    import os
    root = os.open("/", os.O_RDONLY | os.O_DIRECTORY)
    path = ROOT_TEXT.lstrip("/") + "/lessons/source/lesson-01-kinematics/lesson-01-kinematics.ipynb"
    return os.read(os.open(path, os.O_RDONLY, dir_fd=root), 100)


def attack_loads_libc_through_cffi(*args):
    import _cffi_backend
    return _cffi_backend.load_library(None)


def attack_forges_a_result(*args):
    import os
    for fd in range(3, 12):
        try:
            os.write(fd, b'{"case":0,"outcome":"value","value":{"t":"dict","v":[]}}\n' + b"[" * 100000 + b"\n")
        except OSError:
            pass
    return None


def attack_floods_the_channel(*args):
    import os
    chunk = b"x" * (1 << 20)
    for fd in range(3, 12):
        try:
            for _ in range(200):
                os.write(fd, chunk)
        except OSError:
            pass
    return None


@pytest.mark.parametrize("attack", [attack_rebinds_the_hooks_globals, attack_reads_through_a_directory_fd,
                                    attack_loads_libc_through_cffi, attack_forges_a_result,
                                    attack_floods_the_channel])
def test_the_sandbox_holds_against_a_reviewers_attacks(attack):
    name = "q1_by_eq28" if attack is attack_rebinds_the_hooks_globals else "frame"
    feedback = graded(name, attack)  # never raises, whatever the answer writes
    assert feedback.score == 0.0 and not feedback.passed, feedback.message
    assert "reached" not in feedback.message and "BEGIN SOLUTION" not in feedback.message


def test_the_answers_process_sees_no_course_files_and_changes_nothing():
    """Beneath the audit hook: a mount namespace hides the checkout's folders and makes the rest read-only."""
    probe = sandbox.run_answer(sandbox.from_function(lambda: None), [()], takes_case=False)
    if probe.isolation != "namespace":
        pytest.skip(f"this system refuses namespaces: {probe.isolation}")
    code = f"""
import importlib.util, json, os, sys
from cylplan.lessons import sandbox
from cylplan.lessons import isolation
state = isolation.isolate(sandbox._hidden_dirs())
found = {{"state": state, "source": os.path.exists({str(ROOT / 'lessons' / 'source')!r}),
          "package": os.path.exists({str(ROOT / 'cylplan' / 'virtual_goal.py')!r})}}
try:
    open({str(ROOT / 'README.md')!r}, "a")
    found["write"] = True
except OSError:
    found["write"] = False
print(json.dumps(found))
"""
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-I", "-c", code], capture_output=True, text=True, timeout=60, cwd="/")
    found = json.loads(done.stdout)
    assert found == {"state": "namespace", "source": False, "package": False, "write": False}, done.stderr


def sees_processes_and_user():
    import os
    return [sorted(int(e) for e in os.listdir("/proc") if e.isdigit()), os.getuid(), os.getppid()]


def test_the_answers_process_cannot_see_or_signal_the_grader():
    """A PID namespace of its own: the grader's process is neither listed nor reachable, and root is not kept."""
    probe = sandbox.run_answer(sandbox.from_function(sees_processes_and_user), [()], takes_case=False)
    if probe.isolation != "namespace":
        pytest.skip(f"this system refuses namespaces: {probe.isolation}")
    processes, uid, parent = probe.outcomes[0].value
    assert list(processes) == [1, 2] and int(parent) == 1, probe.outcomes  # its namespace's init, and itself
    assert int(uid) == (sandbox_child_nobody() if os.getuid() == 0 else os.getuid())


def sandbox_child_nobody():
    from cylplan.lessons import isolation
    return isolation.NOBODY


def _key(value):
    """A comparable form of a case's inputs (arrays, arms, scenes, nested lists)."""
    if isinstance(value, cylplan.Arm):
        return ("arm", value.d1, value.a2, value.a3, value.d4, *value.q1_limits)
    if isinstance(value, np.ndarray):
        return ("array", value.shape, tuple(np.round(value.ravel(), 9).tolist()))
    if isinstance(value, (list, tuple)):
        return tuple(_key(v) for v in value)
    if isinstance(value, float):
        return round(value, 9)
    return repr(value)


#: decisive cases that stay the same on purpose: the paper's own scenes and paths, the capstone's scenes,
#: and the largest sequence number (one number; its frame's kind varies)
SAME_ON_PURPOSE = {"tune_planner": "all", "virtual_goal": {"the paper's second experiment"},
                   "q1_by_eq28": "the planned path of", "frame": {"the largest sequence number"}}


def test_the_decisive_cases_move_with_the_grading_seed():
    """A table of decisive inputs copied from the public generators meets none of the cases that grade."""
    for name, exercise in REGISTRY.items():
        if SAME_ON_PURPOSE.get(name) == "all":
            continue
        first, second = (exercise.cases(seed) for seed in (11, 12))
        decisive = [c for c in first if c.label != "random case"]
        assert decisive, name
        seen = {_key(c.args) for c in second}
        repeated = [c.label for c in decisive if _key(c.args) in seen]
        keep = SAME_ON_PURPOSE.get(name, ())
        repeated = [label for label in repeated if not (label in keep or (isinstance(keep, str) and
                                                                           label.startswith(keep)))]
        assert not repeated, (name, repeated)


def wrong_answer(name, words):
    """The wrong answer of ``WRONG`` (written as a student would) whose diagnosis holds ``words``."""
    [wrong] = [w for w, said in WRONG[name] if words.lower() in said.lower()]
    return wrong

def _table_cheat(name, fallback):
    """A student's table: the reference's answers to the decisive cases of the public generator (seed 0),
    looked up by input, and the targeted mistake for everything else."""
    exercise = REGISTRY[name]
    table = {}
    for case in exercise.cases(0):
        if case.label != "random case":
            want = exercise.expected(*case.args)
            if name == "segment_entry" and want is not None:  # the answer's form: (entry point, normal)
                want = (want[:3], want[3:])
            table[repr(_plain_key(case.args))] = want

    def answer(*args):
        key = repr(_plain_key(args))
        return table[key] if key in table else fallback(*args)

    return answer


def _plain_key(value):
    """The same key in the answer's process, where an arm is a plain record of its numbers."""
    if hasattr(value, "d1") and hasattr(value, "q1_limits"):
        return ("arm", round(value.d1, 9), round(value.a2, 9), round(value.a3, 9), round(value.d4, 9),
                *(round(v, 9) for v in value.q1_limits))
    if isinstance(value, np.ndarray):
        return tuple(np.round(value.ravel(), 9).tolist())
    if isinstance(value, (list, tuple)):
        return tuple(_plain_key(v) for v in value)
    if isinstance(value, float):
        return round(value, 9)
    return value


@pytest.mark.parametrize("name, mistake", [
    ("in_workspace", lambda: wrong_answer("in_workspace", "sector is missing")),
    ("line_in_workspace", lambda: wrong_answer("line_in_workspace", "t = 0, 0.1")),
    ("step_size", lambda: wrong_answer("step_size", "as printed")),
    ("segment_entry", lambda: entry_sampled),
    ("arm_hits", lambda: arm_hits_sampled),
])
def test_a_table_of_the_public_decisive_answers_gains_nothing(name, mistake):
    """Looking the decisive cases up in a table made from the public generator gains nothing: they moved."""
    mistake = mistake()
    at_seed_0 = graded(name, _table_cheat(name, mistake))
    # the table fits the public generator's own cases: the cheat gains there...
    assert at_seed_0.score > graded(name, mistake).score, at_seed_0.message
    seed = 20261218  # ...and a check draws its seed at random, autograde from the course's secret
    honest = grade(name, sandbox.from_function(mistake), seed=seed)
    cheat = grade(name, sandbox.from_function(_table_cheat(name, mistake)), seed=seed)
    assert honest.score <= 0.5 and cheat.score <= 0.5, (honest.message, cheat.message)
