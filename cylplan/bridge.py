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
poses along the same motions again; where a tree edge came from a partial
extension, its middle poses were proven by the sweep, not at the full margins.
The random samples come from the run's seeded generator, so a seed gives one
bridge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import collision
from .arm import Arm


@dataclass(frozen=True)
class Proof:
    """What a pose and a motion must keep: the planner's margins and its motion proof."""

    margins: tuple[float, float, float]  #: (F, F_z, F_ee) for every pose
    sweep_margin: float                  #: mm, clearance at the motion samples
    sweep_spacing: float                 #: mm, largest body motion between two samples


def joint_scale(arm: Arm) -> np.ndarray:
    """Per-joint factors that turn (q1, q2, q3) into millimetres of end-effector motion (at most)."""
    return np.array([arm.workspace_bounds().r_outer, 1.0, 1.0])


def poses_keep_margins(arm: Arm, q: np.ndarray, obstacles: np.ndarray, proof: Proof) -> np.ndarray:
    """(M,) True where the pose q (M, 3) keeps the planner's margins from every obstacle."""
    if len(obstacles) == 0:
        return np.ones(len(q), dtype=bool)
    hits = np.asarray(collision.body_hits(arm, _with_q4(q), obstacles, *proof.margins).any(axis=-1))
    return np.logical_not(hits)


def first_bad_motion(arm: Arm, q: np.ndarray, obstacles: np.ndarray, proof: Proof) -> int | None:
    """Index k of the first motion q[k]→q[k+1] that fails the motion proof, or None."""
    return collision.first_motion_hit(arm, _with_q4(q), obstacles, proof.sweep_margin, proof.sweep_spacing)


def segment_poses(arm: Arm, q_a: np.ndarray, q_b: np.ndarray, step: float) -> np.ndarray:
    """Poses (K+1, 3) along the joint-space line q_a→q_b, no body point moving more than ``step`` between two."""
    motion = float(collision.max_body_motion(arm, _with_q4(q_a), _with_q4(q_b)))
    count = max(1, int(math.ceil(motion / step)))
    t = np.linspace(0.0, 1.0, count + 1)[:, None]
    poses = q_a + t * (q_b - q_a)
    poses[-1] = q_b  # exactly: the end is an accepted pose, compared by value
    return poses


def clear_prefix(arm: Arm, poses: np.ndarray, obstacles: np.ndarray, proof: Proof, exempt_last: bool) -> int:
    """How many poses of ``poses`` (the first is already accepted) can be walked in order, all proven clear.

    Returns k ≥ 1: poses[:k] are joined by proven motions, and every pose
    among them but the first (and the last, when ``exempt_last`` says it is an
    accepted pose too) keeps the margins.
    """
    keep = poses_keep_margins(arm, poses, obstacles, proof)
    keep[0] = True
    if exempt_last:
        keep[-1] = True
    usable = len(poses) if keep.all() else int(np.argmin(keep))
    if usable < 2:
        return 1
    bad = first_bad_motion(arm, poses[:usable], obstacles, proof)
    return usable if bad is None else bad + 1


def segment_clear(arm: Arm, q_a: np.ndarray, q_b: np.ndarray, obstacles: np.ndarray, proof: Proof,
                  step: float) -> np.ndarray | None:
    """The poses of the joint-space line q_a→q_b when all of it is proven clear (ends exempt), else None."""
    poses = segment_poses(arm, q_a, q_b, step)
    return poses if clear_prefix(arm, poses, obstacles, proof, exempt_last=True) == len(poses) else None


class _Tree:
    """An RRT: poses (scaled for nearest-neighbour search) and each pose's parent."""

    def __init__(self, chain: np.ndarray, scale: np.ndarray, capacity: int):
        """A tree whose first nodes are ``chain``: each pose the child of the one before (a path already proven)."""
        self.q = np.empty((max(capacity, 2 * len(chain)), 3))
        self.scaled = np.empty_like(self.q)
        self.parent = np.empty(len(self.q), dtype=int)
        self.scale = scale
        self.size = 0
        for k, q in enumerate(chain):
            self.add(q, k - 1)

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.size == len(self.q):
            grow = len(self.q)
            self.q = np.concatenate([self.q, np.empty((grow, 3))])
            self.scaled = np.concatenate([self.scaled, np.empty((grow, 3))])
            self.parent = np.concatenate([self.parent, np.empty(grow, dtype=int)])
        self.q[self.size], self.scaled[self.size], self.parent[self.size] = q, q * self.scale, parent
        self.size += 1
        return self.size - 1

    def nearest(self, q: np.ndarray) -> int:
        d = self.scaled[: self.size] - q * self.scale
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))

    def branch(self, k: int) -> list[np.ndarray]:
        """Poses from node k back to the root."""
        out = []
        while k >= 0:
            out.append(self.q[k])
            k = int(self.parent[k])
        return out


