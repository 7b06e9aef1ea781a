"""§4 Collision detections: the end effector (eq. 15–17), the arm (eq. 18–21), the cones (eq. 22–23).

Symbols: P_h the end effector, P_g the goal, P_ro (or P_rO) an obstacle's
reference point at the centre of its base, P_C the point of the line P_h P_g
nearest to P_ro, P_o the predicted contact point, P_rh the point a3 above P_h
where the horizontal arm ends, P_o2 frame 2's origin where it starts, F the
arm margin (the paper's scalar in R_Ovi = R_i + F), u the q2 step of eq. (21).

Each printed computation is kept as a ``*_paper`` function so the errata can be
shown on live numbers; the planner's default mode uses the exact versions:

* eq. (16)'s P_C is dimensionally wrong and its angle is the supplement; and
  testing only P_C ∈ Ō_i misses most real hits, because P_ro sits at z = 0
  (errata items 14, 15). ``segment_entry`` intersects the segment with the
  cylinder exactly and returns the entry point and the outward normal there.
* eq. (20) puts the arm at z_h, but it runs at z_rh = z_h + a3, so D_real is
  inflated by 160–280 mm and misses every arm collision (errata item 19); it is
  also a distance to the infinite arm line (item 20). ``body_hits`` tests the
  finite segment P_o2→P_rh and the gripper drop P_rh→P_h.
* eq. (22) measures the angle to the base point only and misses obstacles that
  the motion does hit (item 17); ``ee_cone_select`` subtracts each obstacle's
  angular radius in top view, so it never drops an obstacle the segment hits.
"""

from __future__ import annotations

import math

import numpy as np

from . import obstacles as obs
from .arm import Arm, ArmGeometry

# ------------------------------------------------------- end-effector (4-2)


def foot_point_paper(p_h, p_g, p_ro) -> dict:
    """Eq. (16) as printed, with "D" read as D_Og: D_hg, D_Og, theta, D_Cg, D_CO and P_C.

    theta is taken between P_h→P_g and P_g→P_ro, as printed (the supplement of
    the angle at P_g), and P_C = (X_g + X_h)·D_Cg/D_hg, as printed.
    """
    p_h, p_g, p_ro = (np.asarray(v, dtype=float) for v in (p_h, p_g, p_ro))
    d_hg = float(np.linalg.norm(p_g - p_h))
    d_og = float(np.linalg.norm(p_g - p_ro))
    theta = _angle(p_g - p_h, p_ro - p_g)
    d_cg = d_og * math.cos(theta)
    d_co = d_og * math.sin(theta)
    p_c = (p_g + p_h) * d_cg / d_hg
    return {"D_hg": d_hg, "D_Og": d_og, "theta": theta, "D_Cg": d_cg, "D_CO": d_co, "P_C": p_c}


def foot_point(p_h, p_g, p_ro) -> np.ndarray:
    """Corrected eq. (16): P_C = X_g + (X_h − X_g)·D_Cg/D_hg, the point of segment P_h P_g nearest P_ro.

    With theta measured at P_g between P_g→P_h and P_g→P_ro this is
    h + t*(g − h), t* = (P_ro − h)·(g − h)/|g − h|^2, clamped to the segment.
    """
    p_h, p_g, p_ro = (np.asarray(v, dtype=float) for v in (p_h, p_g, p_ro))
    d = p_g - p_h
    t = float(np.clip(np.dot(p_ro - p_h, d) / np.dot(d, d), 0.0, 1.0))
    return p_h + t * d


def walk_to_contact_paper(p_c, p_h, inside, dt: float = 0.01) -> np.ndarray | None:
    """Eq. (17): walk from P_C toward P_h in t-steps of 0.01 while inside Ō_i; the last inside point is P_o.

    The paper prints ΔX_hc = X_g − X_C, which walks away from P_h; its own text
    ("the line that extends between P_C & P_h") needs X_h − X_C (errata item 16).
    ``inside`` is a function point -> bool. Returns None when P_C is not inside.
    """
    p_c, p_h = np.asarray(p_c, dtype=float), np.asarray(p_h, dtype=float)
    if not inside(p_c):
        return None
    last_inside = p_c
    for k in range(1, int(round(1.0 / dt)) + 1):
        point = p_c + (p_h - p_c) * (k * dt)
        if not inside(point):
            return last_inside
        last_inside = point
    return last_inside


