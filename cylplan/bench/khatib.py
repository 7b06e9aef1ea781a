"""A classic Khatib potential field on cylplan's arm and obstacles, for comparison.

Khatib (1986): descend the gradient of an attractive potential
½·k_att·|P_h(q) − P_g|² plus, for each obstacle and each part of the arm body,
the FIRAS repulsive potential ½·η·(1/d − 1/ρ0)² within the influence
distance ρ0 (zero beyond), where d is that part's clearance from the obstacle
grown by the planner's margins: the horizontal arm P_o2→P_rh against R + F
and H + F_z, the gripper drop P_rh→P_h against R + F_ee and H + F_ee, the same
model as ``collision.body_hits``. The gradient is analytic (the closest
point of a segment moves with q, and by the envelope theorem its motion
along the segment adds nothing).

Descent runs in scaled joint coordinates u = (q1·R, q2, q3), R the outer
radius (mm of arc, like the OMPL adapter), with a fixed step length, clipped
at the joint limits. Every new pose is checked with ``collision.body_hits``
at the margins; the step is short enough (``step`` ≤ 2·F_ee/√3) that no body
point moves farther than twice the smallest margin between checks, so a path
it returns is clear at zero margin. Ends: ``reached`` (within ``step`` of the
goal, then a checked straight motion onto it), ``local_minimum`` (no 1 mm of
progress in ``stall_window`` steps, the classic trap), ``blocked`` (the next
step would meet a grown obstacle: the field failed to hold it off),
``step_limit``.

Tuning: ``tune`` grid-searches η and ρ0 on tuning scenes whose seeds
(``scenes.TUNING_SEED_BASE`` and up) no benchmark set uses; ``KhatibParams``'
defaults are its pick (see docs/bench/khatib-tuning.md).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .. import collision
from ..arm import Arm
from ..errors import ParameterError
from ..planner import PlannerParams
from ..scene import Scene

#: The tuning grid (η in mm³ units of the attractive potential, ρ0 in mm).
ETA_GRID = (1e4, 1e5, 1e6, 1e7)
RHO0_GRID = (20.0, 50.0, 100.0, 200.0)


class KhatibStatus(str, Enum):
    REACHED = "reached"
    LOCAL_MINIMUM = "local_minimum"
    BLOCKED = "blocked"
    STEP_LIMIT = "step_limit"


@dataclass(frozen=True)
class KhatibParams:
    """Gains and limits of the field; lengths in mm."""

    k_att: float = 1.0          #: attractive gain (per mm²)
    eta: float = 1e7            #: repulsive gain η (tuned: docs/bench/khatib-tuning.md)
    rho0: float = 20.0          #: mm, influence distance ρ0
    step: float = 4.0           #: mm of scaled joint travel per step
    max_steps: int = 3000       #: steps before step_limit
    stall_window: int = 60      #: steps without 1 mm of progress that count as a local minimum
    margins: tuple[float, float, float] = field(default_factory=lambda: PlannerParams().margins)  #: (F, F_z, F_ee)

    def __post_init__(self):
        for name, low, high in (("k_att", 1e-9, 1e9), ("eta", 0.0, 1e15), ("rho0", 0.1, 10_000.0),
                                ("step", 0.05, 100.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
                raise ParameterError(name, value, f"must be a number in [{low:g}, {high:g}]")
        for name in ("max_steps", "stall_window"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 1_000_000:
                raise ParameterError(name, value, "must be a whole number in [1, 1000000]")
        if len(self.margins) != 3 or not all(isinstance(m, (int, float)) and 0 <= m <= 1000 for m in self.margins):
            raise ParameterError("margins", self.margins, "must be three numbers of mm (F, F_z, F_ee) in [0, 1000]")
        if self.step > 2 * min(self.margins) / math.sqrt(3) and min(self.margins) > 0:
            raise ParameterError("step", self.step, f"must be at most 2·min(margins)/√3 = "
                                 f"{2 * min(self.margins) / math.sqrt(3):.3g} mm, or a step could pass an obstacle unseen")


@dataclass(frozen=True)
class KhatibResult:
    status: KhatibStatus
    points: np.ndarray
    joints: np.ndarray
    seconds: float
    message: str = ""


# ---------------------------------------------------------------- the potential
def clearances(arm: Arm, q, obstacle_array: np.ndarray, margins) -> tuple[np.ndarray, np.ndarray]:
    """(arm, drop) clearances (N,) of the horizontal arm and the gripper drop from each grown obstacle, mm."""
    return tuple(d for d, _ in _parts(arm, q, obstacle_array, margins))


def potential(arm: Arm, q, scene: Scene, params: KhatibParams) -> float:
    """U(q): attractive plus repulsive; infinite where a part touches a grown obstacle."""
    p_h = arm.fk(np.asarray(q, dtype=float)[:3])
    value = 0.5 * params.k_att * float(np.sum((p_h - scene.goal) ** 2))
    for d, _ in _parts(arm, q, scene.obstacle_array, params.margins):
        if np.any(d <= 0):
            return math.inf
        near = d < params.rho0
        value += float(np.sum(0.5 * params.eta * (1.0 / d[near] - 1.0 / params.rho0) ** 2))
    return value


def gradient(arm: Arm, q, scene: Scene, params: KhatibParams) -> np.ndarray:
    """∇U(q) with respect to (q1, q2, q3): rad⁻¹ and mm⁻¹ units of U."""
    q = np.asarray(q, dtype=float)
    c, s = math.cos(q[0]), math.sin(q[0])
    reach = arm.d4 + q[2]
    p_h = arm.fk(q[:3])
    jacobian = np.array([[-arm.a2 * s - reach * c, 0.0, -s],
                         [arm.a2 * c - reach * s, 0.0, c],
                         [0.0, 1.0, 0.0]])
    grad = params.k_att * jacobian.T @ (p_h - scene.goal)
    for d, d_grad in _parts(arm, q, scene.obstacle_array, params.margins):
        near = (d > 0) & (d < params.rho0)
        if near.any():
            weight = -params.eta * (1.0 / d[near] - 1.0 / params.rho0) / d[near] ** 2
            grad = grad + weight @ d_grad[near]
    return grad


def _parts(arm: Arm, q, obstacle_array: np.ndarray, margins):
    """For the horizontal arm and the drop: (clearance (N,), its gradient (N, 3) in q1, q2, q3)."""
    q = np.asarray(q, dtype=float)
    rows = np.asarray(obstacle_array, dtype=float).reshape(-1, 4)
    cx, cy, radius, height = rows.T
    c, s = math.cos(q[0]), math.sin(q[0])
    reach = arm.d4 + q[2]
    z_arm = arm.d1 + q[1]
    base = np.array([arm.a2 * c, arm.a2 * s])
    along = np.array([-s, c])  # unit, the arm's direction in the top view
    arm_margin, arm_margin_z, ee_margin = margins
    t_arm = np.clip(((cx - base[0]) * along[0] + (cy - base[1]) * along[1]) / reach, 0.0, 1.0)
    out = []
    for t, grow, grow_z, z_low in ((t_arm, arm_margin, arm_margin_z, z_arm), (np.ones_like(cx), ee_margin,
                                                                                ee_margin, z_arm - arm.a3)):
        qx, qy = base[0] + t * reach * along[0], base[1] + t * reach * along[1]
        dx, dy = qx - cx, qy - cy
        centre = np.maximum(np.hypot(dx, dy), 1e-12)
        radial = centre - (radius + grow)
        vertical = z_low - (height + grow_z)
        a, b = np.maximum(radial, 0.0), np.maximum(vertical, 0.0)
        inside = (radial <= 0) & (vertical <= 0)
        d = np.where(inside, np.maximum(radial, vertical), np.hypot(a, b))
        # d(closest point)/dq in the top view, at fixed t (envelope theorem).
        dq1 = np.stack([-arm.a2 * s - t * reach * c, arm.a2 * c - t * reach * s])
        dq3 = np.stack([t * along[0], t * along[1]])
        nx, ny = dx / centre, dy / centre
        d_radial = np.stack([nx * dq1[0] + ny * dq1[1], np.zeros_like(cx), nx * dq3[0] + ny * dq3[1]], axis=-1)
        d_vertical = np.tile([0.0, 1.0, 0.0], (len(cx), 1))
        safe = np.where(d > 0, d, 1.0)[:, None]
        d_grad = np.where(inside[:, None], np.where((radial > vertical)[:, None], d_radial, d_vertical),
                          (a[:, None] * d_radial + b[:, None] * d_vertical) / safe)
        out.append((d, d_grad))
    return out


# ---------------------------------------------------------------- the planner
def plan_khatib(scene: Scene, params: KhatibParams | None = None) -> KhatibResult:
    """Descend the field from the scene's start; deterministic (no random choice)."""
    params = params or KhatibParams()
    arm = scene.arm
    begin = time.perf_counter()
    scale = arm.workspace_bounds().r_outer
    units = np.array([scale, 1.0, 1.0])
    limits = arm.limits[:3]
    obstacles = scene.obstacle_array
    q = arm.ik(scene.start)
    goal_q = arm.ik(scene.goal)
    path = [q]
    best, since_best = math.inf, 0
    status, message = KhatibStatus.STEP_LIMIT, f"{params.max_steps} steps taken"
    for _ in range(params.max_steps):
        gap = float(np.linalg.norm(arm.fk(q) - scene.goal))
        if gap <= params.step:
            if _clear(arm, q, goal_q, obstacles, params.margins):
                path.append(goal_q)
                status, message = KhatibStatus.REACHED, ""
            else:
                status, message = KhatibStatus.BLOCKED, "the last motion onto the goal meets an obstacle"
            break
        if gap < best - 1.0:
            best, since_best = gap, 0
        else:
            since_best += 1
            if since_best >= params.stall_window:
                status, message = KhatibStatus.LOCAL_MINIMUM, f"no progress in {params.stall_window} steps"
                break
        direction = -gradient(arm, q, scene, params) / units  # in u = (q1·R, q2, q3)
        norm = float(np.linalg.norm(direction))
        if not norm > 0:
            status, message = KhatibStatus.LOCAL_MINIMUM, "zero gradient"
            break
        nxt = np.clip(q + params.step * direction / norm / units, limits[:, 0], limits[:, 1])
        if len(obstacles) and collision.body_hits(arm, np.append(nxt, 0.0), obstacles, *params.margins).any():
            status, message = KhatibStatus.BLOCKED, "the next step meets an obstacle grown by the margins"
            break
        q = nxt
        path.append(q)
    joints = np.column_stack([np.array(path), np.zeros(len(path))])
    return KhatibResult(status, arm.fk(joints), joints, time.perf_counter() - begin, message)


