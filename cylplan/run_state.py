"""The state of one planning run (§6): the poses taken, the targets ahead, the trace, and the bounds that skip far obstacles.

Every module of the planner's loop reads and extends one ``RunState``: the
field's step (``corrected_step``, ``paper_step``), the escapes (``escapes``),
the bridge and shortcut pass (``postpass``). Poses are kept as plain tuples
(the inner loop's currency) and become arrays in ``planner.plan``.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from . import collision
from .arm import Arm, ArmGeometry
from .budget import Budget
from .collision import Joints, Row, Vec3, distance3
from .planner_params import PlannerParams
from .plans import Trace
from .scene import Scene


class RunState:
    """The state of one planning run.

    Poses are kept as plain tuples (the inner loop's currency) and become
    arrays in ``plan``. Per obstacle the run also keeps lower bounds on its
    distance from P_h and from the arm body (``Bounds``), carried along by two
    odometers: a bound far beyond the margins rules the obstacle out of a
    step's tests, and an exact distance is computed only where a bound comes
    close. Every pose and every step taken is the one the exact tests would
    take (``cull=False`` computes everything, and a test compares the two).
    """

    def __init__(self, scene: Scene, arm: Arm, params: PlannerParams, seed: int, cull: bool = True,
                 cancel: object = None):
        self.scene, self.arm, self.params, self.seed = scene, arm, params, seed
        self.geometry: ArmGeometry = arm.geometry
        self._rng: np.random.Generator | None = None
        self.obstacles = scene.obstacle_array
        self.rows: list[Row] = [(float(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in self.obstacles]
        self.paper: bool = params.mode == "paper"
        self.cull: bool = cull
        self.points: list[Vec3] = []
        self.q: list[Joints] = []
        self.trace = Trace()
        self.virtual_goals: list[np.ndarray] = []
        self.targets: list[tuple[Vec3, str]] = []
        self.used_waypoints: list[np.ndarray] = []
        self.steps: int = 0
        self.escapes: int = 0
        self.bridge_poses: int = 0
        self.clearance_of_last: float = 0.0  # clearance the last pose is known to keep (the start: none known)
        self.pending_events: list[str] = []
        self.proofs_tried: list[float] = []  # mm: resolutions at which no_path already failed (it cannot change)
        margins = params.margins
        self.margins: tuple[float, float, float] = margins
        # The parameters the inner loop reads, as typed attributes (PlannerParams is a plain Python class).
        self.rho: float = params.rho
        self.ee_margin: float = params.ee_margin
        self.cone_half_angle: float = params.cone_half_angle
        self.k_rep: float = params.k_rep
        self.alpha_near: float = params.alpha_near
        self.alpha_far: float = params.alpha_far
        self.sweep_margin: float = params.sweep_margin
        self.sweep_spacing: float = params.sweep_spacing
        self.q2_step: float = params.q2_step
        self.max_steps: int = params.max_steps
        self.stall_window: int = params.stall_window
        self.hit_reach: float = collision.hit_reach(margins[0], margins[1], margins[2])
        self.least_margin: float = min(margins)
        self.ee_bounds = Bounds(len(self.rows), cull)
        self.body_bounds = Bounds(len(self.rows), cull)
        self.ee_odometer: float = 0.0    # how far P_h may have moved since the start, along every pose visited
        self.body_odometer: float = 0.0  # how far any body point may have moved, every pose evaluated counted
        self.budget = Budget(params.time_budget, cancel)  # last: the clock starts when the run is ready

    @property
    def rng(self) -> np.random.Generator:
        """The run's random generator, from ``seed``; made on first use (most plans draw nothing)."""
        if self._rng is None:
            self._rng = np.random.default_rng(self.seed)
        return self._rng

    def saturate(self, point: Vec3) -> tuple[Vec3, Joints]:
        """Field-pushed points can leave W anywhere; the paper never handles it: saturate the joints.

        Returns the point and its joints (q1, q2, q3).
        """
        g = self.geometry
        q_ik = g.ik_one(point[0], point[1], point[2])
        q = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
        return g.fk_one(q[0], q[1], q[2]), q

    def append(self, point: Vec3, q: Joints, body_odometer: float = -1.0) -> None:
        """Add a pose: P_h and (q1, q2, q3) as float tuples, and advance the odometers to it.

        ``body_odometer`` is the body odometer at the new pose when the caller
        has counted it; by default (-1) the motion from the last pose is added.
        """
        if self.points:
            self.ee_odometer += distance3(point, self.points[-1])
            if body_odometer < 0.0:
                body_odometer = self.body_odometer + collision.max_body_motion_one(self.geometry, self.q[-1], q)
            self.body_odometer = body_odometer
        self.points.append(point)
        self.q.append(q)

    def distance_to_target(self) -> float:
        t, h = self.targets[-1][0], self.points[-1]
        return distance3(t, h)

    def record(self, p_h, target, attract, repels, resultant, alpha: float, selected) -> None:
        # Tuples only: the garbage collector stops tracking tuples of plain values, lists it scans forever.
        self.trace.rows.append((self.steps, p_h, target, attract, tuple(repels), resultant, alpha, tuple(selected),
                                tuple(self.pending_events)))
        self.pending_events = []

    def event(self, event: str) -> None:
        """Add an event to the last step's record (a plan that took no step has none: its message tells)."""
        if not self.trace.rows:
            return
        row = self.trace.rows[-1]
        self.trace.rows[-1] = row[:8] + (row[8] + (event,),)


class DeferredRng:
    """The run's generator, made only when the virtual-goal search draws from it (most searches never do)."""

    def __init__(self, run: RunState):
        self.run = run

    def uniform(self, low: float, high: float) -> float:
        return float(self.run.rng.uniform(low, high))


PARK_SLACK: Final = 60.0  # mm: how far beyond a query's reach an obstacle must be to be parked


class Bounds:
    """Lower bounds on the distance from a moving thing (P_h, or the arm body) to each obstacle.

    Each distance is stored as measured + the thing's odometer then; as no
    point moves farther than the odometer counts, stored − odometer bounds the
    distance now. As in a Verlet list, obstacles far beyond any query are
    parked and looked at again only when the odometer nears the closest of
    them. With ``cull`` false every obstacle is a suspect and all is measured.
    """

    def __init__(self, count: int, cull: bool = True):
        self.stored: list[float] = [-math.inf] * count
        self.cull: bool = cull
        self.active: list[int] = list(range(count))
        self.parked_from: float = math.inf  # the smallest stored value among the parked obstacles

    def suspects(self, odometer: float, within: float) -> list[int]:
        """Indices (in order) of the obstacles whose distance may be ≤ ``within`` at ``odometer``."""
        if not self.cull:
            return self.active
        if odometer + within >= self.parked_from:
            limit = odometer + within + PARK_SLACK
            self.active = [i for i, s in enumerate(self.stored) if s <= limit]
            self.parked_from = min([s for s in self.stored if s > limit], default=math.inf)
        stored = self.stored
        return [i for i in self.active if stored[i] - odometer <= within]


def floats(v) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))
