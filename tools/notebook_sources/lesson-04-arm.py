# %% [markdown]
# # Lesson 04 · Does the arm touch the obstacle?
#
# Goes with `notebooks/04-collisions.ipynb`.

# %%
import numpy as np

from cylplan.lessons import check_arm_hits

# %% [markdown]
# ## Exercise: the arm body against one cylinder
# For joints q and a cylinder (x, y, R, H) standing on z = 0, return True when the arm body
# touches it: the horizontal arm, from frame 2's origin P_o2 = (a2·C1, a2·S1, d1 + q2) to
# P_rh (a3 above the end effector), or the gripper drop from P_rh down to P_h. `arm.fk(q)` and
# `arm.frame2(q)` give you the points.

# %%
def my_arm_hits(q, arm, cylinder):
    raise NotImplementedError  # replace with your code


check_arm_hits(my_arm_hits)

# %% [markdown]
# ## Instructor notes
# The paper's eq. (20) measures the arm at z_h, but it runs at z_h + a3 (errata item 19);
# students who follow the paper fail on arms passing just over or under an obstacle's top. The
# second trap is the infinite line: the arm is a segment from P_o2, so an obstacle behind the
# column or beyond the hand is not touched. Reference: `cylplan.collision.body_hits`.
