# %% [markdown]
# # 04 · Collision detection (§4, eq. 13–23)
#
# **Learning goals**
# 1. Predict where the end effector's motion P_h→P_g first touches a cylinder (eq. 15–17), and see where the printed formulas fail.
# 2. Check the arm body, the horizontal arm P_o2→P_rh and the gripper drop, against the obstacles (eq. 18–20).
# 3. Clear an arm collision by moving joint 2 (eq. 21).
# 4. Save work with cones around the motion without ever ignoring an obstacle in the way (eq. 22–23).

# %%
import numpy as np

import cylplan
from cylplan import collision
from cylplan import obstacles as obs
from cylplan.viz.collision_view import collision_case, collision_figure
from cylplan.viz import palette
from cylplan.viz.errata import counts_figure, kept_figure
from cylplan.widgets import CollisionExplorer

arm = cylplan.Arm()
rng = np.random.default_rng(1)

# %% [markdown]
# ## See it first
# The explorer runs every test of this notebook on one motion P_h→P_g, the arm at P_h and
# one cylinder. In 3-D: the obstacle and, translucent, the obstacle grown by the end
# effector's margin F_ee; the motion (black); the **exact entry point and its outward
# normal** (steel blue, cylplan's corrected colour); the paper's P_C (dark orange, the colour of
# what the paper prints, usually far off the line) and the corrected foot point (steel blue, on
# it); the **arm at its real height z_h + a3** (sand) above the height **eq. (20) looks at,
# z_h** (dark orange bar); and, when the arm hits, the **q2 escape** (green). Each is labelled in
# the view, and the legend names every colour. Below it, a top view with both cones and the arm's vertical plane. Move the
# obstacle: the table says each test's verdict, printed against exact.

# %%
CollisionExplorer()

# %% [markdown]
# ## The end effector: eq. (16) as printed
# The paper projects the obstacle's reference point P_ro (at its base, z = 0) onto the line,
# calls the foot P_C and asks whether P_C ∈ Ō. As printed, θ is the supplement of the angle at
# P_g, so D_Cg comes out negative, and P_C = (X_g + X_h)·D_Cg/D_hg is not even on the line
# (errata item 14):

# %% tags=["nbval-check-output"]
p_h = np.array([-350.0, 350, 380])
p_g = np.array([-380.0, -330, 420])
p_ro = np.array([-360.0, 100, 0])
printed = collision.foot_point_paper(p_h, p_g, p_ro)
corrected = collision.foot_point(p_h, p_g, p_ro)
d = (p_g - p_h) / np.linalg.norm(p_g - p_h)
off_line = lambda p: float(np.linalg.norm(np.cross(p - p_h, d)))  # noqa: E731
print(f"printed:   D_Cg = {printed['D_Cg']:.1f} mm,",
      f"P_C {off_line(printed['P_C']):.1f} mm off the line")
print(f"corrected: P_C = {corrected.round(1)},",
      f"{off_line(corrected):.1e} mm off the line")

# %% [markdown]
# The same case with a cylinder of radius 50 mm standing on P_ro: the printed P_C (dark orange
# cross) lies far from the motion; the corrected one is the foot on the segment.

# %%
collision_figure(collision_case(arm, p_h, p_g, [p_ro[0], p_ro[1], 50.0, 500.0]))

# %% [markdown]
# Even with P_C fixed, testing only P_C ∈ Ō misses real hits, because P_ro sits at the
# floor and pulls the foot away from where the motion crosses the cylinder (errata item 15).
# cylplan intersects the segment with the cylinder exactly (`collision.segment_entry`) and
# returns the entry point and the outward normal there (replacing the 0.01 walk of eq. 17).

# %% tags=["nbval-check-output"]
hits = foot_hits = 0
while hits < 400:
    row = np.array([[rng.uniform(-500, 0), rng.uniform(-400, 400),  # x, y
                     rng.uniform(20, 80), rng.uniform(100, 600)]])   # radius, height
    a, b = rng.uniform([-600, -500, 190], [0, 500, 620], size=(2, 3))
    t, _, _ = collision.segment_entry(a, b, row)
    if np.isfinite(t[0]):
        hits += 1
        foot = collision.foot_point(a, b, [row[0, 0], row[0, 1], 0.0])
        foot_hits += bool(obs.contains(row, foot)[0])
print(f"segments that truly hit a cylinder: {hits}; the P_C test finds {foot_hits}")

# %%
found_by = {"exact segment test": hits, "P_C ∈ Ō test": foot_hits}
counts_figure("item 15: true hits found, of 400 segments that hit", found_by,
              [palette.mpl("corrected"), palette.mpl("printed")])

