# %% [markdown]
# # 09 · Errata: where the paper goes wrong, shown live
#
# Each item that changes behaviour, with the printed formula beside the corrected one on a
# concrete case. The numbers are computed here, by the same library functions the planner
# uses, and each is pinned by a test in `tests/`. Item numbers follow the project's errata list.

# %%
import numpy as np

import cylplan
from cylplan import collision, joints, vectors
from cylplan import obstacles as obs
from cylplan import virtual_goal as vg
from cylplan.viz import errata, palette
from cylplan.viz.collision_view import collision_case, collision_figure
from cylplan.viz.goal_view import goal_case, goal_figure
from cylplan.viz.widget import Viewer

arm = cylplan.Arm()
six = cylplan.Scene.example("paper-six-obstacles")
rng = np.random.default_rng(9)

# %% [markdown]
# ## Item 4: "IK is not possible" — it is, in closed form

# %% tags=["nbval-check-output"]
q = np.array([2.0, 150.0, 320.0])
print("round trip ik(fk(q)) - q:", np.abs(arm.ik(arm.fk(q)) - q).max() < 1e-12)

# %% [markdown]
# ## Item 7: the printed repel vector cannot steer
# P_o lies on the line P_h→P_g, so X_h − X_o is antiparallel to the attract vector.

# %% tags=["nbval-check-output"]
p_h, p_g = np.array([-300.0, 300.0, 380.0]), np.array([-380.0, -330.0, 420.0])
turns = []
for t in rng.uniform(0.05, 0.95, 1000):
    p_o = p_h + t * (p_g - p_h)
    a = vectors.attract(p_h, p_g)
    r = vectors.resultant(a, [vectors.repel_paper(p_h, p_o, 1e9)])
    cos = a @ r / np.linalg.norm(a) / np.linalg.norm(r)
    turns.append(np.degrees(np.arccos(min(1.0, cos))))
print("printed: the step turns less than 1e-4 deg at every one of 1000 contacts:",
      max(turns) < 1e-4)
one_cylinder = cylplan.Scene(obstacles=[cylplan.Cylinder(-300, 40, 80, 500)],
                             start=p_h, goal=p_g)
rec = cylplan.field_at(one_cylinder, p_h, params=cylplan.PlannerParams(rho=300.0))
a, res = rec.attract, rec.resultant / np.linalg.norm(rec.resultant)
turn = np.degrees(np.arccos(a @ res))
print(f"corrected (surface normal): the step turns {turn:.2f} deg")

# %% [markdown]
# Printed (left): the repel vector (wine) lies on the attract line, pointing back; the
# resultant (indigo) keeps the attract vector's direction. Corrected (right): the repel
# vector follows the surface normal and the step turns away from the cylinder.

# %%
errata.repel_figure(one_cylinder)

# %% [markdown]
# ## Item 10: eq. (11) drops "+ P_h"

# %% tags=["nbval-check-output"]
print("printed:", vectors.step_paper([0, 3, 4], 5.0),
      "| corrected:", vectors.step([100, 200, 300], [0, 3, 4], 5.0))

# %%
errata.step_figure()

# %% [markdown]
# ## Items 14 and 15: eq. (16)'s foot point, and testing only P_C

# %% tags=["nbval-check-output"]
p_ro = np.array([-360.0, 100.0, 0.0])
printed = collision.foot_point_paper(p_h, p_g, p_ro)
print(f"printed D_Cg = {printed['D_Cg']:.1f} mm (negative: theta is the supplement)")
print("printed P_C =", printed["P_C"].round(1),
      "| corrected P_C =", collision.foot_point(p_h, p_g, p_ro).round(1))
hits = found = 0
while hits < 300:
    row = np.array([[rng.uniform(-500, 0), rng.uniform(-400, 400),  # x, y
                     rng.uniform(20, 80), rng.uniform(100, 600)]])   # radius, height
    a_, b_ = rng.uniform([-600, -500, 190], [0, 500, 620], size=(2, 3))
    if np.isfinite(collision.segment_entry(a_, b_, row)[0][0]):
        hits += 1
        foot = collision.foot_point(a_, b_, [row[0, 0], row[0, 1], 0])
        found += bool(obs.contains(row, foot)[0])
