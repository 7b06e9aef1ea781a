"""Beyond the paper: a joint-space RRT-Connect bridge where the field gives up.

The vector field of §3–§6 is fast and its paths are smooth, but it is not
complete: thin posts near the core make narrow passages its steps cannot
thread, and a goal that must be reached "the long way round" a wide q1 sector
may need more than one virtual goal (§4-4). When the corrected planner ends
``LOCAL_MINIMUM``, ``ARM_BLOCKED`` or ``NO_VIRTUAL_GOAL`` with its escapes
spent, this module bridges the last pose to the goal with
RRT-Connect (Kuffner and LaValle, ICRA 2000) in joint space.

Joint space suits this arm: its limits are a box, so every straight joint
motion between poses inside the limits stays inside W, core and sector
included, and no virtual goal is needed. q1 is scaled by the outer reach, so a
unit of every coordinate moves the end effector at most about one millimetre.

Every pose added to a tree keeps the planner's margins (corrected eq. 18–20,
``collision.body_hits``) and every motion passes the planner's motion proof
(``collision.first_motion_hit`` at ``sweep_margin``, samples ``sweep_spacing``
apart), so every motion is strictly clear. ``densify`` lays the returned path's
poses along the same motions again, at the same resolution; a tree edge that
came from a partial extension is tested again as ``densify`` will lay it, so
every pose of the returned path keeps the full margins too.
The random samples come from the run's seeded generator, so a seed gives one
bridge.

Like the field's step, the bridge runs on plain floats (``collision.*_one``,
``Arm.geometry``) with exact types, so that mypyc compiles it (setup.py): a
tree extension is a few dozen scalar tests, where numpy's per-call overhead
would cost ten times the maths. A ``Budget`` (the planner's time budget, or a
caller's cancel) ends the search between two iterations.
"""

from __future__ import annotations

import math

import numpy as np
from mypy_extensions import mypyc_attr

from . import collision
from .arm import Arm, ArmGeometry
from .budget import Budget
from .collision import Joints, Row


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: built by the planner and the tests
class Proof:
    """What a pose and a motion must keep: the planner's margins and its motion proof."""

    def __init__(self, margins: tuple[float, float, float], sweep_margin: float, sweep_spacing: float):
        self.margins = margins              #: (F, F_z, F_ee) for every pose
        self.sweep_margin = sweep_margin    #: mm, clearance at the motion samples
        self.sweep_spacing = sweep_spacing  #: mm, largest body motion between two samples

    def __repr__(self) -> str:
        return f"Proof(margins={self.margins}, sweep_margin={self.sweep_margin}, sweep_spacing={self.sweep_spacing})"


