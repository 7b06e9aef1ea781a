"""§4's tests on one motion and one cylinder, printed against exact, and their picture (notebooks 04 and 09).

``collision_case`` runs every test of §4 (eq. 15–23) for the motion
P_h→P_g and the arm at P_h against one cylinder; ``collision_figure`` draws a
top view (the motion, P_C, the cones) and the arm's vertical plane (the real
arm height against the one eq. 20 looks at, the q2 escape).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import collision
from .. import obstacles as obs
from ..arm import Arm
from ..planner import PlannerParams
from .palette import mpl


@dataclass
class CollisionCase:
    """Every test of §4 for the motion P_h→P_g and the arm at P_h, against one cylinder ``row``."""

    p_h: np.ndarray
    p_g: np.ndarray
    row: np.ndarray                #: (4,) x, y, R, H
    q: np.ndarray                  #: the arm's joints at P_h
    ee_margin: float               #: F_ee
    arm_margins: tuple             #: (F, F_z)
    gamma_h: float                 #: rad
    entry_t: float                 #: exact entry parameter on P_h→P_g into the grown cylinder (inf: misses)
    entry: np.ndarray              #: P_o, the exact entry point
    normal: np.ndarray             #: outward normal there
    p_ro: np.ndarray               #: the obstacle's reference point (x, y, 0)
    pc_printed: np.ndarray         #: eq. (16) as printed
    pc_corrected: np.ndarray       #: eq. (16) corrected: the foot on the segment
    pc_printed_inside: bool
    pc_corrected_inside: bool
    cone_printed: bool             #: eq. (22) as printed keeps the obstacle
    cone_corrected: bool
    arm_exact: bool                #: the whole body at its real height meets the grown obstacle
    arm_printed: bool              #: eq. (18)–(20) as printed (z_h)
    arm_real_height: bool          #: eq. (18)–(20) with z_rh = z_h + a3 (still the infinite line, item 20)
    escape: tuple | None           #: (Δq2 mm, i) that clears the body, or None
    body: tuple = field(default=())  #: (P_o2, P_rh, P_h)

    @property
    def ee_hit(self) -> bool:
        return bool(np.isfinite(self.entry_t))


def collision_case(arm: Arm, p_h, p_g, row, params: PlannerParams | None = None, seed: int = 0) -> CollisionCase:
    """Run the end-effector tests (eq. 15–17, 22), the arm tests (eq. 18–20) and the q2 escape (eq. 21)."""
    params = params or PlannerParams()
    p_h, p_g = np.asarray(p_h, dtype=float), np.asarray(p_g, dtype=float)
    rows = np.asarray(row, dtype=float).reshape(1, 4)
    f_ee, f, f_z = params.ee_margin, params.arm_margin, params.arm_margin_z
    q = np.append(arm.ik(p_h), 0.0)
    t, p_o, normal = collision.segment_entry(p_h, p_g, rows, margin=f_ee)
    p_ro = np.array([rows[0, 0], rows[0, 1], 0.0])
    printed = collision.foot_point_paper(p_h, p_g, p_ro)["P_C"]
    corrected = collision.foot_point(p_h, p_g, p_ro)
    hit = bool(collision.body_hits(arm, q, rows, f, f_z, f_ee)[0])
    escape = collision.q2_escape(arm, q, q, rows, params.q2_step, np.random.default_rng(seed), (f, f_z, f_ee)) \
        if hit else None
    return CollisionCase(
        p_h=p_h, p_g=p_g, row=rows[0], q=q, ee_margin=f_ee, arm_margins=(f, f_z), gamma_h=params.cone_half_angle,
        entry_t=float(t[0]), entry=p_o[0], normal=normal[0], p_ro=p_ro,
        pc_printed=printed, pc_corrected=corrected,
        pc_printed_inside=bool(obs.contains(rows, printed, f_ee)[0]),
        pc_corrected_inside=bool(obs.contains(rows, corrected, f_ee)[0]),
        cone_printed=bool(collision.ee_cone_select_paper(p_h, p_g, rows, params.cone_half_angle)[0]),
        cone_corrected=bool(collision.ee_cone_select(p_h, p_g, rows, params.cone_half_angle, f_ee)[0]),
        arm_exact=hit,
        arm_printed=collision.arm_distance_paper(arm, q, rows[0], f, as_printed=True)["collides"],
        arm_real_height=collision.arm_distance_paper(arm, q, rows[0], f, as_printed=False)["collides"],
        escape=escape, body=tuple(arm.body(q)),
    )


def collision_figure(k: CollisionCase, fig=None):
    """Top view (the motion, the cones, P_C) and the arm's vertical plane (the heights) of a ``CollisionCase``."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    x, y, radius, height = (float(v) for v in k.row)
    fig = fig or Figure(figsize=(11, 4.6), layout="constrained")
    top, side = fig.subplots(1, 2)
    top.add_patch(Circle((x, y), radius, color=mpl("obstacle"), alpha=0.5))
    top.add_patch(Circle((x, y), radius + k.ee_margin, fill=False, ls="--", color=mpl("obstacle")))
    top.plot(*np.column_stack([k.p_h, k.p_g])[:2], "k-", lw=2, label="motion P_h→P_g")
    top.plot(*k.p_h[:2], "o", color=mpl("start"), label="P_h")
    top.plot(*k.p_g[:2], "*", color=mpl("goal"), ms=11, label="P_g")
    direction = (k.p_g - k.p_h)[:2]
    heading = np.arctan2(direction[1], direction[0])
    reach = 1.1 * float(np.linalg.norm(direction))
    for sign in (-1, 1):
        a = heading + sign * k.gamma_h
        top.plot([k.p_h[0], k.p_h[0] + reach * np.cos(a)], [k.p_h[1], k.p_h[1] + reach * np.sin(a)],
                 color=mpl("printed"), lw=1, ls=":", label="cone ±γ_h" if sign > 0 else None)
    top.plot([k.p_h[0], k.p_ro[0]], [k.p_h[1], k.p_ro[1]], color=mpl("printed"), lw=1.2,
             label="printed: 3-D angle to P_ro (z = 0) " + ("≤" if k.cone_printed else ">") + " γ_h")
    to_axis = np.array([x, y]) - k.p_h[:2]
    d = float(np.linalg.norm(to_axis))
    if d > radius + k.ee_margin:
        half = np.arcsin((radius + k.ee_margin) / d)
        base = np.arctan2(to_axis[1], to_axis[0])
        for sign in (-1, 1):
            a = base + sign * half
            length = np.sqrt(d * d - (radius + k.ee_margin) ** 2)
            top.plot([k.p_h[0], k.p_h[0] + length * np.cos(a)], [k.p_h[1], k.p_h[1] + length * np.sin(a)],
                     color=mpl("corrected"), lw=1.2, label="corrected: angular radius" if sign > 0 else None)
    top.plot(*k.pc_printed[:2], "X", color=mpl("printed"), ms=9, label="printed P_C")
    top.plot(*k.pc_corrected[:2], "P", color=mpl("corrected"), ms=9, label="corrected P_C")
    if k.ee_hit:
        top.plot(*k.entry[:2], "o", color=mpl("corrected"), ms=8, label="exact entry P_o")
        top.annotate("", xy=k.entry[:2] + 60 * k.normal[:2], xytext=k.entry[:2],
                     arrowprops={"arrowstyle": "->", "color": mpl("corrected"), "lw": 2})
    top.set_aspect("equal", adjustable="datalim")
    top.set_title("top view: the end effector's motion and the cones", fontsize=10)
    top.set_xlabel("x (mm)")
    top.set_ylabel("y (mm)")
    top.legend(fontsize=7, loc="best")
    # The arm's vertical plane: s along the arm from the column's axis, z up.
    p_o2, p_rh, p_h = k.body
    along = (p_rh - p_o2)[:2] / max(float(np.linalg.norm((p_rh - p_o2)[:2])), 1e-9)
    across = np.array([-along[1], along[0]])
    s = lambda p: float(np.dot(np.asarray(p)[:2], along))  # noqa: E731
    offset = float(np.dot(np.array([x, y]) - p_o2[:2], across))
    reach = radius + k.arm_margins[0]
    if abs(offset) < reach:
        chord = np.sqrt(reach ** 2 - offset ** 2)
        side.add_patch(Rectangle((s([x, y]) - chord, 0), 2 * chord, height + k.arm_margins[1], color=mpl("obstacle"),
                                 alpha=0.45, label="obstacle (grown by F) where the arm's plane cuts it"))
    else:
        side.text(0.02, 0.02, f"the obstacle is {abs(offset) - radius:.0f} mm beside the arm's plane",
                  transform=side.transAxes, fontsize=8)
    from matplotlib import patheffects

    def outlined(width: float) -> list:  # the light arm's dark edges, 3:1 on any ground (palette "arm_edges")
        return [patheffects.Stroke(linewidth=width + 2, foreground=mpl("arm_edges")), patheffects.Normal()]

    side.plot([s(p_o2), s(p_rh)], [p_rh[2], p_rh[2]], color=mpl("arm"), lw=5, label="arm at z_h + a3",
              path_effects=outlined(5))
    side.plot([s(p_rh), s(p_h)], [p_rh[2], p_h[2]], color=mpl("drop"), lw=3, label="gripper drop",
              path_effects=outlined(3))
    side.plot([s(p_o2), s(p_rh)], [p_h[2], p_h[2]], color=mpl("printed"), lw=2, ls="--", label="printed eq. (20): z_h")
    if k.escape:
        lift = k.escape[0]
        side.plot([s(p_o2), s(p_rh)], [p_rh[2] + lift, p_rh[2] + lift], color=mpl("start"), lw=3, ls="-.",
                  label=f"after the q2 escape ({lift:+.0f} mm)")
    side.axvline(0, color="0.4", lw=4, label="column")
    side.set_xlim(-40, max(s(p_rh), s([x, y]) + radius) + 60)
    side.set_ylim(0, max(p_rh[2], height) + 120 + (k.escape[0] if k.escape else 0))
    side.set_title("the arm's vertical plane: real height against the printed one", fontsize=10)
    side.set_xlabel("along the arm (mm)")
    side.set_ylabel("z (mm)")
    side.legend(fontsize=7, loc="lower right")
    return fig
