"""A picture for each erratum that changes behaviour (notebooks 04 and 09): the printed version beside the fix.

Each function computes its case with the same library functions the planner
uses and returns a pyplot-free ``matplotlib.figure.Figure``; item numbers are
those of the errata list (README, "What the paper gets wrong").
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .. import joints
from .. import virtual_goal as vg
from ..planner import PlannerParams, field_at, plan
from ..units import to_degrees
from ..verify import verify
from .figures import draw_workspace_outline, top_view, vectors_figure
from .palette import mpl


def _zoom(ax, centre, half: float) -> None:
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)


def repel_figure(scene, p_h=None, rho: float = 300.0, scale: float = 150.0) -> Figure:
    """Item 7: one step of the printed field (the repel vector points back along the attract one) and the corrected one."""
    p_h = scene.start if p_h is None else np.asarray(p_h, dtype=float)
    fig = Figure(figsize=(11, 5), layout="constrained")
    for ax, mode in zip(fig.subplots(1, 2), ("paper", "corrected")):
        record = field_at(scene, p_h, params=PlannerParams(mode=mode, rho=rho))
        vectors_figure(scene, record, ax=ax, scale=scale)
        a, r = record.attract, record.resultant
        turn = float(np.degrees(np.arccos(np.clip(a @ r / np.linalg.norm(a) / np.linalg.norm(r), -1, 1))))
        name = "printed eq. (7)" if mode == "paper" else "corrected: along the surface normal"
        ax.set_title(f"{name}: the step turns {turn:.1f} deg", fontsize=10)
        _zoom(ax, p_h, 2.2 * scale)
    return fig


def step_figure(p_h=(-300.0, 300.0, 380.0), r=(-0.2, -1.0, 0.05), alpha: float = 12.0) -> Figure:
    """Item 10: eq. (11) as printed is a displacement of α from the base, not a point α from P_h."""
    from ..vectors import step, step_paper

    p_h = np.asarray(p_h, dtype=float)
    printed, corrected = step_paper(r, alpha), step(p_h, r, alpha)
    fig = Figure(figsize=(6, 5), layout="constrained")
    ax = fig.subplots()
    ax.plot(0, 0, "s", color="0.3", ms=10, label="column (base)")
    ax.plot(*p_h[:2], "o", color=mpl("start"), ms=9, label="P_h")
    ax.plot(*corrected[:2], "o", color=mpl("corrected"), ms=7, label=f"corrected P_h + α R/|R| ({alpha:g} mm on)")
    ax.plot(*printed[:2], "X", color=mpl("printed"), ms=10, label="printed α R/|R|: next to the base")
    ax.annotate("", xy=printed[:2], xytext=p_h[:2], arrowprops={"arrowstyle": "->", "color": mpl("printed"), "ls": "--"})
    ax.set_aspect("equal")
    ax.set_title("item 10: eq. (11) drops \"+ P_h\"", fontsize=10)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize=8, loc="lower left")
    return fig


def kept_figure(gammas_deg, printed, corrected, total: int) -> Figure:
    """Item 17: how many obstacles that a motion truly hits each cone keeps, per half angle γ_h."""
    fig = Figure(figsize=(6.5, 3.6), layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(gammas_deg))
    ax.bar(x - 0.2, printed, 0.4, color=mpl("printed"), label="printed eq. (22)")
    ax.bar(x + 0.2, corrected, 0.4, color=mpl("corrected"), label="corrected (angular radius)")
    ax.axhline(total, color="k", lw=1, ls="--", label=f"all {total} hit obstacles")
    ax.set_xticks(x, [f"γ_h = {g:g}°" for g in gammas_deg])
    ax.set_ylabel("obstacles kept")
    ax.set_title("item 17: the printed cone drops obstacles in the way", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    return fig


def counts_figure(title: str, counts: dict, colours=None) -> Figure:
    """A bar per count (items 15, 19, 20: how many true hits each test finds)."""
    fig = Figure(figsize=(6.5, 3.2), layout="constrained")
    ax = fig.subplots()
    names = list(counts)
    ax.barh(names, [counts[n] for n in names], color=colours or [mpl("printed"), mpl("attract"), mpl("corrected")][: len(names)])
    for i, n in enumerate(names):
        ax.text(counts[n], i, f" {counts[n]}", va="center", fontsize=9)
    ax.invert_yaxis()
    ax.set_title(title, fontsize=10)
    ax.set_xlim(0, 1.15 * max(counts.values()))
    return fig


def eq27_figure(scene, n_ds=(0.2, 0.35, 0.5, 0.65, 0.8)) -> Figure:
    """Item 25: eq. (27) as printed moves m along the ray from the base (the same search line); corrected, along P_h→P_g."""
    arm, p_h, p_g = scene.arm, scene.start, scene.goal
    fig = Figure(figsize=(6.2, 6.2), layout="constrained")
    ax = fig.subplots()
    draw_workspace_outline(ax, arm)
    ax.plot(*np.column_stack([p_h, p_g])[:2], "k-", lw=1.2, label="P_h→P_g")
    for k, n_d in enumerate(n_ds):
        printed, corrected = vg.moved_midpoint_paper(p_h, p_g, n_d), vg.moved_midpoint(p_h, p_g, n_d)
        for m, colour in ((printed, mpl("printed")), (corrected, mpl("corrected"))):
            b = vg.boundary_point(arm, m, [m[0], m[1], 0.0])
            if b is not None:
                ax.plot([m[0], b[0]], [m[1], b[1]], color=colour, lw=0.8, ls="--")
        ax.plot(*printed[:2], "X", color=mpl("printed"), ms=8, label="printed m = (X_h + X_g)·n_d" if k == 0 else None)
        ax.plot(*corrected[:2], "P", color=mpl("corrected"), ms=8, label="corrected m = X_h + n_d (X_g − X_h)" if k == 0 else None)
    ax.plot(0, 0, "s", color="0.3", ms=8, label="base")
    ax.set_aspect("equal")
    ax.set_title("item 25: printed eq. (27) gives one search line (dashed)", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    return fig


def drift_figure(arm, points, title: str = "") -> Figure:
    """Items 26, 27: q1 by eq. (28)–(30) against the exact solve along a path, and where the end effector lands."""
    paper = joints.paper_joint_solve(arm, points)
    exact = joints.exact_joint_solve(arm, points)
    fig = Figure(figsize=(11, 3.8), layout="constrained")
    left, right = fig.subplots(1, 2)
    left.plot(to_degrees(exact[:, 0]), label="exact IK")
    left.plot(to_degrees(paper[:, 0]), "--", color=mpl("printed"), label="eq. (28)-(30)")
    left.set_xlabel("path point")
    left.set_ylabel("q1 (deg)")
    left.legend(fontsize=8)
    left.set_title("item 26: q1 drifts", fontsize=10)
    landed = arm.fk(paper)
    right.plot(points[:, 0], points[:, 1], "k-", label="the planned path")
    right.plot(landed[:, 0], landed[:, 1], "--", color=mpl("printed"), label="where eq. (28)-(30) puts the end effector")
    right.set_aspect("equal", adjustable="datalim")
    right.set_xlabel("x (mm)")
    right.set_ylabel("y (mm)")
    right.legend(fontsize=8)
    right.set_title(title or "the same path, top view", fontsize=10)
    return fig


def two_plans_figure(scene, left_plan, right_plan, left_title: str, right_title: str) -> Figure:
    """Two plans of one scene in top view, side by side (items 29 and the whole printed pipeline)."""
    fig = Figure(figsize=(11, 5.2), layout="constrained")
    for ax, p, title in zip(fig.subplots(1, 2), (left_plan, right_plan), (left_title, right_title)):
        top_view(scene, p, ax=ax, title=title)
        report = verify(p, scene)
        if report.first_collision is not None:
            point = p.points[report.first_collision]
            ax.plot(*point[:2], "o", ms=14, mfc="none", mec=mpl("printed"), mew=2.5, label="first collision")
            ax.legend(loc="best", fontsize=8)
    return fig


def pipelines_figure(scene, seed: int = 0) -> Figure:
    """The whole printed pipeline beside the corrected planner on one scene."""
    paper = plan(scene, params=PlannerParams(mode="paper"), seed=seed)
    corrected = plan(scene, seed=seed)
    return two_plans_figure(scene, paper, corrected, f"printed pipeline: {paper.status.value}",
                            f"corrected: {corrected.status.value}")