def segment_entry(p_h, p_g, obstacle_array: np.ndarray, margin: float = 0.0, margin_z: float | None = None):
    """Exact first contact of the motion P_h→P_g with each grown cylinder (replaces eq. 16–17).

    Returns ``(t, p_o, normal)``: for each of the N obstacles the segment
    parameter of entry (``inf`` where the segment misses), the entry point P_o
    (N, 3) and the outward unit normal of the grown cylinder there (N, 3).
    A start already inside gives t = 0 and the normal of the nearest face.
    """
    margin_z = margin if margin_z is None else margin_z
    a = np.asarray(p_h, dtype=float)
    d = np.asarray(p_g, dtype=float) - a
    cx, cy = obstacle_array[:, 0], obstacle_array[:, 1]
    radius = obstacle_array[:, 2] + margin
    top = obstacle_array[:, 3] + margin_z
    ox, oy = a[0] - cx, a[1] - cy
    qa = d[0] * d[0] + d[1] * d[1]
    qb = ox * d[0] + oy * d[1]
    qc = ox * ox + oy * oy - radius * radius
    if qa > 1e-18:
        disc = qb * qb - qa * qc
        root = np.sqrt(np.maximum(disc, 0.0))
        xy_lo = np.where(disc >= 0, (-qb - root) / qa, np.inf)
        xy_hi = np.where(disc >= 0, (-qb + root) / qa, -np.inf)
    else:
        xy_lo = np.where(qc <= 0, -np.inf, np.inf)
        xy_hi = np.where(qc <= 0, np.inf, -np.inf)
    if abs(d[2]) > 1e-12:
        t_floor, t_top = (0.0 - a[2]) / d[2], (top - a[2]) / d[2]
        z_lo, z_hi = np.minimum(t_floor, t_top), np.maximum(t_floor, t_top)
    else:
        inside_z = (a[2] >= 0.0) & (a[2] <= top)
        z_lo = np.where(inside_z, -np.inf, np.inf)
        z_hi = np.where(inside_z, np.inf, -np.inf)
    t_lo = np.maximum(np.maximum(xy_lo, z_lo), 0.0)
    t_hi = np.minimum(np.minimum(xy_hi, z_hi), 1.0)
    hit = t_lo <= t_hi
    t = np.where(hit, t_lo, np.inf)
    p_o = a + np.where(hit, t_lo, 0.0)[:, None] * d
    radial = np.stack([p_o[:, 0] - cx, p_o[:, 1] - cy, np.zeros_like(cx)], axis=-1)
    radial_norm = np.linalg.norm(radial, axis=-1, keepdims=True)
    radial = np.where(radial_norm > 1e-12, radial / np.maximum(radial_norm, 1e-12), [[1.0, 0.0, 0.0]])
    up = np.broadcast_to([0.0, 0.0, 1.0], radial.shape)
    enters_top = (z_lo >= xy_lo) & (d[2] < 0)
    started_inside = t_lo <= 0.0
    depth_side = radius - radial_norm[:, 0]
    depth_top = top - p_o[:, 2]
    use_up = np.where(started_inside, depth_top < depth_side, enters_top)
    normal = np.where(use_up[:, None], up, radial)
    return t, p_o, normal


def ee_cone_select_paper(p_h, p_g, obstacle_array: np.ndarray, gamma_h: float) -> np.ndarray:
    """Eq. (22) as printed: keep obstacle i when the angle phi_i between P_h→P_g and P_h→P_roi is ≤ gamma_h."""
    p_h = np.asarray(p_h, dtype=float)
    v = np.asarray(p_g, dtype=float) - p_h
    to_ref = np.column_stack([obstacle_array[:, 0], obstacle_array[:, 1], np.zeros(len(obstacle_array))]) - p_h
    cos_phi = to_ref @ v / (np.linalg.norm(to_ref, axis=-1) * np.linalg.norm(v) + 1e-300)
    return np.arccos(np.clip(cos_phi, -1.0, 1.0)) <= gamma_h


