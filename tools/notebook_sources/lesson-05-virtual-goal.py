# %% [markdown]
# # Lesson 05 · The virtual goal (§4-4, eq. 24–27)
#
# Goes with `notebooks/05-virtual-goal.ipynb`. When the line P_h→P_g leaves W, the planner
# heads first for a virtual goal V_g that both ends see in straight lines inside W, with the
# arm clear of every obstacle at V_g. You may use the building blocks of earlier lessons from
# the library: `arm.in_workspace(p)`, `arm.ik(p)`,
# `cylplan.virtual_goal.segment_in_workspace(arm, a, b)` and
# `cylplan.collision.body_hits(arm, q, rows, 10, 10, 5)` (the arm at q against the obstacle
# rows (x, y, R, H), grown by the planner's margins F = 10, F_z = 10, F_ee = 5 mm).
#
# The check runs your function in a process of its own, with numpy, Python's standard library and
# exactly the library tools named above (the rest of cylplan is not there). It allows the CPU
# time the exercise states for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan import collision
from cylplan import virtual_goal as vg
from cylplan.lessons import check

# %% [markdown]
# ## Exercise: find a proper virtual goal (4 points · the check allows 10 s of CPU time)
# `cylinders` is a list of `cylplan.Cylinder` (with `.x`, `.y`, `.radius`, `.height`).
# Return a proper V_g, or `None` if there is none. Search as eq. (25) does, from a point m on
# the segment along lines toward the outer circle of W, but do better than the paper: move m
# along the segment (eq. 27 as corrected), and search in more directions than the radial
# one: the perpendiculars to the motion, and, with an arm whose q1 range exceeds 180°, any
# direction all the way round (the checker uses such an arm too). `body_hits` returns one
# True/False per obstacle row: ask `.any()` of it.

# %% solution="virtual_goal"
def virtual_goal(p_h, p_g, arm, cylinders):
    ### BEGIN SOLUTION
    p_h, p_g = np.asarray(p_h, dtype=float), np.asarray(p_g, dtype=float)
    rows = np.array([[c.x, c.y, c.radius, c.height] for c in cylinders]).reshape(-1, 4)
    r_out = np.hypot(arm.a2, arm.d4 + arm.q3_limits[1])

    def proper(v):
        if not arm.in_workspace(v):
            return False
        q = np.append(arm.ik(v), 0.0)
        if len(rows) and collision.body_hits(arm, q, rows, 10, 10, 5).any():
            return False
        return (vg.segment_in_workspace(arm, p_h, v)
                and vg.segment_in_workspace(arm, v, p_g))

    along = (p_g - p_h)[:2]
    for n_d in (0.5, 0.35, 0.65, 0.2, 0.8, 0.1, 0.9):
        m = p_h + n_d * (p_g - p_h)
        across = np.array([-along[1], along[0]])
        angles = np.radians(np.arange(0, 360, 15))
        turns = [np.array([np.cos(a), np.sin(a)]) for a in angles]
        for d in (m[:2], across, -across, *turns):
            d = d / np.linalg.norm(d)
            b = m[:2] @ d
            s = -b + np.sqrt(b * b - (m[:2] @ m[:2] - r_out ** 2))
            for t in np.arange(0.02, 1.0001, 0.02):
                v = np.array([*(m[:2] + t * s * d), m[2]])
                if proper(v):
                    return v
    return None
    ### END SOLUTION


# %% check="virtual_goal" points=4
feedback = check("virtual_goal", virtual_goal)
print(feedback)
feedback.points(4)
