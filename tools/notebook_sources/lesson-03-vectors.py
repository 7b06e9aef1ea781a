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
# ## Exercise 1: the attract vector, eq. (6) (1 point · the check allows 10 s of CPU time)
# The corrected field uses the *unit* vector from P_h toward P_g.

# %% solution="attract"
def attract(p_h, p_g):
    ### BEGIN SOLUTION
    d = np.asarray(p_g, dtype=float) - np.asarray(p_h, dtype=float)
    return d / np.linalg.norm(d)
    ### END SOLUTION


# %% check="attract" points=1
feedback = check("attract", attract)
print(feedback)
feedback.points(1)

# %% [markdown]
# ## Exercise 2: the printed repel vector, eq. (7) gated by eq. (8) (1 point · the check allows 10 s of CPU time)
# X_h − X_o, the vector from the contact point P_o to P_h, when D_a = |P_h P_o| ≤ ρ;
# otherwise zero.

# %% solution="repel_printed"
def repel_printed(p_h, p_o, rho):
    ### BEGIN SOLUTION
    v = np.asarray(p_h, dtype=float) - np.asarray(p_o, dtype=float)
    return v if np.linalg.norm(v) <= rho else np.zeros(3)
    ### END SOLUTION


# %% check="repel_printed" points=1
feedback = check("repel_printed", repel_printed)
print(feedback)
feedback.points(1)

# %% [markdown]
# ## Exercise 3: the corrected repel vector (2 points · the check allows 10 s of CPU time)
# Along the obstacle's outward unit normal at the contact point, weighted
# k_rep·(ρ/D_a − 1) when D_a ≤ ρ, and zero beyond ρ.

# %% solution="repel_corrected"
def repel_corrected(normal, d_a, rho, k_rep):
    ### BEGIN SOLUTION
    if d_a > rho:
        return np.zeros(3)
    return np.asarray(normal, dtype=float) * k_rep * (rho / d_a - 1.0)
    ### END SOLUTION


# %% check="repel_corrected" points=2
feedback = check("repel_corrected", repel_corrected)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 4: the resultant and one step, eq. (10)–(11) (2 points · the check allows 10 s of CPU time)
# R is the unit attract vector plus every repel vector in `repels` (a list, maybe empty);
# return the new end-effector point, α mm from P_h along R.

# %% solution="field_step"
def field_step(p_h, p_g, repels, alpha):
    ### BEGIN SOLUTION
    r = attract(p_h, p_g) + sum(repels, np.zeros(3))
    return np.asarray(p_h, dtype=float) + alpha * r / np.linalg.norm(r)
    ### END SOLUTION


# %% check="field_step" points=2
feedback = check("field_step", field_step)
print(feedback)
feedback.points(2)
