# %% [markdown]
# # Lesson 05 · Does the straight line stay in the workspace?
#
# Goes with `notebooks/05-virtual-goal.ipynb`.

# %%
import numpy as np

from cylplan.lessons import check_line_in_workspace

# %% [markdown]
# ## Exercise
# Both end points a and b are reachable. Return True when every point of the segment a→b is.
# The paper samples t = 0, 0.1, …, 1 and compares r(t) with the inner radius. Do better: the
# closest approach of the top-view line to the axis has a closed form.

# %%
def my_line_inside(a, b, arm):
    raise NotImplementedError  # replace with your code


check_line_in_workspace(my_line_inside)

# %% [markdown]
# ## Instructor notes
# Testing the two ends fails at once (the core lies between them). Sampling at 0.1 fails on
# chords that dip into the core between samples (errata item 22). The closest approach
# t* = −(a·d)/(d·d) in top view, clamped to [0, 1], settles the inner radius exactly; the sector
# and the height band still need a check (dense sampling is fine there).
# Reference: `cylplan.virtual_goal.segment_in_workspace`.
