# %% [markdown]
# # Lesson 01 · Kinematics by hand (§2-1, eq. 5)
#
# Goes with `notebooks/01-kinematics.ipynb`. Write each function in the cell that says
# `YOUR CODE HERE`, then run the check under it. The check runs your function on decisive
# cases (the sector edges, angles beyond 180°) and random ones, on three arm geometries, and
# says what is wrong when something is. Use the arm's own numbers: `arm.d1`, `arm.a2`,
# `arm.a3`, `arm.d4`, and its limits `arm.q1_limits` (radians), `arm.q2_limits`,
# `arm.q3_limits` (mm).
#
# The check runs your function in a process of its own, with numpy and Python's standard library
# but not cylplan: the `arm` it receives carries its numbers (`arm.d1`, `arm.a2`, `arm.a3`,
# `arm.d4`, `arm.q1_limits` … `arm.q4_limits`, `arm.limits`) and none of the library's methods.
# Each exercise states the CPU time the check allows for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Exercise 1: forward kinematics, eq. (5) (2 points · the check allows 10 s of CPU time)
# Return the end-effector point `[x, y, z]` in mm for the joints `q = [q1, q2, q3, q4]`
# (q1, q4 in radians; q2, q3 in mm). Read it off the last column of eq. (1)'s T_4^0.

# %% solution="fk"
def fk(q, arm):
    ### BEGIN SOLUTION
    c, s = np.cos(q[0]), np.sin(q[0])
    reach = arm.d4 + q[2]
    return np.array([arm.a2 * c - reach * s, arm.a2 * s + reach * c,
                     arm.d1 + q[1] - arm.a3])
    ### END SOLUTION


# %% check="fk" points=2
feedback = check("fk", fk)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 2: the exact inverse (3 points · the check allows 10 s of CPU time)
# §5-1 says the inverse kinematics is not possible. Show that it is: return
# `[q1, q2, q3]` for a reachable point `p = [x, y, z]`. With L = d4 + q3, eq. (5) says
# x² + y² = a2² + L², and [x, y] is the vector [a2, L] turned by q1. q1 must come out inside
# `arm.q1_limits`.

# %% solution="ik"
def ik(p, arm):
    ### BEGIN SOLUTION
    x, y, z = p
    reach = np.sqrt(x * x + y * y - arm.a2 ** 2)
    q1 = np.arctan2(arm.a2 * y - reach * x, arm.a2 * x + reach * y)
    middle = 0.5 * sum(arm.q1_limits)
    # the turn around the middle of q1's range
    q1 = (q1 - middle + np.pi) % (2 * np.pi) - np.pi + middle
    return np.array([q1, z + arm.a3 - arm.d1, reach - arm.d4])
    ### END SOLUTION


# %% check="ik" points=3
feedback = check("ik", ik)
print(feedback)
feedback.points(3)