print(f"P_C-in-obstacle test finds {found} of {hits} true hits;",
      f"the exact entry finds {hits}")

# %%
collision_figure(collision_case(arm, p_h, p_g, [p_ro[0], p_ro[1], 50.0, 500.0]))

# %%
errata.counts_figure(f"item 15: true hits found, of {hits} segments that hit",
                     {"exact entry": hits, "P_C ∈ Ō test": found},
                     [palette.mpl("corrected"), palette.mpl("printed")])

# %% [markdown]
# ## Item 17: the cone of eq. (22) drops obstacles in the way

# %% tags=["nbval-check-output"]
kept_printed = kept = total = 0
while total < 500:
    row = np.array([[rng.uniform(-500, 0), rng.uniform(-400, 400),  # x, y
                     rng.uniform(20, 80), rng.uniform(100, 600)]])   # radius, height
    a_, b_ = rng.uniform([-600, -500, 190], [0, 500, 620], size=(2, 3))
    if np.isfinite(collision.segment_entry(a_, b_, row)[0][0]):
        total += 1
        gamma = np.radians(60)
        kept_printed += bool(collision.ee_cone_select_paper(a_, b_, row, gamma)[0])
        kept += bool(collision.ee_cone_select(a_, b_, row, gamma)[0])
print(f"gamma_h = 60 deg: printed cone keeps {kept_printed}/{total}",
      "obstacles that are hit;",
      f"corrected keeps {kept}/{total}")

# %%
errata.kept_figure([60], [kept_printed], [kept], total)

# %% [markdown]
# ## Items 19 and 20: the arm test looks at the wrong height

# %% tags=["nbval-check-output"]
rows = six.obstacle_array
contacts = printed_hits = fixed_z_hits = 0
for q in rng.uniform(arm.limits[:, 0], arm.limits[:, 1], size=(3000, 4)):
    p_o2, p_rh, _ = arm.body(q)
    for i in np.flatnonzero(obs.horizontal_segment_touches(rows, p_o2, p_rh)):
        contacts += 1
        printed_test = collision.arm_distance_paper(arm, q, rows[i], as_printed=True)
        fixed_z_test = collision.arm_distance_paper(arm, q, rows[i], as_printed=False)
        printed_hits += printed_test["collides"]
        fixed_z_hits += fixed_z_test["collides"]
print(f"{contacts} arm contacts: printed eq. (20) finds {printed_hits};",
      f"with z_rh = z_h + a3 it finds {fixed_z_hits};",
      f"the finite-segment test finds {contacts}")

# %%
errata.counts_figure(f"items 19, 20: arm contacts found, of {contacts}",
                     {"finite segment at z_h + a3": contacts,
                      "eq. (20) with z_rh = z_h + a3": fixed_z_hits,
                      "printed eq. (20)": printed_hits},
                     [palette.mpl(r) for r in ("corrected", "attract", "printed")])

# %% [markdown]
# ## Item 21: eq. (21)'s q2 step — lowering can never clear a floor-standing cylinder

# %% tags=["nbval-check-output"]
wall = np.array([[-300.0, 0.0, 40.0, 450.0]])
q_now = np.append(arm.ik([-330, -150, 300]), 0.0)
q_next = np.append(arm.ik([-420, 20, 300]), 0.0)
delta, i = collision.q2_escape(arm, q_now, q_next, wall, 5.0,
                               np.random.default_rng(0), (10.0, 10.0, 5.0))
