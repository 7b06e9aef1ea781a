"""ipywidgets explorers used by the notebooks: all logic here, the notebooks only display them.

Every explorer is an ``ipywidgets.VBox`` holding its controls, a text readout
and (where it draws in 3-D) a ``Viewer``. Tests drive them from Python by
setting a control's ``value`` or calling ``click()`` on a button, and read the
``readout``, the ``viewer.state`` and the explorer's own attributes.
Degrees appear only on the angle sliders; everything behind them is radians.
"""

from __future__ import annotations

import html

import ipywidgets as widgets
import numpy as np

from .errors import CylplanError
from .obstacles import Cylinder
from .planner import PlannerParams, field_at, plan
from .units import to_degrees, to_radians
from .viz import meshcat_scene as ms
from .viz.widget import Viewer


def _slider(description, value, low, high, step, fmt=".1f"):
    return widgets.FloatSlider(value=float(value), min=float(low), max=float(high), step=step,
                               description=description, readout_format=fmt, continuous_update=True,
                               layout=widgets.Layout(width="95%"))


def _readout() -> widgets.HTML:
    return widgets.HTML(layout=widgets.Layout(width="100%"))


def _assemble(explorer, viewer, controls) -> None:
    """Lay out viewer, controls and readout, and redraw whenever a control moves."""
    explorer.viewer, explorer.readout = viewer, _readout()
    for control in controls:
        control.observe(explorer._changed, "value")
    widgets.VBox.__init__(explorer, [viewer, *controls, explorer.readout])
    explorer._changed()


def _table(rows) -> str:
    cells = "".join(f"<tr><td style='padding-right:1em'>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>"
                    for k, v in rows)
    return f"<table>{cells}</table>"


class TeachPendant(widgets.VBox):
    """Four joint sliders pose the arm in the viewer (§2-1): q1 and q4 in degrees, q2 and q3 in mm."""

    def __init__(self, scene, q=None, height: int = 420):
        self.scene = scene
        arm = scene.arm
        q = np.append(arm.ik(scene.start), 0.0) if q is None else np.asarray(q, dtype=float)
        limits = arm.limits
        self.sliders = {
            "q1": _slider("q1 (deg)", to_degrees(q[0]), *to_degrees(limits[0]), 0.5),
            "q2": _slider("q2 (mm)", q[1], *limits[1], 1.0),
            "q3": _slider("q3 (mm)", q[2], *limits[2], 1.0),
            "q4": _slider("q4 (deg)", to_degrees(q[3]), *to_degrees(limits[3]), 1.0),
        }
        _assemble(self, Viewer(scene, q=q, height=height), list(self.sliders.values()))

    @property
    def q(self) -> np.ndarray:
        s = self.sliders
        return np.array([float(to_radians(s["q1"].value)), s["q2"].value, s["q3"].value,
                         float(to_radians(s["q4"].value))])

    def _changed(self, _change=None) -> None:
        q = self.q
        self.viewer.pose(q)
        p_h = self.scene.arm.fk(q)
        p_o2, p_rh, _ = self.scene.arm.body(q)
        self.readout.value = _table([
            ("P_h, end effector (eq. 5)", np.round(p_h, 1).tolist()),
            ("P_o2, frame 2 origin (eq. 2)", np.round(p_o2, 1).tolist()),
            ("P_rh, arm end", np.round(p_rh, 1).tolist()),
        ])


class WorkspaceProbe(widgets.VBox):
    """Slide a point and see whether the arm reaches it, and which bound stops it if not (§2-2)."""

    def __init__(self, scene, point=None, height: int = 380):
        self.scene = scene
        b = scene.arm.workspace_bounds()
        point = scene.start if point is None else np.asarray(point, dtype=float)
        self.sliders = {
            "x": _slider("x (mm)", point[0], -b.r_outer - 50, b.r_outer + 50, 1.0),
            "y": _slider("y (mm)", point[1], -b.r_outer - 50, b.r_outer + 50, 1.0),
            "z": _slider("z (mm)", point[2], b.z_min - 60, b.z_max + 60, 1.0),
        }
        _assemble(self, Viewer(scene, height=height), list(self.sliders.values()))

    @property
    def point(self) -> np.ndarray:
        return np.array([s.value for s in self.sliders.values()])

    def verdict(self) -> str:
        try:
            q = self.scene.arm.ik(self.point)
        except CylplanError as error:
            return f"unreachable: {error}"
        return (f"reachable: q1 = {float(to_degrees(q[0])):.2f} deg, q2 = {q[1]:.1f} mm, q3 = {q[2]:.1f} mm")

    def _changed(self, _change=None) -> None:
        text = self.verdict()
        self.readout.value = f"<b>{html.escape(text)}</b>"
        colour = ms.COLOURS["start"] if text.startswith("reachable") else ms.COLOURS["obstacle"]
        self.viewer.apply(ms.point_marker_commands("probe", self.point, colour))
        if text.startswith("reachable"):
            self.viewer.pose(np.append(self.scene.arm.ik(self.point), 0.0))


