"""The virtual-goal explorer of notebook 05 (§4-4, eq. 24–27): drag the goal, watch the search for V_g.

``goal_case`` runs the tests and the search; ``VirtualGoalExplorer`` draws
them in 3-D and in a top view.
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import ipywidgets as widgets
import numpy as np

from .. import virtual_goal as vg
from ..errors import CylplanError
from ..planner import PlannerParams
from ..viz import meshcat_scene as ms
from ..viz.widget import Viewer
from .common import describe, mm, png, readout, slider, table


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
    """Where the top view of P_h→P_g is inside the circle r_inner: (t_in, t_out), or None."""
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


class VirtualGoalExplorer(widgets.VBox):
    """Drag the goal: where the line leaves W, the paper's sampled test against the exact one, the search for V_g.

    3-D: the core (the cylinder r < r_inner the arm cannot reach, grey), the
    line P_h→P_g with its part inside the core in magenta, the paper's 11
    sample points (magenta where it sees the core, white where it does not),
    the search lines m→B (purple), V_g, and eq. (27)'s two moved midpoints.
    """

    def __init__(self, scene, goal=None, n_d: float = 0.3, params: PlannerParams | None = None,
                 seed: int = 0, height: int = 460):
        self.scene, self.params, self.seed = scene, params or PlannerParams(), seed
        b = scene.arm.workspace_bounds()
        goal = scene.goal if goal is None else np.asarray(goal, dtype=float)
        self.controls = {
            "x": slider("goal x (mm)", goal[0], -b.r_outer, b.r_outer, 1.0),
            "y": slider("goal y (mm)", goal[1], -b.r_outer, b.r_outer, 1.0),
            "z": slider("goal z (mm)", goal[2], b.z_min, b.z_max, 1.0),
            "n_d": slider("n_d (eq. 27)", n_d, 0.05, 0.95, 0.05, fmt=".2f"),
        }
        self.viewer = Viewer(height=height)
        self.image = widgets.Image(format="png", layout=widgets.Layout(width="100%", max_width="620px"))
        self.readout = readout()
        self.case: GoalCase | None = None
        self.error = ""
        for c in self.controls.values():
            c.observe(self._changed, "value")
        super().__init__([self.viewer, *self.controls.values(), widgets.HBox([self.image, self.readout])])
        self._changed()

    def goal(self) -> np.ndarray:
        return np.array([self.controls[k].value for k in "xyz"])

    def _changed(self, _change=None) -> None:
        try:
            scene = self.scene.replace(goal=tuple(self.goal()))
            self.case = goal_case(scene, scene.goal, self.controls["n_d"].value, self.params, self.seed)
        except CylplanError as error:
            self.error = describe(error)
            self.readout.value = f"<b>not a valid goal:</b> {html.escape(self.error)}"
            return
        self.error = ""
        self._draw(scene, self.case)
        self.readout.value = table(self.verdicts())
        self.image.value = png(self.figure())

    def verdicts(self) -> list[tuple[str, str]]:
        k = self.case
        where = (f"through the core for t in [{k.core_interval[0]:.3f}, {k.core_interval[1]:.3f}]"
                 if k.core_interval else "not through the core")
        return [
            ("exact: does P_h→P_g leave W?", f"{'yes' if k.leaves_exact else 'no'}, {where}"),
            ("printed: 11 samples at t = 0, 0.1, …, 1", f"{'leaves' if k.leaves_printed else 'stays'} "
             f"({int(k.samples_in_core.sum())} samples in the core)"),
            ("verdicts", "agree" if k.leaves_exact == k.leaves_printed else "DISAGREE: the samples miss the core"),
            ("search lines m→B (eq. 25)", f"{len(k.search_lines)} corrected, {len(k.printed_search_lines)} printed"),
            ("V_g (eq. 26, corrected)", mm(k.v_g) if k.v_g is not None else
             ("not needed" if not k.leaves_exact else "none found")),
            (f"eq. (27) with n_d = {k.n_d:.2f}, printed", f"{mm(k.moved_printed)}, on the ray from the base"),
            (f"eq. (27) with n_d = {k.n_d:.2f}, corrected", f"{mm(k.moved_corrected)}, on P_h→P_g"),
        ]

    def _draw(self, scene, k: GoalCase) -> None:
        arm = scene.arm
        b = arm.workspace_bounds()
        first = self.viewer.scene is None
        self.viewer.show_scene(scene, reframe=first, elevation_deg=55.0)  # from high up: the search is a top-view story
        core = ms.ROOT + "/core"
        commands = [ms.SetObject(ms.g.Cylinder(float(ms.mm_to_m(b.z_max - b.z_min)), float(ms.mm_to_m(b.r_inner))),
                                 ms.g.MeshLambertMaterial(color=0x555555, opacity=0.3), ms._path(core)),
                    ms.SetTransform(ms._translation([0, 0, 0.5 * (b.z_min + b.z_max)]) @ ms.STAND_ON_Z, ms._path(core))]
        commands += ms.segment_commands("line", k.p_h, k.p_g, ms.COLOURS["path"], 3.0, on_top=True)
        if k.core_interval:
            t0, t1 = k.core_interval
            d = k.p_g - k.p_h
            commands += ms.segment_commands("line_in_core", k.p_h + t0 * d, k.p_h + t1 * d, ms.COLOURS["contact"], 6.0,
                                            on_top=True)
        for i, (p, inside) in enumerate(zip(k.samples, k.samples_in_core)):
            commands += ms.point_marker_commands(f"sample_{i}", p, ms.COLOURS["contact"] if inside else 0xffffff, 7.0)
        for i, (m, end) in enumerate(k.search_lines):
            commands += ms.segment_commands(f"search_{i}", m, end, ms.COLOURS["virtual_goal"], 2.5, on_top=True)
        commands += ms.point_marker_commands("m", k.midpoint, 0x444444, 9.0)
        commands += ms.point_marker_commands("moved_printed", k.moved_printed, ms.COLOURS["contact"], 10.0)
        commands += ms.point_marker_commands("moved_corrected", k.moved_corrected, ms.COLOURS["exact"], 10.0)
        if k.v_g is not None:
            commands += ms.point_marker_commands("v_g", k.v_g, ms.COLOURS["virtual_goal"], ms.MARKER_RADIUS + 4)
            commands += ms.segment_commands("via_v_g", k.p_h, k.v_g, ms.COLOURS["virtual_goal"], 4.0)
            commands += ms.segment_commands("via_v_g_2", k.v_g, k.p_g, ms.COLOURS["virtual_goal"], 4.0)
        self.viewer.apply(commands)
        lift = np.array([0.0, 0.0, 30.0])
        labels = ms.obstacle_labels(scene) + [
            {"text": "m", "position": list(ms.mm_to_m(k.midpoint + lift)), "colour": "#444"},
            {"text": "eq. 27 printed", "position": list(ms.mm_to_m(k.moved_printed + lift)), "colour": "#c000c0"},
            {"text": "eq. 27 corrected", "position": list(ms.mm_to_m(k.moved_corrected - lift)), "colour": "#007070"}]
        if k.v_g is not None:
            labels.append({"text": "V_g", "position": list(ms.mm_to_m(k.v_g + lift)), "colour": "#6a3d9a"})
        self.viewer.labels = [{**item, "position": [float(v) for v in item["position"]]} for item in labels]
        self.viewer.legend = ms.legend("obstacle", "start", "goal") + [
            ["line P_h→P_g; in the core", "#111111"], ["inside the core (r < r_inner)", ms.css(ms.COLOURS["contact"])],
            ["paper's sample, sees no core", "#ffffff"], ["search lines m→B, V_g", ms.css(ms.COLOURS["virtual_goal"])],
            ["eq. 27: printed · corrected", f"{ms.css(ms.COLOURS['contact'])}"]]

    def figure(self):
        """Top view of the line, the core, the samples, the search lines, V_g and eq. (27)."""
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle

        from ..viz.figures import draw_workspace_outline

        k, arm = self.case, self.scene.arm
        fig = Figure(figsize=(6.2, 6.2), layout="constrained")
        ax = fig.subplots()
        draw_workspace_outline(ax, arm)
        ax.add_patch(Circle((0, 0), arm.workspace_bounds().r_inner, color="0.5", alpha=0.35, label="core r < r_inner"))
        for c in self.scene.obstacles:
            ax.add_patch(Circle((c.x, c.y), c.radius, color="tab:red", alpha=0.4))
        ax.plot(*np.column_stack([k.p_h, k.p_g])[:2], "k-", lw=1.5, label="P_h→P_g")
        if k.core_interval:
            t = np.array(k.core_interval)
            seg = k.p_h[None, :2] + t[:, None] * (k.p_g - k.p_h)[None, :2]
            ax.plot(seg[:, 0], seg[:, 1], color="m", lw=4, label="inside the core (exact)")
        ax.plot(*k.samples[~k.samples_in_core, :2].T, "o", mfc="white", mec="k", ms=5, label="paper's samples")
        if k.samples_in_core.any():
            ax.plot(*k.samples[k.samples_in_core, :2].T, "o", color="m", ms=6, label="samples in the core")
        for i, (m, end) in enumerate(k.search_lines):
            ax.plot([m[0], end[0]], [m[1], end[1]], color="tab:purple", lw=1, ls="--",
                    label="search lines m→B" if i == 0 else None)
        if k.v_g is not None:
            ax.plot(*k.v_g[:2], "D", color="tab:purple", ms=9, label="V_g")
        ax.plot(*k.moved_printed[:2], "X", color="m", ms=9, label="eq. (27) printed")
        ax.plot(*k.moved_corrected[:2], "P", color="tab:cyan", ms=9, label="eq. (27) corrected")
        ax.plot(*k.p_h[:2], "o", color="tab:green", ms=8)
        ax.plot(*k.p_g[:2], "*", color="tab:blue", ms=13)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title("top view: the line, the core and the search for V_g", fontsize=10)
        ax.legend(fontsize=7, loc="lower left")
        return fig
