# %% [markdown]
# # 02 · The workspace (§2-2, Fig. 2)
#
# **Learning goals**
# 1. Reproduce the paper's Fig. (2): hold two joints at their limits, sweep the third.
# 2. Describe the exact reachable region W: a thick cylindrical-shell *sector*.
# 3. See why the sector's edges are not radial, and test any point for reachability.

# %%
import numpy as np

import cylplan
from cylplan.viz.figures import workspace_figure
from cylplan.widgets import WorkspaceProbe

arm = cylplan.Arm()

# %% [markdown]
# ## The bounds
# From eq. (5): x² + y² = a2² + (d4 + q3)², so q3's limits give a radial band; z = d1 + q2 − a3,
# so q2's give a height band; q1's limits cut a sector.

# %% tags=["nbval-check-output"]
b = arm.workspace_bounds()
print(f"radius  {b.r_inner:.1f} .. {b.r_outer:.1f} mm")
print(f"height  {b.z_min:.1f} .. {b.z_max:.1f} mm")
print(f"q1      {np.degrees(b.q1_min):.0f} .. {np.degrees(b.q1_max):.0f} deg")

# %% [markdown]
# ## Fig. (2), and the exact region beside it
# Left: the paper's construction. Right: 20 000 random points at mid height, coloured by the
# exact test `arm.in_workspace`.

# %%
workspace_figure(arm)

# %% [markdown]
# ## The sector's edges are tangent, not radial
# At q1 = 0 the end effector sits at [a2, L]: its polar angle is atan2(L, a2), which changes
# with the reach L. The edges are half-lines tangent to the circle of radius a2 (errata item 3).
# A 190° sector is not convex. Yet for the default arm, a straight line between two points of W
# leaves W only through the core around the column (notebook 05): the outer radius and the
# height band are convex, and the sector's 170° gap lies behind the core. With a q1 range wider
# than 180° a line can also leave through the gap without touching the core.

# %% tags=["nbval-check-output"]
for reach in (123.7, 400.0, 704.2):
    p = arm.fk([0.0, 100.0, reach - arm.d4])
    angle = np.degrees(np.arctan2(p[1], p[0]))
    print(f"L = {reach:6.1f} mm: polar angle of the q1 = 0 edge = {angle:.2f} deg")

# %% [markdown]
# ## Exact test against IK feasibility
# `in_workspace` checks the bands and the sector; solving the IK and checking the limits is
# the brute-force definition. They agree on every one of 100 000 random points:

# %% tags=["nbval-check-output"]
rng = np.random.default_rng(0)
n = 100_000
pts = np.column_stack([rng.uniform(-750, 750, n),
                       rng.uniform(-750, 750, n),
                       rng.uniform(150, 660, n)])
inside = arm.in_workspace(pts)
q = arm.ik(pts, check=False)
feasible = arm.within_limits(np.nan_to_num(q, nan=-1e9)) & np.isfinite(q).all(axis=1)
print("inside W:", int(inside.sum()), "| IK-feasible:", int(feasible.sum()),
      "| disagreements:", int((inside != feasible).sum()))

# %% [markdown]
# An unreachable point raises `cylplan.OutOfWorkspace`, naming the bound it breaks:

# %% tags=["nbval-check-output"]
try:
    arm.ik([10.0, 10.0, 300.0])
except cylplan.OutOfWorkspace as error:
    print(error.bound, "-", error)

# %% [markdown]
# ## Probe a point
# Slide x, y, z: the readout says whether the arm reaches the point, and why not. The sphere
# in the view turns red when it cannot.

# %%
WorkspaceProbe(cylplan.Scene.example("paper-six-obstacles"))

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("02")
