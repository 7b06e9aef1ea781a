"""OMPL's RRT-Connect on cylplan's arm and obstacles (PyPI ``ompl``, the optional ``bench`` extra).

The state is (q1·R, q2, q3): q1 in radians times the workspace's outer
radius R is millimetres of arc, so a motion-check step means about the same
body travel on every joint (in radians beside millimetres, OMPL's default
resolution let simplified paths through obstacles). q4 is held at 0: it turns
the gripper about its own vertical axis and moves no point of the body model.
A state is valid when the joints are within their limits and
``collision.body_hits`` at the planner's margins finds nothing (``validity``). The returned
path (simplified) is interpolated in joint space so that no body point moves
more than ``interpolation_step`` mm between sets, then its points are
``arm.fk`` of the joints: verify and the length measure see the path the
joints actually trace.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import collision
from ..arm import Arm
from ..errors import ParameterError
from ..planner import PlannerParams
from ..scene import Scene

#: Motion-check resolution (a fraction of the state space's extent) at which verify finds no collision:
#: about 4.9 mm of scaled joint travel for the default arm, so a body point moves under 8.5 mm between checks,
#: less than twice the smallest margin (5 mm).
STRICT_RESOLUTION = 0.002
INSTALL_HINT = "pip install -r requirements-bench.txt (OMPL's Python bindings, PyPI ompl)"


@dataclass(frozen=True)
class RRTParams:
    """RRT-Connect's settings."""

    time_limit: float = 5.0         #: s, OMPL's solve time
    resolution: float | None = None  #: fraction of the space's extent between motion checks; None: OMPL's default
    simplify: bool = True           #: OMPL's path simplification (shortcutting, smoothing)
    interpolation_step: float = 2.0  #: mm, largest body motion between two returned joint sets
    margins: tuple[float, float, float] = field(default_factory=lambda: PlannerParams().margins)  #: (F, F_z, F_ee)

    def __post_init__(self):
        if isinstance(self.time_limit, bool) or not isinstance(self.time_limit, (int, float)) \
                or not 0.01 <= self.time_limit <= 3600:
            raise ParameterError("time_limit", self.time_limit, "must be a number of seconds in [0.01, 3600]")
        if self.resolution is not None and (isinstance(self.resolution, bool)
                                            or not isinstance(self.resolution, (int, float))
                                            or not 1e-5 <= self.resolution <= 0.5):
            raise ParameterError("resolution", self.resolution, "must be None (OMPL's default) or in [1e-5, 0.5]")
        if not isinstance(self.simplify, bool):
            raise ParameterError("simplify", self.simplify, "must be True or False")
        if isinstance(self.interpolation_step, bool) or not isinstance(self.interpolation_step, (int, float)) \
                or not 0.1 <= self.interpolation_step <= 100:
            raise ParameterError("interpolation_step", self.interpolation_step, "must be a number of mm in [0.1, 100]")
        if len(self.margins) != 3 or not all(isinstance(m, (int, float)) and 0 <= m <= 1000 for m in self.margins):
            raise ParameterError("margins", self.margins, "must be three numbers of mm (F, F_z, F_ee) in [0, 1000]")


@dataclass(frozen=True)
class RRTResult:
    status: str            #: "reached", or OMPL's status in snake case ("timeout", "approximate_solution", …)
    points: np.ndarray
    joints: np.ndarray
    seconds: float         #: solve, simplification and interpolation
    message: str = ""


def available() -> bool:
    """Can OMPL's Python bindings be imported?"""
    try:
        import ompl.geometric  # noqa: F401
    except ImportError:
        return False
    return True


def arc_scale(arm: Arm) -> float:
    """mm of arc per radian of q1: the workspace's outer radius."""
    return arm.workspace_bounds().r_outer


