# %% [markdown]
# # Lesson 01 · Kinematics, by hand
#
# Goes with `notebooks/01-kinematics.ipynb`. Write each function, run the check under it: it
# tries your function on 200 random cases against cylplan and tells you the first case where
# they disagree.

# %%
import numpy as np

import cylplan
from cylplan.lessons import check_fk, check_ik

# %% [markdown]
# ## Exercise 1: eq. (5)
# Return the end-effector point [x, y, z] for q = [q1, q2, q3, q4]. Use `arm.d1`, `arm.a2`,
# `arm.a3`, `arm.d4`. Hint: x = a2·C1 − (d4 + q3)·S1.

# %%
def my_fk(q, arm):
    raise NotImplementedError  # replace with your code


check_fk(my_fk)

# %% [markdown]
# ## Exercise 2: the exact inverse
# The paper says IK is not possible (§5-1). Show it is: return [q1, q2, q3] for a reachable
# point p. Hints: x² + y² = a2² + L² with L = d4 + q3; [x, y] is [a2, L] turned by q1;
# `np.arctan2`; keep q1 inside [0°, 190°].

# %%
def my_ik(p, arm):
    raise NotImplementedError  # replace with your code


check_ik(my_ik)

# %% [markdown]
# ## Instructor notes
# - Exercise 1 checks the reading of eq. (5); students who copy eq. (1)'s last column get it right
#   at once, which is the point: the matrix *is* the derivation.
# - Exercise 2: the common bug is `q1 = atan2(y, x)`, which ignores the offset a2 (the check's
#   first counterexample shows an error of atan2(L, a2)). The second is wrapping: q1 must land in
#   [0°, 190°], not (−180°, 180°]. A reference solution is `cylplan.Arm.ik`.