def ee_cone_select(p_h, p_g, obstacle_array: np.ndarray, gamma_h: float, margin: float = 0.0) -> np.ndarray:
    """Corrected eq. (22): top-view angle to the axis minus the angular radius asin((R + F)/d) ≤ gamma_h.

    A segment that hits a cylinder always passes this test, whatever gamma_h,
    so the cone saves work without ever ignoring an obstacle in the way.
    """
    p_h = np.asarray(p_h, dtype=float)
    v = np.asarray(p_g, dtype=float)[:2] - p_h[:2]
    to_axis = obstacle_array[:, :2] - p_h[:2]
    distance = np.linalg.norm(to_axis, axis=-1)
    radius = obstacle_array[:, 2] + margin
    speed = float(np.linalg.norm(v))
    if speed < 1e-9:  # a vertical motion: only obstacles under or over P_h matter
        return distance <= radius
    cos_phi = to_axis @ v / (np.maximum(distance, 1e-12) * speed)
    phi = np.arccos(np.clip(cos_phi, -1.0, 1.0))
    angular_radius = np.arcsin(np.clip(radius / np.maximum(distance, 1e-12), 0.0, 1.0))
    return (distance <= radius) | (phi - angular_radius <= gamma_h)


def projection_t(p_h, p_g, p_ro) -> np.ndarray:
    """Eq. (23): (P_h→P_g · P_h→P_ro)/|P_h→P_g|^2, the segment parameter of P_ro's projection.

    The paper calls this |proj|, but dividing by |a|^2 gives the dimensionless
    t; ranking obstacles by it is unaffected (errata item 18).
    """
    p_h = np.asarray(p_h, dtype=float)
    v = np.asarray(p_g, dtype=float) - p_h
    return (np.asarray(p_ro, dtype=float) - p_h) @ v / float(v @ v)


# ---------------------------------------------------------------- arm (4-3)


def arm_distance_paper(arm: Arm, q, obstacle_row, margin: float = 0.0, as_printed: bool = True) -> dict:
    """Eq. (18)–(20) for one obstacle: beta, D_rO,h, D_rO,R, D_real and the Δz check point.

    ``as_printed`` uses (z_h − z_rO) as the paper does; ``False`` uses the
    arm's real height z_rh = z_h + a3 (errata item 19). ``collides`` is the
    paper's rule: D_real ≤ R + F and (x_rO, y_rO, Δz) ∈ Ō_i.
    """
    p_o2, p_rh, p_h = arm.body(np.asarray(q, dtype=float))
    x, y, radius, height = (float(v) for v in obstacle_row)
    p_ro = np.array([x, y, 0.0])
    beta = _angle(p_ro - p_rh, p_o2 - p_rh)  # eq. (18), (19) and the angle of eq. (20)
    d_roh = float(np.linalg.norm(p_rh - p_ro))
    d_ror = d_roh * math.sin(beta)
    dz = (p_h[2] if as_printed else p_rh[2]) - p_ro[2]
    d_real = math.sqrt(d_ror * d_ror - dz * dz) if d_ror * d_ror >= dz * dz else float("nan")
    check_point = np.array([x, y, dz])
    inside = bool(obs.contains(np.array([[x, y, radius, height]]), check_point)[0])
    considered = 0.0 < beta < math.pi / 2  # the β filter under Fig. (6b)
    collides = considered and inside and (d_real <= radius + margin)
    return {"beta": beta, "D_rO,h": d_roh, "D_rO,R": d_ror, "D_real": d_real,
            "check_point": check_point, "considered": considered, "collides": bool(collides)}


def body_hits(arm: Arm, q, obstacle_array: np.ndarray, arm_margin: float, arm_margin_z: float,
              ee_margin: float) -> np.ndarray:
    """(…, N): does the arm body at q (…, 4) meet each grown obstacle? (corrected eq. 18–20)

    The horizontal arm P_o2→P_rh is tested against R + F and H + F_z (the paper
    has no vertical margin; F_z is an addition), the gripper drop P_rh→P_h,
    end effector included, against R + F_ee and H + F_ee.
    """
    p_o2, p_rh, p_h = arm.body(q)
    return (obs.horizontal_segment_touches(obstacle_array, p_o2, p_rh, arm_margin, arm_margin_z)
            | obs.vertical_segment_touches(obstacle_array, p_h, arm.a3, ee_margin))


