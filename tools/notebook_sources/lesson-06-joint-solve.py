# %% [markdown]
# # Lesson 06 · The paper's joint solve and its drift (§5-1, eq. 28–30)
#
# Goes with `notebooks/06-joint-solve.ipynb`. The paper gets q1 along the path by adding up
# eq. (28)'s angle between consecutive polar directions of P_h. Write it, with each increment
# signed by the turn, and see (below the check) how far it drifts from the exact q1.
#
# The check runs your function in a process of its own, with numpy, Python's standard library and
# the arm's own methods (`arm.ik`), but not the rest of cylplan. It allows the CPU time the
# exercise states for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Exercise: q1 by eq. (28) (2 points · the check allows 10 s of CPU time)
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
