"""matplotlib figures: the top view of a scene with its path. Library code never sets a backend."""

from __future__ import annotations

import numpy as np


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 6))
    return ax


def draw_workspace_outline(ax, arm, n: int = 200) -> None:
    """The top view of W: the inner and outer arcs and the two tangent edges of the q1 sector."""
    (q1_low, q1_high), (q3_low, q3_high) = arm.q1_limits, arm.q3_limits
    q1 = np.linspace(q1_low, q1_high, n)
    reach = np.linspace(q3_low, q3_high, n)
    z = 0.5 * sum(arm.q2_limits)
    inner = arm.fk(np.column_stack([q1, np.full(n, z), np.full(n, q3_low)]))
    outer = arm.fk(np.column_stack([q1, np.full(n, z), np.full(n, q3_high)]))
    edge_low = arm.fk(np.column_stack([np.full(n, q1_low), np.full(n, z), reach]))
    edge_high = arm.fk(np.column_stack([np.full(n, q1_high), np.full(n, z), reach]))
    for curve in (inner, outer, edge_low, edge_high):
        ax.plot(curve[:, 0], curve[:, 1], color="0.5", lw=1)


def top_view(scene, plan=None, ax=None, title: str | None = None):
    """Top view: workspace outline, obstacles (with heights), start, goal, virtual goals and the path."""
    import matplotlib.patches as patches

    ax = _axes(ax)
    draw_workspace_outline(ax, scene.arm)
    for i, c in enumerate(scene.obstacles):
        ax.add_patch(patches.Circle((c.x, c.y), c.radius, color="tab:red", alpha=0.45))
        ax.annotate(f"{i}\nH={c.height:.0f}", (c.x, c.y), ha="center", va="center", fontsize=7)
    ax.plot(*scene.start[:2], "o", color="tab:green", label="start")
    ax.plot(*scene.goal[:2], "*", color="tab:blue", ms=12, label="goal")
    if plan is not None:
        ax.plot(plan.points[:, 0], plan.points[:, 1], color="k", lw=1.5, label=f"path ({plan.status.value})")
        for v in plan.virtual_goals:
            ax.plot(v[0], v[1], "D", color="tab:purple", label="virtual goal")
    ax.plot(0, 0, "s", color="0.3", label="column")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title or scene.name)
    ax.legend(loc="best", fontsize=8)
    return ax
