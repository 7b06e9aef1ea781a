"""The one scene-building layer: arms, obstacles, paths and vectors as meshcat commands.

Every outlet (the notebook widget, standalone HTML, the classic meshcat
Visualizer) draws from the command objects built here with meshcat-python's
own geometry and command classes. cylplan works in millimetres; meshcat in
metres: ``_m`` below is the one place where lengths are converted.

meshcat (three.js) cylinders lie along +y; obstacles and the column are
rotated to stand on z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from meshcat import geometry as g
from meshcat.animation import Animation
from meshcat.commands import Delete, SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path

from ..units import mm_to_m
from . import palette
from .camera import camera_commands, camera_for, scene_box

ROOT = "/cylplan"
#: The palette (``palette.COLOURS``): the same colour for the same thing in every view.
COLOURS = palette.COLOURS
#: What each colour means, for the legends (CSS colours).
LEGEND = {
    "obstacle": "obstacle", "start": "start", "goal": "goal", "virtual_goal": "virtual goal V_g",
    "path": "path", "attract": "attract P_h→P_g", "repel": "repel", "resultant": "resultant R",
    "step": "step direction", "workspace": "workspace W",
    "field_path": "the field's own steps",
}
MARKER_RADIUS = 18.0   # mm: start, goal and virtual goal spheres
PATH_RADIUS = 8.0      # mm: the path is a tube (WebGL lines are one pixel wide); 16 mm: at least 4 px at the opening views
ARM_LINKS = ("carriage", "arm", "drop", "gripper")
LINK_WIDTH = 30.0   # mm, drawn size of the horizontal arm's square section
STAND_ON_Z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)  # +y -> +z


def _m(value):
    """Millimetres -> metres (the only conversion into meshcat's units)."""
    return mm_to_m(value)


def _path(*parts) -> Path:
    return Path(tuple(p for part in parts for p in str(part).strip("/").split("/") if p))


def _translation(p_mm) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = _m(p_mm)
    return t


def _to_metres(transform_mm) -> np.ndarray:
    t = np.array(transform_mm, dtype=float)
    t[:3, 3] = _m(t[:3, 3])
    return t


def _material(colour: int, opacity: float = 1.0):
    return g.MeshLambertMaterial(color=colour, opacity=opacity)


# ------------------------------------------------------------------ obstacles
def obstacle_commands(scene) -> list:
    """Each cylinder of the scene, upright on the floor."""
    commands = [Delete(_path(ROOT, "obstacles"))]
    for i, c in enumerate(scene.obstacles):
        path = _path(ROOT, "obstacles", i)
        commands.append(SetObject(g.Cylinder(float(_m(c.height)), float(_m(c.radius))), _material(COLOURS["obstacle"]), path))
        commands.append(SetTransform(obstacle_transform(c.x, c.y, c.height), path))
    return commands


def obstacle_transform(x: float, y: float, height: float) -> np.ndarray:
    """Stand a meshcat cylinder (along +y, centred) on the floor at (x, y)."""
    return _translation([x, y, height / 2.0]) @ STAND_ON_Z


def resize_obstacle_commands(index: int, c) -> list:
    """Redraw obstacle ``index`` as the cylinder ``c`` (a new radius or height)."""
    path = _path(ROOT, "obstacles", index)
    return [SetObject(g.Cylinder(float(_m(c.height)), float(_m(c.radius))), _material(COLOURS["obstacle"]), path),
            SetTransform(obstacle_transform(c.x, c.y, c.height), path)]


def delete_vector_command(name: str = "") -> Delete:
    """Delete one arrow, or (no name) every vector."""
    return Delete(_path(ROOT, "vectors", name))


def delete_marker_command(name: str) -> Delete:
    return Delete(_path(ROOT, "markers", name))


def translucent_cylinder_commands(name: str, x: float, y: float, z_bottom: float, radius: float, height: float,
                                  colour: int, opacity: float) -> list:
    """An upright see-through cylinder (mm): a grown obstacle, the unreachable core."""
    path = _path(ROOT, name)
    return [SetObject(g.Cylinder(float(_m(height)), float(_m(radius))), _material(colour, opacity), path),
            SetTransform(_translation([x, y, z_bottom + height / 2.0]) @ STAND_ON_Z, path)]


def move_obstacle_commands(index: int, x: float, y: float, height: float) -> list:
    return [SetTransform(obstacle_transform(x, y, height), _path(ROOT, "obstacles", index))]


# ------------------------------------------------------------------------ arm
def arm_commands(arm) -> list:
    """The arm's links as geometry in their own frames; ``arm_pose_commands`` places them."""
    column_height = arm.d1 + arm.q2_limits[1] + 40.0
    commands = [
        SetObject(g.Cylinder(float(_m(column_height)), float(_m(20.0))), _material(COLOURS["column"]),
                  _path(ROOT, "arm", "column")),
        SetTransform(_translation([0, 0, column_height / 2]) @ STAND_ON_Z, _path(ROOT, "arm", "column")),
        SetObject(g.Box(_m([70.0, 70.0, 70.0]).tolist()), _material(COLOURS["carriage"]), _path(ROOT, "arm", "carriage")),
        # A unit-length bar along its local z: its transform scales it to the reach L = d4 + q3.
        SetObject(g.Box([float(_m(LINK_WIDTH)), float(_m(LINK_WIDTH)), 1.0]), _material(COLOURS["arm"]), _path(ROOT, "arm", "arm")),
        SetObject(g.Box(_m([20.0, 20.0, max(arm.a3, 1.0)]).tolist()), _material(COLOURS["drop"]), _path(ROOT, "arm", "drop")),
        SetObject(g.Box(_m([30.0, 60.0, 12.0]).tolist()), _material(COLOURS["gripper"]), _path(ROOT, "arm", "gripper")),
        _edges_command("arm_edges", [float(_m(LINK_WIDTH)), float(_m(LINK_WIDTH)), 1.0]),
        _edges_command("drop_edges", _m([20.0, 20.0, max(arm.a3, 1.0)]).tolist()),
    ]
    return commands


def _edges_command(name: str, size) -> SetObject:
    """The 12 edges of a centred box ``size`` (metres) in dark sand: the light arm's outline, 3:1 on any ground."""
    half = np.asarray(size, dtype=float) / 2
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * half
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]  # differ in one axis
    vertices = corners[np.array(pairs).ravel()].T.astype(np.float32)
    return SetObject(g.LineSegments(g.PointsGeometry(vertices), g.LineBasicMaterial(color=COLOURS["arm_edges"])),
                     path=_path(ROOT, "arm", name))


