"""§4-4's virtual goal on one line: the exact and printed workspace tests, the search for V_g, eq. (27), and its picture.

``goal_case`` tests the line from a scene's start to a goal and searches for
V_g as the planner does; ``goal_figure`` draws it in top view (notebooks 05, 09).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import virtual_goal as vg
from ..errors import CylplanError
from ..planner import PlannerParams
from .palette import mpl


@dataclass
class GoalCase:
    """The line P_h→P_g against W, the paper's sampled test, the search lines, V_g and eq. (27)."""

    p_h: np.ndarray
    p_g: np.ndarray
    leaves_exact: bool             #: the segment leaves W (exact closest approach and dense membership)
    core_interval: tuple | None    #: (t_in, t_out) of the part of P_h→P_g inside the core r < r_inner
    leaves_printed: bool           #: the paper's r(t) < r_ib test at t = 0, 0.1, …, 1
    samples: np.ndarray            #: the paper's 11 sample points
    samples_in_core: np.ndarray    #: which of them it finds inside the core
    midpoint: np.ndarray           #: m of eq. (24)
    search_lines: list             #: [(m, B)] of eq. (25): radial, ±perpendicular, bisector (corrected)
    printed_search_lines: list     #: radial only, as printed
    v_g: np.ndarray | None         #: the corrected search's V_g (eq. 26 corrected), None when not needed or not found
    n_d: float
    moved_printed: np.ndarray      #: eq. (27) as printed: (X_h + X_g)·n_d
    moved_corrected: np.ndarray    #: corrected: X_h + n_d (X_g − X_h)


def core_interval(arm, p_h, p_g) -> tuple[float, float] | None:
    """Where the top view of P_h→P_g is inside the circle r_inner: (t_in, t_out), or None.

    The exact form of the paper's r(t) < r_ib test on the line of eq. (15),
    which samples t = 0, 0.1, …, 1 instead (errata item 22).
    """
    r = arm.workspace_bounds().r_inner
    a, d = np.asarray(p_h, dtype=float)[:2], (np.asarray(p_g, dtype=float) - np.asarray(p_h, dtype=float))[:2]
    qa, qb, qc = float(d @ d), float(a @ d), float(a @ a) - r * r
    if qa < 1e-12:
        return (0.0, 1.0) if qc < 0 else None
    disc = qb * qb - qa * qc
    if disc <= 0:
        return None
    root = np.sqrt(disc)
    t_in, t_out = max((-qb - root) / qa, 0.0), min((-qb + root) / qa, 1.0)
    return (float(t_in), float(t_out)) if t_in < t_out else None


#: Nearest grid goals tried for a preset before it is left out.
MAX_PRESET_TRIES = 20


def preset_goals(scene) -> dict[str, np.ndarray]:
    """Goals that show the explorer's cases, nearest the scene's own at its height (whole millimetres).

    "through the core": the line P_h→P_g crosses the core and the paper's
    samples see it; "the samples miss the core": the line crosses it, but
    between two of the 11 samples (the printed and exact verdicts disagree,
    errata item 22). Found on a grid of goals in W, tested with the exact
    ``core_interval`` and the paper's ``leaves_workspace_paper``; a case the
    scene's start cannot show is left out.
    """
    arm, start, goal = scene.arm, np.asarray(scene.start, dtype=float), np.asarray(scene.goal, dtype=float)
    b = arm.workspace_bounds()
    radius, angle = np.meshgrid(np.arange(np.ceil(b.r_inner) + 5.0, b.r_outer, 10.0),
                                np.linspace(*arm.q1_limits, 181) + np.pi / 2)  # q1 = 0 points along +y
    candidates = np.round(np.column_stack([(radius * np.cos(angle)).ravel(), (radius * np.sin(angle)).ravel(),
                                           np.full(radius.size, goal[2])]))
    candidates = candidates[arm.in_workspace(candidates)]
    d = candidates[:, :2] - start[:2]
    t = np.clip(-(d @ start[:2]) / np.maximum((d * d).sum(axis=1), 1e-12), 0.0, 1.0)
    nearest = np.hypot(*(start[:2] + t[:, None] * d).T)
    crosses = nearest < b.r_inner  # the exact test: the segment's closest approach to the axis
    samples = start[None, None, :2] + np.linspace(0.0, 1.0, 11)[None, :, None] * d[:, None, :]
    seen = (np.hypot(samples[..., 0], samples[..., 1]) < b.r_inner).any(axis=1)  # the paper's 11 samples
    found: dict[str, np.ndarray] = {}
    for kind, mask in (("through the core", crosses & seen), ("the samples miss the core", crosses & ~seen)):
        pick = candidates[mask]
        for k in np.argsort(np.linalg.norm(pick - goal, axis=1))[:MAX_PRESET_TRIES]:
            try:
                scene.replace(goal=tuple(pick[k]))  # a goal the scene's own rules accept (not in an obstacle)
            except CylplanError:
                continue
            found[kind] = pick[k]
            break
    return {"the scene's goal": goal, **found}


