# %% [markdown]
# # Lesson 04 · Collision detection (§4, eq. 13–23)
#
# Goes with `notebooks/04-collisions.ipynb`. A cylinder is a tuple `(x, y, R, H)` in mm: it
# stands on the floor z = 0 with its axis at (x, y), radius R and height H. "Grown by a
# margin" means radius R + margin and height H + margin.
#
# The check runs your function in a process of its own, with numpy and Python's standard library
# but not cylplan: the `arm` it receives carries its numbers (`arm.d1`, `arm.a2`, `arm.a3`,
# `arm.d4`, `arm.q1_limits` … `arm.q4_limits`, `arm.limits`) and none of the library's methods.
# Each exercise states the CPU time the check allows for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Exercise 1: the cone of eq. (22), corrected (2 points · the check allows 10 s of CPU time)
# To save work the planner keeps only obstacles that might be in the way of the motion
# P_h→P_g. Return `True` when the top-view angle between the motion and the direction to the
# obstacle's axis, less the obstacle's angular radius asin((R + margin)/d), is at most γ_h
# (radians). An obstacle over P_h is always kept.

# %% solution="cone_keeps"
def cone_keeps(p_h, p_g, cylinder, gamma_h, margin):
    ### BEGIN SOLUTION
    x, y, radius, _height = cylinder
    v = np.asarray(p_g, dtype=float)[:2] - np.asarray(p_h, dtype=float)[:2]
    to_axis = np.array([x, y]) - np.asarray(p_h, dtype=float)[:2]
    d, r = np.linalg.norm(to_axis), radius + margin
    if d <= r:
        return True
    if np.linalg.norm(v) < 1e-9:
        return False
    phi = np.arccos(np.clip(v @ to_axis / (np.linalg.norm(v) * d), -1.0, 1.0))
    return bool(phi - np.arcsin(min(1.0, r / d)) <= gamma_h)
    ### END SOLUTION


# %% check="cone_keeps" points=2
feedback = check("cone_keeps", cone_keeps)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 2: where the motion enters the grown cylinder (3 points · the check allows 10 s of CPU time)
# Return `(entry point, outward unit normal)` for the first point of the segment P_h→P_g
# inside the cylinder grown by `margin`, or `None` when the segment misses it. The motion
# starts outside. The normal is horizontal on the side and [0, 0, 1] on the top.

# %% solution="segment_entry"
def segment_entry(p_h, p_g, cylinder, margin):
    ### BEGIN SOLUTION
    x, y, radius, height = cylinder
    a = np.asarray(p_h, dtype=float)
    d = np.asarray(p_g, dtype=float) - a
    r, top = radius + margin, height + margin
    o = a[:2] - [x, y]
    qa, qb, qc = d[:2] @ d[:2], o @ d[:2], o @ o - r * r
    if qa > 1e-18:
        disc = qb * qb - qa * qc
        if disc < 0:
            return None
        lo_xy, hi_xy = (-qb - np.sqrt(disc)) / qa, (-qb + np.sqrt(disc)) / qa
    elif qc <= 0:
        lo_xy, hi_xy = -np.inf, np.inf
    else:
        return None
    if abs(d[2]) > 1e-12:
        t_floor, t_top = -a[2] / d[2], (top - a[2]) / d[2]
        lo_z, hi_z = min(t_floor, t_top), max(t_floor, t_top)
    elif 0 <= a[2] <= top:
        lo_z, hi_z = -np.inf, np.inf
    else:
        return None
    lo, hi = max(lo_xy, lo_z, 0.0), min(hi_xy, hi_z, 1.0)
    if lo > hi:
        return None
    point = a + lo * d
    if lo_z >= lo_xy and d[2] < 0:  # the top plane is crossed last: the top is entered
        return point, np.array([0.0, 0.0, 1.0])
    radial = point[:2] - [x, y]
    return point, np.array([*(radial / np.linalg.norm(radial)), 0.0])
    ### END SOLUTION


# %% check="segment_entry" points=3
feedback = check("segment_entry", segment_entry)
print(feedback)
feedback.points(3)

# %% [markdown]
# ## Exercise 3: the arm body at its real height (2 points · the check allows 10 s of CPU time)
# Return `True` when the arm at joints `q` touches the cylinder: the horizontal arm runs from
# P_o2 = (a2·C1, a2·S1) to P_rh, the point above the end effector, at height d1 + q2
# (that is z_h + a3), and the gripper drops a3 from P_rh down to P_h.

# %% solution="arm_hits"
def arm_hits(q, arm, cylinder):
    ### BEGIN SOLUTION
    x, y, radius, height = cylinder
    c, s = np.cos(q[0]), np.sin(q[0])
    z_arm = arm.d1 + q[1]
    p_o2 = np.array([arm.a2 * c, arm.a2 * s])
    p_rh = p_o2 + (arm.d4 + q[2]) * np.array([-s, c])
    d = p_rh - p_o2
    t = np.clip((np.array([x, y]) - p_o2) @ d / (d @ d), 0.0, 1.0)
    bar = np.hypot(*(p_o2 + t * d - [x, y])) <= radius and z_arm <= height
    drop = np.hypot(p_rh[0] - x, p_rh[1] - y) <= radius and z_arm - arm.a3 <= height
    return bool(bar or drop)
    ### END SOLUTION


# %% check="arm_hits" points=2
feedback = check("arm_hits", arm_hits)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 4: clear the arm with joint 2, eq. (21) (2 points · the check allows 10 s of CPU time)
# The arm at `q` touches the cylinder. Return the smallest lift i·u (i = 1, 2, …) of q2 that
# clears the whole body, keeping q2 within `arm.q2_limits`; `None` if no lift does.

# %% solution="q2_escape"
def q2_escape(q, arm, cylinder, u):
    ### BEGIN SOLUTION
    i = 1
    while q[1] + i * u <= arm.q2_limits[1] + 1e-9:
        lifted = np.array(q, dtype=float)
        lifted[1] += i * u
        if not arm_hits(lifted, arm, cylinder):
            return i * u
        i += 1
    return None
    ### END SOLUTION


# %% check="q2_escape" points=2
feedback = check("q2_escape", q2_escape)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 5: which obstacle comes first, eq. (23) (2 points · the check allows 10 s of CPU time)
# When the motion P_h→P_g meets several obstacles, the paper handles the first along the motion:
# eq. (23) projects P_h→P_ro, the vector to each obstacle's reference point, on P_h→P_g. Return
# the indices of `points` (the reference points P_ro) in the order their projections fall along
# the motion, the first first. (Eq. 23 divides by |P_h→P_g|², so it gives the segment parameter t,
# not a length; the order is the same, errata item 18.) The nearest obstacle in a straight line
# is not always the first along the motion.

# %% solution="rank_by_eq23"
def rank_by_eq23(p_h, p_g, points):
    ### BEGIN SOLUTION
    p_h = np.asarray(p_h, dtype=float)
    v = np.asarray(p_g, dtype=float) - p_h
    t = [(np.asarray(p, dtype=float) - p_h) @ v / (v @ v) for p in points]
    return [int(i) for i in np.argsort(t, kind="stable")]
    ### END SOLUTION


# %% check="rank_by_eq23" points=2
feedback = check("rank_by_eq23", rank_by_eq23)
print(feedback)
feedback.points(2)
