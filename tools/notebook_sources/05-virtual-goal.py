# %% [markdown]
# # 05 · The virtual goal point (§4-4, eq. 24–27)
#
# **Learning goals**
# 1. Tell when the straight line P_h→P_g leaves the workspace (it crosses the unreachable core around the column).
# 2. Find a virtual goal V_g that both ends see in straight lines inside W.
# 3. See what the printed search misses, and what eq. (27) really does.

# %%
import numpy as np

import cylplan
from cylplan import virtual_goal as vg
from cylplan.viz.errata import eq27_figure
from cylplan.viz.figures import top_view
from cylplan.viz.widget import Viewer
from cylplan.widgets import VirtualGoalExplorer

scene = cylplan.Scene.example("paper-virtual-goal")
arm = scene.arm
margins = cylplan.PlannerParams().margins

# %% [markdown]
# ## Does the line leave W?
# The paper samples r(t) = √(x(t)² + y(t)²) at t = 0, 0.1, …, 1 and compares it with the inner
# radius r_ib. cylplan computes the line's exact closest approach to the axis and tests dense
# points for the sector and height band too (errata item 22).

# %% tags=["nbval-check-output"]
print("printed test says the line leaves W:",
      vg.leaves_workspace_paper(arm, scene.start, scene.goal))
print("exact test says the line leaves W:  ",
      not vg.segment_in_workspace(arm, scene.start, scene.goal))
r_in = arm.workspace_bounds().r_inner
near_miss = (np.array([-(r_in - 1), 630.0, 300.0]),
             np.array([-(r_in - 1), -570.0, 300.0]))
print("a chord 1 mm inside r_ib: printed test says it leaves W:",
      vg.leaves_workspace_paper(arm, *near_miss),
      "| exact test:", not vg.segment_in_workspace(arm, *near_miss))

# %% [markdown]
# ## Drag the goal
# The grey cylinder is the core r < r_inner that the arm cannot reach. The line P_h→P_g is
# black, and **steel blue where it runs through the core** (the exact test: cylplan's corrected
# colour). The paper's 11 samples are the small spheres: dark orange (the colour of what the
# paper prints) where the printed test sees the core, grey where it does not. The purple lines
# are the search lines m→B of eq. (25), and the large purple sphere is the V_g the corrected
# search chooses, with the two straight lines it offers. Eq. (27)'s moved midpoint is shown
# printed (dark orange) and corrected (steel blue) for the n_d you set, each labelled in the view.
# Press **the samples miss the core** (or drag the goal across the column until the readout
# says **DISAGREE**): the line grazes the core between two samples. **the scene's goal** brings
# it back.

# %%
VirtualGoalExplorer(scene)

# %% [markdown]
# ## The search: eq. (24)–(26)
# Start at the midpoint m (eq. 24), walk toward a point B on the outer boundary in steps of
# t_m (eq. 25), and stop at the first V_g that is *proper* (eq. 26): both lines in W, and (the
# paper forgets these, item 24) V_g itself in W with the arm body clear of every obstacle.

# %% tags=["nbval-check-output"]
m = vg.midpoint(scene.start, scene.goal)
v = vg.find_virtual_goal(arm, scene.obstacle_array, scene.start, scene.goal,
                         np.random.default_rng(0), margins)
print("m   =", m.round(1))
print("V_g =", v.round(1))
print("proper:",
      vg.is_proper(arm, scene.obstacle_array, scene.start, scene.goal, v, margins))

# %% [markdown]
# ## Eq. (27): moving m
# If no t_m works, the paper replaces m by (X_h + X_g)·n_d with a random 0 < n_d < 1. That only
# slides m along the ray from the base through the midpoint: with a radial B it is the same
# search line again (errata item 25). cylplan moves m along the segment instead:
# m = X_h + n_d(X_g − X_h).

# %% tags=["nbval-check-output"]
for n_d in (0.25, 0.5, 0.75):
    p = vg.moved_midpoint_paper(scene.start, scene.goal, n_d)
    c = vg.moved_midpoint(scene.start, scene.goal, n_d)
    printed_angle = np.degrees(np.arctan2(p[1], p[0]))
    corrected_angle = np.degrees(np.arctan2(c[1], c[0]))
    print(f"n_d = {n_d}: printed m at polar angle {printed_angle:.2f} deg, "
          f"corrected m at {corrected_angle:.2f} deg")

# %%
eq27_figure(scene)

# %% [markdown]
# ## Planning through the virtual goal
# The path is planned in two parts: P_h → V_g, then V_g → P_g.

# %% tags=["nbval-check-output"]
result = cylplan.plan(scene, seed=0)
print("status:", result.status.value, "| virtual goals:", len(result.virtual_goals))
print("verify:", "clean" if cylplan.verify(result, scene).ok else "PROBLEMS")

# %%
top_view(scene, result)

# %%
viewer = Viewer(scene, result)
viewer.play(result)
viewer

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("05")