def _clear(arm: Arm, q0, q1, obstacles: np.ndarray, margins) -> bool:
    if not len(obstacles):
        return True
    ends = np.array([np.append(q0, 0.0), np.append(q1, 0.0)])
    samples, _ = collision.motion_samples(arm, ends, min(margins))
    return not collision.body_hits(arm, samples, obstacles, *margins).any()


# ---------------------------------------------------------------- tuning
def tune(scenes: list[Scene], etas=ETA_GRID, rho0s=RHO0_GRID, base: KhatibParams | None = None) -> list[dict]:
    """Every (η, ρ0) of the grid on ``scenes``: reached count and median time, best first."""
    base = base or KhatibParams()
    rows = []
    for eta in etas:
        for rho0 in rho0s:
            params = KhatibParams(**{**base.__dict__, "eta": float(eta), "rho0": float(rho0)})
            results = [plan_khatib(scene, params) for scene in scenes]
            rows.append({"eta": float(eta), "rho0": float(rho0),
                         "reached": sum(r.status is KhatibStatus.REACHED for r in results),
                         "scenes": len(scenes),
                         "time_median_ms": float(np.median([r.seconds for r in results])) * 1e3})
    rows.sort(key=lambda r: (-r["reached"], r["time_median_ms"]))
    return rows
