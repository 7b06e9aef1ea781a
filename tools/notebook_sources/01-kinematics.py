# %% [markdown]
# # 01 · Kinematics: the DH matrices, derived (§2-1, eq. 1, 2, 5)
#
# **Learning goals**
# 1. Read the arm's Denavit–Hartenberg table and build each link's matrix.
# 2. Derive the paper's eq. (1) T_4^0 and eq. (2) T_2^0 with sympy, and check them entry by entry.
# 3. See that the numbers the package runs are *generated* from that derivation.
# 4. Pose the arm with a teach pendant.
#
# The paper prints eq. (1) and (2) but no DH table and no link dimensions. The table
# below reproduces both matrices exactly; the dimensions d1 = 250, a2 = 30, a3 = 60,
# d4 = 120 mm are **assumed** (errata item 1).

# %%
import sympy as sp

import cylplan
from cylplan import symbolic
from cylplan.widgets import TeachPendant

# %% [markdown]
# ## The DH table is data
# One row per link: (θ, d, a, α). Joint 1 turns the column (θ = q1), joint 2 lifts the
# carriage (d = q2), joint 3 extends the arm (d = q3), joint 4 turns the gripper (θ = q4).
# Note `sp.pi/2`: a float π/2 would leave cos(π/2) ≈ 6e-17 in the matrices.

# %% tags=["nbval-check-output"]
for i, (theta, d, a, alpha) in enumerate(symbolic.DH_TABLE, start=1):
    print(f"link {i}: theta = {theta}, d = {d}, a = {a}, alpha = {alpha}")

# %% [markdown]
# Each row becomes A_i = Rot_z(θ) · Trans_z(d) · Trans_x(a) · Rot_x(α):

# %% tags=["nbval-check-output"]
A = symbolic.link_matrices()
print(A[1])

# %% [markdown]
# ## Multiply, simplify, compare with the paper
# T_2^0 = A_1 A_2 and T_4^0 = A_1 A_2 A_3 A_4. sympy simplifies the product; the
# difference from the matrix the paper prints must simplify to zero, entry by entry.

# %% tags=["nbval-check-output"]
T2, T4 = symbolic.t2_0(), symbolic.t4_0()
print("T_2^0 =", T2)
print("T_2^0 - eq. (2) =", sp.simplify(T2 - symbolic.paper_eq2()))
print("T_4^0 - eq. (1) =", sp.simplify(T4 - symbolic.paper_eq1()))

# %% [markdown]
# The end-effector point is the last column, eq. (5). With L = d4 + q3 it reads
# x = a2·C1 − L·S1, y = a2·S1 + L·C1, z = d1 + q2 − a3: the point P_o2 = (a2·C1, a2·S1, d1 + q2)
# of frame 2, plus L along frame 2's z axis, minus a3 in z.

# %% tags=["nbval-check-output"]
print(symbolic.position().T)

# %% [markdown]
# ## The code the package runs is generated
# `python -m cylplan.symbolic` prints these expressions as numpy code, with common
# subexpressions shared, into `cylplan/_kinematics.py`; a test fails if the
# committed file ever differs from a fresh generation. Here is the generated eq. (5):

# %% tags=["nbval-check-output"]
source = symbolic.generate_source()
start = source.index("def phi(")
print(source[start:source.index("return out", start) + len("return out")])

# %% tags=["nbval-check-output"]
arm = cylplan.Arm()
q = [1.0, 100.0, 200.0, 0.3]
print("P_h =", arm.fk(q).round(3))
print("exact IK of P_h:", arm.ik(arm.fk(q)).round(9))

# %% [markdown]
# ## Teach pendant
# Drag the sliders: q1 and q4 in degrees, q2 and q3 in millimetres. The readout
# gives P_h (eq. 5), frame 2's origin P_o2 (eq. 2) and P_rh, where the horizontal
# arm ends, a3 above P_h.

# %%
scene = cylplan.Scene.example("paper-six-obstacles")
TeachPendant(scene)

# %% [markdown]
# **Try it.** Set q3 to 0: how far from the column is P_h? (It is √(a2² + d4²) ≈ 123.7 mm,
# the inner radius of the workspace: next notebook.)

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("01")
