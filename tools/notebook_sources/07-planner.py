# %% [markdown]
# # 07 · The off-line path mode, end to end (§6)
#
# **Learning goals**
# 1. Run the whole planner and read what it reports: a status, the path, the joint sets, the trace.
# 2. Scrub through the trace step by step: vectors, cone, events.
# 3. Edit a scene and watch the path replan.
# 4. Meet a local minimum (which the paper says cannot happen) and its escape.
# 5. See what cylplan adds where the field alone is not enough: a bridge and a shortcut pass,
#    and a proof when no path exists at all.

# %%
import time

import numpy as np
from matplotlib.figure import Figure

import cylplan
from cylplan.viz.figures import heights_figure, top_view
from cylplan.widgets import SceneEditor, StepExplorer

scene = cylplan.Scene.example("paper-six-obstacles")

# %% [markdown]
# ## One plan
# Every parameter lives in `PlannerParams`, with its unit; the defaults:

# %% tags=["nbval-check-output"]
params = cylplan.PlannerParams()
print(f"rho = {params.rho} mm, alpha = {params.alpha_near}/{params.alpha_far} mm, "
      f"F = {params.arm_margin} mm, F_ee = {params.ee_margin} mm, "
      f"u = {params.q2_step} mm, "
      f"gamma_h = {np.degrees(params.cone_half_angle):.0f} deg")
result = cylplan.plan(scene, params=params, seed=0)
print("status:", result.status.value, "| steps:", result.steps,
      "| points:", len(result.points))
print("events:", sorted({e.split(':')[0] for _, e in result.events}))
print("verify:", "clean" if cylplan.verify(result, scene).ok else "PROBLEMS")

# %% [markdown]
# The statuses: **reached**; **local_minimum** (progress stalled and no escape worked);
# **arm_blocked** (no q2 height clears the arm); **no_virtual_goal** (the line leaves W and no
# proper V_g exists); **step_limit**; **time_limit** (the plan's `time_budget`, 0.5 s of CPU by
# default, ran out: you get the path found so far, every motion of it proven clear); **cancelled**
# (the caller stopped it: `SceneEditor` does when you drag on); **goal_blocked** and
# **start_blocked** (the arm at the goal, or boxed in at the start, lies closer to an obstacle than
# the motion proof's `sweep_margin`: reported at once, without a search); **no_path** (proven: no
# motion from the start to the goal keeps the margins, see below); and **collided** and
# **left_workspace**, which only the paper's own pipeline can return (its path runs through an
# obstacle, or steps outside the joint limits; either way the path is kept for study). The
# planner always ends with one of them.

# %% tags=["nbval-check-output"]
short = cylplan.plan(scene, params=params.replace(max_steps=20))
print("with max_steps = 20:", short.status.value, "-", short.message)

# %% [markdown]
# Every plan also has a **time budget**: `time_budget` seconds of CPU (0.5 by default). Steps a
# thousand times smaller than the defaults cannot reach the goal within a millisecond; a
# `sweep_margin` of a metre cannot be kept at the goal at all, and the planner says so before it
# searches (0 steps):

# %% tags=["nbval-check-output"]
tiny = params.replace(alpha_near=0.05, alpha_far=0.05, stall_window=100_000,
                      max_steps=100_000, time_budget=0.001)
tiny_steps = cylplan.plan(scene, params=tiny)
print("1 ms for 0.05 mm steps:", tiny_steps.status.value,
      "| a path so far:", len(tiny_steps.points) > 1,
      "| safe:", cylplan.verify(tiny_steps, scene).safe)
wide = cylplan.plan(scene, params=params.replace(sweep_margin=1000.0))
print("sweep_margin = 1 m:", wide.status.value, "after", wide.steps, "steps -",
      wide.message)

# %% [markdown]
# ## Step by step
# Drag the step slider or press play: the arm, the attract (orange), repel (wine) and
# resultant (indigo) vectors, and the step's events. The arm walks the field's own steps (the
# grey tube); the dark tube is the path the plan returns, after the shortcut pass (below). The
# camera follows the step, close enough to read the arrows; untick "camera follows the step" to
# see the whole scene.

# %%
StepExplorer(scene, result)

# %%
fig = Figure(figsize=(12, 5), layout='constrained')
axes = fig.subplots(1, 2)
top_view(scene, result, ax=axes[0])
heights_figure(scene, result, ax=axes[1])
fig

# %% [markdown]
# ## Edit the scene
# Pick an obstacle and move it, or move the goal: the path is replanned and redrawn. The plan
# itself takes a few milliseconds; what you see also waits for the kernel and the browser, so
# expect the view to follow within a fraction of a second (longer on a busy JupyterHub). While a
# replan runs the readout says **searching…**. A new move cancels a replan that is still running,
# and each replan gets 0.2 s of CPU: where there is no way in, you read *no path within 0.2 s*
# and see the path found so far. An invalid scene, say an obstacle on the start, is refused with
# the reason, and the last valid one stays.

# %%
SceneEditor(scene)

# %% [markdown]
# ## A local minimum, and the escape
# The paper implies its vector method has no local minima (errata item 29). In `trap-near-core`
# an obstacle hugging the inner workspace boundary pins the end effector against the core. The
# plain field stalls; cylplan's escape picks a waypoint around the blocking cylinder (or over it,
# or at random nearby), reachable in a proven-clear straight line, and carries on.

# %% tags=["nbval-check-output"]
trap = cylplan.Scene.example("trap-near-core")
plain = cylplan.plan(trap, params=params.replace(escape=False), seed=0)
escaped = cylplan.plan(trap, params=params, seed=0)
print("without escape:", plain.status.value)
print("with escape:   ", escaped.status.value, "after", escaped.escapes,
      "escape waypoint(s); verify",
      "clean" if cylplan.verify(escaped, trap).ok else "PROBLEMS")