class VectorExplorer(widgets.VBox):
    """Move the end effector, the goal and one obstacle; see attract, repel and resultant (eq. 6–12).

    The readout gives both fields at once: the printed one, whose resultant
    always points where the attract vector does, and the corrected one.
    """

    def __init__(self, p_h=(-300.0, 300.0, 380.0), goal=(-380.0, -330.0, 420.0),
                 obstacle=(-330.0, 40.0, 50.0, 500.0), height: int = 420):
        self.controls = {
            "x_h": _slider("P_h x", p_h[0], -700, 100, 1.0), "y_h": _slider("P_h y", p_h[1], -700, 700, 1.0),
            "x_g": _slider("P_g x", goal[0], -700, 100, 1.0), "y_g": _slider("P_g y", goal[1], -700, 700, 1.0),
            "x_o": _slider("obstacle x", obstacle[0], -650, 50, 1.0), "y_o": _slider("obstacle y", obstacle[1], -650, 650, 1.0),
            "r_o": _slider("radius", obstacle[2], 10, 120, 1.0),
            "rho": _slider("rho (mm)", 60.0, 10, 400, 5.0),
        }
        self.z = (float(p_h[2]), float(goal[2]))
        self.obstacle_height = float(obstacle[3])
        self.mode = widgets.ToggleButtons(options=["corrected", "paper"], value="corrected", description="field")
        self.readout = _readout()
        self.viewer = Viewer(height=height)
        self.error = ""
        for c in self.controls.values():
            c.observe(self._changed, "value")
        self.mode.observe(self._changed, "value")
        super().__init__([self.viewer, self.mode, *self.controls.values(), self.readout])
        self.records = {}
        self._changed()

    def scene(self):
        from .scene import Scene

        c = self.controls
        return Scene(obstacles=[Cylinder(c["x_o"].value, c["y_o"].value, c["r_o"].value, self.obstacle_height)],
                     start=(c["x_h"].value, c["y_h"].value, self.z[0]), goal=(c["x_g"].value, c["y_g"].value, self.z[1]),
                     name="vector explorer")

    def _changed(self, _change=None) -> None:
        try:
            scene = self.scene()
        except CylplanError as error:
            self.error = str(error)
            self.readout.value = f"<b>not a valid configuration:</b> {html.escape(self.error)}"
            return
        self.error = ""
        rho = self.controls["rho"].value
        self.records = {mode: field_at(scene, scene.start, params=PlannerParams(mode=mode, rho=rho))
                        for mode in ("corrected", "paper")}
        shown = self.records[self.mode.value]
        self.viewer.show_scene(scene, workspace=False)
        self.viewer.show_step(shown)
        rows = []
        for mode, r in self.records.items():
            a = r.attract / np.linalg.norm(r.attract)
            res = r.resultant / np.linalg.norm(r.resultant)
            turn = float(np.degrees(np.arccos(np.clip(a @ res, -1, 1))))
            rows.append((f"{mode}: repel vectors", len(r.repels)))
            rows.append((f"{mode}: step alpha (eq. 12)", f"{r.alpha:g} mm"))
            rows.append((f"{mode}: resultant turns away from P_h→P_g by", f"{turn:.2f} deg"))
        self.readout.value = _table(rows)

    def turn_deg(self, mode: str) -> float:
        r = self.records[mode]
        a, res = r.attract / np.linalg.norm(r.attract), r.resultant / np.linalg.norm(r.resultant)
        return float(np.degrees(np.arccos(np.clip(a @ res, -1, 1))))


