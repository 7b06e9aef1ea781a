"""§4-4 The virtual goal point (eq. 24–27).

When part of the straight line P_h→P_g leaves the workspace W (for this arm:
it passes through the unreachable core around the column), the planner first
heads for a virtual goal V_g from which both P_h and P_g are reachable in
straight lines inside W.

The paper's search: m = the midpoint (eq. 24); walk from m toward a point B on
the outer boundary (eq. 25) until V_g is "proper" (eq. 26); failing that, move
m (eq. 27). What is printed, and what is done instead:

* the line test checks only r(t) < r_ib at t-steps of 0.1 (errata item 22):
  ``segment_in_workspace`` is exact: the line's closest approach to the axis,
  its two ends, and whether it crosses one of the sector's two edges;
* B is not specified (item 23): the corrected search tries the radial
  direction through m, both top-view perpendiculars and the sector bisector;
* eq. (26) must also ask that V_g be in W and the arm body at V_g be clear
  (item 24);
* eq. (27), m = (X_h + X_g)·n_d, only rescales the midpoint along the same ray
  from the base, so the same search line comes back (item 25); the corrected
  search uses m = X_h + n_d·(X_g − X_h).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from . import obstacles as obs
from .arm import Arm, ArmGeometry
from .collision import Row, Vec3, body_hits, body_hits_one, body_one


def midpoint(p_h, p_g) -> np.ndarray:
    """m = (X_h + X_g)/2 (eq. 24)."""
    return 0.5 * (np.asarray(p_h, dtype=float) + np.asarray(p_g, dtype=float))


def moved_midpoint_paper(p_h, p_g, n_d: float) -> np.ndarray:
    """Eq. (27) as printed: m = (X_h + X_g)·n_d, a point on the ray from the base through the midpoint."""
    return (np.asarray(p_h, dtype=float) + np.asarray(p_g, dtype=float)) * n_d


def moved_midpoint(p_h, p_g, n_d: float) -> np.ndarray:
    """Corrected eq. (27): m = X_h + n_d·(X_g − X_h), a point elsewhere on the segment, 0 < n_d < 1."""
    p_h = np.asarray(p_h, dtype=float)
    return p_h + n_d * (np.asarray(p_g, dtype=float) - p_h)


def line_points(p_a, p_b, t) -> np.ndarray:
    """[X] = [X_a] + [ΔX]·t (eq. 15 and 25): points of the line a→b at parameters t."""
    p_a = np.asarray(p_a, dtype=float)
    return p_a + np.asarray(t, dtype=float)[..., None] * (np.asarray(p_b, dtype=float) - p_a)


def leaves_workspace_paper(arm: Arm, p_h, p_g) -> bool:
    """The paper's test: r(t) = sqrt(x(t)^2 + y(t)^2) < r_ib at some t = 0, 0.1, …, 1."""
    points = line_points(p_h, p_g, np.linspace(0.0, 1.0, 11))
    return bool(np.any(np.hypot(points[:, 0], points[:, 1]) < arm.workspace_bounds().r_inner))


def segment_in_workspace(arm: Arm, p_a, p_b) -> bool:
    """Is every point of the segment a→b inside W? Exact (``ArmGeometry.segment_in_workspace``)."""
    return arm.geometry.segment_in_workspace((float(p_a[0]), float(p_a[1]), float(p_a[2])),
                                             (float(p_b[0]), float(p_b[1]), float(p_b[2])))


def clears_core(arm: Arm, p_a, p_b) -> np.ndarray:
    """Vectorised first half of ``segment_in_workspace``: does each top-view segment a→b keep out of the core?"""
    p_a, p_b = np.broadcast_arrays(np.asarray(p_a, dtype=float), np.asarray(p_b, dtype=float))
    d = p_b[..., :2] - p_a[..., :2]
    length_sq = (d * d).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(length_sq > 0, -(p_a[..., :2] * d).sum(axis=-1) / length_sq, 0.0)
    closest = p_a[..., :2] + np.clip(t, 0.0, 1.0)[..., None] * d
    return np.hypot(closest[..., 0], closest[..., 1]) >= arm.workspace_bounds().r_inner - 1e-6


