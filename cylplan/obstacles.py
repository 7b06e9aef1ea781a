"""§5-2 Obstacle space: solid vertical cylinders standing on the floor (eq. 31).

An obstacle Ō_i is the set (x − x_i)^2 + (y − y_i)^2 ≤ R_i^2, 0 ≤ z ≤ H_i.
The paper writes the centre as (g_i, u_i), names that clash with the goal's
subscript and with the q2 step u, and omits the floor z ≥ 0 (errata item 28);
here the centre is (x, y) and the floor is part of the set.

Many obstacles are handled as one (N, 4) array of [x, y, radius, height] so the
checks above this module vectorise over obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Cylinder:
    """A solid vertical cylinder on z = 0: centre (x, y), radius and height in mm."""

    x: float
    y: float
    radius: float
    height: float
    name: str = ""

    @property
    def centre(self) -> np.ndarray:
        """The reference point at the base, P_ro = (x, y, 0)."""
        return np.array([self.x, self.y, 0.0])

    def as_row(self) -> np.ndarray:
        """[x, y, radius, height] as a float array."""
        return np.array([self.x, self.y, self.radius, self.height], dtype=float)

    def contains(self, p, margin: float = 0.0, margin_z: float | None = None) -> np.ndarray:
        """Eq. (31) with the floor: True where p (…, 3) is inside or on the cylinder grown by the margins."""
        return contains(self.as_row()[None, :], p, margin, margin_z)[..., 0]

    def to_dict(self) -> dict:
        """The scene file's obstacle object."""
        out = {"x": self.x, "y": self.y, "radius": self.radius, "height": self.height}
        if self.name:
            out["name"] = self.name
        return out


def as_array(obstacles) -> np.ndarray:
    """Cylinders (or rows) -> an (N, 4) float array [x, y, radius, height]."""
    rows = [o.as_row() if isinstance(o, Cylinder) else np.asarray(o, dtype=float) for o in obstacles]
    return np.array(rows, dtype=float).reshape(-1, 4)


def contains(obstacles: np.ndarray, p, margin: float = 0.0, margin_z: float | None = None) -> np.ndarray:
    """Eq. (31) for many obstacles: (…, N) membership of points p (…, 3) in each grown cylinder.

    ``margin`` grows the radius; ``margin_z`` (default: ``margin``) grows the
    height. The floor is not grown: nothing lies below z = 0.
    """
    margin_z = margin if margin_z is None else margin_z
    p = np.asarray(p, dtype=float)[..., None, :]
    dx = p[..., 0] - obstacles[:, 0]
    dy = p[..., 1] - obstacles[:, 1]
    radius = obstacles[:, 2] + margin
    return (dx * dx + dy * dy <= radius * radius) & (p[..., 2] >= 0.0) & (p[..., 2] <= obstacles[:, 3] + margin_z)


def horizontal_segment_touches(obstacles: np.ndarray, a, b, margin: float = 0.0, margin_z: float | None = None) -> np.ndarray:
    """(…, N): does the horizontal segment a→b (z taken from a) meet each grown cylinder?

    The segment is level, so it meets a cylinder exactly when its height lies in
    [0, H + margin_z] and its top-view distance to the axis is ≤ R + margin.
    """
    margin_z = margin if margin_z is None else margin_z
    a = np.asarray(a, dtype=float)[..., None, :]
    b = np.asarray(b, dtype=float)[..., None, :]
    distance_sq = _point_segment_distance_sq_xy(obstacles[:, 0], obstacles[:, 1], a, b)
    radius = obstacles[:, 2] + margin
    z = a[..., 2]
    return (distance_sq <= radius * radius) & (z >= 0.0) & (z <= obstacles[:, 3] + margin_z)


def vertical_segment_touches(obstacles: np.ndarray, p, length, margin: float = 0.0, margin_z: float | None = None) -> np.ndarray:
    """(…, N): does the vertical segment from p up to p + length·z meet each grown cylinder?"""
    margin_z = margin if margin_z is None else margin_z
    p = np.asarray(p, dtype=float)[..., None, :]
    dx = p[..., 0] - obstacles[:, 0]
    dy = p[..., 1] - obstacles[:, 1]
    radius = obstacles[:, 2] + margin
    z_low = p[..., 2]
    z_high = z_low + length
    return (dx * dx + dy * dy <= radius * radius) & (z_high >= 0.0) & (z_low <= obstacles[:, 3] + margin_z)


def _point_segment_distance_sq_xy(cx, cy, a, b):
    """Squared top-view distance from centres (cx, cy) to segments a→b."""
    ex = b[..., 0] - a[..., 0]
    ey = b[..., 1] - a[..., 1]
    length_sq = ex * ex + ey * ey
    with np.errstate(invalid="ignore", divide="ignore"):
        t = ((cx - a[..., 0]) * ex + (cy - a[..., 1]) * ey) / length_sq
    t = np.where(length_sq > 0, np.clip(t, 0.0, 1.0), 0.0)
    dx = a[..., 0] + t * ex - cx
    dy = a[..., 1] + t * ey - cy
    return dx * dx + dy * dy
