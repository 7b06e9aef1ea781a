"""The explorers of notebooks 01, 02, 03 and 07: pose the arm, probe W, see the vectors, scrub a plan, edit a scene."""

from __future__ import annotations

import html
import threading
import time

import ipywidgets as widgets
import numpy as np

from ..errors import CylplanError
from ..obstacles import Cylinder
from ..planner import PlannerParams, Status, field_at, plan
from ..units import to_degrees, to_radians
from ..viz import meshcat_scene as ms
from ..viz.widget import Viewer
from .common import describe, mm, readout, regrid, slider, table, vector_toggle


def _assemble(explorer, viewer, controls) -> None:
    """Lay out viewer, controls and readout, and redraw whenever a control moves."""
    explorer.viewer, explorer.readout = viewer, readout()
    for control in controls:
        control.observe(explorer._changed, "value")
    widgets.VBox.__init__(explorer, [viewer, *controls, explorer.readout])
    explorer._changed()


class TeachPendant(widgets.VBox):
    """Four joint sliders pose the arm in the viewer (§2-1): q1 and q4 in degrees, q2 and q3 in mm."""

    def __init__(self, scene, q=None, height: int = 460):
        self.scene = scene
        arm = scene.arm
        q = np.append(arm.ik(scene.start), 0.0) if q is None else np.asarray(q, dtype=float)
        limits = arm.limits
        self.sliders = {
            "q1": slider("q1 (deg)", to_degrees(q[0]), *to_degrees(limits[0]), 0.5),
            "q2": slider("q2 (mm)", q[1], *limits[1], 1.0),
            "q3": slider("q3 (mm)", q[2], *limits[2], 1.0),
            "q4": slider("q4 (deg)", to_degrees(q[3]), *to_degrees(limits[3]), 1.0),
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
        self.readout.value = table([
            ("P_h, end effector (eq. 5)", mm(p_h)),
            ("P_o2, frame 2 origin (eq. 2)", mm(p_o2)),
            ("P_rh, arm end", mm(p_rh)),
        ])


class WorkspaceProbe(widgets.VBox):
    """Slide a point and see whether the arm reaches it, and which bound stops it if not (§2-2)."""

    def __init__(self, scene, point=None, height: int = 460):
        self.scene = scene
        b = scene.arm.workspace_bounds()
        point = scene.start if point is None else np.asarray(point, dtype=float)
        self.sliders = {
            "x": slider("x (mm)", point[0], -b.r_outer - 50, b.r_outer + 50, 1.0),
            "y": slider("y (mm)", point[1], -b.r_outer - 50, b.r_outer + 50, 1.0),
            "z": slider("z (mm)", point[2], b.z_min - 60, b.z_max + 60, 1.0),
        }
        _assemble(self, Viewer(scene, height=height), list(self.sliders.values()))

    @property
    def point(self) -> np.ndarray:
        return np.array([s.value for s in self.sliders.values()])

    def verdict(self) -> str:
        try:
            q = self.scene.arm.ik(self.point)
        except CylplanError as error:
            return f"unreachable: {describe(error)}"
        return f"reachable: q1 = {float(to_degrees(q[0])):.2f} deg, q2 = {q[1]:.1f} mm, q3 = {q[2]:.1f} mm"

    def _changed(self, _change=None) -> None:
        text = self.verdict()
        self.readout.value = f"<b>{html.escape(text)}</b>"
        colour = ms.COLOURS["start"] if text.startswith("reachable") else ms.COLOURS["obstacle"]
        self.viewer.apply(ms.point_marker_commands("probe", self.point, colour))
        if text.startswith("reachable"):
            self.viewer.pose(np.append(self.scene.arm.ik(self.point), 0.0))


def turn_deg(record) -> float:
    """How far the resultant turns away from the attract vector (degrees)."""
    a = record.attract / np.linalg.norm(record.attract)
    res = record.resultant / np.linalg.norm(record.resultant)
    return float(np.degrees(np.arccos(np.clip(a @ res, -1, 1))))


#: How many units of the attract vector round P_h VectorExplorer's opening view frames.
FRAME_UNITS = 1.2


class VectorExplorer(widgets.VBox):
    """Move the end effector, the goal and one obstacle; see attract, repel and resultant (eq. 6–12).

    Both fields are computed at every move; the toggle chooses which one the
    view draws. Vectors are drawn ``unit`` mm per unit of the attract vector
    (see ``meshcat_scene.step_arrows``), over everything else.
    """

    def __init__(self, p_h=(-300.0, 300.0, 380.0), goal=(-380.0, -330.0, 420.0),
                 obstacle=(-290.0, 40.0, 50.0, 500.0), rho: float = 300.0, height: int = 460):
        self.controls = {
            "x_h": slider("P_h x (mm)", p_h[0], -700, 100, 1.0), "y_h": slider("P_h y (mm)", p_h[1], -700, 700, 1.0),
            "x_g": slider("P_g x (mm)", goal[0], -700, 100, 1.0), "y_g": slider("P_g y (mm)", goal[1], -700, 700, 1.0),
            "x_o": slider("obstacle x (mm)", obstacle[0], -650, 50, 1.0),
            "y_o": slider("obstacle y (mm)", obstacle[1], -650, 650, 1.0),
            "r_o": slider("radius (mm)", obstacle[2], 10, 120, 1.0),
            "rho": slider("ρ (mm)", rho, 10, 400, 5.0),
            "unit": slider("mm per unit", 200.0, 120, 400, 10.0, fmt=".0f"),
        }
        self.z = (float(p_h[2]), float(goal[2]))
        self.obstacle_height = float(obstacle[3])
        self.mode = widgets.ToggleButtons(options=[("corrected", "corrected"), ("printed (paper)", "paper")],
                                          value="corrected", description="field")
        self.show_vectors = vector_toggle()
        self.readout = readout()
        self.viewer = Viewer(height=height)
        self.error = ""
        self.records: dict = {}
        for c in self.controls.values():
            c.observe(self._changed, "value")
        self.mode.observe(self._changed, "value")
        self.show_vectors.observe(lambda change: self.viewer.show_vectors(change["new"]), "value")
        super().__init__([self.viewer, widgets.HBox([self.mode, self.show_vectors]), *self.controls.values(),
                          self.readout])
        self._changed()

    def scene(self):
        from ..scene import Scene

        c = self.controls
        return Scene(obstacles=[Cylinder(c["x_o"].value, c["y_o"].value, c["r_o"].value, self.obstacle_height)],
                     start=(c["x_h"].value, c["y_h"].value, self.z[0]), goal=(c["x_g"].value, c["y_g"].value, self.z[1]),
                     name="vector explorer")

    def _changed(self, _change=None) -> None:
        try:
            scene = self.scene()
        except CylplanError as error:
            self.error = describe(error)
            self.readout.value = f"<b>not a valid configuration:</b> {html.escape(self.error)}"
            return
        self.error = ""
        rho = self.controls["rho"].value
        self.records = {mode: field_at(scene, scene.start, params=PlannerParams(mode=mode, rho=rho))
                        for mode in ("corrected", "paper")}
        shown = self.records[self.mode.value]
        if self.viewer.scene is None:  # the field is horizontal: frame P_h's arrows and the obstacle from high up
            c = scene.obstacles[0]
            # The arrows, not the whole scene: the unit attract vector is then over 120 px long at the opening view
            # (the goal may lie outside it; the attract arrow points at it and the readout names it).
            reach = FRAME_UNITS * self.controls["unit"].value
            focus = np.array([scene.start - reach, scene.start + reach,
                              [c.x - c.radius, c.y - c.radius, 0.0], [c.x + c.radius, c.y + c.radius, c.height]])
            self.viewer.show_scene(scene, workspace=False, reframe=True, elevation_deg=60.0, focus=focus)
        elif not self.viewer.update_scene(scene):
            self.viewer.show_scene(scene, workspace=False, reframe=False)
        else:
            self.viewer.apply(ms.marker_move_commands(scene))
        self.viewer.show_step(shown, unit_mm=self.controls["unit"].value, visible=self.show_vectors.value)
        rows = []
        for mode, r in self.records.items():
            name = "printed" if mode == "paper" else mode
            unit = float(np.linalg.norm(r.attract))
            repels = ", ".join(f"{np.linalg.norm(v) / unit:.2f}" for _, v in r.repels) or "none (D_a > ρ)"
            rows.append((f"{name}: repel vectors, in units of the attract vector", repels))
            rows.append((f"{name}: resultant turns away from P_h→P_g by", f"{turn_deg(r):.2f} deg"))
            rows.append((f"{name}: step α (eq. 12)", f"{r.alpha:g} mm"))
        self.readout.value = table(rows)

    def turn_deg(self, mode: str) -> float:
        return turn_deg(self.records[mode])


def _path_is_not_the_fields(result) -> bool:
    """Did the shortcut pass, its smoothing or the bridge change the path after the field's steps?"""
    return len(result.trace) > 0 and (result.bridge_poses > 0 or any(e.startswith(("shortcut pass", "smoothing"))
                                                                      for _, e in result.events))


class StepExplorer(widgets.VBox):
    """Scrub through a plan's trace: the arm, the vectors and the events of each step (§6).

    The slider counts steps as the planner does, from 1: slider k shows step k.
    With "camera follows the step" on (the default) the camera frames the
    step's arrows (``FRAME_UNITS`` units of the attract vector round P_h, so
    the unit attract vector is over 120 px long at the opening view) and
    looks across the arm's plane; it frames again whenever q1 has turned more
    than ``FOLLOW_AFTER_DEG`` or P_h has moved more than ``FOLLOW_AFTER_UNITS``
    units since it last did, so the arm is never seen end-on and the step
    never leaves the view. Off, the view shows the whole scene and stays put.
    """

    def __init__(self, scene, result, height: int = 460):
        self.scene, self.plan = scene, result
        first = result.trace[0].index if len(result.trace) else 0
        last = result.trace[-1].index if len(result.trace) else 0
        self.step = widgets.IntSlider(value=first, min=first, max=last, description="step",
                                      layout=widgets.Layout(width="95%"))
        self.play = widgets.Play(value=first, min=first, max=last, interval=60, description="play")
        widgets.jslink((self.play, "value"), (self.step, "value"))
        self.show_vectors = vector_toggle()
        self.follow = widgets.Checkbox(value=True, description="camera follows the step", indent=False)
        self.unit = slider("mm per unit", 150.0, 120, 400, 10.0, fmt=".0f")
        self.viewer = Viewer(scene, result, height=height)
        self._framed: tuple | None = None  # (q1, P_h) where the camera last framed the step
        if _path_is_not_the_fields(result):  # the arm scrubs the field's steps: draw them too
            self.viewer.add_path([r.point for r in result.trace] + [result.points[-1]], "field_path")
        self.readout = readout()
        self._rows = {r.index: k for k, r in enumerate(result.trace)} if len(result.trace) else {}
        self.step.observe(self._changed, "value")
        self.unit.observe(self._unit_changed, "value")
        self.show_vectors.observe(lambda change: self.viewer.show_vectors(change["new"]), "value")
        self.follow.observe(self._changed, "value")
        super().__init__([self.viewer, widgets.HBox([self.play, self.step]),
                          widgets.HBox([self.show_vectors, self.follow, self.unit]), self.readout])
        self._changed()

    def _unit_changed(self, _change=None) -> None:
        if self._framed is not None:
            self._framed = None  # the frame is so many units round P_h: frame the step again
        self._changed()

    def _follow(self, q, p_h) -> None:
        unit = self.unit.value
        if self._framed is not None:
            q1, at = self._framed
            turned = abs(float(q[0]) - q1) > np.radians(FOLLOW_AFTER_DEG)
            if not turned and np.linalg.norm(p_h - at) <= FOLLOW_AFTER_UNITS * unit:
                return
        reach = FRAME_UNITS * unit
        self.viewer.face_arm(q, points=np.array([p_h - reach, p_h + reach]))
        self._framed = (float(q[0]), p_h)

    def record(self):
        k = self._rows.get(self.step.value)
        return None if k is None else self.plan.trace[k]

    def _changed(self, _change=None) -> None:
        r = self.record()
        if r is None:
            self.readout.value = "this plan has no steps"
            return
        q = np.append(self.scene.arm.ik(r.point), 0.0)
        if self.follow.value:
            self._follow(q, np.asarray(r.point, dtype=float))
        elif self._framed is not None:  # following turned off: the whole scene again
            self.viewer.face_arm(q)
            self._framed = None
        self.viewer.show_step(r, arm_joints=q, unit_mm=self.unit.value, visible=self.show_vectors.value)
        self.readout.value = table([
            ("step", f"{r.index} of {self.step.max}"), ("P_h", mm(r.point)), ("target", mm(r.target)),
            ("obstacles in the cone (eq. 22)", ", ".join(map(str, r.selected)) or "none"),
            ("repel vectors (obstacle: vector)", "; ".join(f"{i}: {np.round(v, 2).tolist()}" for i, v in r.repels)
             or "none"),
            ("α (eq. 12)", f"{r.alpha:g} mm"), ("events", "; ".join(r.events) or "-"),
        ])


#: degrees q1 may turn, and units of the attract vector P_h may move, before StepExplorer frames the step again.
FOLLOW_AFTER_DEG = 25.0
FOLLOW_AFTER_UNITS = 0.8
#: s of CPU time a replan of ``SceneEditor`` may take before it answers "no path within" it.
EDITOR_TIME_BUDGET = 0.2
#: s a replan runs before the readout says "searching…".
SEARCHING_AFTER = 0.05
#: s a SceneEditor's worker thread waits for the next replan before it ends (the next request starts another):
#: a drag's replans share one thread, and an editor left alone holds none.
WORKER_LINGERS = 10.0


class _Replanning:
    """The ``cancel`` a replan gives the planner, which asks it often (``is_set``) while it searches.

    Once the replan has run ``SEARCHING_AFTER`` it also says "searching…",
    once. Said from the replan's own thread, that message needs no timer
    thread of its own (starting one for each replan of a drag cost the kernel
    more than some plans), and it is always written before the result.
    """

    def __init__(self, cancel: threading.Event, say_searching):
        self.cancel = cancel
        self.say_searching = say_searching
        self.say_at = time.monotonic() + SEARCHING_AFTER

    def is_set(self) -> bool:
        if self.say_searching is not None and time.monotonic() >= self.say_at:
            say, self.say_searching = self.say_searching, None
            say()
        return self.cancel.is_set()


class SceneEditor(widgets.VBox):
    """Move an obstacle or the goal and the path is replanned and redrawn at once (§6).

    The sliders open on the scene's exact values and move them only when the
    user does. While a replan runs, further slider moves only record the
    latest scene; the worker plans that one next, so a fast drag never queues
    stale plans and the last position always wins. In a kernel the replans run
    on a worker thread (``background=True``), one for a whole drag, which ends
    once no replan has come for ``WORKER_LINGERS``; ``settle()`` waits for them.

    A newer request cancels the replan running (``plan``'s ``cancel``), so
    the editor never works on a position the user has left. By default each
    replan gets ``EDITOR_TIME_BUDGET`` (0.2 s of CPU) instead of the library's
    0.5 s, so that a drag through a spot with no way in answers at once: the
    readout says "searching…" while a replan runs longer than
    ``SEARCHING_AFTER``, then the result, or "no path within 0.2 s" with the
    path found so far; where no path exists (``Status.NO_PATH``, proven without
    a search) it says so at once. ``params=PlannerParams()`` gives
    the library's budget.
    """

    def __init__(self, scene, params: PlannerParams | None = None, seed: int = 0, height: int = 460,
                 background: bool | None = None):
        self.base = scene
        self.params = params or PlannerParams(time_budget=EDITOR_TIME_BUDGET)
        self.seed = seed
        self.background = _in_kernel() if background is None else background
        self.obstacles = [Cylinder(c.x, c.y, c.radius, c.height, c.name) for c in scene.obstacles]
        self.bounds = b = scene.arm.workspace_bounds()
        self.which = widgets.Dropdown(options=list(range(len(self.obstacles))), value=0, description="obstacle")
        first = self.obstacles[0]
        self.x = slider("obstacle x (mm)", first.x, -b.r_outer, b.r_outer, 5.0)
        self.y = slider("obstacle y (mm)", first.y, -b.r_outer, b.r_outer, 5.0)
        self.goal = {k: slider(f"goal {k} (mm)", v, lo, hi, 5.0) for k, v, lo, hi in
                     (("x", scene.goal[0], -b.r_outer, b.r_outer), ("y", scene.goal[1], -b.r_outer, b.r_outer),
                      ("z", scene.goal[2], b.z_min, b.z_max))}
        self.viewer = Viewer(height=height)
        self.readout = readout()
        self.result = None
        self.scene = scene
        self.replans = 0
        self._syncing = False
        self._pending = None
        self._busy = False
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)  # a request for the worker waiting
        self._worker: threading.Thread | None = None
        self._cancel = threading.Event()  # set by a newer request: the replan running is stale
        self.cancelled = 0
        self._idle = threading.Event()
        self._idle.set()
        self.which.observe(self._pick, "value")
        for s in (self.x, self.y, *self.goal.values()):
            s.observe(self._changed, "value")
        super().__init__([self.viewer, self.which, self.x, self.y, *self.goal.values(), self.readout])
        self._replan(self._inputs())

    def _pick(self, _change=None) -> None:
        c = self.obstacles[self.which.value]
        self._syncing = True
        try:
            regrid(self.x, c.x, -self.bounds.r_outer, self.bounds.r_outer)
            regrid(self.y, c.y, -self.bounds.r_outer, self.bounds.r_outer)
        finally:
            self._syncing = False

    def _changed(self, _change=None) -> None:
        if self._syncing:
            return
        i = self.which.value
        c = self.obstacles[i]
        if (self.x.value, self.y.value) != (c.x, c.y):
            self.obstacles[i] = Cylinder(self.x.value, self.y.value, c.radius, c.height, c.name)
        self.request()

    def _inputs(self):
        return tuple(self.obstacles), tuple(s.value for s in self.goal.values())

    def request(self) -> None:
        """Ask for a replan of the current sliders; only the latest request waiting is kept."""
        with self._lock:
            self._pending = self._inputs()
            if self._busy:
                self._cancel.set()  # the replan running, if any, is stale; the worker plans _pending next
                return
            self._busy = True
            self._idle.clear()
            if self.background:
                if self._worker is None:
                    self._worker = threading.Thread(target=self._work, daemon=True, name="SceneEditor replans")
                    self._worker.start()
                self._wake.notify()
                return
        while self._next_job(wait=False):
            pass

    def _work(self) -> None:
        """The worker thread: replans as requests come, and ends after ``WORKER_LINGERS`` without one."""
        while self._next_job(wait=True):
            pass

    def _next_job(self, wait: bool) -> bool:
        """Plan the latest request waiting, if any; False once there is none (and the worker, if waiting, ends)."""
        with self._lock:
            if wait and self._pending is None:
                self._wake.wait(WORKER_LINGERS)
            job, self._pending = self._pending, None
            self._cancel.clear()
            if job is None:
                if wait:
                    self._worker = None
                return False
        try:
            self._replan(job)
        except Exception as error:  # noqa: BLE001 — the worker must never die and leave the editor busy
            self.readout.value = f"<b>replan failed:</b> {html.escape(f'{type(error).__name__}: {error}')}"
        with self._lock:
            if self._pending is None:
                self._busy = False
                self._idle.set()
        return True

    def settle(self, timeout: float = 30.0) -> bool:
        """Wait until no replan is running or waiting; True if so."""
        return self._idle.wait(timeout)

    def _plan(self, scene):
        return plan(scene, params=self.params, seed=self.seed, cancel=_Replanning(self._cancel, self._say_searching))

    def _say_searching(self) -> None:
        shown = self.readout.value
        self.readout.value = "<b>searching…</b>" + (shown[shown.index("<table"):] if "<table" in shown else "")

    def _replan(self, job) -> None:
        obstacles, goal = job
        try:
            scene = self.base.replace(obstacles=obstacles, goal=goal)
        except CylplanError as error:
            self.readout.value = f"<b>not a valid scene:</b> {html.escape(describe(error))}"
            return
        # "searching…" only for a replan that takes a while (_Replanning): a quick one would just flicker.
        result = self._plan(scene)
        if result.status is Status.CANCELLED:  # a newer position is waiting: it is planned next
            self.cancelled += 1
            return
        self.replans += 1
        self.scene, self.result = scene, result
        self.viewer.update_plan(scene, result)
        r = result
        if r.status is Status.TIME_LIMIT:
            headline = (f"<b>no path within {self.params.time_budget:g} s</b> (of CPU): the path found so far is "
                        f"shown; move on, or plan this scene with a larger <code>time_budget</code>")
        elif r.status is Status.NO_PATH:
            headline = ("<b>no path exists</b> here: no motion from the start to the goal keeps the margins (the "
                        "message says which obstacles wall the start in); the field's path is shown")
        else:
            headline = f"<b>{html.escape(r.status.value.replace('_', ' '))}</b>"
        self.readout.value = headline + table([("status", r.status.value), ("steps", r.steps),
                                               ("points", len(r.points)), ("virtual goals", len(r.virtual_goals)),
                                               ("escapes", r.escapes), ("path length", f"{r.length:.1f} mm"),
                                               ("message", r.message)])


def _in_kernel() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")
