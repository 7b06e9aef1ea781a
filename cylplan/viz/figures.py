"""matplotlib figures: the workspace (Fig. 2), the top view, heights, vectors and joints along a path.

Library code never picks a backend: figures are made as ``matplotlib.figure.Figure``
objects (no pyplot). Such a figure has no picture of its own in a notebook
unless the inline backend happens to be active, so ``display.register_display``
(run when ``cylplan.viz`` is imported inside IPython) gives ``Figure`` and
``Axes`` of pyplot-free figures a PNG (``png_of``) and an HTML image with their
text alternative (``html_of``): they show wherever the notebook is opened
(JupyterLab, Notebook 7, nbconvert HTML). For handouts,
``save(fig, "fig2.svg")`` (or ``.png``, ``.pdf``) writes any of them.
Every function takes an ``ax`` to draw into, or makes its own figure.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..units import to_degrees
from .palette import mpl


_drawn: dict = {}  #: id(figure) -> its last PNG, while the figure is unchanged (one drawing for PNG and HTML)


def png_of(fig) -> bytes | None:
    """The figure as PNG (96 dpi), None for a pyplot figure (its backend shows it); one drawing while unchanged."""
    from io import BytesIO

    if getattr(fig.canvas, "manager", None) is not None:
        return None  # a pyplot figure: its backend shows it (and a second copy would follow)
    cached = _drawn.get(id(fig))
    if cached is not None and cached[0] is fig and not fig.stale:
        return cached[1]
    buffer = BytesIO()
    fig.savefig(buffer, format="png", dpi=96, bbox_inches="tight")
    _drawn.clear()  # one figure at a time: a notebook shows them one after another
    _drawn[id(fig)] = (fig, buffer.getvalue())
    return buffer.getvalue()


def _number(value: float) -> str:
    return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"


def _panel_words(ax) -> str:
    """One panel in words: its title, its axes and their ranges, its legend, its bars and its labels."""
    parts = [f"panel \"{ax.get_title()}\"" if ax.get_title() else "a panel"]
    names = ["x", "y"] + (["z"] if hasattr(ax, "get_zlabel") else [])
    for name in names:
        label = getattr(ax, f"get_{name}label")()
        low, high = getattr(ax, f"get_{name}lim")()
        parts.append(f"{label or name} from {_number(min(low, high))} to {_number(max(low, high))}")
    legend = ax.get_legend()
    if legend is not None and legend.get_texts():
        parts.append("legend: " + ", ".join(t.get_text() for t in legend.get_texts()))
    for container in getattr(ax, "containers", []):
        across = len({round(b.get_x(), 6) for b in container}) == 1 and len(container) > 1  # barh: values run in x
        if across:
            bars = [(b.get_y() + b.get_height() / 2, b.get_width()) for b in container]
            ticks = {round(t, 6): label.get_text() for t, label in zip(ax.get_yticks(), ax.get_yticklabels())}
        else:
            bars = [(b.get_x() + b.get_width() / 2, b.get_height()) for b in container]
            ticks = {round(t, 6): label.get_text() for t, label in zip(ax.get_xticks(), ax.get_xticklabels())}
        listed = [f"{ticks.get(round(x, 6)) or _number(x)}: {_number(h)}" for x, h in bars[:12]]
        parts.append("bars " + (f"\"{container.get_label()}\" " if not str(container.get_label()).startswith("_") else "")
                     + "; ".join(listed))
    texts = [t.get_text().replace("\n", " ") for t in ax.texts if t.get_text().strip()][:10]
    if texts:
        parts.append("labels: " + ", ".join(texts))
    return ", ".join(parts)


def alt_text(fig) -> str:
    """What a figure shows, in words (WCAG 1.1.1): the figure's own sentence, if it has one, then each panel.

    A figure function may set ``fig.cylplan_alt`` to say what the picture is
    for; the panels' titles, axes, ranges, legends and bar values follow.
    """
    fig = getattr(fig, "figure", fig)
    said = [str(getattr(fig, "cylplan_alt", "")).strip()]
    panels = [ax for ax in fig.axes if ax.get_visible() and (ax.has_data() or ax.get_title())]
    said += [f"{'Figure' if i == 0 else 'Then'}: {_panel_words(ax)}." for i, ax in enumerate(panels)]
    return " ".join(s for s in said if s) or "An empty figure."


def image_html(png: bytes, fig, style: str = "max-width:100%") -> str:
    """``png`` (a drawing of ``fig``) as an ``<img>`` whose ``alt`` is the figure's text alternative."""
    import base64
    import html

    return (f'<img src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}" '
            f'alt="{html.escape(alt_text(fig), quote=True)}" style="{style}">')


def html_of(fig) -> str | None:
    """The figure as an image with its text alternative (JupyterLab shows HTML before PNG; PNG has no alt)."""
    png = png_of(fig)
    return None if png is None else image_html(png, fig)