class StepExplorer(widgets.VBox):
    """Scrub through a plan's trace: the arm, the vectors and the events of each step (§6)."""

    def __init__(self, scene, result, height: int = 420):
        self.scene, self.plan = scene, result
        last = max(len(result.trace) - 1, 0)
        self.step = widgets.IntSlider(value=0, min=0, max=last, description="step", layout=widgets.Layout(width="95%"))
        self.play = widgets.Play(value=0, min=0, max=last, interval=60, description="play")
        widgets.jslink((self.play, "value"), (self.step, "value"))
        self.viewer = Viewer(scene, result, height=height)
        self.readout = _readout()
        self.step.observe(self._changed, "value")
        super().__init__([self.viewer, widgets.HBox([self.play, self.step]), self.readout])
        self._changed()

    def record(self):
        return self.plan.trace[self.step.value] if self.plan.trace else None

    def _changed(self, _change=None) -> None:
        r = self.record()
        if r is None:
            self.readout.value = "this plan has no steps"
            return
        q = np.append(self.scene.arm.ik(r.point), 0.0)
        self.viewer.show_step(r, arm_joints=q)
        self.readout.value = _table([
            ("step", r.index), ("P_h", np.round(r.point, 1).tolist()), ("target", np.round(r.target, 1).tolist()),
            ("obstacles in the cone (eq. 22)", list(r.selected)),
            ("repel vectors (obstacle: vector)", [(i, np.round(v, 2).tolist()) for i, v in r.repels]),
            ("alpha (eq. 12)", f"{r.alpha:g} mm"), ("events", "; ".join(r.events) or "-"),
        ])


class SceneEditor(widgets.VBox):
    """Move an obstacle or the goal and the path is replanned and redrawn at once (§6)."""

    def __init__(self, scene, params: PlannerParams | None = None, seed: int = 0, height: int = 420):
        self.base = scene
        self.params = params or PlannerParams()
        self.seed = seed
        self.obstacles = [Cylinder(c.x, c.y, c.radius, c.height, c.name) for c in scene.obstacles]
        b = scene.arm.workspace_bounds()
        self.which = widgets.Dropdown(options=list(range(len(self.obstacles))), value=0, description="obstacle")
        first = self.obstacles[0]
        self.x = _slider("obstacle x", first.x, -b.r_outer, b.r_outer, 5.0)
        self.y = _slider("obstacle y", first.y, -b.r_outer, b.r_outer, 5.0)
        self.goal = {k: _slider(f"goal {k}", v, lo, hi, 5.0) for k, v, lo, hi in
                     (("x", scene.goal[0], -b.r_outer, b.r_outer), ("y", scene.goal[1], -b.r_outer, b.r_outer),
                      ("z", scene.goal[2], b.z_min, b.z_max))}
        self.viewer = Viewer(height=height)
        self.readout = _readout()
        self.result = None
        self.scene = scene
        self._syncing = False
        self.which.observe(self._pick, "value")
        for s in (self.x, self.y, *self.goal.values()):
            s.observe(self._changed, "value")
        super().__init__([self.viewer, self.which, self.x, self.y, *self.goal.values(), self.readout])
        self.replan()

    def _pick(self, _change=None) -> None:
        c = self.obstacles[self.which.value]
        self._syncing = True
        self.x.value, self.y.value = c.x, c.y
        self._syncing = False

    def _changed(self, _change=None) -> None:
        if self._syncing:
            return
        i = self.which.value
        c = self.obstacles[i]
        self.obstacles[i] = Cylinder(self.x.value, self.y.value, c.radius, c.height, c.name)
        self.replan()

    def replan(self) -> None:
        goal = tuple(s.value for s in self.goal.values())
        try:
            scene = self.base.replace(obstacles=tuple(self.obstacles), goal=goal)
        except CylplanError as error:
            self.readout.value = f"<b>not a valid scene:</b> {html.escape(str(error))}"
            return
        self.scene = scene
        self.result = plan(scene, params=self.params, seed=self.seed)
        self.viewer.show_scene(scene, self.result)
        r = self.result
        self.readout.value = _table([("status", r.status.value), ("steps", r.steps), ("points", len(r.points)),
                                     ("virtual goals", len(r.virtual_goals)), ("escapes", r.escapes),
                                     ("path length", f"{r.length:.1f} mm"), ("message", r.message)])


