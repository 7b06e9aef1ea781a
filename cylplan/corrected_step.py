"""§3–§5, corrected: one step of the field, proven clear before it is taken.

The step reads as the paper's pipeline, each equation corrected (ERRATA.md):
attract toward the target (eq. 6), the obstacles in the cone (eq. 22), the
exact contact of the end effector's line with each grown cylinder (eq. 15–17),
their repel vectors along the surface normal (corrected eq. 7–10), the step
size (eq. 12), the step (eq. 11, "+ P_h"), saturated into W and pushed out of
any grown obstacle; then the arm at the new point (eq. 18–20), lifted or
dropped with q2 when it would collide (eq. 21), and the whole motion proven
clear (``motion_clear``) before the pose is appended.

The inner loop runs on plain floats (``collision.*_one``, ``Arm.geometry``):
among a handful of obstacles numpy's per-call overhead would cost ten times
the maths. Its types are exact so that mypyc can compile it (setup.py); it
also runs as is.
"""

from __future__ import annotations

import math

import numpy as np

from . import collision
from .collision import Body, Joints, Vec3, distance3, hypot2
from .run_state import RunState


def corrected_step(run: RunState, target: Vec3) -> str:
    """One corrected step from P_h toward ``target`` (eq. 6–12, 15–22): "moved", "arrived", "blocked" or "stalled".

    The step's vectors go to the trace (``run.record``); the pose, when the
    motion to it is proven clear, to the path (``move_to``).
    """
    a, q_h = run.points[-1], run.q[-1]
    d = (target[0] - a[0], target[1] - a[1], target[2] - a[2])  # attract vector P_h→P_g (eq. 6)
    distance = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    unit = (d[0] / distance, d[1] / distance, d[2] / distance)
    selected: list[int] = []
    repels: list[tuple[int, Vec3]] = []
    contacts: list[float] = []
    rx, ry, rz = unit  # resultant R (eq. 10), starting from the unit attract vector
    reach = run.rho + run.ee_margin  # an obstacle farther than this can neither repel nor shorten the step
    nearest = math.inf
    for i, gap in ee_near(run, a, reach):
        nearest = min(nearest, gap)
        row = run.rows[i]
        if not collision.cone_one(a, d, row, run.cone_half_angle, run.ee_margin):  # eq. (22)
            continue
        selected.append(i)
        entry = collision.entry_one(a, d, row, run.ee_margin, run.ee_margin)  # eq. (15)-(17), exact
        if entry is None:
            continue
        t, normal = entry
        d_a = t * distance  # eq. (9)
        contacts.append(d_a)
        nearest = min(nearest, d_a)
        if d_a <= run.rho:  # corrected eq. (7)-(8): along the normal, weight k_rep(rho/D_a - 1)
            w = run.k_rep * (run.rho / max(d_a, 1e-9) - 1.0)
            repels.append((i, (w * normal[0], w * normal[1], w * normal[2])))
            rx, ry, rz = rx + w * normal[0], ry + w * normal[1], rz + w * normal[2]
    alpha = run.alpha_near if nearest <= run.rho else run.alpha_far  # eq. (12)
    run.record(a, target, unit, repels, (rx, ry, rz), alpha, selected)
    length = math.sqrt(rx * rx + ry * ry + rz * rz)
    q_c: Joints | None = None
    candidate: Vec3 | None = target
    if distance <= alpha and not contacts:
        pass
    elif length < 1e-9:
        run.event("resultant vanished")
        return "stalled"
    else:  # eq. (11) with "+ P_h"
        stepped, q_stepped = run.saturate((a[0] + alpha * rx / length, a[1] + alpha * ry / length,
                                             a[2] + alpha * rz / length))
        candidate, q_c = push_out(run, stepped, q_stepped)
    if candidate is None:
        return "blocked"
    return move_to(run, q_h, candidate, q_c, candidate == target)


def ee_near(run: RunState, a: Vec3, within: float) -> list[tuple[int, float]]:
    """(i, distance) of the obstacles within ``within`` of P_h = ``a``, in index order.

    The distance is to the solid cylinder, from above or the side; it moves
    by no more than P_h does, so the bounds kept in ``ee_bounds`` rule most
    obstacles out without measuring them.
    """
    near: list[tuple[int, float]] = []
    stored, odometer = run.ee_bounds.stored, run.ee_odometer
    for i in run.ee_bounds.suspects(odometer, within):
        x, y, radius, height = run.rows[i]
        gap_xy = hypot2(a[0] - x, a[1] - y) - radius
        above = a[2] - height
        gap = hypot2(gap_xy, above) if gap_xy > 0 and above > 0 else max(max(gap_xy, above), 0.0)
        stored[i] = gap + odometer
        if gap <= within:
            near.append((i, gap))
    return near