def max_body_motion(arm: Arm, q0, q1) -> np.ndarray:
    """Bound on how far any arm point moves along the joint-space line q0→q1 (mm).

    A point at radius r turns through r·|Δq1|; the reach is largest at an end
    because it is linear in q3; q2 and q3 add their travel.
    """
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    reach = np.hypot(arm.a2, arm.d4 + np.maximum(q0[..., 2], q1[..., 2]))
    return reach * np.abs(q1[..., 0] - q0[..., 0]) + np.abs(q1[..., 1] - q0[..., 1]) + np.abs(q1[..., 2] - q0[..., 2])


def motion_samples(arm: Arm, joints, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint-space samples along the motions joints[k]→joints[k+1], no body point moving more than ``spacing``.

    Returns the samples (M, 4) and, for each, the index k of the motion it belongs to.
    """
    joints = np.asarray(joints, dtype=float)
    a, b = joints[:-1], joints[1:]
    counts = np.maximum(1, np.ceil(max_body_motion(arm, a, b) / spacing).astype(int))
    motion = np.repeat(np.arange(len(a)), counts)
    start = np.repeat(np.cumsum(counts) - counts, counts)
    fraction = (np.arange(int(counts.sum())) - start) / np.repeat(counts, counts)
    samples = a[motion] + fraction[:, None] * (b[motion] - a[motion])
    return np.vstack([samples, joints[-1:]]), np.append(motion, len(a) - 1)


def first_motion_hit(arm: Arm, joints, obstacle_array: np.ndarray, margin: float, spacing: float = 2.0) -> int | None:
    """Index k of the first motion joints[k]→joints[k+1] whose body meets an obstacle grown by ``margin``, or None.

    Samples are close enough that no body point moves more than ``spacing``
    between them; with margin > spacing/2 a clean answer means the motions keep
    strictly clear of the real (ungrown) obstacles.
    """
    joints = np.asarray(joints, dtype=float)
    if len(obstacle_array) == 0 or len(joints) == 0:
        return None
    if len(joints) == 1:
        return 0 if body_hits(arm, joints, obstacle_array, margin, margin, margin).any() else None
    rows = [(float(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in obstacle_array.tolist()]
    poses: list[Joints] = [(q[0], q[1], q[2]) for q in joints.tolist()]
    for k in suspect_motions(arm.geometry, poses, rows, hit_reach(margin, margin, margin)):
        if motion_meets(arm.geometry, poses[k], poses[k + 1], rows, margin, spacing):
            return k
    return None


def motion_hits(arm: Arm, q0, q1, obstacle_array: np.ndarray, margin: float, spacing: float = 2.0) -> bool:
    """Does the arm body meet an obstacle grown by ``margin`` anywhere on the joint-space line q0→q1?"""
    return first_motion_hit(arm, np.stack([q0, q1]), obstacle_array, margin, spacing) is not None


def q2_escape(arm: Arm, q_now, q_next, obstacle_array: np.ndarray, u: float, rng: np.random.Generator,
              margins: tuple[float, float, float]) -> tuple[float, int] | None:
    """Corrected eq. (21): the smallest lift or drop ±i·u of q2 that clears the arm at q_now and q_next.

    i runs 1, 2, … up to q2's whole range (a fixed m was too short, errata
    item 21); at each i both signs are tried, in an order drawn from ``rng``.
    A candidate must keep q2 inside its limits and the whole body (end
    effector included) clear at both configurations. Because every obstacle
    stands on the floor, the set of blocked heights is closed downward, so
    clearing the end of a vertical move clears the whole move. Returns
    (Δq2, i), or None when no height works.
    """
    q_now, q_next = np.asarray(q_now, dtype=float), np.asarray(q_next, dtype=float)
    low, high = arm.q2_limits
    count = int(math.ceil((high - low) / u))
    signs = np.where(rng.random(count) < 0.5, 1.0, -1.0)
    # Small moves usually suffice: test them first, in growing chunks, each chunk in one vectorised call.
    for first, last in ((1, 8), (9, 32), (33, count)):
        if first > count:
            break
        steps = np.arange(first, min(last, count) + 1)
        chunk_signs = signs[steps - 1]
        deltas = np.column_stack([chunk_signs * steps * u, -chunk_signs * steps * u]).ravel()
        lifted_now = np.repeat(q_now[None, :], len(deltas), axis=0)
        lifted_next = np.repeat(q_next[None, :], len(deltas), axis=0)
        lifted_now[:, 1] += deltas
        lifted_next[:, 1] += deltas
        ok = ((lifted_now[:, 1] >= low) & (lifted_now[:, 1] <= high)
              & (lifted_next[:, 1] >= low) & (lifted_next[:, 1] <= high))
        ok &= ~body_hits(arm, lifted_now, obstacle_array, *margins).any(axis=-1)
        ok &= ~body_hits(arm, lifted_next, obstacle_array, *margins).any(axis=-1)
        if ok.any():
            k = int(np.argmax(ok))
            return float(deltas[k]), int(steps[k // 2])
    return None


def _angle(u, v) -> float:
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if nu == 0.0 or nv == 0.0:
        return 0.0
    return math.acos(max(-1.0, min(1.0, float(np.dot(u, v)) / (nu * nv))))


# ------------------------------------------------- scalar twins, for the inner loop
# The planner takes one small step at a time among a handful of obstacles, where
# numpy's per-call overhead dwarfs the arithmetic. These plain-float twins of the
# functions above are property-tested against them (tests/test_collision.py).
# They take float tuples, typed so that mypyc can compile them (see setup.py).
Vec3 = tuple[float, float, float]            # a point or a direction, mm
Joints = tuple[float, float, float]          # (q1 rad, q2 mm, q3 mm)
Row = tuple[float, float, float, float]      # an obstacle: (x, y, radius, height), mm
Body = tuple[float, float, float, float, float, float]  # body_one: carriage x, y, hand x, y, hand z, arm z


def hypot2(x: float, y: float) -> float:
    # math.hypot is not among mypyc's native primitives; this is, and millimetres never overflow
    return math.sqrt(x * x + y * y)


def distance3(a: Vec3, b: Vec3) -> float:
    """|a − b| for two points, mm."""
    dx, dy, dz = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def entry_one(a: Vec3, d: Vec3, row: Row, margin: float, margin_z: float) -> tuple[float, Vec3] | None:
    """Scalar ``segment_entry`` for one obstacle: (t, normal) of the first contact of a + t·d, or None."""
    x, y, radius, height = row
    radius += margin
    top = height + margin_z
    ox, oy = a[0] - x, a[1] - y
    qa = d[0] * d[0] + d[1] * d[1]
    qb = ox * d[0] + oy * d[1]
    qc = ox * ox + oy * oy - radius * radius
    if qa > 1e-18:
        disc = qb * qb - qa * qc
        if disc < 0:
            return None
        root = math.sqrt(disc)
        xy_lo, xy_hi = (-qb - root) / qa, (-qb + root) / qa
    elif qc <= 0:
        xy_lo, xy_hi = -math.inf, math.inf
    else:
        return None
    if abs(d[2]) > 1e-12:
        t_floor, t_top = -a[2] / d[2], (top - a[2]) / d[2]
        z_lo, z_hi = min(t_floor, t_top), max(t_floor, t_top)
    elif 0.0 <= a[2] <= top:
        z_lo, z_hi = -math.inf, math.inf
    else:
        return None
    t_lo = max(max(xy_lo, z_lo), 0.0)
    if t_lo > min(min(xy_hi, z_hi), 1.0):
        return None
    px, py, pz = a[0] + t_lo * d[0], a[1] + t_lo * d[1], a[2] + t_lo * d[2]
    rx, ry = px - x, py - y
    rn = hypot2(rx, ry)
    if t_lo <= 0.0:
        use_up = (top - pz) < (radius - rn)
    else:
        use_up = z_lo >= xy_lo and d[2] < 0
    if use_up:
        return t_lo, (0.0, 0.0, 1.0)
    return t_lo, ((rx / rn, ry / rn, 0.0) if rn > 1e-12 else (1.0, 0.0, 0.0))


def cone_one(a: Vec3, d: Vec3, row: Row, gamma_h: float, margin: float) -> bool:
    """Scalar ``ee_cone_select`` for one obstacle."""
    x, y, radius, _ = row
    radius += margin
    tx, ty = x - a[0], y - a[1]
    distance = hypot2(tx, ty)
    if distance <= radius:
        return True
    speed = hypot2(d[0], d[1])
    if speed < 1e-9:
        return False
    cos_phi = max(-1.0, min(1.0, (tx * d[0] + ty * d[1]) / (distance * speed)))
    return math.acos(cos_phi) - math.asin(radius / distance) <= gamma_h


def body_one(g: ArmGeometry, q1: float, q2: float, q3: float) -> Body:
    """Scalar ``Arm.body`` (g = ``Arm.geometry``): (carriage x, y, hand x, y, hand z, arm z)."""
    c, s = math.cos(q1), math.sin(q1)
    reach = g.d4 + q3
    arm_z = g.d1 + q2
    return g.a2 * c, g.a2 * s, g.a2 * c - reach * s, g.a2 * s + reach * c, arm_z - g.a3, arm_z


def _segment_gap_sq(cx: float, cy: float, ax: float, ay: float, bx: float, by: float) -> float:
    ex, ey = bx - ax, by - ay
    length_sq = ex * ex + ey * ey
    t = 0.0 if length_sq == 0 else max(0.0, min(1.0, ((cx - ax) * ex + (cy - ay) * ey) / length_sq))
    dx, dy = ax + t * ex - cx, ay + t * ey - cy
    return dx * dx + dy * dy


def body_hits_one(body: Body, row: Row, arm_margin: float, arm_margin_z: float, ee_margin: float) -> bool:
    """Scalar ``body_hits`` for one obstacle, from ``body_one``'s tuple."""
    carriage_x, carriage_y, hand_x, hand_y, hand_z, arm_z = body
    x, y, radius, height = row
    r_arm = radius + arm_margin
    if 0.0 <= arm_z <= height + arm_margin_z and _segment_gap_sq(x, y, carriage_x, carriage_y, hand_x, hand_y) <= r_arm * r_arm:
        return True
    r_ee = radius + ee_margin
    dx, dy = hand_x - x, hand_y - y
    return dx * dx + dy * dy <= r_ee * r_ee and arm_z >= 0.0 and hand_z <= height + ee_margin