lowered = [q_next + [0, -k * 5.0, 0, 0] for k in range(1, int(q_next[1] // 5) + 1)]
print(f"smallest clearing move: q2 {delta:+.0f} mm (i = {i})")
print("every lowering step still collides:",
      all(collision.body_hits(arm, q, wall, 10, 10, 5).any() for q in lowered))

# %%
collision_figure(collision_case(arm, arm.fk(q_next), arm.fk(q_now), wall[0]))

# %% [markdown]
# ## Item 22: the workspace line test samples too coarsely and ignores the sector

# %% tags=["nbval-check-output"]
r_in = arm.workspace_bounds().r_inner
chord = (np.array([-(r_in - 1), 630.0, 300.0]),
         np.array([-(r_in - 1), -570.0, 300.0]))
print("chord 1 mm inside the core: printed test flags it:",
      vg.leaves_workspace_paper(arm, *chord),
      "| exact test flags it:", not vg.segment_in_workspace(arm, *chord))

# %% [markdown]
# The chord's part inside the core (steel blue: the exact test) falls between two of the
# paper's samples (all hollow: none is inside).

# %%
empty = cylplan.Scene(obstacles=[], start=chord[0], goal=chord[1])
goal_figure(empty, goal_case(empty, chord[1]))

# %% [markdown]
# ## Item 25: eq. (27) returns the same search line

# %% tags=["nbval-check-output"]
s = cylplan.Scene.example("paper-virtual-goal")
def polar_angle(p):
    return float(np.degrees(np.arctan2(p[1], p[0])))


angles = {round(polar_angle(vg.moved_midpoint_paper(s.start, s.goal, n)), 6)
          for n in (0.2, 0.5, 0.8)}
print("printed eq. (27): polar angles of the moved m:", sorted(angles))
angles = sorted(round(polar_angle(vg.moved_midpoint(s.start, s.goal, n)), 2)
                for n in (0.2, 0.5, 0.8))
print("corrected:                                  ", angles)

# %%
errata.eq27_figure(s)

# %% [markdown]
# ## Items 26 and 27: the joint solve drifts

# %% tags=["nbval-check-output"]
result = cylplan.plan(s, seed=0)
e = joints.paper_solve_error(arm, result.points)
print(f"paper-virtual-goal: eq. (28)-(30) q1 error up to {e.max_q1_error_deg:.2f} deg,",
      f"end effector off by up to {e.max_position_error_mm:.1f} mm; the exact solve: 0")

# %%
errata.drift_figure(arm, result.points, "paper-virtual-goal, top view")

# %% [markdown]
# ## Item 29: "no local minima"

# %% tags=["nbval-check-output"]
trap = cylplan.Scene.example("trap-near-core")
plain = cylplan.plan(trap, params=cylplan.PlannerParams(escape=False))
print("plain field on trap-near-core:", plain.status.value)

# %%
escaped = cylplan.plan(trap)
errata.two_plans_figure(trap, plain, escaped, f"plain field: {plain.status.value}",
                        f"with the escape: {escaped.status.value}")

# %% [markdown]
# ## The whole printed pipeline
# `mode="paper"` keeps every printed flaw but the unavoidable ones; on the paper-like scene its
# path goes through obstacles, where the corrected planner's is clean.

# %% tags=["nbval-check-output"]
for mode in ("paper", "corrected"):
    r = cylplan.plan(six, params=cylplan.PlannerParams(mode=mode))
    rep = cylplan.verify(r, six)
    print(f"{mode:9s}: {r.status.value:9s} collision: {rep.collision},",
          f"minimum clearance {rep.min_clearance:.1f} mm")

# %%
errata.pipelines_figure(six)

# %% [markdown]
# And in 3-D: the printed pipeline's path (dark orange) with the arm at its first colliding
# joint set, beside the corrected path (dark).

# %%
paper_plan = cylplan.plan(six, params=cylplan.PlannerParams(mode="paper"))
viewer = Viewer()
viewer.show_pipelines(six, cylplan.plan(six), paper_plan,
                      cylplan.verify(paper_plan, six).first_collision)
viewer

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback. The numbers in it are
# computed by the library, like everything above.

# %%
from cylplan.widgets.quiz import quiz

quiz("09")
