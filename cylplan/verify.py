"""Independent check of a finished plan: is it safe, and does it do what it says?

Safety is about the points themselves: collisions, clearance, joint limits,
the workspace, and whether the listed points are the joint sets' points.
Completeness is about the plan as a whole: whether the path starts at the
scene's start, ends at its goal, and agrees with the status it reports. The
report keeps the two apart: ``safe`` and ``complete``; ``ok`` is both.

Shares no code with ``collision.py``: it uses only the arm's kinematics and
the obstacles' numbers, and measures exact distances between the arm body
(the horizontal arm P_o2→P_rh and the gripper drop P_rh→P_h) and each solid
cylinder, at zero margin. The motion between consecutive joint sets is
interpolated linearly in joint space, as a controller would move, with
samples so close that no arm point moves more than ``max_motion`` (0.5 mm)
between them.

Hostile input: a joint set that is not finite, or lies farther outside a
joint's limits than that joint's whole range, is a limit violation and is not
sampled (nor are the motions to and from it); the samples are measured in
chunks of bounded size, so memory stays bounded whatever the number of
obstacles; a plan needing more than ``max_samples`` samples is refused with a
``FieldError`` rather than checked for hours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arm import Arm
from .errors import FieldError
from .units import to_degrees

#: mm: how close the first and last points must be to the scene's start and goal to count as there.
JOIN_TOLERANCE = 1e-3
#: Elements (samples × obstacles) measured at once: bounds verify's memory (about 50 MB).
CHUNK_ELEMENTS = 2**18
#: Default largest number of configurations a plan may need checked.
MAX_SAMPLES = 20_000_000

_MOVING_STATUSES = ("local_minimum", "arm_blocked", "no_virtual_goal", "step_limit", "time_limit", "cancelled",
                    "start_blocked", "goal_blocked", "no_path")


@dataclass(frozen=True)
class Report:
    """What ``verify`` found. ``ok`` is True only when the plan is both ``safe`` and ``complete``."""

    ok: bool
    collision: bool
    first_collision: int | None      #: index of the first joint set whose motion (to the next) or pose collides
    min_clearance: float             #: mm, smallest distance from the arm body to an obstacle (≤ 0: contact)
    limit_violations: tuple          #: indices of joint sets outside the limits
    workspace_violations: tuple      #: indices of points outside W
    max_joint_jump: np.ndarray       #: (4,) largest change of each joint between consecutive sets
    mismatched_points: tuple         #: indices where fk(joints) is not the listed point (> 1e-6 mm)
    samples: int                     #: configurations checked
    # Completeness: does the plan join the scene's start to its goal, as its status says?
    points: int = 0                  #: joint sets in the plan
    starts_at_start: bool = False    #: the first point is the scene's start (within JOIN_TOLERANCE)
    ends_at_goal: bool = False       #: the last point is the scene's goal (within JOIN_TOLERANCE)
    start_gap: float = math.inf      #: mm from the first point to the scene's start (inf: no points)
    goal_gap: float = math.inf       #: mm from the last point to the scene's goal (inf: no points)
    status: str | None = None        #: the status the plan reports (None: it reports none)
    status_problem: str = ""         #: how the status disagrees with the path ("": it agrees)
    unsampled: tuple = ()            #: joint sets not sampled: not finite, or absurdly far outside the limits

    @property
    def safe(self) -> bool:
        """No collision, no joint-limit or workspace violation, every point the joint set's point."""
        return not (self.collision or self.limit_violations or self.workspace_violations
                    or self.mismatched_points)

    @property
    def complete(self) -> bool:
        """The path starts at the scene's start, ends at its goal, and its status agrees."""
        return self.starts_at_start and self.ends_at_goal and not self.status_problem

    @property
    def status_agrees(self) -> bool:
        """The plan's status says what its path does (or the plan reports no status)."""
        return not self.status_problem

    @property
    def verdict(self) -> str:
        """One line: "clean: …", or "safe, …" and what is incomplete, or "UNSAFE: …" and what is wrong."""
        if self.points == 0:
            return "INCOMPLETE: the plan has no points, so it joins nothing"
        problems = []
        if self.collision:
            problems.append(f"collision at joint set {self.first_collision}")
        if self.limit_violations:
            problems.append(f"{len(self.limit_violations)} joint set(s) outside the limits")
        if self.workspace_violations:
            problems.append(f"{len(self.workspace_violations)} point(s) outside the workspace")
        if self.mismatched_points:
            problems.append(f"{len(self.mismatched_points)} point(s) not at their joint set")
        gaps = []
        if not self.starts_at_start:
            gaps.append(f"starts {self.start_gap:.1f} mm from the start")
        if not self.ends_at_goal:
            gaps.append(f"ends {self.goal_gap:.1f} mm short of the goal")
        if self.status_problem:
            gaps.append(self.status_problem)
        status = f" (status {self.status})" if self.status and not self.status_problem else ""
        if problems:
            return "UNSAFE: " + "; ".join(problems + gaps) + status
        if gaps:
            return "safe, " + ", ".join(gaps) + status
        return "clean: safe, joins start to goal" + status

    def summary(self) -> str:
        """A short text report: the verdict, then one finding a line."""
        jump = self.max_joint_jump
        lines = [
            self.verdict,
            f"collision: {'yes, first at set ' + str(self.first_collision) if self.collision else 'none'}",
            f"minimum clearance: {self.min_clearance:.2f} mm",
            f"joint-limit violations: {len(self.limit_violations)}"
            + (f" ({len(self.unsampled)} not finite or absurd, not sampled)" if self.unsampled else ""),
            f"workspace violations: {len(self.workspace_violations)}",
            f"largest joint jump: q1 {float(to_degrees(jump[0])):.2f} deg, q2 {jump[1]:.2f} mm, "
            f"q3 {jump[2]:.2f} mm, q4 {float(to_degrees(jump[3])):.2f} deg",
            f"start: {'at the scene start' if self.starts_at_start else f'{self.start_gap:.3f} mm from the scene start'}",
            f"goal: {'reached' if self.ends_at_goal else f'{self.goal_gap:.3f} mm short'}",
            f"status: {self.status or '(none)'}, {self.status_problem or 'agrees with the path'}",
            f"configurations checked: {self.samples}",
        ]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The report as a JSON-ready dict (infinite distances as null)."""
        def finite(x):
            return x if math.isfinite(x) else None

        return {"ok": self.ok, "safe": self.safe, "complete": self.complete, "verdict": self.verdict,
                "collision": self.collision, "first_collision": self.first_collision,
                "min_clearance": finite(self.min_clearance), "limit_violations": list(self.limit_violations),
                "workspace_violations": list(self.workspace_violations),
                "max_joint_jump": [finite(float(v)) for v in self.max_joint_jump],
                "mismatched_points": list(self.mismatched_points), "samples": self.samples,
                "points": self.points, "starts_at_start": self.starts_at_start, "ends_at_goal": self.ends_at_goal,
                "start_gap": finite(self.start_gap), "goal_gap": finite(self.goal_gap), "status": self.status,
                "status_problem": self.status_problem, "unsampled": list(self.unsampled)}


def verify(plan, scene, arm: Arm | None = None, max_motion: float = 0.5, max_samples: int = MAX_SAMPLES) -> Report:
    """Check ``plan`` (anything with ``points`` and ``joints``, and optionally ``status``) against ``scene``.

    Raises ``FieldError`` for points or joints that are not rows of numbers,
    for a bad ``max_motion`` or ``max_samples``, and for a plan needing more
    than ``max_samples`` configurations checked.
    """
    arm = arm or scene.arm
    if isinstance(max_motion, bool) or not isinstance(max_motion, (int, float)) or not 0.01 <= max_motion <= 100:
        raise FieldError("max_motion", max_motion, "must be a number of mm in [0.01, 100]")
    if isinstance(max_samples, bool) or not isinstance(max_samples, int) or max_samples < 1:
        raise FieldError("max_samples", max_samples, "must be a whole number >= 1")
    joints = _rows(getattr(plan, "joints", None), 4, "joints")
    points = _rows(getattr(plan, "points", None), 3, "points")
    status = _status_text(getattr(plan, "status", None))
    cylinders = np.array([[c.x, c.y, c.radius, c.height] for c in scene.obstacles], dtype=float).reshape(-1, 4)
    limits = arm.limits
    span = limits[:, 1] - limits[:, 0]
    with np.errstate(invalid="ignore", over="ignore"):
        sane = np.all(np.isfinite(joints) & (joints >= limits[:, 0] - span) & (joints <= limits[:, 1] + span), axis=1)
    inside = np.zeros(len(joints), dtype=bool)
    inside[sane] = arm.within_limits(joints[sane], tolerance=1e-9)
    limit_violations = np.flatnonzero(~inside)
    finite_points = np.all(np.isfinite(points), axis=1)
    in_w = np.zeros(len(points), dtype=bool)
    in_w[finite_points] = arm.in_workspace(points[finite_points])
    outside = np.flatnonzero(~in_w)
    if len(points) == len(joints):
        listed = np.zeros(len(joints), dtype=bool)
        listed[sane & finite_points] = np.linalg.norm(arm.fk(joints[sane & finite_points])
                                                      - points[sane & finite_points], axis=-1) <= 1e-6
        mismatch = np.flatnonzero(~listed)
    else:
        mismatch = np.arange(max(len(joints), len(points)))
    with np.errstate(invalid="ignore", over="ignore"):
        jump = np.abs(np.diff(joints, axis=0)).max(axis=0) if len(joints) > 1 else np.zeros(4)
    colliding_at, min_clearance, samples = _sweep(arm, joints, sane, cylinders, max_motion, max_samples)
    collision = colliding_at is not None
    # Completeness.
    start_gap = goal_gap = math.inf
    if len(points) and finite_points[0]:
        start_gap = float(np.linalg.norm(points[0] - scene.start))
    if len(points) and finite_points[-1]:
        goal_gap = float(np.linalg.norm(points[-1] - scene.goal))
    starts, ends = start_gap <= JOIN_TOLERANCE, goal_gap <= JOIN_TOLERANCE
    problem = _status_problem(status, len(points), ends, collision, goal_gap,
                              left=bool(len(limit_violations) or len(outside)))
    safe = not (collision or len(limit_violations) or len(outside) or len(mismatch))
    return Report(ok=bool(safe and starts and ends and not problem), collision=collision, first_collision=colliding_at,
                  min_clearance=min_clearance, limit_violations=tuple(int(i) for i in limit_violations),
                  workspace_violations=tuple(int(i) for i in outside), max_joint_jump=jump,
                  mismatched_points=tuple(int(i) for i in mismatch), samples=samples, points=len(points),
                  starts_at_start=bool(starts), ends_at_goal=bool(ends), start_gap=start_gap, goal_gap=goal_gap,
                  status=status, status_problem=problem, unsampled=tuple(int(i) for i in np.flatnonzero(~sane)))


def _rows(value, width: int, name: str) -> np.ndarray:
    """(N, width) float rows (not necessarily finite), or a FieldError naming ``name``."""
    if value is None:
        raise FieldError(name, None, f"is required: the plan must have {name}")
    try:
        rows = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise FieldError(name, type(value).__name__, f"must be rows of {width} numbers") from None
    if rows.size == 0:
        return rows.reshape(0, width)
    if rows.ndim != 2 or rows.shape[1] != width:
        raise FieldError(name, f"shape {rows.shape}", f"must be rows of {width} numbers")
    return rows


def _status_text(status) -> str | None:
    if status is None:
        return None
    value = getattr(status, "value", status)
    return value if isinstance(value, str) else repr(value)[:40]


def _status_problem(status: str | None, count: int, ends: bool, collision: bool, goal_gap: float,
                    left: bool) -> str:
    """How the reported status disagrees with the path, or "" when it agrees."""
    if status is None or count == 0:
        return ""
    if status == "reached" and not ends:
        return f"status says reached, but the path ends {goal_gap:.1f} mm from the goal"
    if status == "collided" and not collision:
        return "status says collided, but no collision was found"
    if status in _MOVING_STATUSES and ends:
        return f"status says {status}, but the path ends at the goal"
    if status == "left_workspace" and not left:
        return "status says left_workspace, but every joint set is inside the limits and W"
    if status not in ("reached", "collided", "left_workspace") + _MOVING_STATUSES:
        return f"status {status!r} is not a status cylplan knows"
    return ""


def _sweep(arm: Arm, joints: np.ndarray, sane: np.ndarray, cylinders: np.ndarray, max_motion: float,
           max_samples: int) -> tuple[int | None, float, int]:
    """(first colliding joint set or None, minimum clearance, configurations checked), in bounded chunks.

    Every motion between two sane joint sets is sampled; a sane set with no
    sampled motion starting from it (the last, or one before an unsampled set)
    is checked on its own.
    """
    n = len(joints)
    if n == 0:
        return None, math.inf, 0
    a, b = joints[:-1], joints[1:]
    moving = sane[:-1] & sane[1:]
    counts = np.zeros(len(a), dtype=np.int64)
    if moving.any():
        am, bm = a[moving], b[moving]
        radius = np.hypot(arm.a2, arm.d4 + np.maximum(am[:, 2], bm[:, 2]))  # reach is linear in q3: largest at an end
        travel = radius * np.abs(bm[:, 0] - am[:, 0]) + np.abs(bm[:, 1] - am[:, 1]) + np.abs(bm[:, 2] - am[:, 2])
        counts[moving] = np.maximum(1, np.ceil(travel / max_motion)).astype(np.int64)
    alone = np.flatnonzero(sane & ~np.append(moving, False))  # sane sets whose own pose no motion samples
    total = int(counts.sum()) + len(alone)
    if total > max_samples:
        raise FieldError("joints", f"{n} joint sets", f"need {total} configurations checked at {max_motion} mm, "
                         f"more than max_samples = {max_samples}: split the plan or raise max_samples")
    block = max(1, CHUNK_ELEMENTS // max(1, len(cylinders)))
    ends = np.cumsum(counts)
    first: int | None = None
    least = math.inf
    for begin in range(0, int(ends[-1]) if len(ends) else 0, block):
        index = np.arange(begin, min(begin + block, int(ends[-1])))
        owner = np.searchsorted(ends, index, side="right")
        fraction = (index - (ends[owner] - counts[owner])) / counts[owner]
        q = a[owner] + fraction[:, None] * (b[owner] - a[owner])
        first, least = _measure(arm, q, owner, cylinders, first, least)
    for begin in range(0, len(alone), block):
        owner = alone[begin: begin + block]
        first, least = _measure(arm, joints[owner], owner, cylinders, first, least)
    return first, least, total


def _measure(arm, q, owner, cylinders, first, least):
    clearance = body_clearance(arm, q, cylinders)
    if clearance.size:
        least = min(least, float(clearance.min()))
        colliding = clearance <= 0.0
        if colliding.any():
            k = int(owner[colliding].min())
            first = k if first is None else min(first, k)
    return first, least


def _interpolate(arm: Arm, joints: np.ndarray, max_motion: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint-space samples along every motion, and the index of the set each motion starts from (all at once)."""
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
