"""§2 The 4-DOF cylindrical manipulator: geometry, limits, kinematics, workspace (§2-2).

Symbols: q = [q1 (rad), q2 (mm), q3 (mm), q4 (rad)]; P_h is the end-effector
point (frame 4's origin), P_o2 frame 2's origin (the carriage), P_rh the point
a3 above P_h where the horizontal arm ends. L = d4 + q3 is the horizontal reach
measured along the arm.

The paper gives no values for d1, a2, a3, d4. The defaults here
(d1 = 250, a2 = 30, a3 = 60, d4 = 120 mm) are an assumption of this package;
every function takes another geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from mypy_extensions import mypyc_attr

from . import _kinematics
from .errors import OutOfWorkspace, SceneError
from .units import to_degrees, to_radians

ASSUMED_GEOMETRY_NOTE = (
    "d1=250, a2=30, a3=60, d4=120 mm are assumed: the paper does not give them"
)

#: Boundary slack, so points computed from limit configurations still count as reachable.
LENGTH_TOLERANCE = 1e-6  # mm
ANGLE_TOLERANCE = 1e-9  # rad


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: its checks, its errors
@dataclass(frozen=True)
class WorkspaceBounds:
    """The workspace W (§2-2): a thick cylindrical-shell sector.

    The radial band comes from q3's limits (r^2 = a2^2 + L^2), the height band
    from q2's, and the sector from q1's; the sector's two edges are half-lines
    tangent to the circle of radius |a2|, not radial lines.
    """

    r_inner: float
    r_outer: float
    z_min: float
    z_max: float
    q1_min: float
    q1_max: float


def _two_numbers(field_name: str, value: object) -> tuple[float, float]:
    """[low, high] as two floats, or a SceneError naming the field (not a TypeError from unpacking)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:  # type: ignore[arg-type]
        raise SceneError(field_name, value, "must be two numbers [low, high]")
    try:
        low, high = (float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise SceneError(field_name, value, "must be two numbers [low, high]") from None
    except OverflowError:  # an int beyond any float, such as 10**400
        raise SceneError(field_name, value, "must be two finite numbers [low, high]") from None
    return low, high


#: The largest length (and prismatic limit) an arm may have, mm: a kilometre. Beyond it the squares the
#: geometry takes lose their millimetres (and 1e308 overflows to an infinite reach).
MAX_LENGTH_MM = 1e6


class ArmGeometry:
    """An arm's numbers as plain floats, and its one-configuration kinematics (``Arm.geometry``).

    The planner's inner loop and the scalar collision checks take this rather
    than the ``Arm``: compiled by mypyc it is a C struct, so reading a2 is a
    load, not a Python attribute lookup. ``Arm`` builds it from its validated
    fields; build it no other way.
    """

    def __init__(self, d1: float, a2: float, a3: float, d4: float, q1_limits: tuple[float, float],
                 q2_limits: tuple[float, float], q3_limits: tuple[float, float]):
        self.d1, self.a2, self.a3, self.d4 = d1, a2, a3, d4
        self.q1_low, self.q1_high = q1_limits
        self.q2_low, self.q2_high = q2_limits
        self.q3_low, self.q3_high = q3_limits
        self.q1_middle: float = 0.5 * (q1_limits[0] + q1_limits[1])
        self.r_inner: float = math.hypot(a2, d4 + q3_limits[0])  # W's bands, as in workspace_bounds
        self.r_outer: float = math.hypot(a2, d4 + q3_limits[1])
        self.z_min: float = d1 + q2_limits[0] - a3
        self.z_max: float = d1 + q2_limits[1] - a3

    def ik_one(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """``Arm.ik(check=False)`` for one point: (q1, q2, q3)."""
        reach = math.sqrt(max(x * x + y * y - self.a2 * self.a2, 0.0))
        q1 = self.wrap_q1(math.atan2(self.a2 * y - reach * x, self.a2 * x + reach * y))
        return q1, z + self.a3 - self.d1, reach - self.d4

    def clip_one(self, q1: float, q2: float, q3: float) -> tuple[float, float, float]:
        """``Arm.clip`` for one configuration."""
        return (min(max(q1, self.q1_low), self.q1_high), min(max(q2, self.q2_low), self.q2_high),
                min(max(q3, self.q3_low), self.q3_high))

    def fk_one(self, q1: float, q2: float, q3: float) -> tuple[float, float, float]:
        """``Arm.fk`` for one configuration (eq. 5, the generated code)."""
        return _kinematics.phi_scalar(q1, q2, q3, self.d1, self.a2, self.a3, self.d4)

    def wrap_q1(self, q1: float) -> float:
        """Wrap an angle into the turn centred on q1's limit range."""
        return (q1 - self.q1_middle + math.pi) % (2 * math.pi) - math.pi + self.q1_middle

    def in_workspace_one(self, x: float, y: float, z: float) -> bool:
        """``Arm.in_workspace`` for one point: the radial band, the height band and the q1 sector."""
        tol, atol = LENGTH_TOLERANCE, ANGLE_TOLERANCE
        r = math.sqrt(x * x + y * y)
        if not (self.r_inner - tol <= r <= self.r_outer + tol and self.z_min - tol <= z <= self.z_max + tol):
            return False
        q1 = self.ik_one(x, y, z)[0]
        return self.q1_low - atol <= q1 <= self.q1_high + atol

    def segment_in_workspace(self, a: tuple[float, float, float], b: tuple[float, float, float]) -> bool:
        """Is every point of the segment a→b in W (§2-2)? Exact, where eq. (24)–(26) sample (errata item 22).

        Along a straight line the height is linear and r² convex, so the
        height band and the outer circle hold wherever they hold at the two
        ends; the core is the one part a line can cross between two points of
        W, found by its exact closest approach to the axis. The sector's edges
        are the half-lines q1 = limit (``crosses_edge``): a segment whose ends
        are in W leaves the sector only by crossing one of them.
        """
        if not (self.in_workspace_one(a[0], a[1], a[2]) and self.in_workspace_one(b[0], b[1], b[2])):
            return False
        dx, dy = b[0] - a[0], b[1] - a[1]
        length_sq = dx * dx + dy * dy
        t_star = 0.0 if length_sq == 0.0 else min(max(-(a[0] * dx + a[1] * dy) / length_sq, 0.0), 1.0)
        cx, cy = a[0] + t_star * dx, a[1] + t_star * dy
        if math.sqrt(cx * cx + cy * cy) < self.r_inner - 1e-6:
            return False
        return not (self.crosses_edge(a, b, self.q1_low - ANGLE_TOLERANCE)
                    or self.crosses_edge(a, b, self.q1_high + ANGLE_TOLERANCE))

    def crosses_edge(self, a: tuple[float, float, float], b: tuple[float, float, float], q1: float) -> bool:
        """Does the top view of a→b cross the half-line of the points whose q1 is ``q1``, from one side to the other?

        ``ik_one`` inverted: the point of angle q1 and reach s is
        a2·e(q1) + s·e⊥(q1), e = (cos q1, sin q1), e⊥ = (−sin q1, cos q1),
        so the edge starts on the circle of radius |a2| and runs along e⊥.
        """
        ex, ey = math.cos(q1), math.sin(q1)
        ox, oy = self.a2 * ex, self.a2 * ey  # where the half-line starts
        side_a = -ey * (a[1] - oy) - ex * (a[0] - ox)  # cross(e⊥, p − o): > 0 where q1 is just above the edge's
        side_b = -ey * (b[1] - oy) - ex * (b[0] - ox)
        if not ((side_a < 0.0 < side_b) or (side_b < 0.0 < side_a)):
            return False
        t = side_a / (side_a - side_b)
        px, py = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        return -ey * (px - ox) + ex * (py - oy) > 0.0  # on the half-line (s > 0), not on its backward extension


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: its checks, its errors
@dataclass(frozen=True)
class Arm:
    """Geometry and joint limits of the paper's arm (DH table in ``cylplan.symbolic``)."""

    d1: float = 250.0
    a2: float = 30.0
    a3: float = 60.0
    d4: float = 120.0
    q1_limits: tuple[float, float] = (0.0, float(to_radians(190.0)))
    q2_limits: tuple[float, float] = (0.0, 431.8)
    q3_limits: tuple[float, float] = (0.0, 584.2)
    q4_limits: tuple[float, float] = (-math.pi, math.pi)
    _limits: np.ndarray = field(init=False, repr=False, compare=False)
    #: The same numbers as plain floats, for the planner's inner loop and the scalar checks.
    geometry: ArmGeometry = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in ("d1", "a2", "a3", "d4"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or \
                    not (isinstance(value, int) or math.isfinite(value)):
                raise SceneError(f"arm.{name}", value, "must be a finite number of millimetres")
            if abs(value) > MAX_LENGTH_MM:  # also an int beyond any float, such as 10**400
                raise SceneError(f"arm.{name}", value, f"must be within ±{MAX_LENGTH_MM:.0f} mm (a kilometre)")
        for name in ("q1_limits", "q2_limits", "q3_limits", "q4_limits"):
            low, high = _two_numbers(f"arm.{name}", getattr(self, name))
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise SceneError(f"arm.{name}", (low, high), "must be two finite numbers [low, high] with low < high")
            if name in ("q2_limits", "q3_limits") and max(abs(low), abs(high)) > MAX_LENGTH_MM:
                raise SceneError(f"arm.{name}", (low, high), f"must be within ±{MAX_LENGTH_MM:.0f} mm (a kilometre)")
            object.__setattr__(self, name, (low, high))
        if self.q1_limits[1] - self.q1_limits[0] >= 2 * math.pi:
            raise SceneError("arm.q1_limits", self.q1_limits, "must span less than a full turn")
        if self.d4 + self.q3_limits[0] <= 0:
            raise SceneError("arm.d4", self.d4, "plus q3's lower limit must be > 0 (the reach L = d4 + q3 must stay positive)")
        if self.a3 < 0:
            raise SceneError("arm.a3", self.a3, "must be >= 0 (the gripper hangs a3 below the arm)")
        limits = np.array([self.q1_limits, self.q2_limits, self.q3_limits, self.q4_limits])
        object.__setattr__(self, "_limits", limits)
        object.__setattr__(self, "geometry", ArmGeometry(float(self.d1), float(self.a2), float(self.a3),
                                                         float(self.d4), self.q1_limits, self.q2_limits,
                                                         self.q3_limits))

    def __reduce__(self):
        # Rebuilt from its fields (and checked again) when unpickled or deep-copied; the geometry follows.
        return (Arm, (self.d1, self.a2, self.a3, self.d4, self.q1_limits, self.q2_limits, self.q3_limits,
                      self.q4_limits))

    # ------------------------------------------------------------------ limits
    @property
    def limits(self) -> np.ndarray:
        """Joint limits as a (4, 2) array [[low, high], …] in rad and mm."""
        return self._limits.copy()

    def within_limits(self, q, tolerance: float = 1e-9) -> np.ndarray:
        """True where every joint of q (…, 3|4) lies inside its limits."""
        q = np.asarray(q, dtype=float)
        n = q.shape[-1]
        low, high = self._limits[:n, 0], self._limits[:n, 1]
        return np.all((q >= low - tolerance) & (q <= high + tolerance), axis=-1)

    def clip(self, q) -> np.ndarray:
        """Saturate each joint of q (…, 3|4) at its limits."""
        q = np.asarray(q, dtype=float)
        n = q.shape[-1]
        return np.clip(q, self._limits[:n, 0], self._limits[:n, 1])

    # ------------------------------------------------------------ kinematics
    def fk(self, q) -> np.ndarray:
        """End-effector point P_h (…, 3) mm from joints (…, 3|4) (eq. 5)."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:  # one configuration: plain floats are ~10x cheaper than array maths
            return np.array(_kinematics.phi_scalar(float(q[0]), float(q[1]), float(q[2]),
                                                    self.d1, self.a2, self.a3, self.d4))
        return _kinematics.phi(q[..., 0], q[..., 1], q[..., 2], self.d1, self.a2, self.a3, self.d4)

    def transform(self, q) -> np.ndarray:
        """T_4^0 (…, 4, 4) from joints (…, 4); a missing q4 counts as 0 (eq. 1)."""
        q = np.asarray(q, dtype=float)
        q4 = q[..., 3] if q.shape[-1] > 3 else np.zeros(q.shape[:-1])
        return _kinematics.t4_0(q[..., 0], q[..., 1], q[..., 2], q4, self.d1, self.a2, self.a3, self.d4)

    def frame2(self, q) -> np.ndarray:
        """T_2^0 (…, 4, 4), the carriage frame (eq. 2)."""
        q = np.asarray(q, dtype=float)
        return _kinematics.t2_0(q[..., 0], q[..., 1], self.d1, self.a2)

    def body(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The collision model of §4-3: (P_o2, P_rh, P_h), each (…, 3).

        The horizontal arm is the segment P_o2→P_rh, the gripper drop P_rh→P_h.
        """
        q = np.asarray(q, dtype=float)
        p_h = self.fk(q)
        p_o2 = self.frame2(q)[..., :3, 3]
        p_rh = p_h.copy()
        p_rh[..., 2] += self.a3
        return p_o2, p_rh, p_h

    def ik(self, p, check: bool = True) -> np.ndarray:
        """Exact position IK: P_h (…, 3) -> [q1, q2, q3] (…, 3).

        From eq. (5) with L = d4 + q3: x^2 + y^2 = a2^2 + L^2 gives L, then
        [x, y] = Rot(q1)·[a2, L] gives q1 = atan2(a2·y − L·x, a2·x + L·y), and
        q2 = z + a3 − d1 is eq. (29). The solution is unique inside W, so, unlike
        the paper's §5-1 says, IK *is* possible (errata item 4).

        Raises ``OutOfWorkspace`` (naming the point and the bound) when
        ``check`` is true and a point is unreachable; with ``check=False`` the
        raw values come back (NaN where x^2 + y^2 < a2^2).
        """
        p = np.asarray(p, dtype=float)
        if check:
            self._raise_if_outside(p)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        with np.errstate(invalid="ignore"):
            reach = np.sqrt(x * x + y * y - self.a2 * self.a2)
        q1 = self._wrap_q1(np.arctan2(self.a2 * y - reach * x, self.a2 * x + reach * y))
        out = np.empty(p.shape[:-1] + (3,))
        out[..., 0] = q1
        out[..., 1] = z + self.a3 - self.d1
        out[..., 2] = reach - self.d4
        if check:
            out = self.clip(out)  # boundary points within tolerance land exactly on the limit
        return out

    def ik_one(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """``ik(check=False)`` for one point, in plain floats (the planner's inner loop)."""
        return self.geometry.ik_one(x, y, z)

    def clip_one(self, q1: float, q2: float, q3: float) -> tuple[float, float, float]:
        """``clip`` for one configuration, in plain floats."""
        return self.geometry.clip_one(q1, q2, q3)

    def fk_one(self, q1: float, q2: float, q3: float) -> tuple[float, float, float]:
        """``fk`` for one configuration, in plain floats (eq. 5)."""
        return self.geometry.fk_one(q1, q2, q3)

    def _wrap_q1(self, q1):
        """Wrap angles into the turn centred on q1's limit range."""
        middle = 0.5 * (self.q1_limits[0] + self.q1_limits[1])
        return (q1 - middle + math.pi) % (2 * math.pi) - math.pi + middle

    # -------------------------------------------------------------- workspace
    def workspace_bounds(self) -> WorkspaceBounds:
        """The bands and sector that make up W (§2-2)."""
        (q1_min, q1_max), (q2_min, q2_max), (q3_min, q3_max) = self.q1_limits, self.q2_limits, self.q3_limits
        return WorkspaceBounds(
            r_inner=math.hypot(self.a2, self.d4 + q3_min),
            r_outer=math.hypot(self.a2, self.d4 + q3_max),
            z_min=self.d1 + q2_min - self.a3,
            z_max=self.d1 + q2_max - self.a3,
            q1_min=q1_min,
            q1_max=q1_max,
        )

    def violations(self, p) -> list[tuple[str, np.ndarray]]:
        """For each bound of W, a boolean mask (…,) of the points that break it."""
        p = np.asarray(p, dtype=float)
        b = self.workspace_bounds()
        r = np.hypot(p[..., 0], p[..., 1])
        q = self.ik(p, check=False)
        tol, atol = LENGTH_TOLERANCE, ANGLE_TOLERANCE
        return [
            ("r_inner", ~(r >= b.r_inner - tol)),
            ("r_outer", r > b.r_outer + tol),
            ("z_min", ~(p[..., 2] >= b.z_min - tol)),
            ("z_max", p[..., 2] > b.z_max + tol),
            ("q1_min", (r >= b.r_inner - tol) & (q[..., 0] < b.q1_min - atol)),
            ("q1_max", (r >= b.r_inner - tol) & (q[..., 0] > b.q1_max + atol)),
        ]

    def in_workspace(self, p) -> np.ndarray:
        """True where P_h (…, 3) is reachable: radial band, height band and q1 sector."""
        masks = self.violations(p)
        outside = masks[0][1].copy()
        for _, mask in masks[1:]:
            outside |= mask
        return ~outside

    def _raise_if_outside(self, p: np.ndarray) -> None:
        b = self.workspace_bounds()
        for bound, mask in self.violations(p):
            if np.any(mask):
                index = np.argwhere(mask)[0]
                point = p[tuple(index)] if p.ndim > 1 else p
                idx = tuple(int(i) for i in index) if p.ndim > 1 else None
                raise OutOfWorkspace(point, bound, self._explain(bound, point, b), index=idx)

    def _explain(self, bound: str, point, b: WorkspaceBounds) -> str:
        r = math.hypot(point[0], point[1])
        if bound == "r_inner":
            return f"its distance from the base axis, {r:.3f} mm, is below the inner radius {b.r_inner:.3f} mm (q3 would go below its limit)"
        if bound == "r_outer":
            return f"its distance from the base axis, {r:.3f} mm, is beyond the outer radius {b.r_outer:.3f} mm (q3 would exceed its limit)"
        if bound == "z_min":
            return f"its height {point[2]:.3f} mm is below {b.z_min:.3f} mm (q2 would go below its limit)"
        if bound == "z_max":
            return f"its height {point[2]:.3f} mm is above {b.z_max:.3f} mm (q2 would exceed its limit)"
        q1 = float(to_degrees(self.ik(point, check=False)[0]))
        low, high = (float(to_degrees(v)) for v in self.q1_limits)
        return f"it needs q1 = {q1:.2f} deg, outside q1's limits [{low:.1f}, {high:.1f}] deg"

    # ------------------------------------------------------------ scene files
    def to_dict(self) -> dict:
        """The scene file's ``arm`` object."""
        return {
            "d1": self.d1, "a2": self.a2, "a3": self.a3, "d4": self.d4,
            "q1_limits_deg": [float(to_degrees(v)) for v in self.q1_limits],
            "q2_limits": list(self.q2_limits),
            "q3_limits": list(self.q3_limits),
        }
