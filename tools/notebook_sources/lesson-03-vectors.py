# %% [markdown]
# # Lesson 03 · The step and the segment test
#
# Goes with `notebooks/03-vectors.ipynb` and `04-collisions.ipynb`.

# %%
import numpy as np

from cylplan.lessons import check_segment_hits, check_step

# %% [markdown]
# ## Exercise 1: eq. (11), corrected
# Given the current point P_h, the resultant R and the step size α, return the new point.
# (The paper's printed formula forgets one term.)

# %%
def my_step(p_h, r, alpha):
    raise NotImplementedError  # replace with your code


check_step(my_step)

# %% [markdown]
# ## Exercise 2: does the motion hit the cylinder?
# The paper tests only whether one foot point P_C lies in the obstacle, and misses most hits.
# Decide exactly whether the segment a→b meets the solid cylinder (x, y, R, H), which stands on
# z = 0. Hint: intersect the parameter intervals where the segment is inside the circle (a
# quadratic in t) and inside 0 ≤ z ≤ H, with [0, 1].

# %%
def my_hits(a, b, cylinder):
    raise NotImplementedError  # replace with your code


check_segment_hits(my_hits)

# %% [markdown]
# ## Instructor notes
# - Exercise 1 is eq. (11) plus "+ P_h" (errata item 10).
# - Exercise 2: a quarter of the cases pass just over the obstacle's top, which catches solutions
#   that test only the top view. Students who sample the segment get most cases and then fail on
#   a graze: a good moment to discuss exact tests against sampling. Reference:
#   `cylplan.collision.segment_entry`.
