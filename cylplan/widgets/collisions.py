"""The collision explorer of notebook 04 (§4, eq. 13–23): every test, printed against exact, on one obstacle.

``cylplan.viz.collision_view.collision_case`` runs the tests; ``CollisionExplorer``
draws them in 3-D and in a top view and an arm-plane side view, and says each verdict.
"""

from __future__ import annotations

import dataclasses
import html
from dataclasses import dataclass

import ipywidgets as widgets
import numpy as np

from ..arm import Arm
from ..errors import CylplanError
from ..obstacles import Cylinder
from ..planner import PlannerParams
from ..viz import camera
from ..viz import meshcat_scene as ms
from ..viz import words
from ..viz.collision_view import CollisionCase, collision_case, collision_figure
from ..viz.widget import Viewer
from .common import describe, figure_html, mm, readout, slider, table, vector_toggle


@dataclass
class _Layout:
    """What the viewer's framing needs of a scene; the explorer's arm may stand inside the obstacle on purpose."""

    arm: Arm
    obstacles: list
    start: np.ndarray
    goal: np.ndarray


def _verdict(hit: bool) -> str:
    return "HIT" if hit else "clear"


def printed_in_view(p_c) -> np.ndarray:
    """Where the view shows the printed P_C: itself, or straight above it on the floor when it lies under it."""
    p_c = np.asarray(p_c, dtype=float)
    return np.array([p_c[0], p_c[1], max(float(p_c[2]), 0.0)])


def printed_pc_words(p_c) -> str:
    """The printed P_C's label: where it is, when that is out of sight under the floor.

    The label stays at the view's edge when the point lies outside it (``label(edge=True)``), so the
    opening view can frame the motion, the arm and the obstacle and still say where eq. (16) puts P_C.
    """
    x, y, z = (float(v) for v in np.asarray(p_c, dtype=float))
    return "printed P_C" if z >= 0.0 else f"printed P_C: {-z:.0f} mm under the floor at ({x:.0f}, {y:.0f})"