class _Checks:
    """A ``Proof`` over one scene, as typed fields for the inner loop."""

    def __init__(self, arm: Arm, obstacles: np.ndarray, proof: Proof):
        self.g: ArmGeometry = arm.geometry
        self.rows: list[Row] = [(float(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in np.asarray(obstacles)]
        margins = proof.margins
        self.f: float = float(margins[0])
        self.f_z: float = float(margins[1])
        self.f_ee: float = float(margins[2])
        self.sweep_margin: float = float(proof.sweep_margin)
        self.sweep_spacing: float = float(proof.sweep_spacing)
        self.sweep_reach: float = collision.hit_reach(self.sweep_margin, self.sweep_margin, self.sweep_margin)
        self.margin_reach: float = collision.hit_reach(self.f, self.f_z, self.f_ee)
        self.reach: float = max(self.margin_reach, self.sweep_reach)

    def near(self, poses: list[Joints]) -> list[Row]:
        """The obstacles a test along ``poses`` (one straight joint motion) could meet; the others are too far.

        No body point moves farther than ``max_body_motion`` of the whole
        motion from where it is at the first pose, so an obstacle farther than
        that plus the larger test's reach (``hit_reach``) from the first pose
        can meet neither a pose's margins nor a motion's sweep.
        """
        first = poses[0]
        span = collision.max_body_motion_one(self.g, first, poses[-1]) + self.reach
        body = collision.body_one(self.g, first[0], first[1], first[2])
        return [row for row in self.rows if collision.body_gap_one(body, row) <= span]

    def segment(self, a: Joints, b: Joints, step: float) -> list[Joints]:
        """Poses along the joint-space line a→b, no body point moving more than ``step`` between two; b exactly."""
        count = max(1, int(math.ceil(collision.max_body_motion_one(self.g, a, b) / step)))
        out: list[Joints] = [a]
        for j in range(1, count):
            t = j / count
            out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])))
        out.append(b)  # exactly: the end is an accepted pose, compared by value
        return out

    def clear_prefix(self, poses: list[Joints], exempt_last: bool) -> int:
        """How many poses of ``poses`` (the first already accepted) can be walked in order, all proven clear.

        Returns k ≥ 1: poses[:k] are joined by proven motions, and every pose
        among them but the first (and the last, when ``exempt_last`` says it is
        an accepted pose too) keeps the margins.
        """
        rows = self.near(poses)
        g, n = self.g, len(poses)
        usable = n
        gaps: list[float] = []  # per pose, a lower bound on the body's distance to the obstacles
        for k in range(n):
            q = poses[k]
            body = collision.body_one(g, q[0], q[1], q[2])
            tested = 0 < k and not (k == n - 1 and exempt_last)
            least, hit = math.inf, False
            for row in rows:
                gap = collision.body_gap_one(body, row)
                least = min(least, gap)
                if tested and gap <= self.margin_reach and collision.body_hits_one(body, row, self.f, self.f_z,
                                                                                   self.f_ee):
                    hit = True
                    break
            if hit:
                usable = k
                break
            gaps.append(least)
        if usable < 2:
            return 1
        # The motion proof where a motion may come within reach (collision.suspect_motions, from the gaps above).
        for k in range(usable - 1):
            a, b = poses[k], poses[k + 1]
            if min(gaps[k], gaps[k + 1]) <= 0.5 * collision.max_body_motion_one(g, a, b) + self.sweep_reach:
                if collision.motion_meets(g, a, b, rows, self.sweep_margin, self.sweep_spacing):
                    return k + 1
        return usable

    def segment_clear(self, a: Joints, b: Joints, step: float) -> bool:
        """Is all of the joint-space line a→b proven clear (its ends exempt from the margins)?"""
        poses = self.segment(a, b, step)
        return self.clear_prefix(poses, True) == len(poses)


def joint_scale(arm: Arm) -> np.ndarray:
    """Per-joint factors that turn (q1, q2, q3) into millimetres of end-effector motion (at most)."""
    return np.array([arm.workspace_bounds().r_outer, 1.0, 1.0])


def segment_poses(arm: Arm, q_a: np.ndarray, q_b: np.ndarray, step: float) -> np.ndarray:
    """Poses (K+1, 3) along the joint-space line q_a→q_b, no body point moving more than ``step`` between two."""
    checks = _Checks(arm, np.zeros((0, 4)), Proof((0.0, 0.0, 0.0), 1.0, 1.0))
    return np.array(checks.segment(_joints(q_a), _joints(q_b), step))


def segment_clear(arm: Arm, q_a: np.ndarray, q_b: np.ndarray, obstacles: np.ndarray, proof: Proof,
                  step: float) -> np.ndarray | None:
    """The poses of the joint-space line q_a→q_b when all of it is proven clear (ends exempt), else None."""
    checks = _Checks(arm, obstacles, proof)
    poses = checks.segment(_joints(q_a), _joints(q_b), step)
    return np.array(poses) if checks.clear_prefix(poses, True) == len(poses) else None


