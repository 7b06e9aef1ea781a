"""Independent check of a finished path: collisions, clearance, limits, workspace, jumps.

Shares no code with ``collision.py``: it uses only the arm's kinematics and
the obstacles' numbers, and measures exact distances between the arm body
(the horizontal arm P_o2→P_rh and the gripper drop P_rh→P_h) and each solid
cylinder, at zero margin. The motion between consecutive joint sets is
interpolated linearly in joint space, as a controller would move, with
samples so close that no arm point moves more than ``max_motion`` (0.5 mm)
between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arm import Arm
from .units import to_degrees


@dataclass(frozen=True)
class Report:
    """What ``verify`` found. ``ok`` is True only when nothing is wrong."""

    ok: bool
    collision: bool
    first_collision: int | None      #: index of the first joint set whose motion (to the next) or pose collides
    min_clearance: float             #: mm, smallest distance from the arm body to an obstacle (≤ 0: contact)
    limit_violations: tuple          #: indices of joint sets outside the limits
    workspace_violations: tuple      #: indices of points outside W
    max_joint_jump: np.ndarray       #: (4,) largest change of each joint between consecutive sets
    mismatched_points: tuple         #: indices where fk(joints) is not the listed point (> 1e-6 mm)
    samples: int                     #: configurations checked

    def summary(self) -> str:
        """A short text report, one finding a line."""
        jump = self.max_joint_jump
        lines = [
            "clean" if self.ok else "PROBLEMS FOUND",
            f"collision: {'yes, first at set ' + str(self.first_collision) if self.collision else 'none'}",
            f"minimum clearance: {self.min_clearance:.2f} mm",
            f"joint-limit violations: {len(self.limit_violations)}",
            f"workspace violations: {len(self.workspace_violations)}",
            f"largest joint jump: q1 {float(to_degrees(jump[0])):.2f} deg, q2 {jump[1]:.2f} mm, "
            f"q3 {jump[2]:.2f} mm, q4 {float(to_degrees(jump[3])):.2f} deg",
            f"configurations checked: {self.samples}",
        ]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The report as a JSON-ready dict."""
        return {"ok": self.ok, "collision": self.collision, "first_collision": self.first_collision,
                "min_clearance": self.min_clearance, "limit_violations": list(self.limit_violations),
                "workspace_violations": list(self.workspace_violations),
                "max_joint_jump": self.max_joint_jump.tolist(), "mismatched_points": list(self.mismatched_points),
                "samples": self.samples}


def verify(plan, scene, arm: Arm | None = None, max_motion: float = 0.5) -> Report:
    """Check ``plan`` (anything with ``points`` and ``joints``) against ``scene``'s solid cylinders."""
    arm = arm or scene.arm
    joints = np.asarray(plan.joints, dtype=float).reshape(-1, 4)
    points = np.asarray(plan.points, dtype=float).reshape(-1, 3)
    cylinders = np.array([[c.x, c.y, c.radius, c.height] for c in scene.obstacles], dtype=float).reshape(-1, 4)
    samples, owner = _interpolate(arm, joints, max_motion)
    clearance = body_clearance(arm, samples, cylinders)
    colliding = clearance <= 0.0
    first = int(owner[np.argmax(colliding)]) if colliding.any() else None
    limits = np.flatnonzero(~arm.within_limits(joints, tolerance=1e-9))
    outside = np.flatnonzero(~arm.in_workspace(points)) if len(points) else np.array([], int)
    mismatch = np.flatnonzero(np.linalg.norm(arm.fk(joints) - points, axis=-1) > 1e-6) if len(points) == len(joints) else np.arange(len(joints))
    jump = np.abs(np.diff(joints, axis=0)).max(axis=0) if len(joints) > 1 else np.zeros(4)
    min_clearance = float(clearance.min()) if clearance.size else math.inf
    ok = not colliding.any() and not len(limits) and not len(outside) and not len(mismatch)
    return Report(ok=bool(ok), collision=bool(colliding.any()), first_collision=first, min_clearance=min_clearance,
                  limit_violations=tuple(int(i) for i in limits), workspace_violations=tuple(int(i) for i in outside),
                  max_joint_jump=jump, mismatched_points=tuple(int(i) for i in mismatch), samples=len(samples))