class CollisionExplorer(widgets.VBox):
    """Move the motion P_h→P_g and one cylinder; see every test of §4 in 3-D and in two plane views.

    3-D: the obstacle and (translucent) the obstacle grown by F_ee; the motion
    P_h→P_g; the exact entry point with its outward normal; the printed P_C
    (off the line) and the corrected one (on it); the arm at P_h, with the
    height eq. (20) looks at (z_h, the printed colour) under the arm's real
    height z_h + a3; and, when the arm hits, the q2 escape (green). Colours are
    ``palette``'s: printed dark orange, corrected steel blue. The images below
    draw the top view with both cones and the arm's vertical plane.
    """

    def __init__(self, p_h=(-526.0, 218.0, 434.0), goal=(-232.0, 178.0, 476.0),
                 obstacle=(-336.0, 134.0, 54.0, 535.0), arm: Arm | None = None,
                 params: PlannerParams | None = None, height: int = 460):
        self.arm = arm or Arm()
        self.params = params or PlannerParams()
        b = self.arm.workspace_bounds()
        r = b.r_outer
        self.controls = {
            "x_h": slider("P_h x (mm)", p_h[0], -r, r, 1.0), "y_h": slider("P_h y (mm)", p_h[1], -r, r, 1.0),
            "z_h": slider("P_h z (mm)", p_h[2], b.z_min, b.z_max, 1.0),
            "x_g": slider("P_g x (mm)", goal[0], -r, r, 1.0), "y_g": slider("P_g y (mm)", goal[1], -r, r, 1.0),
            "z_g": slider("P_g z (mm)", goal[2], b.z_min, b.z_max, 1.0),
            "x_o": slider("obstacle x (mm)", obstacle[0], -r, r, 1.0),
            "y_o": slider("obstacle y (mm)", obstacle[1], -r, r, 1.0),
            "r_o": slider("radius R (mm)", obstacle[2], 5, 150, 1.0),
            "h_o": slider("height H (mm)", obstacle[3], 20, b.z_max + 100, 1.0),
            "gamma": slider("γ_h (deg)", np.degrees(self.params.cone_half_angle), 5, 90, 1.0, fmt=".0f"),
        }
        self.show_vectors = vector_toggle()
        self.viewer = Viewer(height=height)
        self.image = widgets.HTML(layout=widgets.Layout(width="100%", max_width="1000px"))  # an <img> with alt
        self.readout = readout()
        self.case: CollisionCase | None = None
        self.error = ""
        for c in self.controls.values():
            c.observe(self._changed, "value")
        self.show_vectors.observe(lambda change: self.viewer.show_vectors(change["new"]), "value")
        sliders = list(self.controls.values())
        super().__init__([self.viewer, self.show_vectors,
                          widgets.HBox([widgets.VBox(sliders[:6], layout=widgets.Layout(width="50%")),
                                        widgets.VBox(sliders[6:], layout=widgets.Layout(width="50%"))]),
                          self.readout, self.image])
        self._changed()

    # ---------------------------------------------------------------- inputs
    def inputs(self):
        c = {k: s.value for k, s in self.controls.items()}
        return (np.array([c["x_h"], c["y_h"], c["z_h"]]), np.array([c["x_g"], c["y_g"], c["z_g"]]),
                np.array([c["x_o"], c["y_o"], c["r_o"], c["h_o"]]))

    def _changed(self, _change=None) -> None:
        p_h, p_g, row = self.inputs()
        params = dataclasses.replace(self.params, cone_half_angle=float(np.radians(self.controls["gamma"].value)))
        try:
            self.case = collision_case(self.arm, p_h, p_g, row, params)
        except CylplanError as error:
            self.error = describe(error)
            self.readout.value = f"<b>not a valid pose:</b> {html.escape(self.error)}"
            return
        self.error = ""
        self._draw(self.case)
        self.readout.value = self.verdicts_html()
        self.image.value = figure_html(self.figure())

    # ---------------------------------------------------------------- readout
    def verdicts(self) -> list[tuple[str, str]]:
        k = self.case
        entry = f"HIT at t = {k.entry_t:.3f}, P_o = {mm(k.entry)}, normal {np.round(k.normal, 2).tolist()}" \
            if k.ee_hit else "clear"
        escape = "-" if not k.arm_exact else (f"lift q2 by {k.escape[0]:+.0f} mm (i = {k.escape[1]})" if k.escape
                                              else "no height within q2's limits clears it")
        return [
            ("end effector, exact segment test (F_ee grown)", entry),
            ("end effector, printed P_C ∈ Ō test (eq. 16)", f"{_verdict(k.pc_printed_inside)}: P_C = {mm(k.pc_printed)}"),
            ("end effector, corrected P_C, still P_C-only", f"{_verdict(k.pc_corrected_inside)}: P_C = {mm(k.pc_corrected)}"),
            (f"cone γ_h = {np.degrees(k.gamma_h):.0f} deg: printed (eq. 22)",
             "keeps the obstacle" if k.cone_printed else "drops the obstacle"),
            ("cone: corrected (angular radius)", "keeps the obstacle" if k.cone_corrected else "drops the obstacle"),
            ("arm at P_h, exact body test at z_h + a3", _verdict(k.arm_exact)),
            ("arm at P_h, printed eq. (20) at z_h", _verdict(k.arm_printed)),
            ("arm at P_h, eq. (20) at z_h + a3 (infinite line)", _verdict(k.arm_real_height)),
            ("q2 escape (eq. 21, corrected)", escape),
        ]

    def verdicts_html(self) -> str:
        k = self.case
        wrong = []
        if k.pc_printed_inside != k.ee_hit:
            wrong.append("the printed P_C test disagrees with the exact test")
        if k.ee_hit and not k.cone_printed:
            wrong.append("the printed cone drops an obstacle the motion hits")
        if k.arm_printed != k.arm_exact:
            wrong.append("the printed arm test disagrees with the exact one")
        note = ("<p><b>Printed against exact:</b> " + html.escape("; ".join(wrong)) + ".</p>") if wrong else \
            "<p>Here the printed tests agree with the exact ones. Move the obstacle to find where they do not.</p>"
        return table(self.verdicts()) + note

    # ---------------------------------------------------------------- drawing
    def _draw(self, k: CollisionCase) -> None:
        x, y, radius, height = (float(v) for v in k.row)
        layout = _Layout(self.arm, [Cylinder(x, y, radius, height)], k.p_h, k.p_g)
        f = k.ee_margin
        commands = [ms.clear_command()] + ms.background_commands()
        commands += ms.floor_commands(self.arm.workspace_bounds().r_outer + 60.0)
        if self.viewer.scene is None:  # frame the motion, the arm and the obstacle, not all of W
            focus = np.array([k.p_h, k.p_g, *k.body, [x - radius, y - radius, 0.0], [x + radius, y + radius, height],
                              [0.0, 0.0, 0.0]])
            focus = np.concatenate([focus - 120.0, focus + 120.0])
            position, target = camera.camera_for(layout, k.q, elevation_deg=25.0, points=focus)
            commands += camera.camera_commands(position)
            self.viewer.camera_target = camera.camera_target_local(target)
        commands += ms.obstacle_commands(layout)
        commands += ms.translucent_cylinder_commands("grown", x, y, 0.0, radius + f, height + f,
                                                     ms.COLOURS["obstacle"], 0.22)
        commands += ms.marker_commands(layout)
        commands += ms.arm_commands(self.arm) + ms.arm_pose_commands(self.arm, k.q)
        commands += ms.segment_commands("motion", k.p_h, k.p_g, ms.COLOURS["path"], 3.5, on_top=True)
        commands += ms.point_marker_commands("pc_printed", printed_in_view(k.pc_printed), ms.COLOURS["printed"], 11.0)
        commands += ms.point_marker_commands("pc_corrected", k.pc_corrected, ms.COLOURS["corrected"], 9.0)
        commands += ms.point_marker_commands("p_ro", k.p_ro, 0x333333, 9.0)
        p_o2, p_rh, _ = k.body
        printed_bar = np.array([[p_o2[0], p_o2[1], k.p_h[2]], [p_rh[0], p_rh[1], k.p_h[2]]])
        commands += ms.segment_commands("printed_arm_height", *printed_bar, ms.COLOURS["printed"], 5.0, on_top=True)
        printed, corrected = ms.css(ms.COLOURS["printed"]), ms.css(ms.COLOURS["corrected"])
        labels = [ms.label("0", [x, y, height + 30.0], ms.css(ms.COLOURS["obstacle"])),
                  ms.label(printed_pc_words(k.pc_printed), printed_in_view(k.pc_printed) + [0, 0, 20], printed,
                           edge=True),
                  ms.label("corrected P_C", k.pc_corrected - [0, 0, 25], corrected),
                  ms.label("eq. (20) looks at z_h", 0.3 * printed_bar[0] + 0.7 * printed_bar[1] - [0, 0, 15], printed)]
        if k.ee_hit:
            commands += ms.point_marker_commands("entry", k.entry, ms.COLOURS["corrected"], 11.0)
            labels.append(ms.label("exact entry P_o", k.entry + [0, 0, 25], corrected))
        else:
            commands.append(ms.delete_marker_command("entry"))
        vectors = [ms.delete_vector_command()]
        if k.ee_hit:
            vectors += ms.arrow_commands("normal", k.entry, k.normal, ms.COLOURS["corrected"], 110.0, shaft_radius_mm=5.0)
        if k.escape:
            lift = np.array([0.0, 0.0, k.escape[0]])
            commands += ms.segment_commands("escape", p_o2 + lift, p_rh + lift, ms.COLOURS["start"], 9.0)
            labels.append(ms.label(f"q2 escape {k.escape[0]:+.0f} mm", p_rh + lift + [0, 0, 25],
                                   ms.css(ms.COLOURS["start"])))
        commands += vectors + [ms.vectors_visible_command(self.show_vectors.value)]
        self.viewer.scene = layout
        self.viewer.apply(commands)
        self.viewer.labels = labels
        self.viewer.say(scene=f"One obstacle at ({x:.0f}, {y:.0f}) mm, radius {radius:.0f}, height {height:.0f}, "
                              f"grown by F_ee = {f:.0f} mm. The motion from P_h {words.point(k.p_h)} to P_g "
                              f"{words.point(k.p_g)}: " + ("it enters the grown obstacle at "
                                                          f"{words.point(k.entry)}." if k.ee_hit else "it misses it."),
                        pose=words.pose_words(self.arm, k.q))
        self.viewer.legend = [["obstacle, and grown by F_ee", ms.css(ms.COLOURS["obstacle"])],
                              ["motion P_h→P_g", ms.css(ms.COLOURS["path"])],
                              ["corrected: P_C on the line, exact entry and normal", corrected],
                              ["printed: P_C, the arm's height", printed], ["q2 escape", ms.css(ms.COLOURS["start"])]]

    def figure(self):
        """The top view and the arm-plane view of the current case, as a matplotlib ``Figure``."""
        return collision_figure(self.case)