def link_transforms(arm, q) -> dict[str, np.ndarray]:
    """World transforms (metres) of the moving links at joints q (4,)."""
    q = np.asarray(q, dtype=float)
    q = np.append(q, 0.0) if q.shape == (3,) else q
    t2 = _to_metres(arm.frame2(q))
    reach = arm.d4 + q[2]
    bar = np.eye(4)
    bar[2, 3] = float(_m(reach)) / 2.0
    bar[2, 2] = float(_m(reach))  # scale the unit bar to the reach
    p_h = arm.fk(q)
    drop = _translation(p_h + [0, 0, arm.a3 / 2.0])
    drop[:3, :3] = t2[:3, :3] @ np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])  # turn with q1, stay vertical
    gripper = _to_metres(arm.transform(q))
    gripper = gripper @ _translation([6.0, 0.0, 0.0])  # hang just below P_h (frame 4's x points down at q4 = 0)
    return {"carriage": t2, "arm": t2 @ bar, "drop": drop, "gripper": gripper, "arm_edges": t2 @ bar, "drop_edges": drop}


def arm_pose_commands(arm, q) -> list:
    """Place the arm's links for joints q: one SetTransform per moving link."""
    return [SetTransform(t, _path(ROOT, "arm", name)) for name, t in link_transforms(arm, q).items()]