def goal_case(scene, p_g, n_d: float = 0.3, params: PlannerParams | None = None, seed: int = 0) -> GoalCase:
    """Test the line from the scene's start to ``p_g`` and search for a virtual goal as the planner does."""
    params = params or PlannerParams()
    arm = scene.arm
    p_h, p_g = np.asarray(scene.start, dtype=float), np.asarray(p_g, dtype=float)
    r_inner = arm.workspace_bounds().r_inner
    samples = vg.line_points(p_h, p_g, np.linspace(0.0, 1.0, 11))
    m = vg.midpoint(p_h, p_g)

    def lines(paper):
        found = []
        for direction in vg.search_directions(arm, m, p_h, p_g, paper):
            b = vg.boundary_point(arm, m, direction)
            if b is not None:
                found.append((m, b))
        return found

    leaves = not vg.segment_in_workspace(arm, p_h, p_g)
    margins = (params.arm_margin, params.arm_margin_z, params.ee_margin)
    v_g = vg.find_virtual_goal(arm, scene.obstacle_array, p_h, p_g, np.random.default_rng(seed), margins,
                               t_step=params.vg_t_step, random_tries=params.vg_random_tries) if leaves else None
    return GoalCase(
        p_h=p_h, p_g=p_g, leaves_exact=leaves, core_interval=core_interval(arm, p_h, p_g),
        leaves_printed=vg.leaves_workspace_paper(arm, p_h, p_g), samples=samples,
        samples_in_core=np.hypot(samples[:, 0], samples[:, 1]) < r_inner, midpoint=m,
        search_lines=lines(False), printed_search_lines=lines(True), v_g=v_g, n_d=float(n_d),
        moved_printed=vg.moved_midpoint_paper(p_h, p_g, n_d), moved_corrected=vg.moved_midpoint(p_h, p_g, n_d))



def goal_figure(scene, k: GoalCase, fig=None):
    """Top view of a ``GoalCase``: the line, the core, the samples, the search lines, V_g and eq. (27)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    from .figures import draw_workspace_outline

    arm = scene.arm
    fig = fig or Figure(figsize=(6.2, 6.2), layout="constrained")
    ax = fig.subplots()
    draw_workspace_outline(ax, arm)
    ax.add_patch(Circle((0, 0), arm.workspace_bounds().r_inner, color="0.5", alpha=0.35, label="core r < r_inner"))
    for c in scene.obstacles:
        ax.add_patch(Circle((c.x, c.y), c.radius, color=mpl("obstacle"), alpha=0.4))
    ax.plot(*np.column_stack([k.p_h, k.p_g])[:2], "k-", lw=1.5, label="P_h→P_g")
    if k.core_interval:
        t = np.array(k.core_interval)
        seg = k.p_h[None, :2] + t[:, None] * (k.p_g - k.p_h)[None, :2]
        ax.plot(seg[:, 0], seg[:, 1], color=mpl("corrected"), lw=4, label="inside the core (exact)")
    ax.plot(*k.samples[~k.samples_in_core, :2].T, "o", mfc="white", mec="k", ms=5, label="paper's samples")
    if k.samples_in_core.any():
        ax.plot(*k.samples[k.samples_in_core, :2].T, "o", color=mpl("printed"), ms=6, label="samples in the core")
    for i, (m, end) in enumerate(k.search_lines):
        ax.plot([m[0], end[0]], [m[1], end[1]], color=mpl("virtual_goal"), lw=1, ls="--",
                label="search lines m→B" if i == 0 else None)
    if k.v_g is not None:
        ax.plot(*k.v_g[:2], "D", color=mpl("virtual_goal"), ms=9, label="V_g")
    ax.plot(*k.moved_printed[:2], "X", color=mpl("printed"), ms=9, label="eq. (27) printed")
    ax.plot(*k.moved_corrected[:2], "P", color=mpl("corrected"), ms=9, label="eq. (27) corrected")
    ax.plot(*k.p_h[:2], "o", color=mpl("start"), ms=8)
    ax.plot(*k.p_g[:2], "*", color=mpl("goal"), ms=13)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("top view: the line, the core and the search for V_g", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    return fig