def _interpolate(arm: Arm, joints: np.ndarray, max_motion: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint-space samples along every motion, and the index of the set each motion starts from."""
    if len(joints) < 2:
        return joints, np.zeros(len(joints), dtype=int)
    a, b = joints[:-1], joints[1:]
    radius = np.hypot(arm.a2, arm.d4 + np.maximum(a[:, 2], b[:, 2]))  # reach is linear in q3: largest at an end
    travel = radius * np.abs(b[:, 0] - a[:, 0]) + np.abs(b[:, 1] - a[:, 1]) + np.abs(b[:, 2] - a[:, 2])
    counts = np.maximum(1, np.ceil(travel / max_motion).astype(int))
    owner = np.repeat(np.arange(len(a)), counts)
    first_of = np.repeat(np.cumsum(counts) - counts, counts)
    fraction = (np.arange(counts.sum()) - first_of) / np.repeat(counts, counts)
    samples = a[owner] + fraction[:, None] * (b[owner] - a[owner])
    return np.vstack([samples, joints[-1:]]), np.append(owner, len(joints) - 1)


def body_clearance(arm: Arm, q: np.ndarray, cylinders: np.ndarray) -> np.ndarray:
    """(K,) exact distance from the arm body at each configuration to the nearest solid cylinder.

    Positive: the gap in mm. Zero or negative: contact or overlap (minus the
    depth of the overlap).
    """
    if len(cylinders) == 0:
        return np.full(len(q), math.inf)
    c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
    reach = arm.d4 + q[:, 2]
    hand_x = arm.a2 * c1 - reach * s1
    hand_y = arm.a2 * s1 + reach * c1
    carriage_x, carriage_y = arm.a2 * c1, arm.a2 * s1
    arm_z = arm.d1 + q[:, 1]
    hand_z = arm_z - arm.a3
    cx, cy, radius, height = (cylinders[None, :, k] for k in range(4))
    # Horizontal arm: a level segment, so its gap is a top-view gap and a constant height gap.
    ex, ey = (hand_x - carriage_x)[:, None], (hand_y - carriage_y)[:, None]
    t = ((cx - carriage_x[:, None]) * ex + (cy - carriage_y[:, None]) * ey) / np.maximum(ex * ex + ey * ey, 1e-300)
    t = np.clip(t, 0.0, 1.0)
    d_arm = np.hypot(carriage_x[:, None] + t * ex - cx, carriage_y[:, None] + t * ey - cy)
    arm_gap = _solid_gap(d_arm - radius, arm_z[:, None], arm_z[:, None], height)
    # Gripper drop: a vertical segment from hand_z up to arm_z.
    d_drop = np.hypot(hand_x[:, None] - cx, hand_y[:, None] - cy)
    drop_gap = _solid_gap(d_drop - radius, hand_z[:, None], arm_z[:, None], height)
    return np.minimum(arm_gap, drop_gap).min(axis=1)


def _solid_gap(radial_gap, z_low, z_high, height):
    """Signed distance between a vertical interval [z_low, z_high] at top-view gap ``radial_gap`` and [0, height]."""
    vertical_gap = np.maximum(np.maximum(z_low - height, 0.0 - z_high), 0.0)
    outside = np.hypot(np.maximum(radial_gap, 0.0), vertical_gap)
    depth = np.minimum(-radial_gap, np.minimum(height - z_low, z_high - 0.0))
    return np.where((radial_gap <= 0) & (vertical_gap <= 0), -np.maximum(depth, 0.0), outside)
