"""§5-1 Joint variables along the path: the paper's solve (eq. 28–30) beside the exact one.

The paper says IK is "not possible" and builds q1 from the angle between the
base-to-P_h directions of consecutive path points (eq. 28), q2 from eq. (29)
and q3 from eq. (30). Position IK is in fact closed-form and unique
(``Arm.ik``; errata item 4), and the plan's joint sets use it. The paper's
solve is kept to measure how far it drifts:

* eq. (28) gives the unsigned angle between consecutive *polar* directions: an
  increment, not q1, and one that equals Δq1 only when a2 = 0 or the reach is
  constant, since the polar angle is q1 + atan2(L, a2) (errata item 26). Here
  the increments are summed from the exact q1 of the first point; the sign,
  which the printed formula loses, is restored from the turn direction (the
  only fix needed to follow a path that turns both ways).
* eq. (30) is singular at q1 = 90° (first form) and 0°/180° (second form); the
  paper's "switch to Eq (29)" means the other form of eq. (30) (item 27).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arm import Arm
from .units import to_degrees


def q1_increment_paper(p_h, p_h_new, signed: bool = True) -> float:
    """Eq. (28): the angle between P_o1→P_h and P_o1→P_hnew in top view (signed by the turn if asked)."""
    a = np.asarray(p_h, dtype=float)[:2]
    b = np.asarray(p_h_new, dtype=float)[:2]
    cos_angle = float(a @ b) / (float(np.linalg.norm(a) * np.linalg.norm(b)) or 1.0)
    angle = math.acos(max(-1.0, min(1.0, cos_angle)))
    if signed and a[0] * b[1] - a[1] * b[0] < 0:
        angle = -angle
    return angle


def q2_paper(arm: Arm, p_h_new) -> float:
    """Eq. (29): q2 = z_hm + a3 − d1 (exact: joint two alone moves along z)."""
    return float(p_h_new[2]) + arm.a3 - arm.d1


def q3_paper(arm: Arm, p_h_new, q1: float) -> float:
    """Eq. (30): q3 from the y row of eq. (5), or from the x row where cos(q1) is near zero."""
    x, y = float(p_h_new[0]), float(p_h_new[1])
    c, s = math.cos(q1), math.sin(q1)
    if abs(c) >= abs(s):
        return (y - arm.d4 * c - arm.a2 * s) / c
    return (x + arm.d4 * s - arm.a2 * c) / -s


def paper_joint_solve(arm: Arm, points) -> np.ndarray:
    """Joint sets (N, 4) along a path by eq. (28)–(30), starting from the exact q1 of the first point."""
    points = np.asarray(points, dtype=float)
    out = np.zeros((len(points), 4))
    q1 = float(arm.ik(points[0], check=False)[0])
    for k, p in enumerate(points):
        if k > 0:
            q1 += q1_increment_paper(points[k - 1], p)
        out[k] = (q1, q2_paper(arm, p), q3_paper(arm, p, q1), 0.0)
    return out


def exact_joint_solve(arm: Arm, points, q4: float = 0.0) -> np.ndarray:
    """Joint sets (N, 4) by the exact closed-form IK; q4 (gripper turn) is held at ``q4``."""
    points = np.asarray(points, dtype=float)
    q = np.empty(points.shape[:-1] + (4,))
    q[..., :3] = arm.ik(points)
    q[..., 3] = q4
    return q


@dataclass(frozen=True)
class JointSolveError:
    """How far the paper's solve drifts from the exact one along a path."""

    max_q1_error_deg: float
    max_position_error_mm: float
    q1_error_deg: np.ndarray
    position_error_mm: np.ndarray


def paper_solve_error(arm: Arm, points) -> JointSolveError:
    """Compare eq. (28)–(30) with the exact solve on the same path points."""
    points = np.asarray(points, dtype=float)
    paper = paper_joint_solve(arm, points)
    exact = exact_joint_solve(arm, points)
    q1_error = np.abs(to_degrees(paper[:, 0] - exact[:, 0]))
    position_error = np.linalg.norm(arm.fk(paper) - points, axis=-1)
    return JointSolveError(float(q1_error.max()), float(position_error.max()), q1_error, position_error)