def save(fig, path, dpi: int = 150):
    """Write a figure (or the figure of an ``Axes``) for a handout: the suffix picks SVG, PNG or PDF."""
    import pathlib

    fig = getattr(fig, "figure", fig)
    path = pathlib.Path(path)
    if path.suffix.lower() not in (".svg", ".png", ".pdf"):
        from ..errors import ParameterError

        raise ParameterError("path", path.name, "must end in .svg, .png or .pdf")
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def _axes(ax, projection=None, size=(6, 6)):
    if ax is None:
        fig = Figure(figsize=size)
        ax = fig.add_subplot(projection=projection)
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
        ax.add_patch(patches.Circle((c.x, c.y), c.radius, color=mpl("obstacle"), alpha=0.45))
        ax.annotate(f"{i}\nH={c.height:.0f}", (c.x, c.y), ha="center", va="center", fontsize=7)
    ax.plot(*scene.start[:2], "o", color=mpl("start"), label="start")
    ax.plot(*scene.goal[:2], "*", color=mpl("goal"), ms=12, label="goal")
    if plan is not None:
        ax.plot(plan.points[:, 0], plan.points[:, 1], color=mpl("path"), lw=2.5, label=f"path ({plan.status.value})")
        for k, v in enumerate(plan.virtual_goals):
            ax.plot(v[0], v[1], "D", color=mpl("virtual_goal"), label="virtual goal" if k == 0 else None)
    ax.plot(0, 0, "s", color="0.3", label="column")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title or scene.name)
    ax.legend(loc="best", fontsize=8)
    return ax


def paper_workspace_curves(arm, n: int = 60) -> list[np.ndarray]:
    """Fig. (2)'s construction: hold each pair of joints at a combination of limits, sweep the third (eq. 5)."""
    limits = arm.limits[:3]
    curves = []
    for sweep in range(3):
        held = [j for j in range(3) if j != sweep]
        for a in limits[held[0]]:
            for b in limits[held[1]]:
                q = np.zeros((n, 3))
                q[:, sweep] = np.linspace(*limits[sweep], n)
                q[:, held[0]], q[:, held[1]] = a, b
                curves.append(arm.fk(q))
    return curves


def workspace_figure(arm, fig=None, samples: int = 20_000, seed: int = 0):
    """Fig. (2) reproduced (left, 3-D) beside the exact region in top view, sampled and tested (right)."""
    fig = fig or Figure(figsize=(11, 5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    for curve in paper_workspace_curves(arm):
        ax3.plot(curve[:, 0], curve[:, 1], curve[:, 2], color=mpl("workspace"), lw=1)
    ax3.set_title("Fig. (2) as the paper draws it", fontsize=10)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax = fig.add_subplot(1, 2, 2)
    rng = np.random.default_rng(seed)
    b = arm.workspace_bounds()
    points = np.column_stack([rng.uniform(-b.r_outer, b.r_outer, samples), rng.uniform(-b.r_outer, b.r_outer, samples),
                              np.full(samples, 0.5 * (b.z_min + b.z_max))])
    inside = arm.in_workspace(points)
    ax.scatter(points[inside, 0], points[inside, 1], s=1, color=mpl("corrected"), label="in W (exact test)")
    ax.scatter(points[~inside, 0], points[~inside, 1], s=1, color="0.85", label="outside W")
    draw_workspace_outline(ax, arm)
    ax.set_aspect("equal")
    ax.set_title(f"exact W, top view: r in [{b.r_inner:.1f}, {b.r_outer:.1f}] mm", fontsize=10)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="lower left", fontsize=8, markerscale=6)
    return fig


def heights_figure(scene, plan, ax=None):
    """End-effector and arm heights along the path, against the heights of the obstacles passed."""
    ax = _axes(ax, size=(8, 4))
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(plan.points, axis=0), axis=-1))])
    ax.plot(s, plan.points[:, 2], label="end effector z_h")
    ax.plot(s, plan.points[:, 2] + scene.arm.a3, label="arm z_rh = z_h + a3")
    for i, c in enumerate(scene.obstacles):
        ax.axhline(c.height, color=mpl("obstacle"), lw=0.6, alpha=0.5)
        ax.annotate(f"H{i}", (s[-1], c.height), fontsize=7, color=mpl("obstacle"))
    ax.set_xlabel("path length (mm)")
    ax.set_ylabel("height (mm)")
    ax.set_title("heights along the path (red lines: obstacle tops H0, H1, …)")
    ax.legend(fontsize=8)
    return ax


def joints_figure(plan, fig=None):
    """The four joint variables along the plan (q1, q4 in degrees; q2, q3 in mm)."""
    fig = fig or Figure(figsize=(9, 6))
    axes = fig.subplots(2, 2, sharex=True)
    names = [("q1 (deg)", True), ("q2 (mm)", False), ("q3 (mm)", False), ("q4 (deg)", True)]
    for k, (ax, (name, angle)) in enumerate(zip(axes.flat, names)):
        values = to_degrees(plan.joints[:, k]) if angle else plan.joints[:, k]
        ax.plot(values)
        ax.set_ylabel(name)
    for ax in axes[1]:
        ax.set_xlabel("joint set")
    fig.suptitle("joint sets of the plan (exact solve)")
    return fig


def vectors_figure(scene, record, ax=None, scale: float = 60.0):
    """Top view of one planner step: attract (orange), repels (wine), resultant (indigo), as in the 3-D views."""
    ax = _axes(ax)
    top_view(scene, None, ax=ax, title=f"step {record.index}: alpha = {record.alpha:g} mm")
    p = record.point
    arrows = [(record.attract, mpl("attract"), "attract")]
    arrows += [(v, mpl("repel"), f"repel {i}") for i, v in record.repels]
    arrows.append((record.resultant, mpl("resultant"), "resultant"))
    for v, colour, label in arrows:
        n = float(np.linalg.norm(v[:2]))
        if n > 1e-12:
            d = v[:2] / max(float(np.linalg.norm(record.attract[:2])), 1e-12) * scale
            ax.annotate("", xy=(p[0] + d[0], p[1] + d[1]), xytext=(p[0], p[1]),
                        arrowprops={"arrowstyle": "->", "color": colour, "lw": 2.5})
            ax.plot([], [], color=colour, lw=2.5, label=label)
    ax.legend(loc="best", fontsize=8)
    return ax
