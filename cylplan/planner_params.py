"""The planner's parameters (§6): one frozen dataclass, every value checked against its bounds.

``PlannerParams`` holds every gain, margin, step and budget of a run, with its
unit; ``PARAMETER_BOUNDS`` says what each may be, so that every run ends in
bounded time and memory whatever is chosen. A value out of bounds is a
``ParameterError`` naming the field, the value and the rule.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, fields
from typing import Final

from .arm import Arm
from .errors import ParameterError, shown
from .scene import Scene
from .units import to_radians

#: (smallest, largest) value of each parameter: every run ends, in bounded time and memory, whatever is chosen.
#: Lengths in mm. A parameter's default always lies well inside.
PARAMETER_BOUNDS: Final = {
    "rho": (0.0, 10_000.0), "alpha_near": (0.05, 1000.0), "alpha_far": (0.05, 1000.0), "k_rep": (0.0, 1e6),
    "ee_margin": (0.0, 1000.0), "arm_margin": (0.0, 1000.0), "arm_margin_z": (0.0, 1000.0),
    "q2_step": (0.05, 1000.0), "cone_half_angle": (0.0, math.pi), "max_steps": (1, 100_000),
    "stall_window": (1, 100_000), "max_escapes": (0, 1000), "sweep_spacing": (0.1, 100.0),
    "sweep_margin": (0.0, 1000.0), "vg_t_step": (1e-4, 1.0), "vg_random_tries": (1, 1000),
    "paper_q2_tries": (1, 1000), "bridge_iterations": (0, 100_000), "time_budget": (0.001, 3600.0),
}
#: Largest number of q2 heights the lift search may try (q2's range / q2_step).
MAX_Q2_TRIES: Final = 2000
#: Largest number of virtual-goal candidates × obstacles measured at once.
MAX_VG_ELEMENTS: Final = 5_000_000
#: Seeds: whole numbers in [0, MAX_SEED].
MAX_SEED: Final = 2**128 - 1


def check_seed(seed: object) -> int:
    """``seed`` as an int, or a ``ParameterError``: a whole number in [0, 2**128 - 1] (numpy takes no negative seed)."""
    if isinstance(seed, bool) or not hasattr(type(seed), "__index__"):
        raise ParameterError("seed", shown(seed), "must be a whole number")
    value = operator.index(seed)  # type: ignore[arg-type]
    if not 0 <= value <= MAX_SEED:
        raise ParameterError("seed", shown(value), "must lie in [0, 2**128 - 1]")
    return value


@dataclass(frozen=True)
class PlannerParams:
    """Every planner parameter, with its unit. Lengths in mm, angles in radians."""

    mode: str = "corrected"        #: "corrected" or "paper"
    rho: float = 60.0              #: mm, influence distance of an obstacle (eq. 8)
    alpha_near: float = 2.0        #: mm, step within rho of an obstacle (eq. 12's 0.2, read in cm)
    alpha_far: float = 12.0        #: mm, step elsewhere (eq. 12's 1.2, read in cm)
    k_rep: float = 1.0             #: gain of the corrected repel weight k_rep·(rho/D_a − 1)
    ee_margin: float = 5.0         #: mm, F_ee: end effector and gripper drop clearance
    arm_margin: float = 10.0       #: mm, F of R_Ovi = R_i + F (eq. 20): horizontal arm clearance
    arm_margin_z: float = 10.0     #: mm, F_z: clearance of the arm over an obstacle's top (not in the paper)
    q2_step: float = 5.0           #: mm, u of eq. (21)
    cone_half_angle: float = float(to_radians(60.0))  #: rad, gamma_h of eq. (22)
    max_steps: int = 5000          #: steps before STEP_LIMIT
    stall_window: int = 40         #: steps without getting closer to the target that count as a stall
    escape: bool = True            #: escape local minima through waypoints (corrected mode)
    max_escapes: int = 8           #: escape waypoints before the bridge (or LOCAL_MINIMUM without one)
    sweep_spacing: float = 2.0     #: mm, largest body motion between two samples of a motion check
    sweep_margin: float = 1.5      #: mm, clearance demanded at those samples (> sweep_spacing/2)
    vg_t_step: float = 0.02        #: step of t_m along m→B (eq. 25)
    vg_random_tries: int = 40      #: new midpoints tried by eq. (27)
    paper_q2_tries: int = 100      #: m of eq. (21) in paper mode
    bridge_iterations: int = 10000  #: RRT-Connect iterations of the joint-space bridge where the field fails (0: none)
    shortcut: bool = True          #: shorten the finished path by proven-clear straight lines (corrected mode)
    time_budget: float = 0.5       #: s of the planning thread's CPU time before TIME_LIMIT (the path so far)

    def __post_init__(self):
        if not isinstance(self.mode, str) or self.mode not in ("corrected", "paper"):
            raise ParameterError("mode", self.mode, 'must be "corrected" or "paper"')
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "mode":
                continue
            if f.name in ("escape", "shortcut"):
                if not isinstance(value, bool):
                    raise ParameterError(f.name, value, "must be True or False")
                continue
            if f.type in ("int", int):
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ParameterError(f.name, shown(value), "must be a whole number (a count)")
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f.name, shown(value), "must be a finite number")
            low, high = PARAMETER_BOUNDS[f.name]
            if isinstance(value, float) and not math.isfinite(value):
                raise ParameterError(f.name, value, "must be a finite number")
            if not low <= value <= high:  # ints compared exactly, before any float conversion
                raise ParameterError(f.name, shown(value), f"must lie in [{low:g}, {high:g}] (the planner's budget)")
            if value == 0 and f.name not in ("k_rep", "arm_margin", "arm_margin_z", "ee_margin", "max_escapes",
                                                 "bridge_iterations"):
                raise ParameterError(f.name, value, "must be > 0")
        if self.alpha_near > self.alpha_far:
            raise ParameterError("alpha_near", self.alpha_near, f"must not exceed alpha_far ({self.alpha_far})")
        if self.sweep_margin <= self.sweep_spacing / 2:
            raise ParameterError("sweep_margin", self.sweep_margin,
                                 f"must exceed sweep_spacing/2 = {self.sweep_spacing / 2} or motions could graze")
        if self.cone_half_angle > math.pi:
            raise ParameterError("cone_half_angle", self.cone_half_angle, "must be at most pi radians")

    def replace(self, **changes) -> "PlannerParams":
        """A copy with some parameters changed, validated again."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return PlannerParams(**values)

    @property
    def margins(self) -> tuple[float, float, float]:
        """(F, F_z, F_ee), the order ``collision.body_hits`` takes them."""
        return (self.arm_margin, self.arm_margin_z, self.ee_margin)

    def check_for(self, scene: Scene, arm: Arm) -> None:
        """The bounds that depend on the arm and the scene: every search the planner runs stays bounded.

        q2's lift search tries at most ``MAX_Q2_TRIES`` heights; the virtual-goal
        search measures at most ``MAX_VG_ELEMENTS`` candidate–obstacle pairs at
        once (the default step is always allowed).
        """
        q2_range = arm.q2_limits[1] - arm.q2_limits[0]
        if self.q2_step < q2_range / MAX_Q2_TRIES:
            raise ParameterError("q2_step", self.q2_step,
                                 f"must be at least q2's range / {MAX_Q2_TRIES} = {q2_range / MAX_Q2_TRIES:.4g} mm "
                                 f"for this arm (the lift search tries every multiple)")
        obstacles = max(1, len(scene.obstacles))
        smallest = min(0.02, max(PARAMETER_BOUNDS["vg_t_step"][0], obstacles / MAX_VG_ELEMENTS))
        if self.vg_t_step < smallest:
            raise ParameterError("vg_t_step", self.vg_t_step,
                                 f"must be at least {smallest:.4g} with {len(scene.obstacles)} obstacles "
                                 f"(1/vg_t_step candidates are tested against every obstacle at once)")