class _Tree:
    """An RRT: poses and each pose's parent; distances scaled so that a unit of each joint is about 1 mm.

    The nearest node is found by a scan of all of them: compiled, a few
    nanoseconds a node, faster at the sizes a bridge reaches within its budget
    than the cells or k-d trees that would avoid the scan (measured).
    """

    def __init__(self, chain: list[Joints], q1_scale: float):
        """A tree whose first nodes are ``chain``: each pose the child of the one before (a path already proven)."""
        self.q: list[Joints] = []
        self.parent: list[int] = []
        self.q1_scale: float = q1_scale
        for k, q in enumerate(chain):
            self.add(q, k - 1)

    def add(self, q: Joints, parent: int) -> int:
        self.q.append(q)
        self.parent.append(parent)
        return len(self.q) - 1

    def gap(self, a: Joints, b: Joints) -> float:
        d0 = (b[0] - a[0]) * self.q1_scale
        return math.sqrt(d0 * d0 + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]))

    def nearest(self, q: Joints) -> int:
        s = self.q1_scale
        best, at = math.inf, 0
        k = 0
        for p in self.q:
            d0 = (p[0] - q[0]) * s
            d1 = p[1] - q[1]
            d2 = p[2] - q[2]
            d = d0 * d0 + d1 * d1 + d2 * d2
            if d < best:
                best, at = d, k
            k += 1
        return at

    def branch(self, k: int) -> list[Joints]:
        """Poses from node k back to the root."""
        out: list[Joints] = []
        while k >= 0:
            out.append(self.q[k])
            k = self.parent[k]
        return out


def rrt_connect(arm: Arm, obstacles: np.ndarray, start_chain, q_goal, proof: Proof, rng: np.random.Generator,
                iterations: int, step: float = 150.0, resolution: float = 12.0,
                budget: Budget | None = None) -> np.ndarray | None:
    """A proven-clear joint path (K, 3) from start_chain[0] to q_goal by RRT-Connect, or None within ``iterations``.

    ``start_chain`` (M, 3) is a path already proven from its first pose (the
    field's path up to where it gave up): it seeds the start tree, so the
    bridge may leave from any pose the field visited, and the returned path
    begins with a prefix of it. Each iteration draws one pose uniformly inside
    the joint limits, extends one tree toward it by at most ``step`` (mm of
    end-effector motion), and pulls the other tree toward the new pose as far
    as proven clear (the "connect" heuristic); then the trees swap roles.
    Motions are checked with poses at most ``resolution`` mm apart. A spent
    ``budget`` ends the search with None (``budget.reason`` says why).
    """
    checks = _Checks(arm, obstacles, proof)
    scale = float(joint_scale(arm)[0])
    low, high = _joints(arm.limits[:3, 0]), _joints(arm.limits[:3, 1])
    chain = [_joints(q) for q in np.asarray(start_chain, dtype=float).reshape(-1, 3)]
    goal = _joints(q_goal)
    if checks.segment_clear(chain[-1], goal, resolution):
        return np.array(chain + [goal])
    from_start = _Tree(chain, scale)
    grow, other = from_start, _Tree([goal], scale)
    for _ in range(iterations):
        if budget is not None and budget.spent():
            return None
        sample = _sample(rng, low, high)
        new = _extend(checks, grow, sample, step, resolution, False)
        if new >= 0:
            reached = _extend(checks, other, grow.q[new], step, resolution, True)
            if reached >= 0 and other.q[reached] == grow.q[new]:
                a, b = grow.branch(new)[::-1], other.branch(reached)[1:]
                path = np.array(a + b)
                return path if grow is from_start else path[::-1]
        grow, other = other, grow
    return None


