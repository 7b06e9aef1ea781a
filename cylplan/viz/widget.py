"""The notebook viewer: an anywidget that runs meshcat's viewer bundle in the output cell.

Commands travel over the widget's comm as binary buffers, so it needs no port,
no zmq server and no proxy: it works on JupyterHub, Binder and any remote
kernel. The viewer keeps the compacted scene (``SceneState``) and replays it
to every view that announces itself, so a reloaded page or a cell shown twice
shows the same scene. The viewer bundle is sent once per page on request and
never lands in the saved notebook.
"""

from __future__ import annotations

import pathlib

import anywidget
import numpy as np
import traitlets

from . import camera
from . import meshcat_scene as ms
from . import words
from .html import BUNDLE
from .state import SceneState


class Viewer(anywidget.AnyWidget):
    """A meshcat 3-D view in the notebook. ``show_scene``, ``pose``, ``move_obstacle``, ``draw_path``, ``play``."""

    _esm = (pathlib.Path(__file__).with_name("keys.js").read_text(encoding="utf-8")
            + pathlib.Path(__file__).with_name("viewer.js").read_text(encoding="utf-8"))
    height = traitlets.Int(460).tag(sync=True)
    camera_target = traitlets.List([0.0, 0.3, 0.0]).tag(sync=True)  # orbit centre, camera frame (y up)
    #: Text drawn over the 3-D view at world points (meshcat has no text geometry): [{text, position (m), colour}].
    labels = traitlets.List([]).tag(sync=True)
    #: The colour key shown in the view's corner: [[label, CSS colour], ...].
    legend = traitlets.List([]).tag(sync=True)
    #: The view's accessible name, and what it shows in words (``words``), following the scene.
    title = traitlets.Unicode("3-D view of the arm and its scene").tag(sync=True)
    description = traitlets.Unicode("Nothing is drawn yet.").tag(sync=True)

    def __init__(self, scene=None, plan=None, q=None, **kwargs):
        super().__init__(**kwargs)
        self.state = SceneState()
        self.scene = None
        self._legend_scene: list = []
        self._legend_vectors: list = []
        self._virtual_goals_drawn = 0
        self._arrows: dict = {}  #: name -> (colour, radius, on_top) of each arrow drawn
        self._said: dict = {}  #: the parts of ``description``: scene, pose, paths, step
        self._step_words = ""
        self.camera_position: list | None = None  #: world metres of the camera this view last placed, if any
        self.sent_commands = 0
        self.on_msg(self._on_message)
        if scene is not None:
            self.show_scene(scene, plan, q)

    # ------------------------------------------------------------ the comm
    def _on_message(self, _widget, content, _buffers) -> None:
        kind = content.get("type") if isinstance(content, dict) else None
        if kind == "need-bundle":
            self.send({"type": "bundle"}, buffers=[BUNDLE.read_bytes()])
        elif kind == "ready":
            self._send_packed(self.state.replay())

    def _send_packed(self, packed: list[bytes]) -> None:
        if packed:
            self.send({"type": "commands"}, buffers=packed)
            self.sent_commands += len(packed)

    def apply(self, commands) -> None:
        """Record meshcat command objects in the scene and send them to every open view."""
        self._send_packed(self.state.apply_all(commands))

    # ------------------------------------------------------------- the API
    def show_scene(self, scene, plan=None, q=None, workspace: bool = True, reframe: bool | None = None,
                   elevation_deg: float = camera.ELEVATION_DEG, focus=None) -> None:
        """Draw a scene (and a plan's path and markers) from nothing.

        The camera is framed on the scene (or on the ``focus`` points, mm) the
        first time, or when ``reframe``; a redraw of the same viewer keeps the
        view the user has turned to.
        """
        reframe = self.scene is None if reframe is None else reframe
        self.scene = scene
        if reframe:
            if q is None:
                q = plan.joints[0] if plan is not None and len(plan.joints) else np.append(scene.arm.ik(scene.start), 0.0)
            position, target = camera.camera_for(scene, q, elevation_deg=elevation_deg, points=focus)
            self.camera_target = camera.camera_target_local(target)
            self.camera_position = [float(v) for v in position]
        self._arrows = {}
        commands = [ms.clear_command()] + ms.scene_commands(scene, plan, q, workspace, camera=False)
        self.apply(commands + (camera.camera_commands(position) if reframe else []))
        self.labels = ms.obstacle_labels(scene)
        self._virtual_goals_drawn = len(plan.virtual_goals) if plan is not None else 0
        keys = ["obstacle", "start", "goal"] + (["path"] if plan is not None and len(plan.points) > 1 else [])
        keys += ["virtual_goal"] if plan is not None and len(plan.virtual_goals) else []
        self._legend_scene = ms.legend(*keys)
        self.legend = self._legend_scene + self._legend_vectors
        self._said = {"scene": words.scene_words(scene)}
        if q is not None:
            self._said["pose"] = words.pose_words(scene.arm, q)
        if plan is not None:
            self._said["path"] = words.path_words(plan.points, f"The planned path ({plan.status.value})")
        self.say()

    def say(self, **parts) -> None:
        """Update the parts of the description given (a part set to "" is dropped) and send it."""
        self._said.update(parts)
        self.description = " ".join(text for text in self._said.values() if text)

    def update_scene(self, scene, q=None) -> bool:
        """Redraw only what changed since the last scene: obstacles moved or resized, markers, the arm.

        Returns False (and draws nothing) when the scenes differ in their arm or
        number of obstacles: then call ``show_scene``.
        """
        commands = self._scene_changes(scene, q)
        if commands is None:
            return False
        self.apply(commands)
        self.say()
        return True

    def _scene_changes(self, scene, q) -> list | None:
        """The commands that turn the last scene into ``scene`` (None if it must be drawn anew); the labels and
        the words follow, the words to be sent by the caller's ``say``."""
        old = self.scene
        if old is None or len(old.obstacles) != len(scene.obstacles) or old.arm != scene.arm:
            return None
        commands = []
        for i, (a, b) in enumerate(zip(old.obstacles, scene.obstacles)):
            if (a.radius, a.height) != (b.radius, b.height):
                commands += ms.resize_obstacle_commands(i, b)
            elif (a.x, a.y) != (b.x, b.y):
                commands += ms.move_obstacle_commands(i, b.x, b.y, b.height)
        if q is None:
            q = np.append(scene.arm.ik(scene.start), 0.0)
        commands += ms.arm_pose_commands(scene.arm, q)
        self.scene = scene
        self.labels = ms.obstacle_labels(scene)
        self._said.update(scene=words.scene_words(scene), pose=words.pose_words(scene.arm, q))
        return commands

    def update_plan(self, scene, plan) -> None:
        """Redraw only what a replan changes: moved obstacles, the markers and the path (the scene editor's drag).

        Everything else (floor, workspace, arm, camera) stays as drawn, so a
        drag sends a few kilobytes per move instead of the whole scene, in one
        message and one change of the words: in a browser without a GPU every
        message and every change costs the page a frame, and a drag is many moves.
        """
        q = plan.joints[0] if len(plan.joints) else None
        commands = self._scene_changes(scene, q)
        if commands is None:
            self.show_scene(scene, plan)
            return
        if len(plan.virtual_goals) == self._virtual_goals_drawn:
            commands += ms.marker_move_commands(scene, plan.virtual_goals)
        else:
            commands += ms.marker_commands(scene, plan.virtual_goals)
        self._virtual_goals_drawn = len(plan.virtual_goals)
        self.apply(commands + ms.path_commands(plan.points))
        self.say(path=words.path_words(plan.points, f"The planned path ({plan.status.value})"))

    def add_path(self, points, key: str) -> None:
        """Draw another path beside the plan's, in colour ``key`` of ``meshcat_scene.COLOURS``, with its legend row."""
        self.apply(ms.path_commands(points, name=key, colour=ms.COLOURS[key]))
        self._legend_scene = self._legend_scene + ms.legend(key)
        self.say(**{key: words.path_words(points, ms.LEGEND.get(key, key).capitalize())})
        self.legend = self._legend_scene + self._legend_vectors

    def show_pipelines(self, scene, corrected, paper, first_collision: int | None) -> None:
        """The corrected path (black) and the paper pipeline's path (the printed colour) in one view.

        The arm stands at the paper path's first colliding joint set, which a
        sphere and a label mark, so the collision is seen, not only read.
        """
        q = paper.joints[first_collision] if first_collision is not None else None
        self.show_scene(scene, corrected, q=q, reframe=True, elevation_deg=50.0)  # paths read best from above
        commands = ms.path_commands(paper.points, name="paper_path", colour=ms.COLOURS["printed"])
        labels = ms.obstacle_labels(scene)
        if first_collision is not None:
            p = paper.points[first_collision]
            commands += ms.point_marker_commands("first_collision", p, ms.COLOURS["printed"], 26.0)
            # above the arm standing there (its horizontal arm runs a3 over the point), not on it
            above = np.asarray(p) + [0.0, 0.0, scene.arm.a3 + 110.0]
            labels.append(ms.label(f"paper: first collision, set {first_collision}", above,
                                   ms.css(ms.COLOURS["printed"])))
        self.apply(commands)
        self.labels = labels
        self.say(path=words.path_words(corrected.points, "The corrected path (reached, verified clean)"),
                  paper=words.path_words(paper.points, "The paper's path")
                  + (f" Its first collision is at set {first_collision}, {words.point(paper.points[first_collision])}."
                     if first_collision is not None else ""))
        self._legend_scene = ms.legend("obstacle", "start", "goal") + [
            ["corrected path (reached, verified clean)", ms.css(ms.COLOURS["path"])],
            ["paper's path; its first collision", ms.css(ms.COLOURS["printed"])]]
        self.legend = self._legend_scene

    def face_arm(self, q, points=None) -> None:
        """Move the camera round to look across the arm's plane at q, with ``points`` (mm; default the whole
        scene) in view (``camera_for``)."""
        position, target = camera.camera_for(self._scene(), q, points=points)
        self.camera_target = camera.camera_target_local(target)
        self.camera_position = [float(v) for v in position]
        self.apply(camera.camera_commands(position))

    def pose(self, q) -> None:
        """Move the arm to joints q = [q1 rad, q2 mm, q3 mm(, q4 rad)]."""
        self.apply(ms.arm_pose_commands(self._scene().arm, q))
        self.say(pose=words.pose_words(self._scene().arm, q))

    def move_obstacle(self, index: int, x: float, y: float) -> None:
        c = self._scene().obstacles[index]
        self.apply(ms.move_obstacle_commands(index, x, y, c.height))
        self.say(**{f"moved_{index}": f"Obstacle {index} is now at ({x:.0f}, {y:.0f}) mm."})

    def draw_path(self, points, name: str = "path") -> None:
        self.apply(ms.path_commands(points, name=name))
        self.say(**{name: words.path_words(points, "The path" if name == "path" else f"The path {name}")})

    def draw_markers(self, scene, virtual_goals=()) -> None:
        self.apply(ms.marker_commands(scene, virtual_goals))

    def show_step(self, record, arm_joints=None, unit_mm: float = ms.UNIT_MM, visible: bool = True) -> None:
        """The vectors of one planner step, ``unit_mm`` per unit (and, if given, the arm at that step).

        Arrows drawn before are moved and scaled, not replaced; only arrows
        that appear or go are created or deleted.
        """
        arrows = ms.step_arrows(record, unit_mm=unit_mm)
        wanted = {a.name for a in arrows}
        commands = []
        for name in [n for n in self._arrows if n not in wanted]:
            commands.append(ms.delete_vector_command(name))
            del self._arrows[name]
        for arrow in arrows:
            key = (arrow.colour, arrow.radius, arrow.on_top)
            if self._arrows.get(arrow.name) != key:
                commands += ms.arrow_object_commands(arrow)
                self._arrows[arrow.name] = key
            commands += ms.arrow_move_commands(arrow)
        commands.append(ms.vectors_visible_command(visible))
        if arm_joints is not None:
            commands += ms.arm_pose_commands(self._scene().arm, arm_joints)
        self.apply(commands)
        self._step_words = words.step_words(record)
        self.say(step=self._step_words if visible else "",
                  **({"pose": words.pose_words(self._scene().arm, arm_joints)} if arm_joints is not None else {}))
        self._legend_vectors = ms.legend("attract", "repel", "resultant", "step") if visible else []
        self.legend = self._legend_scene + self._legend_vectors

    def show_vectors(self, visible: bool) -> None:
        """Show or hide the vectors drawn by ``show_step``."""
        self.apply([ms.vectors_visible_command(visible)])
        self.say(step=self._step_words if visible else "")
        self._legend_vectors = ms.legend("attract", "repel", "resultant", "step") if visible else []
        self.legend = self._legend_scene + self._legend_vectors

    def play(self, plan, fps: int = 30, repetitions: int = 1) -> None:
        """Animate the arm along a plan's joint sets."""
        self.apply([ms.animation_command(self._scene().arm, plan.joints, fps=fps, repetitions=repetitions)])

    def scrub(self, plan, index: int) -> None:
        """Show the arm at joint set ``index`` of a plan."""
        self.pose(plan.joints[int(np.clip(index, 0, len(plan.joints) - 1))])

    def _scene(self):
        if self.scene is None:
            raise RuntimeError("call show_scene(scene) first: the viewer needs a scene to pose its arm in")
        return self.scene
