# %% [markdown]
# # Lesson 07 · Capstone: tune the plain potential field (§6)
#
# Goes with `notebooks/07-planner.ipynb`. Without its escape from local minima
# (`escape=False`), the corrected field with its default parameters reaches only 2 of the 8
# seeded hard scenes `cylplan.random_scene(seed, hard=True)` for the seeds below. Choose
# parameters so that it reaches all 8: each plan is judged by `cylplan.verify`. Your score is the
# share of the 6 scenes the defaults miss that your parameters reach with a clean path (so `{}`
# scores 0), halved if they lose one of the 2 the defaults reach.
#
# The check runs `tune_planner` in a process of its own, without cylplan (return the parameters
# you chose; the search belongs in the cells above), and plans the scenes itself.

# %% locked=true grade_id="imports"
import cylplan
from cylplan.lessons import check

SEEDS = (0, 1, 6, 8, 15, 47, 61, 110)
print("you may set: rho, alpha_near, alpha_far, k_rep, cone_half_angle, stall_window")

# %% [markdown]
# Explore first: plan one scene with your parameters and look at how it ends.

# %%
scene = cylplan.random_scene(6, hard=True)
trial = cylplan.PlannerParams(escape=False)
result = cylplan.plan(scene, params=trial, seed=0)
print(scene.name, result.status.value, "-", result.message)

# %% [markdown]
# ## Exercise 1: when has the field stalled? (2 points · the check allows 10 s of CPU time)
# A plain field can stop making progress without ever stopping: it circles, creeps or oscillates
# in a local minimum (errata item 29), and the planner then escapes (eq. 21's lift of q2, lesson
# 04). `distances` lists the distance to the target after each step, from step 0. Keep the best
# distance so far; a step that beats it by more than `alpha_near / 2` is progress and restarts
# the count. Return the first step at which `window` steps in a row brought no progress (the
# moment the planner escapes), or `None` if that never happens.

# %% solution="stall_step"
def stall_step(distances, window, alpha_near):
    ### BEGIN SOLUTION
    best, since = distances[0], 0
    for k in range(1, len(distances)):
        if distances[k] < best - 0.5 * alpha_near:
            best, since = distances[k], 0
        else:
            since += 1
        if since >= window:
            return k
    return None
    ### END SOLUTION


# %% check="stall_step" points=2
feedback = check("stall_step", stall_step)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 2: your parameters (4 points · the check allows 10 s of CPU time)
# Return a dict of `PlannerParams` fields, for example `{"rho": 60.0}`. Think about what
# ends a plan as a local minimum, and how far an obstacle pushes.

# %% solution="tune_planner"
def tune_planner():
    ### BEGIN SOLUTION
    return {"rho": 40.0, "stall_window": 120}
    ### END SOLUTION


# %% check="tune_planner" points=4
feedback = check("tune_planner", tune_planner)
print(feedback)
feedback.points(4)
