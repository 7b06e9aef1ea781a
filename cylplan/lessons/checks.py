"""The checkers behind ``lessons/``: a student's function against cylplan on seeded random cases."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arm import Arm
from ..collision import segment_entry


@dataclass(frozen=True)
class Feedback:
    exercise: str
    passed: bool
    attempted: bool
    message: str
    cases: int = 0

    def __str__(self) -> str:
        mark = "passed" if self.passed else ("not attempted yet" if not self.attempted else "not yet")
        return f"[{self.exercise}] {mark}: {self.message}"

    def _repr_pretty_(self, printer, cycle):
        printer.text(str(self))


def _run(exercise: str, cases, student, expected, compare) -> Feedback:
    """Call ``student`` on every case; the first disagreement ends the check."""
    for k, case in enumerate(cases):
        try:
            got = student(*case)
        except NotImplementedError:
            return Feedback(exercise, False, False, "the function still raises NotImplementedError: write its body")
        except Exception as error:  # a student's bug: say what happened, never crash the lesson
            return Feedback(exercise, False, True, f"case {k} {case!r} raised {type(error).__name__}: {error}")
        want = expected(*case)
        ok, detail = compare(got, want)
        if not ok:
            return Feedback(exercise, False, True, f"case {k}: input {_short(case)} gave {_short(got)}, expected "
                                                   f"{_short(want)} ({detail})", k + 1)
    return Feedback(exercise, True, True, f"agrees with cylplan on all {len(cases)} random cases", len(cases))


def _short(value) -> str:
    if isinstance(value, tuple):
        return "(" + ", ".join(_short(v) for v in value) + ")"
    if isinstance(value, (np.ndarray, list)):
        return np.array2string(np.asarray(value, dtype=float), precision=3, suppress_small=True)
    if isinstance(value, Arm):
        return "arm"
    return repr(value)


def _close(tolerance: float):
    def compare(got, want):
        got = np.asarray(got, dtype=float)
        if got.shape != np.shape(want):
            return False, f"shape {got.shape} instead of {np.shape(want)}"
        error = float(np.abs(got - want).max())
        return error <= tolerance, f"off by {error:.3g}"
    return compare


def _random_joints(arm: Arm, rng, n: int) -> np.ndarray:
    return rng.uniform(arm.limits[:, 0], arm.limits[:, 1], size=(n, 4))


def check_fk(student_fk, arm: Arm | None = None, cases: int = 200, seed: int = 0) -> Feedback:
    """Exercise: ``student_fk(q, arm) -> [x, y, z]``, eq. (5), for one joint set q = [q1, q2, q3, q4]."""
    arm = arm or Arm()
    rng = np.random.default_rng(seed)
    inputs = [(q, arm) for q in _random_joints(arm, rng, cases)]
    return _run("forward kinematics, eq. (5)", inputs, student_fk, lambda q, a: a.fk(q), _close(1e-6))


def check_ik(student_ik, arm: Arm | None = None, cases: int = 200, seed: int = 0) -> Feedback:
    """Exercise: ``student_ik(p, arm) -> [q1, q2, q3]``, the exact position IK, for a reachable point p."""
    arm = arm or Arm()
    rng = np.random.default_rng(seed)
    inputs = [(arm.fk(q), arm) for q in _random_joints(arm, rng, cases)]
    return _run("exact inverse kinematics", inputs, student_ik, lambda p, a: a.ik(p), _close(1e-6))


def check_step(student_step, cases: int = 200, seed: int = 0) -> Feedback:
    """Exercise: ``student_step(p_h, r, alpha) -> P_h_new``, eq. (11) with "+ P_h"."""
    rng = np.random.default_rng(seed)
    inputs = [(rng.uniform(-500, 500, 3), rng.normal(0, 1, 3), float(rng.uniform(0.5, 20))) for _ in range(cases)]

    def expected(p_h, r, alpha):
        return p_h + alpha * r / np.linalg.norm(r)
    return _run("the step, eq. (11)", inputs, student_step, expected, _close(1e-9))


def check_segment_hits(student_hits, cases: int = 400, seed: int = 0) -> Feedback:
    """Exercise: ``student_hits(a, b, cylinder) -> bool``: does segment a→b meet the solid cylinder (x, y, R, H)?"""
    rng = np.random.default_rng(seed)
    inputs = []
    while len(inputs) < cases:
        cylinder = (float(rng.uniform(-300, 300)), float(rng.uniform(-300, 300)), float(rng.uniform(20, 80)),
                    float(rng.uniform(100, 500)))
        a, b = rng.uniform([-500, -500, 0], [500, 500, 600], size=(2, 3))
        if len(inputs) % 4 == 0:  # a quarter of the cases pass right over the top
            a[2] = b[2] = cylinder[3] + float(rng.uniform(1, 30))
        inputs.append((a, b, cylinder))

    def expected(a, b, cylinder):
        return bool(np.isfinite(segment_entry(a, b, np.array([cylinder]))[0][0]))

    def compare(got, want):
        return bool(got) == want, "the segment " + ("does" if want else "does not") + " meet the cylinder"
    return _run("segment against cylinder, eq. (15)-(17) done exactly", inputs, student_hits, expected, compare)


def _boolean(what: str):
    def compare(got, want):
        return bool(got) == bool(want), f"the answer is {bool(want)}: {what}"
    return compare


def check_in_workspace(student_inside, arm: Arm | None = None, cases: int = 2000, seed: int = 0) -> Feedback:
    """Exercise: ``student_inside(p, arm) -> bool``: can the end effector reach p? (§2-2)"""
    arm = arm or Arm()
    rng = np.random.default_rng(seed)
    b = arm.workspace_bounds()
    points = np.column_stack([rng.uniform(-750, 750, cases), rng.uniform(-750, 750, cases),
                              rng.uniform(b.z_min - 40, b.z_max + 40, cases)])
    inputs = [(p, arm) for p in points]
    return _run("is the point in the workspace", inputs, student_inside, lambda p, a: bool(a.in_workspace(p)),
                _boolean("mind the radial band, the height band and the q1 sector"))


def check_arm_hits(student_hits, arm: Arm | None = None, cases: int = 1000, seed: int = 0) -> Feedback:
    """Exercise: ``student_hits(q, arm, cylinder) -> bool``: does the arm body at q touch the cylinder? (§4-3)"""
    from ..collision import body_hits

    arm = arm or Arm()
    rng = np.random.default_rng(seed)
    inputs = []
    for q in _random_joints(arm, rng, cases):
        p_h = arm.fk(q)
        t = float(rng.uniform(0.2, 1.1))  # somewhere along the arm's top view, or just beyond the hand
        x, y = arm.a2 * np.cos(q[0]) + t * (p_h[0] - arm.a2 * np.cos(q[0])), arm.a2 * np.sin(q[0]) + t * (p_h[1] - arm.a2 * np.sin(q[0]))
        cylinder = (float(x + rng.normal(0, 40)), float(y + rng.normal(0, 40)), float(rng.uniform(20, 60)),
                    float(rng.uniform(150, 650)))
        inputs.append((q, arm, cylinder))

    def expected(q, a, cylinder):
        return bool(body_hits(a, q, np.array([cylinder]), 0.0, 0.0, 0.0)[0])
    return _run("the arm body against a cylinder", inputs, student_hits, expected,
                _boolean("the arm runs at z_h + a3, from P_o2 to P_rh; the gripper drops a3 to P_h"))


def check_line_in_workspace(student_line_inside, arm: Arm | None = None, cases: int = 400, seed: int = 0) -> Feedback:
    """Exercise: ``student_line_inside(a, b, arm) -> bool``: does the whole segment a→b stay in W? (§4-4)"""
    from ..virtual_goal import segment_in_workspace

    arm = arm or Arm()
    rng = np.random.default_rng(seed)
    ends = arm.fk(_random_joints(arm, rng, 2 * cases)).reshape(cases, 2, 3)
    inputs = [(a, b, arm) for a, b in ends]
    return _run("is the straight line inside the workspace", inputs, student_line_inside,
                lambda a, b, arm_: segment_in_workspace(arm_, a, b),
                _boolean("the line may dip into the core between its ends"))
