# %% [markdown]
# # Lesson 02 · The workspace
#
# Goes with `notebooks/02-workspace.ipynb`.

# %%
import numpy as np

from cylplan.lessons import check_in_workspace

# %% [markdown]
# ## Exercise: can the arm reach p?
# Return True when the end effector can reach the point p. Three conditions: the distance from
# the column's axis (from q3's limits: r² = a2² + (d4 + q3)²), the height (from q2's limits), and
# the sector of q1 (from 0° to 190°; remember the sector's edges are not radial). Use `arm.a2`,
# `arm.d4`, `arm.d1`, `arm.a3`, `arm.q1_limits`, `arm.q2_limits`, `arm.q3_limits`.

# %%
def my_inside(p, arm):
    raise NotImplementedError  # replace with your code


check_in_workspace(my_inside)

# %% [markdown]
# ## Instructor notes
# The usual first answer tests the two bands and the polar angle atan2(y, x) against
# [0°, 190°]. The checker's counterexample then sits near a sector edge: the edge at q1 = 0 is
# the half-line of polar angle atan2(L, a2), not the x axis. The cleanest answer solves the IK
# (lesson 01) and checks the joint limits. Reference: `cylplan.Arm.in_workspace`.