def max_body_motion_one(g: ArmGeometry, q0: Joints, q1: Joints) -> float:
    """Scalar ``max_body_motion`` for one motion q0→q1."""
    reach = hypot2(g.a2, g.d4 + max(q0[2], q1[2]))
    return reach * abs(q1[0] - q0[0]) + abs(q1[1] - q0[1]) + abs(q1[2] - q0[2])


def body_gap_one(body: Body, row: Row) -> float:
    """Lower bound on the distance from the arm body to one ungrown obstacle (0 when touching)."""
    carriage_x, carriage_y, hand_x, hand_y, hand_z, arm_z = body
    x, y, radius, height = row
    arm_xy = max(0.0, math.sqrt(_segment_gap_sq(x, y, carriage_x, carriage_y, hand_x, hand_y)) - radius)
    arm_gap = hypot2(arm_xy, max(0.0, arm_z - height))
    drop_xy = max(0.0, hypot2(hand_x - x, hand_y - y) - radius)
    drop_gap = hypot2(drop_xy, max(0.0, hand_z - height))
    return min(arm_gap, drop_gap)


def hit_reach(arm_margin: float, arm_margin_z: float, ee_margin: float) -> float:
    """How close the body must come to an (ungrown) obstacle before ``body_hits`` can report it, mm.

    A hit of the horizontal arm puts it within R + F across and H + F_z up, so
    at most hypot(F, F_z) from the solid cylinder; a hit of the drop within
    hypot(F_ee, F_ee). An obstacle whose distance is known to exceed this
    needs no test: the planner keeps such lower bounds (``body_gap_one``,
    shrunk by ``max_body_motion``) and skips the obstacles they rule out.
    """
    return max(hypot2(arm_margin, arm_margin_z), hypot2(ee_margin, ee_margin)) + 1e-6