# %%
fig = Figure(figsize=(12, 6), layout='constrained')
axes = fig.subplots(1, 2)
top_view(trap, plain, ax=axes[0], title="trap-near-core, no escape")
top_view(trap, escaped, ax=axes[1], title="trap-near-core, with escape")
fig

# %% [markdown]
# ## When the field is not enough: the bridge and the shortcut pass
# Two additions of cylplan's, both held to the same margins and motion proof as a field step:
#
# - **The shortcut pass.** The field's path bends round every obstacle it feels, and lifts and
#   drops q2 step by step over the tops (the zig-zag of heights you may see with the pass off).
#   Once a path is found, each of its corners is joined to the farthest later corner that a
#   straight, proven-clear line can reach, and then each corner left is cut by a proven chord
#   (the smoothing step). `shortcut=False` keeps the field's own path.
# - **The bridge.** Where the field reaches a dead end with its escapes spent (or after three
#   escapes in a row that brought it no nearer the goal), or finds no virtual goal (a goal
#   "the long way round" a wide q1 sector), a joint-space RRT-Connect
#   joins the field's path to the goal. Joint motions between poses inside the limits stay in
#   W, so no virtual goal is needed. The message and the trace's events say when it ran.

# %% tags=["nbval-check-output"]
from cylplan.bench.metrics import vertical_reversals

field_path = cylplan.plan(scene, params=params.replace(shortcut=False), seed=0)
for label, r in (("field's path", field_path), ("after the pass", result)):
    print(f"{label:>14}: {r.length:6.1f} mm, {len(r.points):3d} points,",
          f"height reverses {vertical_reversals(r.points):2d} times (by > 1 mm)")

# %%
fig = Figure(figsize=(12, 4.5), layout='constrained')
axes = fig.subplots(1, 2)
heights_figure(scene, field_path, ax=axes[0])
axes[0].set_title("shortcut=False: the field's own path")
heights_figure(scene, result, ax=axes[1])
axes[1].set_title("default: after the shortcut pass")
fig

# %% tags=["nbval-check-output"]
from cylplan.bench.scenes import long_way_scene

far = long_way_scene(32)  # the field finds no virtual goal here
print("q1 limits (deg):", np.round(np.degrees(far.arm.q1_limits), 1))
for label, p in (("field alone", params.replace(escape=False)), ("cylplan", params)):
    r = cylplan.plan(far, params=p, seed=0)
    print(f"{label:>11}: {r.status.value}, bridge poses {r.bridge_poses},",
          "verify", "clean" if cylplan.verify(r, far).ok else "not clean")

# %% [markdown]
# ## When there is no way at all
# A search can only fail to find a path: it cannot tell "none found" from "none exists", and
# would search until its budget ran out. For this arm cylplan can tell. Raising the arm never
# brings it nearer an obstacle (the arm only hits below a top plus F_z, the drop only below a
# top plus F_ee), so if the start and goal are joined at all, they are joined with q2 at its
# top, where only the taller obstacles remain, in the plane of q1 and q3. Four posts taller than
# the arm round the base cut that plane into closed rooms, one between each two posts: the plan
# ends **no_path** once the field is stuck, naming the posts that wall the start in
# (`cylplan/reachability.py`). In the top view, the start's room lies between posts 1 and 2.

# %% tags=["nbval-check-output"]
import textwrap

posts = [(150, 0), (0, 150), (-150, 0), (0, -150)]
rooms = scene.replace(obstacles=[cylplan.Cylinder(x, y, 25, 900) for x, y in posts])
walled = cylplan.plan(rooms, params=params, seed=0)
print("status:", walled.status.value, "| bridge poses:", walled.bridge_poses,
      "| verify:", "safe" if cylplan.verify(walled, rooms).safe else "PROBLEMS")
print(textwrap.fill(walled.message, 95))

# %%
fig = Figure(figsize=(6.5, 6), layout='constrained')
top_view(rooms, walled, ax=fig.subplots(),
         title="posts taller than the arm: the start's room has no way out")
fig

# %% [markdown]
# ## And the paper's pipeline?
# `mode="paper"` runs the printed equations with only the unavoidable fixes. Its path runs
# through obstacles; `verify` says where.

# %% tags=["nbval-check-output"]
paper = cylplan.plan(scene, params=params.replace(mode="paper"))
report = cylplan.verify(paper, scene)
print("paper mode:", paper.status.value,
      "| first colliding joint set:", report.first_collision,
      f"| deepest overlap {-report.min_clearance:.1f} mm")

# %% [markdown]
# ## How is it this fast, and can I change it?
# A plan takes a few milliseconds, so `SceneEditor` replans while you drag. Two reasons, neither
# of which changes a single decision: the planner keeps, for each obstacle, a lower bound on its
# distance and skips the obstacles that are clearly far away (a *Verlet list*); and the planner's
# modules are typed Python that the install also compiles with mypyc, when a C compiler is there.
# `cylplan.KERNEL` says which is running. The loop of Fig. 8 is `cylplan/planner.py`; one step of
# the field is `cylplan/corrected_step.py` (the printed one: `paper_step.py`); the escapes and the
# bridge are `escapes.py` and `postpass.py`. **Edit any of them and restart the kernel: your edit
# runs** (as plain Python, until the next install compiles it).

# %%
print(cylplan.KERNEL)
start = time.perf_counter()
for _ in range(10):
    cylplan.plan(scene, params=params)
print(f"one plan of {scene.name}: {(time.perf_counter() - start) / 10 * 1000:.1f} ms")

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("07")