class HardwareCell(widgets.VBox):
    """The hardware-connect cell (§6, real mode): a dry run until "the arm's workspace is clear" is ticked.

    ``url`` is any ``cylplan.hardware.connect`` URL. The stream runs in a
    background thread so that Pause, Resume, Stop and E-stop stay live while
    the arm moves; ``start(wait=True)`` blocks until it ends. The joint sets are
    resampled so no joint exceeds its speed limit at ``rate_hz``, and checked
    against the limits before anything is sent.
    """

    def __init__(self, result, url: str = "cylplan://emulator", rate_hz: float = 50.0):
        import threading

        self.plan, self.url, self.rate_hz = result, url, rate_hz
        self.workspace_clear = widgets.Checkbox(value=False, description="the arm's workspace is clear", indent=False)
        self.buttons = {name: widgets.Button(description=name) for name in ("Stream", "Pause", "Resume", "Stop", "E-stop")}
        self.buttons["E-stop"].button_style = "danger"
        self.progress = widgets.IntProgress(value=0, min=0, max=1, description="sets")
        self.readout = _readout()
        self.link = None
        self.run = None
        self.error = None
        self.sets = None
        self._thread = None
        self._lock = threading.Lock()
        self.buttons["Stream"].on_click(lambda _b: self.start())
        self.buttons["Pause"].on_click(lambda _b: self.link and self.link.pause())
        self.buttons["Resume"].on_click(lambda _b: self.link and self.link.resume())
        self.buttons["Stop"].on_click(lambda _b: self.link and self.link.stop())
        self.buttons["E-stop"].on_click(lambda _b: self.estop())
        super().__init__([self.workspace_clear, widgets.HBox(list(self.buttons.values())), self.progress, self.readout])
        self.readout.value = f"target: {html.escape(url)}. Dry run until the box is ticked."

    def _connect(self):
        from .hardware import connect

        if self.link is None:
            self.link = connect(self.url)
        return self.link

    def start(self, wait: bool = False):
        """Dry run (box unticked) or stream (box ticked); returns the ``StreamRun`` when ``wait``."""
        import threading

        from .hardware import check_stream, resample

        self.error = None
        try:
            link = self._connect()
            self.sets = resample(self.plan.joints, link.max_speed, self.rate_hz)
            check_stream(self.sets, link.limits, link.max_speed, self.rate_hz)
        except CylplanError as error:
            self.error = error
            self.readout.value = f"<b>refused, nothing was sent:</b> {html.escape(str(error))}"
            return None
        if not self.workspace_clear.value:
            self.readout.value = (f"<b>dry run:</b> {len(self.sets)} joint sets at {self.rate_hz:g} Hz would be sent to "
                                  f"{html.escape(link.name)}; all inside the limits and speeds. Nothing was sent: "
                                  "tick the box when the arm's workspace is clear.")
            return None
        self.progress.max = len(self.sets)
        self._thread = threading.Thread(target=self._stream, daemon=True)
        self._thread.start()
        if wait:
            self._thread.join()
            return self.run
        return None

    def _stream(self) -> None:
        try:
            if self.link.estopped_on_device():
                self.link.clear_estop()
            self.link.approach(self.sets[0], rate_hz=self.rate_hz, progress=False)
            self.run = self.link.stream(self.sets, rate_hz=self.rate_hz,
                                        progress=lambda done: done is not None and setattr(self.progress, "value", done))
            self.readout.value = (f"<b>{self.run.status}</b>: {self.run.acknowledged} of {len(self.sets)} sets "
                                  f"acknowledged, {self.run.retries} resent")
        except CylplanError as error:
            self.error = error
            self.readout.value = f"<b>stopped:</b> {html.escape(str(error))}"

    def estop(self) -> None:
        if self.link is not None:
            self.link.estop()
            self.readout.value = "<b>E-STOP</b> sent: the controller refuses every set until resumed."

    def figure(self):
        """Commanded against measured joints, per set."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=(10, 6))
        axes = fig.subplots(2, 2, sharex=True)
        if self.run is None or not self.run.log:
            return fig
        names = ("q1 (deg)", "q2 (mm)", "q3 (mm)", "q4 (deg)")
        for j, (ax, name) in enumerate(zip(axes.flat, names)):
            scale = (lambda v: to_degrees(v)) if j in (0, 3) else (lambda v: v)
            ax.plot(self.run.times, scale(self.run.commanded[:, j]), label="commanded")
            ax.plot(self.run.times, scale(self.run.measured[:, j]), label="measured (encoders)")
            ax.set_ylabel(name)
        axes[0, 0].legend(fontsize=8)
        for ax in axes[1]:
            ax.set_xlabel("time (s)")
        fig.suptitle("real mode: commanded against measured joints")
        return fig

    def close(self) -> None:
        if self._thread is not None:
            self._thread.join(timeout=10)
        if self.link is not None:
            self.link.close()
            self.link = None