def q2_escape_one(g: ArmGeometry, q_now: Joints, q_next: Joints, rows: list[Row], u: float, rng: np.random.Generator,
                  margins: tuple[float, float, float], gaps_now: list[float] | None = None,
                  gaps_next: list[float] | None = None) -> tuple[float, int] | None:
    """Scalar ``q2_escape`` over obstacle ``rows``: the same answer for the same ``rng`` state.

    (It draws the signs one at a time, as far as it gets, where ``q2_escape``
    draws them all; the generator is left further on there.)

    ``gaps_now`` and ``gaps_next``, if given, are lower bounds on the body's
    distance to each obstacle at q_now and q_next. A lift of |Δq2| moves every
    body point by |Δq2|, so an obstacle whose bound exceeds ``hit_reach`` + |Δq2|
    cannot be hit by that lift and is not tested.
    """
    low, high = g.q2_low, g.q2_high
    count = int(math.ceil((high - low) / u))
    reach = hit_reach(margins[0], margins[1], margins[2])
    n = len(rows)
    gaps_now = gaps_now if gaps_now is not None else [-math.inf] * n
    gaps_next = gaps_next if gaps_next is not None else [-math.inf] * n
    q1_now, q2_now, q3_now = q_now
    q1_next, q2_next, q3_next = q_next
    for i in range(1, count + 1):
        sign = 1.0 if rng.random() < 0.5 else -1.0  # q2_escape's i-th draw: the same stream, drawn as needed
        for delta in (sign * i * u, -sign * i * u):
            if not (low <= q2_now + delta <= high and low <= q2_next + delta <= high):
                continue
            within = reach + abs(delta)
            body_now: Body | None = None
            body_next: Body | None = None
            for k in range(n):
                if gaps_now[k] <= within:
                    if body_now is None:
                        body_now = body_one(g, q1_now, q2_now + delta, q3_now)
                    if body_hits_one(body_now, rows[k], margins[0], margins[1], margins[2]):
                        break
                if gaps_next[k] <= within:
                    if body_next is None:
                        body_next = body_one(g, q1_next, q2_next + delta, q3_next)
                    if body_hits_one(body_next, rows[k], margins[0], margins[1], margins[2]):
                        break
            else:
                return delta, i
    return None


