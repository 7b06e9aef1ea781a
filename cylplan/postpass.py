"""Beyond the paper: what runs after the field loop (corrected mode).

Where the field reaches a dead end (escapes spent, or no virtual goal toward
the target), a joint-space RRT-Connect bridge (``bridge``) joins the path the
field found to the goal, held to the same margins and motion proof
(``bridge_to_goal``). A reached path is then shortened (``shortcut``): from
each corner to the farthest later corner a straight line proven clear by the
same tests as a field step replaces the field's way round; then each corner
left is cut by a proven chord (``smooth``).
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from . import bridge, collision
from .collision import Joints, Vec3, distance3
from .run_state import RunState, floats

#: mm: how far the corners the shortcut pass starts from may lie from the path.
SHORTCUT_TOLERANCE: Final = 1.0
#: Straight lines the shortcut pass may test on one path.
MAX_SHORTCUT_TRIES: Final = 2000
#: Chords the smoothing step may test on one path, and across one corner (each half as long as the one before).
MAX_SMOOTHING_TRIES: Final = 400
SMOOTHING_TRIES_PER_CORNER: Final = 2
#: Random pairs tried when shortening a bridge in joint space (after a greedy pass).
BRIDGE_SHORTCUT_TRIES: Final = 60
#: mm: the bridge's poses lie alpha_far apart, clamped to this range.
BRIDGE_RESOLUTION: Final = (2.0, 50.0)


def bridge_to_goal(run: RunState) -> int:
    """Join the field's path to the goal by RRT-Connect in joint space; the poses added (0: none found).

    The bridge may leave from any pose the field visited (its whole path
    seeds RRT-Connect's start tree); the field's path is kept up to there.
    A spent time budget ends the search with no bridge (``run.budget.reason`` says so).
    """
    goal = run.scene.goal
    q_goal = run.arm.ik(goal)
    proof = bridge.Proof(run.margins, run.sweep_margin, run.sweep_spacing)
    chain = np.array(run.q)
    # Poses one field step apart, within bounds that keep the bridge's cost and size sane at any alpha_far.
    resolution = min(max(run.alpha_far, BRIDGE_RESOLUTION[0]), BRIDGE_RESOLUTION[1])
    path = bridge.rrt_connect(run.arm, run.obstacles, chain, q_goal, proof, run.rng,
                              run.params.bridge_iterations, resolution=resolution, budget=run.budget)
    if path is None:
        return 0
    kept = 1
    while kept < min(len(path), len(chain)) and np.array_equal(path[kept], chain[kept]):
        kept += 1
    run.points, run.q = run.points[:kept], run.q[:kept]
    path = bridge.shortcut_joint_path(run.arm, path[kept - 1:], run.obstacles, proof, run.rng,
                                      BRIDGE_SHORTCUT_TRIES, resolution=resolution, budget=run.budget)
    dense = bridge.densify(run.arm, path, resolution)
    g = run.geometry
    for row in dense[1:].tolist():
        q: Joints = (float(row[0]), float(row[1]), float(row[2]))
        run.points.append(g.fk_one(q[0], q[1], q[2]))
        run.q.append(q)
    run.points[-1] = floats(goal)
    return len(dense) - 1


def shortcut(run: RunState) -> int:
    """Replace runs of the finished path by straight lines, each proven clear; the number of lines.

    The path is reduced to its corners (``corner_indices``); from each corner the
    farthest later corner joined by a proven line (``proven_line``) is
    taken, else the path to the next corner is kept as it was. At most
    ``MAX_SHORTCUT_TRIES`` lines are tested.
    """
    points, poses = run.points, run.q
    if len(points) < 3:
        return 0
    corners = corner_indices(points, SHORTCUT_TOLERANCE)
    out_points: list[Vec3] = [points[0]]
    out_poses: list[Joints] = [poses[0]]
    a, made, tries = 0, 0, 0
    while a < len(corners) - 1:
        line: tuple[list[Vec3], list[Joints]] | None = None
        b = len(corners) - 1
        while b > a + 1 and tries < MAX_SHORTCUT_TRIES and not run.budget.spent():
            tries += 1
            line = proven_line(run, corners[a], corners[b])
            if line is not None:
                break
            b -= 1
        if line is not None:
            out_points.extend(line[0][1:])
            out_poses.extend(line[1][1:])
            made += 1
            a = b
        else:
            i, j = corners[a], corners[a + 1]
            out_points.extend(points[i + 1: j + 1])
            out_poses.extend(poses[i + 1: j + 1])
            a += 1
    run.points, run.q = out_points, out_poses
    return made


def smooth(run: RunState) -> int:
    """Cut the corners of a shortened path by proven chords; the number of corners cut.

    Each corner b of the path (``corner_indices``), between corners a and c,
    is replaced by the chord from the path point m points before it to the
    one m points after it, m first as large as a and c allow, then half that
    (``SMOOTHING_TRIES_PER_CORNER`` tries), when the chord is proven clear
    (``proven_line``, the same standard as a field step). A chord across a corner is shorter
    than the two sides it replaces, so the path only shortens. The corners
    are taken from the goal back, so that the indices before them stay valid.
    """
    if len(run.points) < 3:
        return 0
    corners = corner_indices(run.points, SHORTCUT_TOLERANCE)
    cut, tries = 0, 0
    for n in range(len(corners) - 2, 0, -1):
        a, b, c = corners[n - 1], corners[n], corners[n + 1]
        m = min(b - a, c - b, len(run.points) - 1 - b)  # a cut after this corner may have shortened the path
        for _ in range(SMOOTHING_TRIES_PER_CORNER):
            if m < 1 or tries >= MAX_SMOOTHING_TRIES or run.budget.spent():
                break
            tries += 1
            line = proven_line(run, b - m, b + m)
            if line is not None:
                run.points = run.points[: b - m] + line[0] + run.points[b + m + 1:]
                run.q = run.q[: b - m] + line[1] + run.q[b + m + 1:]
                cut += 1
                break
            m //= 2
    return cut


def proven_line(run: RunState, i: int, j: int) -> tuple[list[Vec3], list[Joints]] | None:
    """Points and poses of the straight line from path point i to j, when it is proven clear; else None.

    The same standard as a field step: poses at most alpha_far apart keep
    the margins, every motion between them passes the motion proof, and the
    line stays in W. The end effector's own line is tested first: cheapest.
    """
    g = run.geometry
    a, b = run.points[i], run.points[j]
    d = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
    for row in run.rows:
        if collision.entry_one(a, d, row, run.ee_margin, run.ee_margin) is not None:
            return None
    if not g.segment_in_workspace(a, b):
        return None
    count = max(1, int(math.ceil(math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / run.alpha_far)))
    f, f_z, f_ee = run.margins
    points: list[Vec3] = [a]
    poses: list[Joints] = [run.q[i]]
    for k in range(1, count):
        t = k / count
        q_ik = g.ik_one(a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2])
        q = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
        body = collision.body_one(g, q[0], q[1], q[2])
        for row in run.rows:
            if collision.body_hits_one(body, row, f, f_z, f_ee):
                return None
        points.append(g.fk_one(q[0], q[1], q[2]))
        poses.append(q)
    points.append(b)
    poses.append(run.q[j])
    margin = run.sweep_margin
    for k in collision.suspect_motions(g, poses, run.rows, collision.hit_reach(margin, margin, margin)):
        if collision.motion_meets(g, poses[k], poses[k + 1], run.rows, margin, run.sweep_spacing):
            return None
    return points, poses


def corner_indices(points: list[Vec3], tolerance: float) -> list[int]:
    """Indices of the points a polyline within ``tolerance`` mm of the path needs (Douglas–Peucker), in order."""
    n = len(points)
    keep = [False] * n
    keep[0] = keep[n - 1] = True
    stack: list[tuple[int, int]] = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = points[i], points[j]
        d = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
        length_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        worst, at = -1.0, i + 1
        for k in range(i + 1, j):
            p = points[k]
            t = 0.0
            if length_sq > 0.0:
                t = min(max(((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / length_sq, 0.0), 1.0)
            gap = distance3(p, (a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]))
            if gap > worst:
                worst, at = gap, k
        if worst > tolerance:
            keep[at] = True
            stack.append((i, at))
            stack.append((at, j))
    return [k for k in range(n) if keep[k]]