def validity(arm: Arm, obstacle_array: np.ndarray, margins) -> "callable":
    """The test OMPL asks of a state, on joints [q1, q2, q3(, q4)]: within the limits and no body hit.

    The body test is ``collision.body_hits`` at ``margins``, in its scalar
    form (``body_one``/``body_hits_one``, the same model; compiled, about 13×
    cheaper per call than the array form), so RRT-Connect's time is not
    spent in numpy's per-call overhead.
    """
    geometry = arm.geometry
    low, high = arm.limits[:3, 0].tolist(), arm.limits[:3, 1].tolist()
    rows = [tuple(float(v) for v in row) for row in np.asarray(obstacle_array, dtype=float).reshape(-1, 4)]
    arm_margin, arm_margin_z, ee_margin = (float(m) for m in margins)

    def valid(q) -> bool:
        q1, q2, q3 = float(q[0]), float(q[1]), float(q[2])
        if not (low[0] <= q1 <= high[0] and low[1] <= q2 <= high[1] and low[2] <= q3 <= high[2]):
            return False
        body = collision.body_one(geometry, q1, q2, q3)
        return not any(collision.body_hits_one(body, row, arm_margin, arm_margin_z, ee_margin) for row in rows)
    return valid


def plan_rrt_connect(scene: Scene, params: RRTParams | None = None, seed: int = 0) -> RRTResult:
    """Plan with RRT-Connect; raises ``ImportError`` when OMPL is not installed (see ``available``)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    params = params or RRTParams()
    arm = scene.arm
    scale = arc_scale(arm)
    # OMPL seeds one process-wide generator, and only before its first sample: the seed decides the first
    # solve in a process and is ignored (OMPL's complaint silenced) afterwards.
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # OMPL refuses 0
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i, factor in enumerate((scale, 1.0, 1.0)):
        bounds.setLow(i, float(arm.limits[i, 0]) * factor)
        bounds.setHigh(i, float(arm.limits[i, 1]) * factor)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    valid = validity(arm, scene.obstacle_array, params.margins)
    setup.setStateValidityChecker(lambda s: valid((s[0] / scale, s[1], s[2])))
    if params.resolution is not None:
        setup.getSpaceInformation().setStateValidityCheckingResolution(params.resolution)
    ends = []
    for point in (scene.start, scene.goal):
        q = arm.ik(point)
        state = space.allocState()
        state[0], state[1], state[2] = float(q[0]) * scale, float(q[1]), float(q[2])
        ends.append(state)
    setup.setStartAndGoalStates(ends[0], ends[1])
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    begin = time.perf_counter()
    status = setup.solve(float(params.time_limit))
    exact = setup.haveExactSolutionPath()
    if not setup.haveSolutionPath():
        return RRTResult(_snake(status), np.zeros((0, 3)), np.zeros((0, 4)), time.perf_counter() - begin)
    if params.simplify and exact:
        setup.simplifySolution()
    path = setup.getSolutionPath()
    rows = np.array([[path.getState(k)[0] / scale, path.getState(k)[1], path.getState(k)[2]]
                     for k in range(path.getStateCount())])
    joints = densify(arm, rows, params.interpolation_step)
    if exact:  # OMPL's states are the IK's to rounding: the ends are the scene's exact start and goal sets
        joints[0, :3], joints[-1, :3] = arm.ik(scene.start), arm.ik(scene.goal)
    seconds = time.perf_counter() - begin
    points = arm.fk(joints)
    return RRTResult("reached" if exact else _snake(status), points, joints, seconds)


def densify(arm: Arm, joints3: np.ndarray, step: float) -> np.ndarray:
    """(M, 4) joint sets along the joint-space polyline ``joints3`` (N, 3), no body point moving more than ``step``."""
    if len(joints3) < 2:
        return np.column_stack([joints3, np.zeros(len(joints3))])
    four = np.column_stack([joints3, np.zeros(len(joints3))])
    samples, _ = collision.motion_samples(arm, four, step)
    return samples


def _snake(status) -> str:
    text = str(status).strip().lower()
    return "_".join(part for part in text.replace("-", " ").split() if part) or "unknown"


def strict_resolution_note(arm: Arm) -> str:
    """What ``STRICT_RESOLUTION`` means for ``arm``: mm of scaled joint travel between motion checks."""
    limits = arm.limits[:3]
    extent = math.sqrt(((limits[0, 1] - limits[0, 0]) * arc_scale(arm)) ** 2
                       + (limits[1, 1] - limits[1, 0]) ** 2 + (limits[2, 1] - limits[2, 0]) ** 2)
    return f"{STRICT_RESOLUTION} of the space's extent = {STRICT_RESOLUTION * extent:.1f} mm between motion checks"
