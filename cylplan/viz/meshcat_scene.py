"""The one scene-building layer: arms, obstacles, paths and vectors as meshcat commands.

Every outlet (the notebook widget, standalone HTML, the classic meshcat
Visualizer) draws from the command objects built here with meshcat-python's
own geometry and command classes. cylplan works in millimetres; meshcat in
metres: ``_m`` below is the one place where lengths are converted.

meshcat (three.js) cylinders lie along +y; obstacles and the column are
rotated to stand on z.
"""

from __future__ import annotations

import numpy as np
from meshcat import geometry as g
from meshcat.animation import Animation
from meshcat.commands import Delete, SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path

from ..units import mm_to_m

ROOT = "/cylplan"
COLOURS = {
    "column": 0x7f7f7f, "carriage": 0x1f77b4, "arm": 0xff7f0e, "drop": 0xbcbd22, "gripper": 0x2f2f2f,
    "obstacle": 0xd62728, "start": 0x2ca02c, "goal": 0x1f3fff, "virtual_goal": 0x9467bd, "path": 0x111111,
    "workspace": 0x8c8c8c, "attract": 0x2ca02c, "repel": 0xd62728, "resultant": 0x111111,
}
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
    ]
    return commands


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
    return {"carriage": t2, "arm": t2 @ bar, "drop": drop, "gripper": gripper}


def arm_pose_commands(arm, q) -> list:
    """Place the arm's links for joints q: one SetTransform per moving link."""
    return [SetTransform(t, _path(ROOT, "arm", name)) for name, t in link_transforms(arm, q).items()]


# -------------------------------------------------------------- markers, path
def marker_commands(scene, virtual_goals=()) -> list:
    """Spheres at the start (green), the goal (blue) and each virtual goal (purple)."""
    commands = [Delete(_path(ROOT, "markers"))]
    for name, point, colour in (("start", scene.start, "start"), ("goal", scene.goal, "goal")):
        commands.append(SetObject(g.Sphere(float(_m(12.0))), _material(COLOURS[colour]), _path(ROOT, "markers", name)))
        commands.append(SetTransform(_translation(point), _path(ROOT, "markers", name)))
    for i, v in enumerate(virtual_goals):
        path = _path(ROOT, "markers", f"virtual_goal_{i}")
        commands.append(SetObject(g.Sphere(float(_m(12.0))), _material(COLOURS["virtual_goal"]), path))
        commands.append(SetTransform(_translation(v), path))
    return commands


def point_marker_commands(name: str, point, colour: int, radius_mm: float = 15.0) -> list:
    """One sphere marker at ``point`` (mm), replacing any earlier marker of that name."""
    path = _path(ROOT, "markers", name)
    return [SetObject(g.Sphere(float(_m(radius_mm))), _material(colour), path), SetTransform(_translation(point), path)]


def clear_command() -> Delete:
    """Delete everything cylplan drew (its whole subtree)."""
    return Delete(_path(ROOT))


def path_commands(points, name: str = "path", colour: int = COLOURS["path"]) -> list:
    """The end-effector path as a line."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    path = _path(ROOT, name)
    if len(points) < 2:
        return [Delete(path)]
    vertices = _m(points).T.astype(np.float32)
    return [SetObject(g.Line(g.PointsGeometry(vertices), g.LineBasicMaterial(color=colour)), path=path)]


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


# ------------------------------------------------------------------- vectors
def arrow_commands(name: str, origin, vector, colour: int, length_mm: float | None = None) -> list:
    """An arrow (meshcat has none): a shaft cylinder and a cone, from ``origin`` along ``vector`` (mm).

    ``length_mm`` draws the direction at that length; by default the vector's own length.
    """
    origin = np.asarray(origin, dtype=float)
    vector = np.asarray(vector, dtype=float)
    norm = float(np.linalg.norm(vector))
    path = _path(ROOT, "vectors", name)
    if norm < 1e-12:
        return [Delete(path)]
    length = length_mm if length_mm is not None else norm
    head = min(25.0, 0.35 * length)
    shaft = max(length - head, 1e-3)
    rotation = _rotation_y_to(vector / norm)
    base = np.eye(4)
    base[:3, :3] = rotation
    base[:3, 3] = _m(origin)
    shaft_t, head_t = base.copy(), base.copy()
    shaft_t[:3, 3] += rotation[:, 1] * float(_m(shaft / 2))
    head_t[:3, 3] += rotation[:, 1] * float(_m(shaft + head / 2))
    material = _material(colour)
    return [
        SetObject(g.Cylinder(float(_m(shaft)), float(_m(3.0))), material, _path(ROOT, "vectors", name, "shaft")),
        SetTransform(shaft_t, _path(ROOT, "vectors", name, "shaft")),
        SetObject(g.Cylinder(float(_m(head)), radiusTop=0.0, radiusBottom=float(_m(8.0))), material,
                  _path(ROOT, "vectors", name, "head")),
        SetTransform(head_t, _path(ROOT, "vectors", name, "head")),
    ]


def step_vector_commands(record, scale_mm: float = 80.0) -> list:
    """The vectors of one planner step (a ``StepRecord``): attract, each repel, and the resultant."""
    commands = [Delete(_path(ROOT, "vectors"))]
    commands += arrow_commands("attract", record.point, record.attract, COLOURS["attract"], scale_mm)
    for i, v in record.repels:
        commands += arrow_commands(f"repel_{i}", record.point, v, COLOURS["repel"],
                                   scale_mm * min(3.0, float(np.linalg.norm(v))))
    commands += arrow_commands("resultant", record.point, record.resultant, COLOURS["resultant"], scale_mm)
    return commands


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


#: Where the camera looks (world metres): the middle of the default workspace, not the column's foot.
CAMERA_TARGET_M = (-0.25, 0.0, 0.3)
CAMERA_POSITION_M = (0.55, -0.85, 0.95)


def camera_target_local(target_m=CAMERA_TARGET_M) -> list:
    """The orbit target in the camera's y-up frame (world (x, y, z) is (x, z, −y) there)."""
    x, y, z = target_m
    return [x, z, -y]


def camera_commands(position_m=CAMERA_POSITION_M) -> list:
    """A view from above and to the side that frames the workspace; ``position_m`` is in world metres.

    meshcat's default camera lives in a frame turned +90° about x (y up), so
    world (x, y, z) is written there as (x, z, −y).
    """
    x, y, z = position_m
    return [SetProperty("position", [x, z, -y], _path("/Cameras/default/rotated/<object>"))]


def scene_commands(scene, plan=None, q=None, workspace: bool = True) -> list:
    """Everything for a full view: camera, workspace, obstacles, markers, arm (at q or the plan's start), path."""
    arm = scene.arm
    if q is None:
        q = plan.joints[0] if plan is not None and len(plan.joints) else np.append(arm.ik(scene.start), 0.0)
    commands = camera_commands()
    if workspace:
        commands += workspace_commands(arm)
    commands += obstacle_commands(scene)
    commands += marker_commands(scene, plan.virtual_goals if plan is not None else ())
    commands += arm_commands(arm) + arm_pose_commands(arm, q)
    if plan is not None:
        commands += path_commands(plan.points)
    return commands