# %% [markdown]
# ## The arm: eq. (18)–(20)
# The paper measures the arm at z_h, but the horizontal arm runs at z_rh = z_h + a3. As
# printed, D_real² works out to the horizontal distance squared plus a3·(2z_h + a3): it adds
# 162–280 mm in quadrature over W's heights (190–621.8 mm), and the test almost never fires
# (errata item 19). It also measures to the *infinite* arm
# line (item 20). cylplan tests the finite segment P_o2→P_rh and the gripper drop.

# %% tags=["nbval-check-output"]
rows = cylplan.Scene.example("paper-six-obstacles").obstacle_array
found = printed_found = 0
for q in rng.uniform(arm.limits[:, 0], arm.limits[:, 1], size=(3000, 4)):
    p_o2, p_rh, _ = arm.body(q)
    for i in np.flatnonzero(obs.horizontal_segment_touches(rows, p_o2, p_rh)):
        found += 1
        printed_found += collision.arm_distance_paper(arm, q, rows[i])["collides"]
print(f"arm-obstacle contacts: {found}; the printed eq. (20) detects {printed_found}")

# %%
counts_figure("items 19, 20: arm contacts found, of 3000 random poses",
              {"finite-segment test": found, "printed eq. (20)": printed_found},
              [palette.mpl("corrected"), palette.mpl("printed")])

# %% [markdown]
# ## Clearing the arm with joint 2: eq. (21)
# The paper adds ±i·u to q2. Which i, which u, which sign, and whether joint limits or the
# gripper are checked, it does not say (errata item 21). cylplan tries i = 1, 2, … over q2's
# whole range, both signs per i in a seeded random order, and takes the first height that
# clears the whole body at both the current and the next point. Floor-standing cylinders can
# only be cleared by lifting:

# %% tags=["nbval-check-output"]
wall = np.array([[-300.0, 0.0, 40.0, 450.0]])
q_now = np.append(arm.ik([-330, -150, 300]), 0.0)
q_next = np.append(arm.ik([-420, 20, 300]), 0.0)
arm_hits = collision.body_hits(arm, q_next, wall, 10, 10, 5)
print("arm hits at the next point:", bool(arm_hits.any()))
delta, i = collision.q2_escape(arm, q_now, q_next, wall, 5.0,
                               np.random.default_rng(0), (10.0, 10.0, 5.0))
height = arm.d1 + q_next[1] + delta
print(f"q2 escape: {delta:+.0f} mm (i = {i}, u = 5 mm);",
      f"arm height then {height:.0f} mm over a 450 mm obstacle")

# %% [markdown]
# In the arm's vertical plane (right): the arm (sand) runs through the wall; the printed
# test looks 60 mm lower (dark orange, dashed); the lift (green, dash-dotted) clears the top.

# %%
collision_figure(collision_case(arm, arm.fk(q_next), arm.fk(q_now), wall[0]))

# %% [markdown]
# ## The cones: eq. (22)–(23)
# To save work the paper keeps only obstacles whose reference point lies within a cone of
# half angle γ_h around the motion. Measured to the base point, that cone drops obstacles the
# motion hits (errata item 17). cylplan measures the top-view angle to the axis minus the
# obstacle's angular radius asin((R + F)/d), which can never drop one:

# %% tags=["nbval-check-output"]
kept = {"printed": [], "corrected": []}
segments = []
while len(segments) < 1000:
    row = np.array([[rng.uniform(-500, 0), rng.uniform(-400, 400),  # x, y
                     rng.uniform(20, 80), rng.uniform(100, 600)]])   # radius, height
    a, b = rng.uniform([-600, -500, 190], [0, 500, 620], size=(2, 3))
    if np.isfinite(collision.segment_entry(a, b, row)[0][0]):
        segments.append((a, b, row))
for gamma in (90, 60, 30):
    g = np.radians(gamma)
    printed = sum(bool(collision.ee_cone_select_paper(a, b, r, g)[0])
                  for a, b, r in segments)
    fixed = sum(bool(collision.ee_cone_select(a, b, r, g)[0]) for a, b, r in segments)
    print(f"gamma_h = {gamma:2d} deg: printed cone keeps {printed}/1000",
          f"hitting obstacles, corrected keeps {fixed}/1000")
    kept["printed"].append(printed)
    kept["corrected"].append(fixed)

# %%
kept_figure((90, 60, 30), kept["printed"], kept["corrected"], 1000)

# %% [markdown]
# Eq. (23) ranks several detected obstacles by (P_h→P_g · P_h→P_ro)/|P_h→P_g|²: the
# dimensionless parameter t of the projection, not its length as the text says (item 18),
# which ranks them the same.

# %% tags=["nbval-check-output"]
print("t of the projection:", collision.projection_t(p_h, p_g, p_ro).round(4))

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("04")