def is_proper_paper(arm: Arm, obstacle_array: np.ndarray, p_h, p_g, v_g) -> bool:
    """Eq. (26) as printed: both lines pass the r_ib test and V_g is outside every obstacle."""
    outside = not obs.contains(obstacle_array, v_g).any() if len(obstacle_array) else True
    return outside and not leaves_workspace_paper(arm, p_h, v_g) and not leaves_workspace_paper(arm, v_g, p_g)


def is_proper(arm: Arm, obstacle_array: np.ndarray, p_h, p_g, v_g, margins: tuple[float, float, float]) -> bool:
    """Corrected eq. (26): V_g in W, the arm body at V_g clear, and both lines P_h→V_g, V_g→P_g inside W."""
    if not arm.in_workspace(v_g):
        return False
    if len(obstacle_array) and body_hits(arm, arm.ik(v_g), obstacle_array, *margins).any():
        return False
    return segment_in_workspace(arm, p_h, v_g) and segment_in_workspace(arm, v_g, p_g)


def boundary_point(arm: Arm, m, direction) -> np.ndarray | None:
    """B: where the top-view ray from m along ``direction`` meets the outer workspace circle (same z as m)."""
    b = _boundary_one(arm.workspace_bounds().r_outer, _vec(m), (float(direction[0]), float(direction[1])))
    return None if b is None else np.array(b)


def search_directions(arm: Arm, m, p_h, p_g, paper: bool) -> list[np.ndarray]:
    """Directions from m toward B: radial only (paper); also ±perpendiculars and the sector bisector (corrected)."""
    directions = _directions_one(_vec(m), _vec(p_h), _vec(p_g), _bisector(arm))
    return [np.array([d[0], d[1], 0.0]) for d in (directions[:1] if paper else directions)]


class Draws(Protocol):
    """What the search draws its new midpoints from: a numpy ``Generator``, or anything with its ``uniform``."""

    def uniform(self, low: float, high: float) -> float: ...


def find_virtual_goal(arm: Arm, obstacle_array: np.ndarray, p_h, p_g, rng: Draws,
                      margins: tuple[float, float, float], paper: bool = False, t_step: float = 0.02,
                      random_tries: int = 40) -> np.ndarray | None:
    """Search for V_g (eq. 24–27): walk m→B in t_m steps; failing that, move m at random.

    Returns the first proper V_g, or None when none is found after
    ``random_tries`` new midpoints (then the plan ends NO_VIRTUAL_GOAL).
    The search runs on plain floats (``search_candidates``, ``first_proper``):
    a failed one tests 8,000 candidates, where numpy's cost per call would
    be most of the time.
    """
    g = arm.geometry
    h, goal = _vec(p_h), _vec(p_g)
    t_values: list[float] = np.arange(t_step, 1.0 + 1e-9, t_step).tolist()
    bisector = _bisector(arm)
    rows = [_row(r) for r in obstacle_array.tolist()]
    for attempt in range(random_tries + 1):
        if attempt == 0:
            m: Vec3 = (0.5 * (h[0] + goal[0]), 0.5 * (h[1] + goal[1]), 0.5 * (h[2] + goal[2]))  # eq. (24)
        else:
            n_d = float(rng.uniform(0.05, 0.95))
            m = (_vec(moved_midpoint_paper(p_h, p_g, n_d)) if paper else
                 (h[0] + n_d * (goal[0] - h[0]), h[1] + n_d * (goal[1] - h[1]), h[2] + n_d * (goal[2] - h[2])))
        directions = _directions_one(m, h, goal, bisector)
        if paper:
            for c in search_candidates(g.r_outer, m, directions[:1], t_values):
                if is_proper_paper(arm, obstacle_array, p_h, p_g, np.array(c)):
                    return np.array(c)
            continue
        found = first_proper(g, rows, h, goal, m, directions, t_values, margins)
        if found is not None:
            return np.array(found)
    return None


def search_candidates(r_outer: float, m: Vec3, directions: list[tuple[float, float]],
                      t_values: list[float]) -> list[Vec3]:
    """The points of every search line m→B (eq. 25) at parameters ``t_values``, line after line, in order."""
    out: list[Vec3] = []
    for d in directions:
        b = _boundary_one(r_outer, m, d)
        if b is None:
            continue
        for t in t_values:
            out.append(_line_point(m, b, t))
    return out


