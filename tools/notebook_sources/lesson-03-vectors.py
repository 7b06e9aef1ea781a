# %% [markdown]
# # Lesson 03 · The vectors (§3, eq. 6–12)
#
# Goes with `notebooks/03-vectors.ipynb`. Points are arrays `[x, y, z]` in mm. The printed
# field and the corrected one differ: write both, and see in the notebook why the printed
# repel vector cannot steer.
#
# The check runs your function in a process of its own, with numpy and Python's standard library
# but not cylplan: the `arm` it receives carries its numbers (`arm.d1`, `arm.a2`, `arm.a3`,
# `arm.d4`, `arm.q1_limits` … `arm.q4_limits`, `arm.limits`) and none of the library's methods.
# Each exercise states the CPU time the check allows for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Warm-up 1: the attract vector, eq. (6) (0.5 points · the check allows 10 s of CPU time)
# The corrected field uses the *unit* vector from P_h toward P_g.

# %% solution="attract"
def attract(p_h, p_g):
    ### BEGIN SOLUTION
    d = np.asarray(p_g, dtype=float) - np.asarray(p_h, dtype=float)
    return d / np.linalg.norm(d)
    ### END SOLUTION


# %% check="attract" points=0.5
feedback = check("attract", attract)
print(feedback)
feedback.points(0.5)

# %% [markdown]
# ## Warm-up 2: the printed repel vector, eq. (7) gated by eq. (8) (0.5 points · the check allows 10 s of CPU time)
# X_h − X_o, the vector from the contact point P_o to P_h, when D_a = |P_h P_o| ≤ ρ;
# otherwise zero.

# %% solution="repel_printed"
def repel_printed(p_h, p_o, rho):
    ### BEGIN SOLUTION
    v = np.asarray(p_h, dtype=float) - np.asarray(p_o, dtype=float)
    return v if np.linalg.norm(v) <= rho else np.zeros(3)
    ### END SOLUTION


# %% check="repel_printed" points=0.5
feedback = check("repel_printed", repel_printed)
print(feedback)
feedback.points(0.5)

# %% [markdown]
# ## Warm-up 3: the corrected repel vector (0.5 points · the check allows 10 s of CPU time)
# Along the obstacle's outward unit normal at the contact point, weighted
# k_rep·(ρ/D_a − 1) when D_a ≤ ρ, and zero beyond ρ.

# %% solution="repel_corrected"
def repel_corrected(normal, d_a, rho, k_rep):
    ### BEGIN SOLUTION
    if d_a > rho:
        return np.zeros(3)
    return np.asarray(normal, dtype=float) * k_rep * (rho / d_a - 1.0)
    ### END SOLUTION


# %% check="repel_corrected" points=0.5
feedback = check("repel_corrected", repel_corrected)
print(feedback)
feedback.points(0.5)

# %% [markdown]
# ## Warm-up 4: the resultant and one step, eq. (10)–(11) (0.5 points · the check allows 10 s of CPU time)
# R is the unit attract vector plus every repel vector in `repels` (a list, maybe empty);
# return the new end-effector point, α mm from P_h along R.

# %% solution="field_step"
def field_step(p_h, p_g, repels, alpha):
    ### BEGIN SOLUTION
    r = attract(p_h, p_g) + sum(repels, np.zeros(3))
    return np.asarray(p_h, dtype=float) + alpha * r / np.linalg.norm(r)
    ### END SOLUTION


# %% check="field_step" points=0.5
feedback = check("field_step", field_step)
print(feedback)
feedback.points(0.5)

# %% [markdown]
# ## Exercise 5: the step size, eq. (12), corrected (2 points · the check allows 10 s of CPU time)
# Eq. (12) takes the small step α_near within ρ and the large one α_far elsewhere, but switches
# on D_a, the contact distance along the motion, while its text says "the nearest obstacle"
# (errata item 11). Take the small step when *either* the nearest obstacle's surface (`gap`, mm)
# or any contact ahead (`contacts`, a list of D_a in mm, maybe empty) is within ρ (≤ ρ). And
# never step past the goal: when the goal is `d_goal` mm away and nearer than the step, the step
# is `d_goal`.

# %% solution="step_size"
def step_size(gap, contacts, d_goal, rho, alpha_near, alpha_far):
    ### BEGIN SOLUTION
    near = gap <= rho or any(d <= rho for d in contacts)
    return min(alpha_near if near else alpha_far, d_goal)
    ### END SOLUTION


# %% check="step_size" points=2
feedback = check("step_size", step_size)
print(feedback)
feedback.points(2)
