"""Every benchmarked planner behind one call: ``attempt(name, scene, settings, seed)`` → ``Attempt``.

Planners: ``paper`` (``PlannerParams(mode="paper")``), ``field-no-escape``
(the corrected field, ``escape=False``), ``corrected`` (the defaults),
``khatib`` (``bench.khatib``) and OMPL's RRT-Connect at OMPL's default
motion-check resolution (``rrt-connect-default``) and at the strict one where
``verify`` finds no collision (``rrt-connect-strict``). Statuses are kept as
their ``.value`` strings, whatever the planner, so new statuses need no change here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..planner import PlannerParams, plan
from ..scene import Scene
from . import khatib, rrt_connect

PLANNERS = ("paper", "field-no-escape", "corrected", "khatib", "rrt-connect-default", "rrt-connect-strict")
RRT_PLANNERS = ("rrt-connect-default", "rrt-connect-strict")
#: The status a planner gets on every scene when OMPL is not importable.
NOT_INSTALLED = "not_installed"


@dataclass(frozen=True)
class Attempt:
    """What one planner returned for one scene: a status (a string), the path and the time it took."""

    status: str
    points: np.ndarray
    joints: np.ndarray
    seconds: float
    message: str = ""
    cpu_seconds: float = 0.0  #: process CPU time of the call (what a busy machine does not distort)


@dataclass(frozen=True)
class Settings:
    """The parameters of every planner in one run."""

    khatib: khatib.KhatibParams = field(default_factory=khatib.KhatibParams)
    rrt_default: rrt_connect.RRTParams = field(default_factory=rrt_connect.RRTParams)
    rrt_strict: rrt_connect.RRTParams = field(
        default_factory=lambda: rrt_connect.RRTParams(resolution=rrt_connect.STRICT_RESOLUTION))


def check_planner(name: object) -> str:
    if not isinstance(name, str) or name not in PLANNERS:
        raise ParameterError("planner", name, f"must be one of {list(PLANNERS)}")
    return name


def attempt(name: str, scene: Scene, settings: Settings, seed: int) -> Attempt:
    """Run planner ``name`` on ``scene`` with ``seed``; the time is the planner's alone (verify not included)."""
    check_planner(name)
    if name in ("paper", "field-no-escape", "corrected"):
        params = {"paper": PlannerParams(mode="paper"), "field-no-escape": PlannerParams(escape=False),
                  "corrected": PlannerParams()}[name]
        begin, cpu = time.perf_counter(), time.process_time()
        result = plan(scene, params=params, seed=seed)
        seconds = time.perf_counter() - begin
        return Attempt(result.status.value, result.points, result.joints, seconds, result.message,
                       time.process_time() - cpu)
    cpu = time.process_time()
    if name == "khatib":
        result = khatib.plan_khatib(scene, settings.khatib)
        return Attempt(result.status.value, result.points, result.joints, result.seconds, result.message,
                       time.process_time() - cpu)
    if not rrt_connect.available():
        return Attempt(NOT_INSTALLED, np.zeros((0, 3)), np.zeros((0, 4)), 0.0, rrt_connect.INSTALL_HINT)
    params = settings.rrt_default if name == "rrt-connect-default" else settings.rrt_strict
    result = rrt_connect.plan_rrt_connect(scene, params, seed)
    return Attempt(result.status, result.points, result.joints, result.seconds, result.message,
                   time.process_time() - cpu)