def move_to(run: RunState, q_h: Joints, candidate: Vec3, q_c: Joints | None, final: bool) -> str:
    """Take the step to ``candidate``, lifting or dropping q2 first when the arm would collide (eq. 21)."""
    g = run.geometry
    if q_c is None:
        q_ik = g.ik_one(candidate[0], candidate[1], candidate[2])
        q_c = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
    # The target itself was validated at zero margin; the margins are for the way there.
    margins = (0.0, 0.0, 0.0) if final else run.margins
    motion = collision.max_body_motion_one(g, q_h, q_c)
    odometer = run.body_odometer + motion
    body, gaps = body_gaps(run, q_c, odometer, max(run.hit_reach, 0.5 * motion + run.sweep_margin + motion))
    hit = -1
    for i, gap in gaps:
        if (gap <= run.hit_reach or not run.cull) and collision.body_hits_one(
                body, run.rows[i], margins[0], margins[1], margins[2]):
            hit = i
            break
    if hit >= 0:
        stored = run.body_bounds.stored
        escape = collision.q2_escape_one(g, q_h, q_c, run.rows, run.q2_step, run.rng, run.margins,
                                         [s - odometer - motion for s in stored], [s - odometer for s in stored])
        if escape is None:
            run.body_odometer = odometer + motion  # there and back
            return "blocked"
        delta, i = escape
        sign = "+" if delta > 0 else "-"
        run.event(f"arm collision with obstacle {hit}: q2 {sign}{i}u")
        q_h = (q_h[0], q_h[1] + delta, q_h[2])
        run.append(g.fk_one(q_h[0], q_h[1], q_h[2]), q_h, odometer + motion + abs(delta))  # back from q_c, then the lift
        run.clearance_of_last = run.least_margin  # q2_escape checked the lifted pose with the margins
        q_c = (q_c[0], q_c[1] + delta, q_c[2])
        candidate = g.fk_one(q_c[0], q_c[1], q_c[2])
        final = False
        motion = collision.max_body_motion_one(g, q_h, q_c)
        odometer = run.body_odometer + motion
        body, gaps = body_gaps(run, q_c, odometer, 0.5 * motion + run.sweep_margin + motion)
    clear_by = min(min(margins[0], margins[1]), margins[2])  # both ends passed body_hits with at least this clearance
    if not motion_clear(run, q_h, q_c, motion, gaps, min(clear_by, run.clearance_of_last)):
        run.body_odometer = odometer + motion
        return "blocked"
    run.append(candidate, q_c, odometer)
    run.clearance_of_last = clear_by
    return "arrived" if final else "moved"


def body_gaps(run: RunState, q: Joints, odometer: float, within: float) -> tuple[Body, list[tuple[int, float]]]:
    """The body at q, and (i, distance) of the obstacles whose distance may be ≤ ``within``, measured.

    ``odometer`` is the body odometer at q; obstacles whose bound rules
    them out are left unmeasured.
    """
    body = collision.body_one(run.geometry, q[0], q[1], q[2])
    gaps: list[tuple[int, float]] = []
    stored = run.body_bounds.stored
    for i in run.body_bounds.suspects(odometer, within):
        gap = collision.body_gap_one(body, run.rows[i])
        stored[i] = gap + odometer
        gaps.append((i, gap))
    return body, gaps


def motion_clear(run: RunState, q_a: Joints, q_b: Joints, motion: float, gaps_b: list[tuple[int, float]],
                  known_clearance: float) -> bool:
    """Is the joint-space motion q_a→q_b clear? Cheap when both ends are far enough from everything.

    No body point moves more than ``motion`` (``max_body_motion``) along
    the way, so every intermediate pose is within half of it of an end
    pose: if both ends keep that much clearance (plus sweep_margin), the
    motion does. ``known_clearance`` is what the end poses are already known
    to keep. Otherwise the distances at q_b (``gaps_b``, every obstacle
    within needed + motion of it) are used, and at q_a measured where they
    could be short (an obstacle farther than needed + motion from q_b is
    farther than needed from q_a); failing that the body is sampled every
    sweep_spacing mm.
    """
    arm = run.arm
    needed = 0.5 * motion + run.sweep_margin
    if needed < known_clearance:
        return True
    body_a: Body | None = None
    for i, gap_b in gaps_b:
        if gap_b > needed + motion and run.cull:
            continue
        if body_a is None:
            body_a = collision.body_one(run.geometry, q_a[0], q_a[1], q_a[2])
        if gap_b <= needed or collision.body_gap_one(body_a, run.rows[i]) <= needed:
            return not collision.motion_hits(arm, np.array(q_a + (0.0,)), np.array(q_b + (0.0,)),
                                             run.obstacles, run.sweep_margin, run.sweep_spacing)
    return True


def push_out(run: RunState, point: Vec3, q: Joints) -> tuple[Vec3 | None, Joints | None]:
    """Move a point that landed inside a grown obstacle onto its surface (the nearer face).

    Returns the point and its joints, or (None, None) when it stays inside.
    """
    margin = run.params.ee_margin
    reach = math.sqrt(2.0) * margin + 1e-6  # inside the grown cylinder means within this of the solid one
    a = run.points[-1]
    for attempt in range(4):
        moved = distance3(point, a)
        inside = -1
        for i in run.ee_bounds.suspects(run.ee_odometer + moved, reach):
            if _inside(point, run.rows[i], margin):
                inside = i
                break
        if inside < 0:
            return point, q
        if attempt == 3:
            return None, None
        x, y, radius, height = run.rows[inside]
        radius, top = radius + margin + 1e-6, height + margin + 1e-6
        ox, oy = point[0] - x, point[1] - y
        d = hypot2(ox, oy)
        if top - point[2] < radius - d:
            point = (point[0], point[1], top)
        elif d > 1e-12:
            point = (x + ox / d * radius, y + oy / d * radius, point[2])
        else:
            point = (x + radius, y, point[2])
        point, q = run.saturate(point)
    return None, None


def _inside(point, row, margin: float) -> bool:
    """Eq. (31) with the floor, for one point and one obstacle grown by ``margin``."""
    x, y, radius, height = row
    dx, dy = point[0] - x, point[1] - y
    r = radius + margin
    return dx * dx + dy * dy <= r * r and 0.0 <= point[2] <= height + margin
