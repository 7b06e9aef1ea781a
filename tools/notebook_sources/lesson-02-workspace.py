# %% [markdown]
# # Lesson 02 · The workspace W (§2-2, §4-4)
#
# Goes with `notebooks/02-workspace.ipynb` and `notebooks/05-virtual-goal.ipynb`. W is the set
# of points the end effector reaches with every joint inside its limits. Each check runs on
# three arm geometries, one of them with a q1 range wider than 180°.
#
# The check runs your function in a process of its own, with numpy and Python's standard library
# but not cylplan: the `arm` it receives carries its numbers (`arm.d1`, `arm.a2`, `arm.a3`,
# `arm.d4`, `arm.q1_limits` … `arm.q4_limits`, `arm.limits`) and none of the library's methods.
# Each exercise states the CPU time the check allows for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Exercise 1: is a point in W? (2 points · the check allows 10 s of CPU time)
# Return `True` when the arm can put its end effector at `p`. Mind all three joint limits;
# the edges of the q1 sector are not radial lines.

# %% solution="in_workspace"
def in_workspace(p, arm):
    ### BEGIN SOLUTION
    x, y, z = p
    if x * x + y * y < arm.a2 ** 2:
        return False
    reach = np.sqrt(x * x + y * y - arm.a2 ** 2)
    q1 = np.arctan2(arm.a2 * y - reach * x, arm.a2 * x + reach * y)
    middle = 0.5 * sum(arm.q1_limits)
    q1 = (q1 - middle + np.pi) % (2 * np.pi) - np.pi + middle
    q2, q3 = z + arm.a3 - arm.d1, reach - arm.d4
    limits = (arm.q1_limits, arm.q2_limits, arm.q3_limits)
    return bool(all(low <= v <= high for v, (low, high) in zip((q1, q2, q3), limits)))
    ### END SOLUTION


# %% check="in_workspace" points=2
feedback = check("in_workspace", in_workspace)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 2: does a straight line stay in W? (3 points · the check allows 10 s of CPU time)
# Both ends `a` and `b` are in W. Return `True` when every point of the segment a→b is.
# The paper samples t = 0, 0.1, …, 1 (eq. 15); a short chord through the core falls between
# samples, and so does a graze, however dense the samples. The top view of the line has a
# closest approach to the axis in closed form; and a line may also leave through the gap of a
# q1 sector wider than 180° without touching the core.

# %% solution="line_in_workspace"
def line_in_workspace(a, b, arm):
    ### BEGIN SOLUTION
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    r_inner = np.hypot(arm.a2, arm.d4 + arm.q3_limits[0])
    d = b[:2] - a[:2]
    t = np.clip(-(a[:2] @ d) / (d @ d), 0.0, 1.0) if d @ d > 0 else 0.0
    if np.hypot(*(a[:2] + t * d)) < r_inner:
        return False
    n = int(np.ceil(np.linalg.norm(b - a) / 2.0)) + 1  # the sector: points 2 mm apart
    points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    return all(in_workspace(p, arm) for p in points)
    ### END SOLUTION


# %% check="line_in_workspace" points=3
feedback = check("line_in_workspace", line_in_workspace)
print(feedback)
feedback.points(3)
