# %% [markdown]
# # 03 · The vectors (§3, eq. 6–12)
#
# **Learning goals**
# 1. Compute the attract vector P_h→P_g (eq. 6), the repel vector (eq. 7–9), their resultant (eq. 10) and the step (eq. 11–12).
# 2. See why the printed repel vector **cannot steer**: it always points straight back along the attract vector.
# 3. Use the corrected repel vector: along the obstacle's outward surface normal, weighted k_rep(ρ/D_a − 1).
#
# Symbols: P_h the end effector, P_g the goal, P_o the predicted contact point on an obstacle,
# D_a = |P_h P_o| (eq. 9), ρ the influence distance, α the step size.

# %%
import numpy as np

import cylplan
from cylplan import vectors
from cylplan.widgets import VectorExplorer

# %% [markdown]
# ## The printed field, on one concrete case
# The paper finds P_o by walking along the line P_h→P_g (§4-2), so P_o lies **on** that line.
# Then X_h − X_o = −D_a·û, exactly antiparallel to the attract vector, and the resultant
# R = (D_hg − D_a)·û has the attract vector's direction (errata item 7).

# %% tags=["nbval-check-output"]
p_h, p_g = np.array([-300.0, 300.0, 380.0]), np.array([-380.0, -330.0, 420.0])
p_o = p_h + 0.3 * (p_g - p_h)                       # a contact on the way
attract = vectors.attract(p_h, p_g)                  # eq. (6)
repel = vectors.repel_paper(p_h, p_o, rho=300.0)     # eq. (7) gated by eq. (8)
r = vectors.resultant(attract, [repel])              # eq. (10)
cos = attract @ r / np.linalg.norm(attract) / np.linalg.norm(r)
print("|repel| =", round(float(np.linalg.norm(repel)), 1), "mm")
angle = np.degrees(np.arccos(min(1, cos)))
print("angle between the resultant and the attract vector:",
      round(float(angle), 6), "deg")

# %% [markdown]
# Eq. (11) as printed, P_h_new = α·R/|R|, is a displacement, not a point: it drops "+ P_h"
# (errata item 10). Eq. (12) picks the step: α_near within ρ of an obstacle, α_far elsewhere.
# The paper gives 0.2 and 1.2 with no unit; cylplan reads them as centimetres (2 and 12 mm).

# %% tags=["nbval-check-output"]
print("printed eq. (11):", vectors.step_paper(r, 12.0).round(3))
print("corrected:       ", vectors.step(p_h, r, 12.0).round(3))
print("eq. (12):", vectors.step_size(np.array([40.0]), 60.0, 2.0, 12.0), "mm near,",
      vectors.step_size(np.array([90.0]), 60.0, 2.0, 12.0), "mm far")

# %% [markdown]
# ## The corrected repel vector
# Along the outward surface normal n at the predicted contact, with weight k_rep(ρ/D_a − 1):
# zero at ρ, unbounded at contact. Unless the motion hits the cylinder dead centre, n has a
# component across the line of motion, and the step slides around the obstacle.

# %% tags=["nbval-check-output"]
weights = vectors.repel_weight(np.array([60.0, 30, 10, 2]), rho=60.0, k_rep=1.0)
print("weights at D_a = 60, 30, 10, 2 mm:", weights)

# %% [markdown]
# ## Both fields at one point of a real scene
# `cylplan.field_at` runs exactly one planner step and returns its record.

# %% tags=["nbval-check-output"]
scene = cylplan.Scene(obstacles=[cylplan.Cylinder(-340, 20, 50, 500)],
                      start=p_h, goal=p_g)
for mode in ("paper", "corrected"):
    params = cylplan.PlannerParams(mode=mode, rho=300.0)
    rec = cylplan.field_at(scene, p_h, params=params)
    a = rec.attract / np.linalg.norm(rec.attract)
    res = rec.resultant / np.linalg.norm(rec.resultant)
    turn = np.degrees(np.arccos(min(1, a @ res)))
    print(f"{mode:9s}: {len(rec.repels)} repel vector(s),",
          f"the step turns {turn:.2f} deg")

# %% [markdown]
# ## Explore
# Move the end effector, the goal and the obstacle; switch between the printed and the
# corrected field. The arrows start at P_h and are drawn over everything, so no obstacle
# hides them: **orange** the attract vector, **wine** each repel vector, **indigo** the
# resultant R, **steel blue** the step's direction R/|R| (its real length α is 2 or 12 mm). Every
# vector is measured in units of the attract vector, drawn at the "mm per unit" you choose.
#
# In the opening pose both fields have a repel vector. The printed one points straight back
# along the attract vector, so the resultant does not turn (0 deg in the readout); the
# corrected one points along the obstacle's surface normal, and the step turns away from
# the obstacle. Move P_h toward the obstacle: the printed repel vector *shrinks* (its length
# is D_a), the corrected one grows without bound.

# %%
VectorExplorer()

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("03")