def _sample(rng: np.random.Generator, low: Joints, high: Joints) -> Joints:
    """A pose drawn inside the limits; one in four on a face of the limits box that passes obstacles.

    A cylindrical arm gets past a post by rising over it (q2 at its top) or by
    drawing its arm in short of it (q3 at its bottom): narrow slabs of joint
    space that uniform samples seldom hit, and that thin posts near the core
    make the only way through. (Four numbers in one draw: a draw costs more
    than the arithmetic.)
    """
    u = rng.random(4).tolist()
    q1 = low[0] + (high[0] - low[0]) * float(u[0])
    q2 = low[1] + (high[1] - low[1]) * float(u[1])
    q3 = low[2] + (high[2] - low[2]) * float(u[2])
    face = float(u[3])
    if face < 0.125:
        q3 = low[2]
    elif face < 0.25:
        q2 = high[1]
    return (q1, q2, q3)


def _extend(checks: _Checks, tree: _Tree, target: Joints, step: float, resolution: float, whole: bool) -> int:
    """Grow ``tree`` from its nearest node toward ``target``: by at most ``step``, or (``whole``) as far as clear.

    Returns the index of the last node added, or -1 when not even the first
    motion is clear. With ``whole`` the target itself is added when all of the
    way to it is clear (it is then an accepted pose of the other tree).
    """
    near = tree.nearest(target)
    start = tree.q[near]
    gap = tree.gap(start, target)
    if gap < 1e-9:
        return near
    if whole or gap <= step:
        end = target
    else:
        f = step / gap
        end = (start[0] + (target[0] - start[0]) * f, start[1] + (target[1] - start[1]) * f,
               start[2] + (target[2] - start[2]) * f)
    poses = checks.segment(start, end, resolution)
    usable = checks.clear_prefix(poses, whole)
    while 2 <= usable < len(poses):  # a partial extension: ``densify`` will lay its own poses start→node, test those
        node = poses[usable - 1]
        again = checks.segment(start, node, resolution)
        if checks.clear_prefix(again, False) == len(again):
            break
        usable -= 1
    if usable < 2:
        return -1
    return tree.add(poses[usable - 1], near)  # one straight joint motion, proven pose by pose


def shortcut_joint_path(arm: Arm, path: np.ndarray, obstacles: np.ndarray, proof: Proof, rng: np.random.Generator,
                        tries: int, resolution: float = 12.0, budget: Budget | None = None) -> np.ndarray:
    """Shorten a joint path by proven-clear straight joint motions between its poses.

    First a greedy pass from the start (each pose joined to the farthest pose
    it reaches in one clear motion), then ``tries`` random pairs, as in
    OMPL's path simplification. A spent ``budget`` stops it where it is (the
    path is then shortened less, never less safe).
    """
    checks = _Checks(arm, obstacles, proof)
    poses = [_joints(q) for q in np.asarray(path, dtype=float)]
    greedy = [poses[0]]
    i = 0
    while i < len(poses) - 1:
        for j in range(len(poses) - 1, i, -1):
            if j == i + 1 or ((budget is None or not budget.spent()) and checks.segment_clear(poses[i], poses[j],
                                                                                                resolution)):
                greedy.append(poses[j])
                i = j
                break
    poses = greedy
    for _ in range(tries):
        if len(poses) < 3 or (budget is not None and budget.spent()):
            break
        pair = rng.choice(len(poses), size=2, replace=False)
        i, j = sorted([int(pair[0]), int(pair[1])])
        if j - i < 2:
            continue
        if checks.segment_clear(poses[i], poses[j], resolution):
            poses = poses[: i + 1] + poses[j:]
    return np.array(poses)


def densify(arm: Arm, path: np.ndarray, resolution: float) -> np.ndarray:
    """The joint path with poses inserted so that no body point moves more than ``resolution`` between two."""
    checks = _Checks(arm, np.zeros((0, 4)), Proof((0.0, 0.0, 0.0), 1.0, 1.0))
    joints = [_joints(q) for q in np.asarray(path, dtype=float)]
    out: list[Joints] = [joints[0]]
    for a, b in zip(joints[:-1], joints[1:]):
        out.extend(checks.segment(a, b, resolution)[1:])
    return np.array(out)


def _joints(q) -> Joints:
    return (float(q[0]), float(q[1]), float(q[2]))