# -------------------------------------------------------------- markers, path
def _unlit(colour: int, **properties):
    """A flat colour, unaffected by the lights: markers and paths read the same from every side."""
    return g.MeshBasicMaterial(color=colour, **properties)


def _stem_transform(point) -> np.ndarray:
    """A unit-height post (1 m along meshcat's y) scaled to stand from the floor up to ``point``."""
    height = max(float(point[2]), 1.0)
    scale = np.diag([1.0, float(_m(height)), 1.0, 1.0])
    return _translation([point[0], point[1], height / 2.0]) @ STAND_ON_Z @ scale


def _stem(name: str, point, colour: int) -> list:
    """A thin post from the floor to a marker: where a point floats is hard to judge in 3-D without it."""
    path = _path(ROOT, "markers", f"{name}_stem")
    return [SetObject(g.Cylinder(1.0, float(_m(2.0))), _unlit(colour, opacity=0.6), path),
            SetTransform(_stem_transform(point), path)]


def _marker_points(scene, virtual_goals) -> list[tuple[str, np.ndarray, str]]:
    named = [("start", scene.start, "start"), ("goal", scene.goal, "goal")]
    return named + [(f"virtual_goal_{i}", np.asarray(v), "virtual_goal") for i, v in enumerate(virtual_goals)]


def marker_commands(scene, virtual_goals=()) -> list:
    """Spheres on posts at the start (green), the goal (blue) and each virtual goal (purple): ``palette``."""
    commands = [Delete(_path(ROOT, "markers"))]
    for name, point, colour in _marker_points(scene, virtual_goals):
        commands += point_marker_commands(name, point, COLOURS[colour], MARKER_RADIUS)
        commands += _stem(name, point, COLOURS[colour])
    return commands


def marker_move_commands(scene, virtual_goals=()) -> list:
    """Move the markers ``marker_commands`` drew (same number of virtual goals): transforms only.

    Replacing an object makes three.js drop and recompile its shader when no
    other object shares it, which costs a frame of 100 ms in software WebGL;
    moving it costs nothing.
    """
    commands = []
    for name, point, _ in _marker_points(scene, virtual_goals):
        commands.append(SetTransform(_translation(point), _path(ROOT, "markers", name)))
        commands.append(SetTransform(_stem_transform(point), _path(ROOT, "markers", f"{name}_stem")))
    return commands


def point_marker_commands(name: str, point, colour: int, radius_mm: float = MARKER_RADIUS) -> list:
    """One sphere marker at ``point`` (mm), replacing any earlier marker of that name."""
    path = _path(ROOT, "markers", name)
    return [SetObject(g.Sphere(float(_m(radius_mm))), _material(colour), path), SetTransform(_translation(point), path)]


def clear_command() -> Delete:
    """Delete everything cylplan drew (its whole subtree)."""
    return Delete(_path(ROOT))


