# %% [markdown]
# # Welcome to cylplan
#
# **cylplan** plans, checks, shows and executes collision-free paths for a 4-DOF
# cylindrical manipulator among static cylinder obstacles, after the paper
# *"Cylindrical Manipulator Path Planning Among Static Obstacles Using Artificial
# Potential Fields"* (the text at hand gives its title, abstract and keywords, in English and
# Arabic, but no authors, venue or year, so none are cited here). It teaches the paper **and
# where it goes wrong**: the
# planner you run here is the corrected one, and the paper's own pipeline is
# kept beside it so you can watch it fail.
#
# **Learning goals of this notebook**
# 1. See the whole method (§3–§6 of the paper) in three cells.
# 2. Know what the status of a plan means, and why a path is only trusted after an independent check.
# 3. Find your way through the series.
#
# Lengths are in millimetres and angles in radians inside the library. The arm's
# dimensions d1 = 250, a2 = 30, a3 = 60, d4 = 120 mm are **assumed**: the paper
# does not give them.

# %%
import cylplan
from cylplan.viz.figures import top_view
from cylplan.viz.widget import Viewer

# %% [markdown]
# ## 1. A scene
# Six cylinders stand between the start and the goal of the end effector, like the
# paper's first experiment (Fig. 9). The paper gives no coordinates; these are ours.

# %% tags=["nbval-check-output"]
scene = cylplan.Scene.example("paper-six-obstacles")
print(scene.name, "-", len(scene.obstacles), "obstacles")
print("start", scene.start, "goal", scene.goal)

# %% [markdown]
# ## 2. Plan
# `cylplan.plan` runs the off-line path mode: attract toward the goal (eq. 6),
# repel from the obstacles in the way (eq. 7–10, corrected), step (eq. 11–12), keep
# the arm clear by moving joint 2 (eq. 18–21), and solve the joints at every point.
# It always ends with a **status**: it never loops forever and never returns a
# path through an obstacle.

# %% tags=["nbval-check-output"]
result = cylplan.plan(scene, seed=0)
print("status:", result.status.value)
print("steps:", result.steps, "| path points:", len(result.points),
      "| virtual goals:", len(result.virtual_goals))
print(f"path length: {result.length:.1f} mm")

# %% [markdown]
# ## 3. Check it independently
# `cylplan.verify` shares no code with the planner's collision checks. It moves
# the arm between consecutive joint sets the way a controller would (linearly in
# joint space, no arm point moving more than 0.5 mm between samples) and measures
# the exact distance from the arm body to every cylinder.

# %% tags=["nbval-check-output"]
report = cylplan.verify(result, scene)
print(report.summary())

# %%
top_view(scene, result)

# %% [markdown]
# ## And the paper's own pipeline?
# The same scene, planned as printed (`mode="paper"`). Its repel vector points
# straight back along the attract vector, so it cannot steer around anything
# (errata item 7), and its arm test looks at the wrong height (item 19):

# %% tags=["nbval-check-output"]
paper = cylplan.plan(scene, params=cylplan.PlannerParams(mode="paper"))
paper_report = cylplan.verify(paper, scene)
print("paper mode status:", paper.status.value)
print("collides:", paper_report.collision,
      "| first colliding set:", paper_report.first_collision)

# %% [markdown]
# Both paths in 3-D: the corrected one (dark) reaches the goal and is verified clean; the
# paper's (dark orange, the colour of what the paper prints) runs into an obstacle, and the arm stands at its first colliding joint
# set. Drag to turn the view; click it first to zoom with the wheel.

# %%
viewer = Viewer()
viewer.show_pipelines(scene, result, paper, paper_report.first_collision)
viewer

# %% [markdown]
# ## The series
# | notebook | paper | what you do |
# |---|---|---|
# | 00-welcome | all | this page |
# | 01-kinematics | §2-1, eq. (1), (2), (5) | derive the DH matrices with sympy; a teach pendant |
# | 02-workspace | §2-2 | Fig. 2 and the exact reachable region |
# | 03-vectors | §3, eq. (6)–(12) | attract, repel and resultant arrows |
# | 04-collisions | §4, eq. (13)–(23) | end-effector and arm detection, the cones |
# | 05-virtual-goal | §4-4, eq. (24)–(27) | when the straight line leaves the workspace |
# | 06-joint-solve | §5-1, eq. (28)–(30) | the paper's solve against the exact one |
# | 07-planner | §6 | the off-line path mode, step by step |
# | 08-real-mode | §6 | stream the joint sets to a controller |
# | 09-errata | all | every correction, printed beside the fix |
#
# How fast it all is, measured against baselines: the README's "Performance" section and
# `make bench`. Every library function the notebooks use names, in its docstring, the
# equation it implements.
