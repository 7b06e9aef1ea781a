# %% [markdown]
# # Lesson 06 · The paper's joint solve and its drift (§5-1, eq. 28–30)
#
# Goes with `notebooks/06-joint-solve.ipynb`. The paper gets q1 along the path by adding up
# eq. (28)'s angle between consecutive polar directions of P_h. Write it, with each increment
# signed by the turn, and see (below the check) how far it drifts from the exact q1.
#
# The check runs your function in a process of its own, with numpy and Python's standard library
# but not cylplan. In exercise 1 the `arm` keeps its own methods (`arm.ik`); in exercise 2, which
# replaces them, it carries only its numbers (`arm.d1`, `arm.a2`, `arm.a3`, `arm.d4`, the limits).
# Each exercise states the CPU time the check allows for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Exercise 1: q1 by eq. (28) (2 points · the check allows 10 s of CPU time)
# `points` is an (N, 3) array of end-effector points. Return N values of q1: the exact q1 of
# the first point (`arm.ik(points[0])[0]`), then each next one the previous plus the signed
# top-view angle from P_o1→P_h to P_o1→P_hnew (P_o1 is the base, the origin).

# %% solution="q1_by_eq28"
def q1_by_eq28(points, arm):
    ### BEGIN SOLUTION
    points = np.asarray(points, dtype=float)
    q1 = [float(arm.ik(points[0], check=False)[0])]
    for a, b in zip(points[:-1], points[1:]):
        cos = a[:2] @ b[:2] / (np.linalg.norm(a[:2]) * np.linalg.norm(b[:2]))
        angle = np.arccos(np.clip(cos, -1.0, 1.0))
        if a[0] * b[1] - a[1] * b[0] < 0:
            angle = -angle
        q1.append(q1[-1] + angle)
    return np.array(q1)
    ### END SOLUTION


# %% check="q1_by_eq28" points=2
feedback = check("q1_by_eq28", q1_by_eq28)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 2: q2 and q3 by eq. (29)–(30) (2 points · the check allows 10 s of CPU time)
# Given the end-effector point `p = [x, y, z]` and its q1 (radians), return `[q2, q3]` as the
# paper does: eq. (29) for q2, and for q3 one of the two formulas of eq. (30), which divide by
# cos q1 and by −sin q1. Each is singular somewhere (errata item 27): pick, at every q1, the one
# that divides by the larger of |cos q1| and |sin q1|. The checker tries q1 = 90° exactly (in
# floating point cos q1 is then 6e-17, not zero), 0°, 180° and the angles near them.

# %% solution="q2_q3_by_eq30"
def q2_q3_by_eq30(p, q1, arm):
    ### BEGIN SOLUTION
    x, y, z = p
    c, s = np.cos(q1), np.sin(q1)
    q2 = z + arm.a3 - arm.d1
    if abs(c) >= abs(s):
        q3 = (y - arm.d4 * c - arm.a2 * s) / c
    else:
        q3 = (x + arm.d4 * s - arm.a2 * c) / -s
    return np.array([q2, q3])
    ### END SOLUTION


# %% check="q2_q3_by_eq30" points=2
feedback = check("q2_q3_by_eq30", q2_q3_by_eq30)
print(feedback)
feedback.points(2)

# %% [markdown]
# How far eq. (28) drifts from the exact q1 on the paper-like virtual-goal scene (once your
# function works):

# %%
import cylplan

scene = cylplan.Scene.example("paper-virtual-goal")
points = cylplan.plan(scene, seed=0).points
try:
    drift = np.degrees(np.abs(q1_by_eq28(points, scene.arm)
                              - scene.arm.ik(points)[:, 0])).max()
    print(f"largest q1 drift along the path: {drift:.1f} deg")
except NotImplementedError:
    print("write q1_by_eq28 first")