def tube_mesh(points, radius: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N·sides, 3) and faces of a tube of ``radius`` along a polyline (mm in, mm out)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-6])
    points = points[keep]
    tangent = np.gradient(points, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    # A side vector perpendicular to the tangent: z x t, or x x t where the path runs vertically.
    reference = np.where(np.abs(tangent[:, 2:3]) > 0.9, [[1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]])
    side = np.cross(reference, tangent)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    up = np.cross(tangent, side)
    angles = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = np.cos(angles)[None, :, None] * side[:, None, :] + np.sin(angles)[None, :, None] * up[:, None, :]
    vertices = (points[:, None, :] + radius * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(points) - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + j, i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return vertices, faces


def path_commands(points, name: str = "path", colour: int = COLOURS["path"], radius_mm: float = PATH_RADIUS,
                  **material) -> list:
    """The end-effector path as a tube ``radius_mm`` thick, so it can be seen at any zoom."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    path = _path(ROOT, name)
    if len(points) < 2 or np.ptp(points, axis=0).max() < 1e-6:
        return [Delete(path)]
    vertices, faces = tube_mesh(points, radius_mm)
    return [SetObject(g.TriangularMeshGeometry(_m(vertices), faces), _unlit(colour, **material), path=path)]


def segment_commands(name: str, a, b, colour: int, radius_mm: float = 3.0, on_top: bool = False) -> list:
    """A straight segment a→b as a thin tube; ``on_top`` draws it over everything (depth test off)."""
    extra = {"depthTest": False, "transparent": True} if on_top else {}
    return path_commands(np.array([a, b], dtype=float), name=name, colour=colour, radius_mm=radius_mm, **extra)


def workspace_commands(arm, n: int = 96) -> list:
    """The boundary of W as line segments: inner and outer arcs at both heights, sector edges, verticals."""
    (l1, h1), (l3, h3) = arm.q1_limits, arm.q3_limits
    segments = []
    for z_q2 in arm.q2_limits:
        for q3 in (l3, h3):
            arc = arm.fk(np.column_stack([np.linspace(l1, h1, n), np.full(n, z_q2), np.full(n, q3)]))
            segments += [(arc[k], arc[k + 1]) for k in range(n - 1)]
        for q1 in (l1, h1):
            a, c = arm.fk([q1, z_q2, l3]), arm.fk([q1, z_q2, h3])
            segments.append((a, c))
    for q1 in (l1, h1):
        for q3 in (l3, h3):
            segments.append((arm.fk([q1, arm.q2_limits[0], q3]), arm.fk([q1, arm.q2_limits[1], q3])))
    vertices = _m(np.array(segments).reshape(-1, 3)).T.astype(np.float32)
    return [SetObject(g.LineSegments(g.PointsGeometry(vertices), g.LineBasicMaterial(color=COLOURS["workspace"])),
                      path=_path(ROOT, "workspace"))]


def floor_commands(radius_mm: float, spacing_mm: float = 100.0) -> list:
    """A floor disc with a 100 mm grid under the scene, in place of meshcat's 20 m grid (a band at the horizon)."""
    disc = _path(ROOT, "floor", "disc")
    commands = [SetProperty("visible", False, _path("/Grid")), SetProperty("visible", False, _path("/Axes")),
                SetObject(g.Cylinder(float(_m(4.0)), float(_m(radius_mm))), _material(COLOURS["floor"]), disc),
                SetTransform(_translation([0.0, 0.0, -2.5]) @ STAND_ON_Z, disc)]
    ticks = np.arange(-np.floor(radius_mm / spacing_mm), np.floor(radius_mm / spacing_mm) + 1) * spacing_mm
    segments = []
    for t in ticks:
        half = np.sqrt(max(radius_mm ** 2 - t ** 2, 0.0))
        segments += [([t, -half, 0.5], [t, half, 0.5]), ([-half, t, 0.5], [half, t, 0.5])]
    vertices = _m(np.array(segments).reshape(-1, 3)).T.astype(np.float32)
    commands.append(SetObject(g.LineSegments(g.PointsGeometry(vertices), g.LineBasicMaterial(color=COLOURS["floor_grid"])),
                              path=_path(ROOT, "floor", "grid")))
    return commands


def background_commands() -> list:
    """A pale sky, so dark paths and coloured vectors stand out (meshcat's default is blue to navy)."""
    return [SetProperty("top_color", [0.97, 0.98, 1.0], _path("/Background")),
            SetProperty("bottom_color", [0.82, 0.85, 0.9], _path("/Background"))]


# ------------------------------------------------------------------- vectors
#: Drawn length of a unit vector by default: 2·a3 = 120 mm for the default arm, so a vector is never a speck.
UNIT_MM = 120.0
MAX_UNITS = 4.0  # longer vectors (the repel weight is unbounded at contact) are drawn at this many units


@dataclass(frozen=True)
class Arrow:
    """One arrow to draw: from ``origin`` along ``vector`` (mm), ``length`` mm long, ``radius`` mm thick."""

    name: str
    origin: tuple
    vector: tuple
    colour: int
    length: float
    radius: float = 6.0
    on_top: bool = True

    @property
    def path(self) -> Path:
        return _path(ROOT, "vectors", self.name)


def arrow_commands(name: str, origin, vector, colour: int, length_mm: float | None = None,
                   shaft_radius_mm: float = 6.0, on_top: bool = True) -> list:
    """An arrow (meshcat has none): a shaft cylinder and a cone, from ``origin`` along ``vector`` (mm).

    ``length_mm`` draws the direction at that length; by default the vector's own length.
    ``on_top`` switches the depth test off, so no column or obstacle hides the arrow.
    """
    norm = float(np.linalg.norm(np.asarray(vector, dtype=float)))
    if norm < 1e-12:
        return [Delete(_path(ROOT, "vectors", name))]
    arrow = Arrow(name, tuple(np.asarray(origin, dtype=float)), tuple(np.asarray(vector, dtype=float)), colour,
                  norm if length_mm is None else float(length_mm), shaft_radius_mm, on_top)
    return arrow_object_commands(arrow) + arrow_move_commands(arrow)


def arrow_object_commands(arrow: Arrow) -> list:
    """The arrow's two parts, each one metre long along meshcat's y: ``arrow_move_commands`` scales them.

    Moving and scaling the same objects, rather than replacing them, spares
    three.js a shader compile per redraw (100 ms a frame in software WebGL).
    """
    extra = {"depthTest": False, "transparent": True} if arrow.on_top else {}
    material = g.MeshLambertMaterial(color=arrow.colour, **extra)
    shaft = g.Cylinder(1.0, float(_m(arrow.radius)))
    head = g.Cylinder(1.0, radiusTop=0.0, radiusBottom=float(_m(2.4 * arrow.radius)))
    return [SetObject(shaft, material, arrow.path.append("shaft")), SetObject(head, material, arrow.path.append("head"))]


def arrow_move_commands(arrow: Arrow) -> list:
    """Place and scale an arrow's parts (drawn by ``arrow_object_commands``) for its origin, vector and length."""
    vector = np.asarray(arrow.vector, dtype=float)
    rotation = _rotation_y_to(vector / np.linalg.norm(vector))
    head = min(6.0 * arrow.radius, 0.4 * arrow.length)
    shaft = max(arrow.length - head, 1e-3)
    commands = []
    for part, length, start in (("shaft", shaft, 0.0), ("head", head, shaft)):
        t = np.eye(4)
        t[:3, :3] = rotation @ np.diag([1.0, float(_m(length)), 1.0])
        t[:3, 3] = _m(np.asarray(arrow.origin, dtype=float)) + rotation[:, 1] * float(_m(start + length / 2))
        commands.append(SetTransform(t, arrow.path.append(part)))
    return commands


def drawn_length(vector, unit, unit_mm: float = UNIT_MM) -> float:
    """The drawn length of ``vector`` when ``unit`` is one unit long: ``unit_mm`` per unit, at most MAX_UNITS."""
    return unit_mm * min(MAX_UNITS, float(np.linalg.norm(vector)) / max(float(unit), 1e-12))


def step_arrows(record, unit_mm: float = UNIT_MM) -> list[Arrow]:
    """The arrows of one planner step (a ``StepRecord``) at a scale one can read.

    Every vector is measured in units of the attract vector (one unit in the
    corrected field, which normalises it; |P_h P_g| mm in the printed one), so
    both fields are drawn alike: ``unit_mm`` millimetres per unit. The step's
    direction R/|R| is drawn 0.55 units long (its real length α is 2 or 12 mm).
    """
    unit = float(np.linalg.norm(record.attract))
    p = tuple(np.asarray(record.point, dtype=float))
    arrows = [Arrow("attract", p, tuple(record.attract), COLOURS["attract"], drawn_length(record.attract, unit, unit_mm),
                    7.0)]
    arrows += [Arrow(f"repel_{i}", p, tuple(v), COLOURS["repel"], drawn_length(v, unit, unit_mm), 7.0)
               for i, v in record.repels]
    arrows += [Arrow("resultant", p, tuple(record.resultant), COLOURS["resultant"],
                     drawn_length(record.resultant, unit, unit_mm), 5.0),
               Arrow("step", p, tuple(record.resultant), COLOURS["step"], 0.55 * unit_mm, 9.0)]
    return [a for a in arrows if np.linalg.norm(a.vector) > 1e-12 and a.length > 1e-9]


def vectors_visible_command(visible: bool) -> SetProperty:
    """Show or hide every vector at once (the explorers' "show vectors" toggle)."""
    return SetProperty("visible", bool(visible), _path(ROOT, "vectors"))


def _rotation_y_to(direction) -> np.ndarray:
    """A rotation matrix taking +y to the unit vector ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    v = np.cross(y, direction)
    c = float(np.dot(y, direction))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k * (1.0 / (1.0 + c))


# ------------------------------------------------------------------ animation
def animation_command(arm, joints, fps: int = 30, max_frames: int = 500, play: bool = True,
                      repetitions: int = 1) -> SetAnimation:
    """An animation of the arm through joint sets (N, 4), at most ``max_frames`` frames."""
    joints = np.asarray(joints, dtype=float).reshape(-1, 4)
    if len(joints) > max_frames:
        joints = joints[np.linspace(0, len(joints) - 1, max_frames).round().astype(int)]
    animation = Animation(default_framerate=fps)
    for frame, q in enumerate(joints):
        transforms = link_transforms(arm, q)
        for name, t in transforms.items():
            at = animation.at_frame(_AnimationTarget(_path(ROOT, "arm", name)), frame)
            scale = np.linalg.norm(t[:3, :3], axis=0)
            rigid = t.copy()
            rigid[:3, :3] = t[:3, :3] / scale
            at.set_transform(rigid)
            if name == "arm":
                at.set_property("scale", "vector3", [float(v) for v in scale])
    return SetAnimation(animation, play=play, repetitions=repetitions)


class _AnimationTarget:
    """What meshcat's ``Animation.at_frame`` needs from a visualizer: a path."""

    def __init__(self, path: Path):
        self.path = path


# ------------------------------------------------------------ labels, legend
def obstacle_labels(scene) -> list[dict]:
    """An index label above each obstacle (meshcat has no text: the viewer draws these as an HTML overlay)."""
    return [label(str(i), [c.x, c.y, c.height + 25.0], css(COLOURS["obstacle"])) for i, c in enumerate(scene.obstacles)]


def label(text: str, point_mm, colour: str = "#111", edge: bool = False) -> dict:
    """One overlay label at a point (mm), in the form ``Viewer.labels`` takes (metres).

    ``edge``: when the point is out of view, the label stays at the view's edge, on the point's side.
    """
    out = {"text": text, "position": [float(v) for v in _m(np.asarray(point_mm, dtype=float))], "colour": colour}
    return {**out, "edge": True} if edge else out


css = palette.css


def legend(*keys) -> list[list[str]]:
    """Legend rows [label, CSS colour] for the named colours."""
    return [[LEGEND[k], css(COLOURS[k])] for k in keys]


def scene_commands(scene, plan=None, q=None, workspace: bool = True, camera: bool = True) -> list:
    """Everything for a full view: camera, floor, workspace, obstacles, markers, arm (at q or the plan's start), path."""
    arm = scene.arm
    if q is None:
        q = plan.joints[0] if plan is not None and len(plan.joints) else np.append(arm.ik(scene.start), 0.0)
    commands = background_commands() + floor_commands(float(np.abs(scene_box(scene)[:, :2]).max()) + 60.0)
    if camera:
        commands += camera_commands(camera_for(scene, q)[0])
    if workspace:
        commands += workspace_commands(arm)
    commands += obstacle_commands(scene)
    commands += marker_commands(scene, plan.virtual_goals if plan is not None else ())
    commands += arm_commands(arm) + arm_pose_commands(arm, q)
    if plan is not None:
        commands += path_commands(plan.points)
    return commands
