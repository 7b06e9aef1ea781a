"""Beyond the paper: escaping the field's local minima through waypoints.

The paper claims the vector method has no local minima; it has
(``trap-near-core``). When progress stalls or the arm is blocked, the
corrected planner sets a temporary waypoint around the blocking cylinder (a
ring around it, over its top, or random nearby points, as in Barraquand and
Latombe's randomized path planner), reachable from the stall point in a
straight, proven-clear line, and the field heads for it.
"""

from __future__ import annotations

import math

import numpy as np

from . import collision, virtual_goal
from .run_state import RunState, floats


def escape(run: RunState) -> bool:
    """Pick a waypoint around the blocker, over it, or at random nearby, reachable in a clear straight line."""
    p_h = np.array(run.points[-1])
    if run.targets[-1][1] == "escape waypoint":
        run.targets.pop()  # a waypoint that led into another stall is dropped
    goal = np.array(run.targets[-1][0])
    candidates = escape_candidates(run, p_h, goal)
    if len(candidates) == 0:
        return False
    order = np.argsort(np.linalg.norm(candidates - goal, axis=-1) + 0.25 * np.linalg.norm(candidates - p_h, axis=-1))
    for k in order:
        c = candidates[k]
        if straight_line_clear(run, p_h, c):
            run.escapes += 1
            run.used_waypoints.append(c)
            run.targets.append((floats(c), "escape waypoint"))
            run.pending_events.append(f"escape waypoint {run.escapes} set")
            return True
    return False


def escape_candidates(run: RunState, p_h, goal) -> np.ndarray:
    """Waypoints to try: rings around the two nearest cylinders, over their tops, and 48 seeded random points."""
    p, arm = run.params, run.arm
    b = arm.workspace_bounds()
    groups = []
    if len(run.obstacles):
        gap = np.hypot(p_h[0] - run.obstacles[:, 0], p_h[1] - run.obstacles[:, 1]) - run.obstacles[:, 2]
        for i in np.argsort(gap)[:2]:
            x, y, radius, height = run.obstacles[i]
            angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
            over = height + max(p.ee_margin, p.arm_margin_z - arm.a3) + 10.0
            heights = {float(p_h[2]), float(goal[2])}
            if over <= b.z_max:
                heights.add(float(over))
            for ring in (radius + p.ee_margin + 0.5 * p.rho, radius + p.ee_margin + 1.5 * p.rho):
                for z in heights:
                    groups.append(np.column_stack([x + ring * np.cos(angles), y + ring * np.sin(angles),
                                                   np.full(angles.shape, z)]))
            if over <= b.z_max:
                groups.append(np.array([[p_h[0], p_h[1], over]]))
    groups.append(p_h + run.rng.uniform(-250, 250, size=(48, 3)) * np.array([1.0, 1.0, 0.5]))
    candidates = np.concatenate(groups)
    keep = arm.in_workspace(candidates) & virtual_goal.clears_core(arm, p_h, candidates)
    if len(run.obstacles):
        keep &= ~collision.body_hits(arm, arm.ik(candidates, check=False), run.obstacles, *p.margins).any(axis=-1)
    keep &= np.linalg.norm(candidates - p_h, axis=-1) > 2 * p.alpha_far
    for used in run.used_waypoints:
        keep &= np.linalg.norm(candidates - used, axis=-1) > 20.0
    return candidates[keep]


def straight_line_clear(run: RunState, a, b) -> bool:
    """Can the end effector move from a to b in a straight line, inside W, with the arm clear all along?

    The tests run cheapest first: the end effector's own line against the
    grown obstacles, then the arm body every sweep_spacing mm along the
    line (stopping at the first hit), then W.
    """
    p, g = run.params, run.geometry
    a3, b3 = floats(a), floats(b)
    d = (b3[0] - a3[0], b3[1] - a3[1], b3[2] - a3[2])
    for row in run.rows:
        if collision.entry_one(a3, d, row, p.ee_margin, p.ee_margin) is not None:
            return False
    length = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    n = max(2, int(math.ceil(length / p.sweep_spacing)) + 1)
    f, f_z, f_ee = run.margins
    for j in range(n):
        t = j / (n - 1)
        q = g.ik_one(a3[0] + t * d[0], a3[1] + t * d[1], a3[2] + t * d[2])
        body = collision.body_one(g, q[0], q[1], q[2])
        for row in run.rows:
            if collision.body_hits_one(body, row, f, f_z, f_ee):
                return False
    return g.segment_in_workspace(a3, b3)
