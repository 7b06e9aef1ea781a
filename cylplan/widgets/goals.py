"""The virtual-goal explorer of notebook 05 (§4-4, eq. 24–27): drag the goal, watch the search for V_g.

``cylplan.viz.goal_view.goal_case`` runs the tests and the search;
``VirtualGoalExplorer`` draws them in 3-D and in a top view.
"""

from __future__ import annotations

import html
import ipywidgets as widgets
import numpy as np

from ..errors import CylplanError
from ..planner import PlannerParams
from ..viz import meshcat_scene as ms
from ..viz.goal_view import GoalCase, goal_case, goal_figure, preset_goals
from ..viz.widget import Viewer
from .common import describe, figure_html, mm, readout, regrid, slider, table


class VirtualGoalExplorer(widgets.VBox):
    """Drag the goal: where the line leaves W, the paper's sampled test against the exact one, the search for V_g.

    3-D: the core (the cylinder r < r_inner the arm cannot reach, grey), the
    line P_h→P_g with its part inside the core (corrected colour), the paper's 11
    sample points (printed colour where one sees the core, grey where it does not),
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
        self.presets = preset_goals(scene)
        self.preset_buttons = [widgets.Button(description=name, tooltip=f"move the goal to: {name}",
                                              layout=widgets.Layout(width="auto")) for name in self.presets]
        for button in self.preset_buttons:
            button.on_click(lambda b: self.show_preset(b.description))
        self._syncing = False
        self.viewer = Viewer(height=height)
        self.image = widgets.HTML(layout=widgets.Layout(width="100%", max_width="620px"))  # an <img> with alt
        self.readout = readout()
        self.case: GoalCase | None = None
        self.error = ""
        for c in self.controls.values():
            c.observe(self._changed, "value")
        super().__init__([self.viewer, widgets.HBox([widgets.Label("show:"), *self.preset_buttons]),
                          *self.controls.values(), widgets.HBox([self.image, self.readout])])
        self._changed()

    def show_preset(self, name: str) -> None:
        """Move the goal to one of ``presets`` (``goal_view.preset_goals``): one click to each case the prose names."""
        b = self.scene.arm.workspace_bounds()
        bounds = {"x": (-b.r_outer, b.r_outer), "y": (-b.r_outer, b.r_outer), "z": (b.z_min, b.z_max)}
        self._syncing = True
        try:
            for axis, value in zip("xyz", self.presets[name]):
                regrid(self.controls[axis], float(value), *bounds[axis])
        finally:
            self._syncing = False
        self._changed()

    def goal(self) -> np.ndarray:
        return np.array([self.controls[k].value for k in "xyz"])

    def _changed(self, _change=None) -> None:
        if self._syncing:
            return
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
        self.image.value = figure_html(self.figure())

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
        commands = ms.translucent_cylinder_commands("core", 0.0, 0.0, b.z_min, b.r_inner, b.z_max - b.z_min,
                                                    0x555555, 0.3)
        commands += ms.segment_commands("line", k.p_h, k.p_g, ms.COLOURS["path"], 3.0, on_top=True)
        if k.core_interval:
            t0, t1 = k.core_interval
            d = k.p_g - k.p_h
            commands += ms.segment_commands("line_in_core", k.p_h + t0 * d, k.p_h + t1 * d, ms.COLOURS["corrected"], 6.0,
                                            on_top=True)
        for i, (p, inside) in enumerate(zip(k.samples, k.samples_in_core)):
            colour = ms.COLOURS["printed"] if inside else ms.COLOURS["field_path"]
            commands += ms.point_marker_commands(f"sample_{i}", p, colour, 7.0)
        for i, (m, end) in enumerate(k.search_lines):
            commands += ms.segment_commands(f"search_{i}", m, end, ms.COLOURS["virtual_goal"], 2.5, on_top=True)
        commands += ms.point_marker_commands("m", k.midpoint, 0x444444, 9.0)
        commands += ms.point_marker_commands("moved_printed", k.moved_printed, ms.COLOURS["printed"], 10.0)
        commands += ms.point_marker_commands("moved_corrected", k.moved_corrected, ms.COLOURS["corrected"], 10.0)
        if k.v_g is not None:
            commands += ms.point_marker_commands("v_g", k.v_g, ms.COLOURS["virtual_goal"], ms.MARKER_RADIUS + 4)
            commands += ms.segment_commands("via_v_g", k.p_h, k.v_g, ms.COLOURS["virtual_goal"], 4.0)
            commands += ms.segment_commands("via_v_g_2", k.v_g, k.p_g, ms.COLOURS["virtual_goal"], 4.0)
        self.viewer.apply(commands)
        lift = np.array([0.0, 0.0, 30.0])
        printed, corrected = ms.css(ms.COLOURS["printed"]), ms.css(ms.COLOURS["corrected"])
        labels = ms.obstacle_labels(scene) + [ms.label("m", k.midpoint + lift, "#444"),
                                              ms.label("eq. 27 printed", k.moved_printed + lift, printed),
                                              ms.label("eq. 27 corrected", k.moved_corrected - lift, corrected)]
        if k.v_g is not None:
            labels.append(ms.label("V_g", k.v_g + lift, ms.css(ms.COLOURS["virtual_goal"])))
        self.viewer.labels = labels
        self.viewer.legend = ms.legend("obstacle", "start", "goal") + [
            ["line P_h→P_g", ms.css(ms.COLOURS["path"])],
            ["corrected: the line's part inside the core (exact), eq. 27", corrected],
            ["printed: the paper's samples inside the core, eq. 27", printed],
            ["the paper's samples that see no core", ms.css(ms.COLOURS["field_path"])],
            ["search lines m→B, V_g", ms.css(ms.COLOURS["virtual_goal"])]]

    def figure(self):
        """The top view of the current case, as a matplotlib ``Figure``."""
        return goal_figure(self.scene, self.case)