def _line_point(a: Vec3, b: Vec3, t: float) -> Vec3:
    """[X] = [X_a] + [ΔX]·t (eq. 25) for one t, on plain floats (``line_points``)."""
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]))


def _boundary_one(r_out: float, m: Vec3, direction: tuple[float, float]) -> Vec3 | None:
    """``boundary_point`` (B of eq. 25) on plain floats."""
    norm = math.sqrt(direction[0] * direction[0] + direction[1] * direction[1])
    if norm < 1e-12:
        return None
    dx, dy = direction[0] / norm, direction[1] / norm
    b_coef = m[0] * dx + m[1] * dy
    c_coef = (m[0] * m[0] + m[1] * m[1]) - r_out * r_out
    disc = b_coef * b_coef - c_coef
    if disc < 0:
        return None
    s = -b_coef + math.sqrt(disc)
    if s <= 0:
        return None
    return (m[0] + s * dx, m[1] + s * dy, m[2])


def _directions_one(m: Vec3, p_h: Vec3, p_g: Vec3, bisector: tuple[float, float]) -> list[tuple[float, float]]:
    """``search_directions`` (corrected, errata item 23) on plain floats, top view: radial, ±perpendicular,
    the sector bisector."""
    radial = (m[0], m[1]) if math.sqrt(m[0] * m[0] + m[1] * m[1]) >= 1e-9 else (1.0, 0.0)
    along = (p_g[0] - p_h[0], p_g[1] - p_h[1])
    return [radial, (-along[1], along[0]), (along[1], -along[0]), bisector]


def _bisector(arm: Arm) -> tuple[float, float]:
    """Top view of the end effector at the middle of q1's and q3's ranges: the sector's bisector direction."""
    point = arm.fk([0.5 * sum(arm.q1_limits), 0.0, 0.5 * sum(arm.q3_limits)])
    return (float(point[0]), float(point[1]))


def first_proper(g: ArmGeometry, rows: list[Row], p_h: Vec3, p_g: Vec3, m: Vec3,
                 directions: list[tuple[float, float]], t_values: list[float],
                 margins: tuple[float, float, float]) -> Vec3 | None:
    """The first point of the search lines from m (``search_candidates``, in order) that is a proper V_g, or None.

    Proper is corrected eq. (26) (``is_proper``): neither line P_h→V_g nor
    V_g→P_g through the core, V_g in W, the arm body at V_g clear by the
    margins, both lines in W. The candidates are made and tested one at a
    time, cheapest test first, so the search stops at the first proper one.
    """
    f, f_z, f_ee = margins
    for d in directions:
        b = _boundary_one(g.r_outer, m, d)
        if b is None:
            continue
        for t in t_values:
            v = _line_point(m, b, t)
            if not (_clears_core_one(g.r_inner, p_h, v) and _clears_core_one(g.r_inner, v, p_g)):
                continue
            if not g.in_workspace_one(v[0], v[1], v[2]):
                continue
            q = g.ik_one(v[0], v[1], v[2])
            body = body_one(g, q[0], q[1], q[2])
            hit = False
            for row in rows:
                if body_hits_one(body, row, f, f_z, f_ee):
                    hit = True
                    break
            if hit:
                continue
            if g.segment_in_workspace(p_h, v) and g.segment_in_workspace(v, p_g):
                return v
    return None


def _clears_core_one(r_inner: float, a: Vec3, b: Vec3) -> bool:
    """``clears_core`` for one top-view segment a→b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    length_sq = dx * dx + dy * dy
    t = 0.0 if length_sq <= 0.0 else min(max(-(a[0] * dx + a[1] * dy) / length_sq, 0.0), 1.0)
    cx, cy = a[0] + t * dx, a[1] + t * dy
    return math.sqrt(cx * cx + cy * cy) >= r_inner - 1e-6


def _vec(p) -> Vec3:
    return (float(p[0]), float(p[1]), float(p[2]))


def _row(r) -> Row:
    return (float(r[0]), float(r[1]), float(r[2]), float(r[3]))
