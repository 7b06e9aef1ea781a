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
# ## Exercise: your parameters (4 points · the check allows 10 s of CPU time)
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
