"""Where the 3-D views look from: the camera that frames a scene across the arm's plane, and what it shows.

``camera_for`` places the camera so that the scene (or given points) fills
the view, looking along the normal of the arm's vertical plane from the side
away from most obstacles; ``on_screen_px`` says how long a segment comes out
on screen, as three.js projects it (the legibility tests measure the views
with it); ``camera_commands`` are the meshcat commands that put the camera
there. Millimetres in, metres out, as in ``meshcat_scene``.
"""

from __future__ import annotations

import numpy as np
from meshcat.commands import SetProperty
from meshcat.path import Path

from ..units import mm_to_m


def _m(value):
    return mm_to_m(value)


def _path(*parts) -> Path:
    return Path(tuple(p for part in parts for p in str(part).strip("/").split("/") if p))


VERTICAL_FOV_DEG = 36.0   # narrower than meshcat's 75°: less distortion near the camera
ASPECT = 2.2              # width / height of a viewer in a notebook column (1000 x 460 px)
ELEVATION_DEG = 28.0      # how far above the horizontal the camera looks down (within 30° of the arm plane's normal)


def scene_points(scene) -> np.ndarray:
    """Points (N, 3) in mm outlining what a view must hold: W's rims, the column, each obstacle, the markers."""
    arm = scene.arm
    q1 = np.linspace(*arm.q1_limits, 48)
    points = [np.array([[0.0, 0.0, 0.0], [0.0, 0.0, arm.d1 + arm.q2_limits[1]], scene.start, scene.goal])]
    for q2 in arm.q2_limits:
        for q3 in arm.q3_limits:
            points.append(arm.fk(np.column_stack([q1, np.full(48, q2), np.full(48, q3)])))
    angle = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    for c in scene.obstacles:
        ring = np.column_stack([c.x + c.radius * np.cos(angle), c.y + c.radius * np.sin(angle)])
        points += [np.column_stack([ring, np.zeros(12)]), np.column_stack([ring, np.full(12, c.height)])]
    return np.concatenate(points)


def scene_box(scene) -> np.ndarray:
    """Corners (2, 3) in mm of the box holding ``scene_points``."""
    points = scene_points(scene)
    return np.array([points.min(axis=0), points.max(axis=0)])


def arm_plane_normal(arm, q) -> np.ndarray:
    """Horizontal unit normal of the arm's vertical plane (the plane of the column and the arm) at joints q."""
    p_o2, p_rh, _ = arm.body(np.asarray(q, dtype=float))
    along = np.array([p_rh[0] - p_o2[0], p_rh[1] - p_o2[1], 0.0])
    along /= max(np.linalg.norm(along), 1e-12)
    return np.array([-along[1], along[0], 0.0])


def camera_for(scene, q, aspect: float = ASPECT, elevation_deg: float = ELEVATION_DEG, points=None):
    """(position, target) in world metres: the whole scene in view, looking across the arm's plane at q.

    The camera looks along the normal of the arm's vertical plane, from the
    side away from most obstacles (so they do not stand between it and the
    arm), ``elevation_deg`` above the horizontal, and backs off until every
    one of ``scene_points`` (or of ``points``, mm) fits the field of view.
    """
    points = scene_points(scene) if points is None else np.asarray(points, dtype=float).reshape(-1, 3)
    box = np.array([points.min(axis=0), points.max(axis=0)])
    target = box.mean(axis=0)
    normal = arm_plane_normal(scene.arm, q)
    obstacles = np.array([[c.x, c.y] for c in scene.obstacles]).reshape(-1, 2)
    bulk = obstacles.mean(axis=0) if len(obstacles) else target[:2]
    if normal[:2] @ (bulk - target[:2]) > 0:
        normal = -normal
    e = np.radians(elevation_deg)
    back = np.cos(e) * normal + np.array([0.0, 0.0, np.sin(e)])          # target -> camera
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    corners = points - target
    tan_v = np.tan(np.radians(VERTICAL_FOV_DEG) / 2)
    tan_h = tan_v * aspect
    # Distance at which each corner just fits: |x| <= tan_h (d - depth), |y| <= tan_v (d - depth).
    depth = corners @ back
    need = np.maximum(np.abs(corners @ right) / tan_h, np.abs(corners @ up) / tan_v) + depth
    distance = 1.1 * float(need.max())
    return _m(target + distance * back), _m(target)


def projected_px(position_m, target_local, points_mm, height_px: float) -> np.ndarray:
    """Screen positions (N, 2) in pixels from the view's centre (x right, y up) of world points (N, 3) in mm,
    the camera at ``position_m`` (world metres) looking at ``target_local`` (``camera_target_local``'s frame),
    as three.js projects them.

    three.js keeps the vertical field of view (``VERTICAL_FOV_DEG``) whatever the view's width, so the
    scale in pixels is height_px / (2 tan(fov/2)) per unit of distance over depth.
    """
    x, y, z = (float(v) for v in target_local)
    target, camera = np.array([x, -z, y]), np.asarray(position_m, dtype=float)
    ahead = (target - camera) / np.linalg.norm(target - camera)
    right = np.cross(ahead, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, ahead)
    scale = 0.5 * height_px / np.tan(np.radians(VERTICAL_FOV_DEG) / 2)
    v = _m(np.asarray(points_mm, dtype=float).reshape(-1, 3)) - camera
    return np.column_stack([v @ right, v @ up]) * scale / (v @ ahead)[:, None]


def on_screen_px(position_m, target_local, a_mm, b_mm, height_px: float) -> float:
    """Pixels between world points a and b (mm) on screen (``projected_px``)."""
    a, b = projected_px(position_m, target_local, [a_mm, b_mm], height_px)
    return float(np.linalg.norm(b - a))


def screen_fill(position_m, target_local, points_mm, width_px: float, height_px: float) -> tuple[float, float]:
    """How much of a view's width and height the points' on-screen box fills (1.0: edge to edge; more: cut off)."""
    xy = projected_px(position_m, target_local, points_mm, height_px)
    extent = xy.max(axis=0) - xy.min(axis=0)
    return float(extent[0] / width_px), float(extent[1] / height_px)


def camera_target_local(target_m) -> list:
    """The orbit target in the camera's y-up frame (world (x, y, z) is (x, z, −y) there)."""
    x, y, z = (float(v) for v in target_m)
    return [x, z, -y]


def camera_commands(position_m) -> list:
    """Place meshcat's default camera at ``position_m`` (world metres).

    meshcat's default camera lives in a frame turned +90° about x (y up), so
    world (x, y, z) is written there as (x, z, −y).
    """
    x, y, z = (float(v) for v in position_m)
    camera = _path("/Cameras/default/rotated/<object>")
    return [SetProperty("fov", VERTICAL_FOV_DEG, camera), SetProperty("position", [x, z, -y], camera)]