def suspect_motions(g: ArmGeometry, poses: list[Joints], rows: list[Row], reach: float) -> list[int]:
    """Indices k of the motions poses[k]→poses[k+1] that could bring the body within ``reach`` of an obstacle.

    Part of the motion proof, which the paper lacks: eq. (18)–(20) test only the
    poses, not the motions between them.

    No body point moves more than ``max_body_motion`` along a motion, so every
    pose on it is within half of that of one end: a motion whose two ends both
    keep more than that plus ``reach`` from every obstacle cannot come within
    ``reach`` (``hit_reach`` turns margins into such a reach). The rest are suspects.
    """
    gaps: list[float] = []
    for q in poses:
        body = body_one(g, q[0], q[1], q[2])
        gap = math.inf
        for row in rows:
            gap = min(gap, body_gap_one(body, row))
        gaps.append(gap)
    suspects: list[int] = []
    for k in range(len(poses) - 1):
        if min(gaps[k], gaps[k + 1]) <= 0.5 * max_body_motion_one(g, poses[k], poses[k + 1]) + reach:
            suspects.append(k)
    return suspects


def motion_meets(g: ArmGeometry, q0: Joints, q1: Joints, rows: list[Row], margin: float, spacing: float) -> bool:
    """Does the body meet an obstacle grown by ``margin`` at samples of q0→q1 where no point moves more than ``spacing``?

    The body test at each sample is corrected eq. (18)–(20) (``body_hits_one``).
    """
    count = max(1, int(math.ceil(max_body_motion_one(g, q0, q1) / spacing)))
    for j in range(count + 1):
        t = j / count
        body = body_one(g, q0[0] + t * (q1[0] - q0[0]), q0[1] + t * (q1[1] - q0[1]), q0[2] + t * (q1[2] - q0[2]))
        for row in rows:
            if body_hits_one(body, row, margin, margin, margin):
                return True
    return False