def rrt_connect(arm: Arm, obstacles: np.ndarray, start_chain, q_goal, proof: Proof, rng: np.random.Generator,
                iterations: int, step: float = 150.0, resolution: float = 12.0) -> np.ndarray | None:
    """A proven-clear joint path (K, 3) from start_chain[0] to q_goal by RRT-Connect, or None within ``iterations``.

    ``start_chain`` (M, 3) is a path already proven from its first pose (the
    field's path up to where it gave up): it seeds the start tree, so the
    bridge may leave from any pose the field visited, and the returned path
    begins with a prefix of it. Each iteration draws one pose uniformly inside
    the joint limits, extends one tree toward it by at most ``step`` (mm of
    end-effector motion), and pulls the other tree toward the new pose as far
    as proven clear (the "connect" heuristic); then the trees swap roles.
    Motions are checked with poses at most ``resolution`` mm apart.
    """
    scale = joint_scale(arm)
    low, high = arm.limits[:3, 0], arm.limits[:3, 1]
    chain = np.asarray(start_chain, dtype=float).reshape(-1, 3)
    q_goal = np.asarray(q_goal, dtype=float)[:3]
    if segment_clear(arm, chain[-1], q_goal, obstacles, proof, resolution) is not None:
        return np.vstack([chain, q_goal])
    from_start = _Tree(chain, scale, 256)
    trees = [from_start, _Tree(q_goal[None, :], scale, 256)]
    for _ in range(iterations):
        grow, other = trees
        sample = _sample(rng, low, high)
        new = _extend(arm, grow, sample, obstacles, proof, step, resolution, whole=False)
        if new is not None:
            reached = _extend(arm, other, grow.q[new], obstacles, proof, step, resolution, whole=True)
            if reached is not None and np.array_equal(other.q[reached], grow.q[new]):
                a, b = grow.branch(new)[::-1], other.branch(reached)[1:]
                path = np.array(a + b)
                return path if grow is from_start else path[::-1]
        trees.reverse()
    return None


def _sample(rng: np.random.Generator, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """A pose drawn inside the limits; one in four on a face of the limits box that passes obstacles.

    A cylindrical arm gets past a post by rising over it (q2 at its top) or by
    drawing its arm in short of it (q3 at its bottom): narrow slabs of joint
    space that uniform samples seldom hit, and that thin posts near the core
    make the only way through.
    """
    q = rng.uniform(low, high)
    face = rng.random()
    if face < 0.125:
        q[2] = low[2]
    elif face < 0.25:
        q[1] = high[1]
    return q


def _extend(arm: Arm, tree: _Tree, target: np.ndarray, obstacles: np.ndarray, proof: Proof, step: float,
            resolution: float, whole: bool) -> int | None:
    """Grow ``tree`` from its nearest node toward ``target``: by at most ``step``, or (``whole``) as far as clear.

    Returns the index of the last node added, or None when not even the first
    motion is clear. With ``whole`` the target itself is added when all of the
    way to it is clear (it is then an accepted pose of the other tree).
    """
    near = tree.nearest(target)
    start = tree.q[near]
    gap = float(np.linalg.norm((target - start) * tree.scale))
    if gap < 1e-9:
        return near
    end = target if whole or gap <= step else start + (target - start) * (step / gap)
    poses = segment_poses(arm, start, end, resolution)
    reaches_target = whole or gap <= step
    usable = clear_prefix(arm, poses, obstacles, proof, exempt_last=whole and reaches_target)
    if usable < 2:
        return None
    return tree.add(poses[usable - 1].copy(), near)  # one straight joint motion, proven pose by pose


def shortcut_joint_path(arm: Arm, path: np.ndarray, obstacles: np.ndarray, proof: Proof, rng: np.random.Generator,
                        tries: int, resolution: float = 12.0) -> np.ndarray:
    """Shorten a joint path by proven-clear straight joint motions between its poses.

    First a greedy pass from the start (each pose joined to the farthest pose
    it reaches in one clear motion), then ``tries`` random pairs, as in
    OMPL's path simplification.
    """
    poses = [np.asarray(q, dtype=float) for q in path]
    greedy = [poses[0]]
    i = 0
    while i < len(poses) - 1:
        for j in range(len(poses) - 1, i, -1):
            if j == i + 1 or segment_clear(arm, poses[i], poses[j], obstacles, proof, resolution) is not None:
                greedy.append(poses[j])
                i = j
                break
    poses = greedy
    for _ in range(tries):
        if len(poses) < 3:
            break
        i, j = sorted(int(k) for k in rng.choice(len(poses), size=2, replace=False))
        if j - i < 2:
            continue
        if segment_clear(arm, poses[i], poses[j], obstacles, proof, resolution) is not None:
            poses = poses[: i + 1] + poses[j:]
    return np.array(poses)


def densify(arm: Arm, path: np.ndarray, resolution: float) -> np.ndarray:
    """The joint path with poses inserted so that no body point moves more than ``resolution`` between two."""
    out = [path[0]]
    for q_a, q_b in zip(path[:-1], path[1:]):
        out.extend(segment_poses(arm, q_a, q_b, resolution)[1:])
    return np.array(out)


def _with_q4(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return np.concatenate([q, np.zeros(q.shape[:-1] + (1,))], axis=-1)
