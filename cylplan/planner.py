"""§6 The off-line path mode: one loop over the modules of §3–§5.

Each step: attract toward the current target (eq. 6), find the obstacles in
the cone (eq. 22), predict the end effector's contact with each (eq. 15–17),
add their repel vectors (eq. 7–10), take a step (eq. 11–12), check the arm at
the new point (eq. 18–20) and, if it would collide, lift or drop it with q2
(eq. 21). A virtual goal (eq. 24–27) is inserted first when the straight line
leaves the workspace, and the joint sets are solved at every point (§5-1).

``mode="corrected"`` (the default) uses the corrected equations of each
module and proves every motion clear before taking it; ``mode="paper"`` runs
the printed pipeline with only the unavoidable fixes, to teach the errata. Its
path may run through obstacles; such a plan ends ``Status.COLLIDED``, a status
the corrected mode never returns.

Beyond the paper: the paper claims the vector method has no local minima; it
has (``trap-near-core``). When progress stalls, the corrected planner escapes
through a temporary waypoint around the blocking cylinder (a ring around it,
over its top, or random nearby points, as in Barraquand and Latombe's
randomized path planner), reachable from the stall point in a straight,
proven-clear line. Where the field still reaches a dead end (escapes spent,
or no virtual goal toward the target), a joint-space RRT-Connect bridge
(``bridge``) joins the path the field found to the goal, held to the same
margins and motion proof. A reached path is then shortened by a shortcut pass:
from each corner to the farthest later corner a straight line proven clear by
the same tests replaces the field's way round (``shortcut=False`` keeps the
field's path; the trace always shows the field's steps).

The paper mode keeps its printed pipeline's path whole wherever it goes: a
path that steps outside the joint limits ends ``Status.LEFT_WORKSPACE``.

Speed, without changing a decision: per obstacle, lower bounds on its distance
from P_h and from the arm body rule most obstacles out of each step's tests
(``_Bounds``, a Verlet list), and the trace keeps tuples until it is read.

Step-size unit (eq. 12): the paper's 0.2 and 1.2 have no unit. Read as
centimetres (2 mm near obstacles, 12 mm elsewhere) planning is 6–10× cheaper
than in millimetres and every motion is still proven clear, because the
motion check samples the arm body every 2 mm whatever the step. Read as inches
the steps jump into obstacles (errata item 13).
"""

from __future__ import annotations

import functools
import json
import math
import operator
import pathlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Final, SupportsIndex

import numpy as np
from mypy_extensions import mypyc_attr

from . import bridge, collision, vectors, virtual_goal
from .arm import Arm, ArmGeometry
from .collision import Body, Joints, Row, Vec3, distance3, hypot2
from .errors import FieldError, OutOfWorkspace, ParameterError
from .joints import exact_joint_solve
from .obstacles import contains
from .scene import Scene, json_problem, parse_json, read_text_file, short_path, write_text_file
from .units import to_radians


class Status(str, Enum):
    """How a plan ended."""

    REACHED = "reached"                  # the path ends at the goal
    LOCAL_MINIMUM = "local_minimum"      # progress stalled and no escape worked
    ARM_BLOCKED = "arm_blocked"          # no q2 lift or drop clears the arm, and no escape worked
    NO_VIRTUAL_GOAL = "no_virtual_goal"  # the line leaves W and no proper virtual goal exists
    STEP_LIMIT = "step_limit"            # max_steps taken without reaching the goal
    COLLIDED = "collided"                # paper mode only: its path runs through an obstacle
    LEFT_WORKSPACE = "left_workspace"    # paper mode only: its printed pipeline stepped outside the joint limits


#: (smallest, largest) value of each parameter: every run ends, in bounded time and memory, whatever is chosen.
#: Lengths in mm. A parameter's default always lies well inside.
PARAMETER_BOUNDS: Final = {
    "rho": (0.0, 10_000.0), "alpha_near": (0.05, 1000.0), "alpha_far": (0.05, 1000.0), "k_rep": (0.0, 1e6),
    "ee_margin": (0.0, 1000.0), "arm_margin": (0.0, 1000.0), "arm_margin_z": (0.0, 1000.0),
    "q2_step": (0.05, 1000.0), "cone_half_angle": (0.0, math.pi), "max_steps": (1, 100_000),
    "stall_window": (1, 100_000), "max_escapes": (0, 1000), "sweep_spacing": (0.1, 100.0),
    "sweep_margin": (0.0, 1000.0), "vg_t_step": (1e-4, 1.0), "vg_random_tries": (1, 1000),
    "paper_q2_tries": (1, 1000), "bridge_iterations": (0, 100_000),
}
#: Largest number of q2 heights the lift search may try (q2's range / q2_step).
MAX_Q2_TRIES: Final = 2000
#: Largest number of virtual-goal candidates × obstacles measured at once.
MAX_VG_ELEMENTS: Final = 5_000_000
#: mm: how far the corners the shortcut pass starts from may lie from the path.
SHORTCUT_TOLERANCE: Final = 1.0
#: Straight lines the shortcut pass may test on one path.
MAX_SHORTCUT_TRIES: Final = 2000
#: Random pairs tried when shortening a bridge in joint space (after a greedy pass).
BRIDGE_SHORTCUT_TRIES: Final = 60
#: mm: the bridge's poses lie alpha_far apart, clamped to this range.
BRIDGE_RESOLUTION: Final = (2.0, 50.0)
#: Seeds: whole numbers in [0, MAX_SEED].
MAX_SEED: Final = 2**128 - 1


def _shown(value: object) -> object:
    """A value fit for an error message: huge integers and long texts shortened."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"<integer of {len(str(abs(value))) if value.bit_length() < 14000 else 'thousands of'} digits>"
    text = repr(value)
    return value if len(text) <= 80 else text[:80] + "…"


def check_seed(seed: object) -> int:
    """``seed`` as an int, or a ``ParameterError``: a whole number in [0, 2**128 - 1] (numpy takes no negative seed)."""
    if isinstance(seed, bool) or not hasattr(type(seed), "__index__"):
        raise ParameterError("seed", _shown(seed), "must be a whole number")
    value = operator.index(seed)  # type: ignore[arg-type]
    if not 0 <= value <= MAX_SEED:
        raise ParameterError("seed", _shown(value), "must lie in [0, 2**128 - 1]")
    return value


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: its checks, its errors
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
                    raise ParameterError(f.name, _shown(value), "must be a whole number (a count)")
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f.name, _shown(value), "must be a finite number")
            low, high = PARAMETER_BOUNDS[f.name]
            if isinstance(value, float) and not math.isfinite(value):
                raise ParameterError(f.name, value, "must be a finite number")
            if not low <= value <= high:  # ints compared exactly, before any float conversion
                raise ParameterError(f.name, _shown(value), f"must lie in [{low:g}, {high:g}] (the planner's budget)")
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


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: its checks, its errors
@dataclass(frozen=True)
class StepRecord:
    """One planner step, for the step explorer and for teaching."""

    index: int
    point: np.ndarray           #: P_h before the step
    target: np.ndarray          #: P_g (or the current virtual goal / escape waypoint)
    attract: np.ndarray         #: eq. (6) (unit vector in corrected mode)
    repels: tuple               #: ((obstacle index, vector), …) eq. (7)/(8) or the corrected normal
    resultant: np.ndarray       #: eq. (10)
    alpha: float                #: eq. (12)
    selected: tuple             #: obstacle indices inside the cone (eq. 22); corrected mode: among those within rho + F_ee
    events: tuple = ()          #: "arm collision with obstacle 3: q2 +6u", "virtual goal set", "stall", …


class Trace:
    """``Plan.trace``: one ``StepRecord`` per step, built when it is read.

    The planner keeps each step as a tuple of plain floats; turning every one
    into arrays would cost more than the step itself.
    """

    def __init__(self, rows=None):
        self.rows = rows if rows is not None else []

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[j] for j in range(*k.indices(len(self.rows)))]
        index, point, target, attract, repels, resultant, alpha, selected, events = self.rows[k]
        return StepRecord(index, np.array(point, dtype=float), np.array(target, dtype=float),
                          np.array(attract, dtype=float), tuple((int(i), np.array(v, dtype=float)) for i, v in repels),
                          np.array(resultant, dtype=float), float(alpha), tuple(int(i) for i in selected),
                          tuple(events))

    def __iter__(self):
        return (self[k] for k in range(len(self.rows)))

    def __repr__(self) -> str:
        return f"Trace({len(self.rows)} steps)"

    def __reduce__(self):
        return (Trace, (self.rows,))


Sequence.register(Trace)


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: its checks, its errors
@dataclass
class Plan:
    """The result of ``plan``: a status, the path and its joint sets, and how it was found."""

    status: Status
    points: np.ndarray
    joints: np.ndarray
    virtual_goals: list = field(default_factory=list)
    trace: Trace = field(default_factory=Trace)
    steps: int = 0
    seconds: float = 0.0
    mode: str = "corrected"
    message: str = ""
    escapes: int = 0
    bridge_poses: int = 0  #: poses the joint-space bridge added after the field ended (0: no bridge)

    @property
    def reached(self) -> bool:
        """True when the path ends at the goal."""
        return self.status is Status.REACHED

    @property
    def length(self) -> float:
        """Path length of the end effector, mm."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=-1).sum()) if len(self.points) > 1 else 0.0

    @property
    def events(self) -> list[tuple[int, str]]:
        """(step, event) for every event in the trace."""
        return [(r.index, e) for r in self.trace for e in r.events]

    def to_dict(self) -> dict:
        """PLAN.json as in DESIGN.md."""
        return {
            "status": self.status.value,
            "points": np.round(self.points, 6).tolist(),
            "joints": np.round(self.joints, 9).tolist(),
            "virtual_goals": [np.round(v, 6).tolist() for v in self.virtual_goals],
            "steps": self.steps,
            "seconds": round(self.seconds, 6),
            "mode": self.mode,
            "message": self.message,
        }

    @classmethod
    def from_dict(cls, data: dict) -> "Plan":
        """A plan from PLAN.json's object; every field is checked, and a ``FieldError`` names the one that is wrong.

        ``status``, ``points`` and ``joints`` are required; ``virtual_goals``,
        ``steps``, ``seconds``, ``mode`` and ``message`` are optional; no other
        key is allowed. Numbers must be finite (joint values far outside the
        limits are allowed here: ``verify`` reports them as violations).
        """
        if not isinstance(data, dict):
            raise FieldError("(plan)", _shown(type(data).__name__), "must be a JSON object")
        for key in data:
            if key not in _PLAN_KEYS:
                raise FieldError(str(key)[:60], "(present)", f"is not a PLAN.json key: use one of {sorted(_PLAN_KEYS)}")
        for key in ("status", "points", "joints"):
            if key not in data:
                raise FieldError(key, None, "is required in PLAN.json")
        raw_status = data["status"]
        if not isinstance(raw_status, str) or raw_status not in _STATUS_VALUES:
            raise FieldError("status", _shown(raw_status), f"must be one of {list(_STATUS_VALUES)}")
        points = _array_of_rows(data["points"], 3, "points", "[x, y, z] in mm")
        joints = _array_of_rows(data["joints"], 4, "joints", "[q1 rad, q2 mm, q3 mm, q4 rad]")
        if len(points) != len(joints):
            raise FieldError("joints", len(joints), f"must have one set per point ({len(points)} points)")
        goals = _array_of_rows(data.get("virtual_goals", []), 3, "virtual_goals", "[x, y, z] in mm", _MAX_VIRTUAL_GOALS)
        steps = data.get("steps", 0)
        if isinstance(steps, bool) or not isinstance(steps, int) or not 0 <= steps <= _MAX_PLAN_ROWS:
            raise FieldError("steps", _shown(steps), f"must be a whole number in [0, {_MAX_PLAN_ROWS}]")
        seconds = data.get("seconds", 0.0)
        if (isinstance(seconds, bool) or not isinstance(seconds, (int, float))
                or not 0 <= seconds <= 1e9):  # NaN fails both comparisons
            raise FieldError("seconds", _shown(seconds), "must be a number of seconds in [0, 1e9]")
        mode = data.get("mode", "corrected")
        if not isinstance(mode, str) or mode not in ("corrected", "paper"):
            raise FieldError("mode", _shown(mode), 'must be "corrected" or "paper"')
        message = data.get("message", "")
        if not isinstance(message, str) or len(message) > 10_000:
            raise FieldError("message", _shown(message), "must be a text of at most 10000 characters")
        return cls(status=Status(raw_status), points=points, joints=joints, virtual_goals=list(goals),
                   steps=steps, seconds=float(seconds), mode=mode, message=message)

    def dumps(self) -> str:
        """PLAN.json's text."""
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def save(self, path) -> pathlib.Path:
        """Write PLAN.json to a regular file (``cylplan.scene.write_text_file``): replaced whole or not at all."""
        return write_text_file(path, self.dumps(), "path")

    @classmethod
    def load(cls, path) -> "Plan":
        """Read a PLAN.json written by ``save`` or ``python -m cylplan plan --out``.

        Only a regular file of at most ``MAX_PLAN_BYTES`` is read; integers of
        more than 40 digits are refused unconverted; any problem is a
        ``FieldError``.
        """
        text = read_text_file(path, MAX_PLAN_BYTES, functools.partial(_plan_file_problem, path))
        try:
            data = parse_json(text)
        except ValueError as error:
            raise FieldError("(plan file)", short_path(path),
                             f"must be a readable PLAN.json (valid JSON: {json_problem(error)})") from None
        if not isinstance(data, dict):
            raise FieldError("(plan file)", short_path(path), "must hold a JSON object")
        return cls.from_dict(data)


def _plan_file_problem(path: object, rule: str) -> FieldError:
    return FieldError("(plan file)", short_path(path), f"must be a readable PLAN.json: {rule}")


_PLAN_KEYS: Final = frozenset({"status", "points", "joints", "virtual_goals", "steps", "seconds", "mode", "message"})
_STATUS_VALUES: Final = tuple(s.value for s in Status)
#: Largest PLAN.json read, in bytes, and most rows (points, joint sets) accepted.
MAX_PLAN_BYTES: Final = 64 * 2**20
_MAX_PLAN_ROWS: Final = 1_000_000
_MAX_VIRTUAL_GOALS: Final = 10_000


def _array_of_rows(value: object, width: int, field_name: str, form: str, max_rows: int = _MAX_PLAN_ROWS) -> np.ndarray:
    """A PLAN.json list of rows as an (N, width) float array, or a FieldError naming the row and column."""
    if not isinstance(value, list):
        raise FieldError(field_name, _shown(type(value).__name__), f"must be a list of {form} rows of numbers")
    if len(value) > max_rows:
        raise FieldError(field_name, f"{len(value)} rows", f"must have at most {max_rows} rows")
    for k, row in enumerate(value):
        if not isinstance(row, list) or len(row) != width:
            raise FieldError(f"{field_name}[{k}]", _shown(row if isinstance(row, list) and len(row) < 10 else type(row).__name__),
                             f"must be a row of {width} numbers {form}")
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise FieldError(f"{field_name}[{k}][{j}]", _shown(v), "must be a number")
            if isinstance(v, int) and abs(v) > 10**15:  # bounded before float() could overflow
                raise FieldError(f"{field_name}[{k}][{j}]", _shown(v), "must lie within ±1e15")
            if isinstance(v, float) and not math.isfinite(v):
                raise FieldError(f"{field_name}[{k}][{j}]", v, "must be a finite number")
    if not value:
        return np.zeros((0, width))
    return np.array(value, dtype=float).reshape(len(value), width)


def plan(scene: object, arm: object = None, params: object = None, seed: SupportsIndex = 0) -> Plan:
    """Plan a path for ``scene``: always terminates, with a ``Status``; the same seed gives the same path.

    Parameters outside their bounds (``PARAMETER_BOUNDS``, ``PlannerParams.check_for``)
    and seeds outside [0, 2**128 - 1] raise ``ParameterError``, as does an argument of
    the wrong kind (the arguments are typed ``object`` so that the compiled module's
    own type check does not answer with a bare TypeError first).
    """
    checked_seed = check_seed(seed)
    if not isinstance(scene, Scene):
        raise ParameterError("scene", _shown(scene), "must be a cylplan.Scene (Scene.example(name), Scene.load(path) "
                                                     "or random_scene(seed))")
    if arm is not None and not isinstance(arm, Arm):
        raise ParameterError("arm", _shown(arm), "must be a cylplan.Arm or None (then the scene's arm)")
    if params is not None and not isinstance(params, PlannerParams):
        raise ParameterError("params", _shown(params), "must be a cylplan.PlannerParams or None (the defaults)")
    the_arm = arm if isinstance(arm, Arm) else scene.arm
    the_params = params if isinstance(params, PlannerParams) else PlannerParams()
    the_params.check_for(scene, the_arm)
    return _plan(scene, the_arm, the_params, checked_seed, cull=True)


def _plan(scene: Scene, arm: Arm, params: PlannerParams, seed: int, cull: bool) -> Plan:
    """``plan``; with ``cull=False`` every test is computed, none ruled out by a distance bound."""
    started = time.perf_counter()
    run = _Run(scene, arm, params, seed, cull)
    status, message = run.execute()
    if not run.paper:
        status, message = run.complete(status, message)
    points = np.array(run.points)
    try:
        joints = exact_joint_solve(arm, points)  # §5-1: the exact solve, not eq. (28)-(30)
    except OutOfWorkspace:  # only the printed pipeline steps outside W: its path is kept for study
        status, message, joints = _left_workspace(arm, points)
    status, message, points, joints = _guard(arm, scene, params, status, message, points, joints)
    return Plan(status=status, points=points, joints=joints, virtual_goals=run.virtual_goals,
                trace=run.trace, steps=run.steps, seconds=time.perf_counter() - started,
                mode=params.mode, message=message, escapes=run.escapes, bridge_poses=run.bridge_poses)


def field_at(scene: Scene, p_h, target=None, params: PlannerParams | None = None,
             seed: SupportsIndex = 0) -> StepRecord:
    """The vectors of one planner step taken at ``p_h`` toward ``target`` (default: the goal), as a ``StepRecord``.

    Runs exactly the step the planner runs (paper or corrected, per
    ``params.mode``); nothing is planned beyond it. For the explorers.
    """
    params = params or PlannerParams()
    p_h = np.asarray(p_h, dtype=float)
    target = scene.goal if target is None else np.asarray(target, dtype=float)
    params.check_for(scene, scene.arm)
    run = _Run(scene, scene.arm, params, check_seed(seed))
    run._append(_floats(p_h), _floats(scene.arm.ik(p_h)))
    run.steps = 1
    if params.mode == "paper":
        run._paper_step(_floats(target))
    else:
        run._corrected_step(_floats(target))
    return run.trace[-1]


def _left_workspace(arm: Arm, points: np.ndarray) -> tuple[Status, str, np.ndarray]:
    """The paper mode's end where its pipeline left W: the status, which point and why, and unclipped joints."""
    outside = np.flatnonzero(~arm.in_workspace(points))
    k = int(outside[0]) if len(outside) else 0
    bounds = [name for name, mask in arm.violations(points[k]) if bool(mask)]
    joints = np.zeros((len(points), 4))
    joints[:, :3] = arm.ik(points, check=False)  # beyond the limits where the pipeline went: verify shows them
    return (Status.LEFT_WORKSPACE,
            f"the paper's pipeline left the workspace at point {k} ({', '.join(bounds) or 'a joint limit'})", joints)


def _guard(arm, scene, params, status, message, points, joints):
    """Last line of defence: check every motion of the finished path at zero margin.

    The corrected mode proves each motion clear before taking it, so this never
    trips there; if it ever did, the path is cut before the first bad motion.
    The paper mode's path is kept whole and marked COLLIDED, to be studied.
    """
    obstacle_array = scene.obstacle_array
    if len(points) < 2 or len(obstacle_array) == 0:
        return status, message, points, joints
    k = collision.first_motion_hit(arm, joints, obstacle_array, margin=0.0, spacing=0.5)
    if k is None:
        return status, message, points, joints
    if params.mode == "paper":
        if status is Status.LEFT_WORKSPACE:
            return status, f"{message}; its path also runs through an obstacle at step {k}", points, joints
        return Status.COLLIDED, f"the paper's path runs through an obstacle at step {k}", points, joints
    return Status.ARM_BLOCKED, f"safety guard cut the path before motion {k}", points[: k + 1], joints[: k + 1]


class _Run:
    """The state of one planning run.

    Poses are kept as plain tuples (the inner loop's currency) and become
    arrays in ``plan``. Per obstacle the run also keeps lower bounds on its
    distance from P_h and from the arm body (``_Bounds``), carried along by two
    odometers: a bound far beyond the margins rules the obstacle out of a
    step's tests, and an exact distance is computed only where a bound comes
    close. Every pose and every step taken is the one the exact tests would
    take (``cull=False`` computes everything, and a test compares the two).
    """

    def __init__(self, scene: Scene, arm: Arm, params: PlannerParams, seed: int, cull: bool = True):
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
        self.ee_bounds = _Bounds(len(self.rows), cull)
        self.body_bounds = _Bounds(len(self.rows), cull)
        self.ee_odometer: float = 0.0    # how far P_h may have moved since the start, along every pose visited
        self.body_odometer: float = 0.0  # how far any body point may have moved, every pose evaluated counted

    @property
    def rng(self) -> np.random.Generator:
        """The run's random generator, from ``seed``; made on first use (most plans draw nothing)."""
        if self._rng is None:
            self._rng = np.random.default_rng(self.seed)
        return self._rng

    # ------------------------------------------------------------ the loop
    def execute(self) -> tuple[Status, str]:
        """The off-line path mode's loop (§6, Fig. 8): step, detect, escape, until a status."""
        start = self.scene.start
        self._append(_floats(start), _floats(self.arm.ik(start)))
        self.targets = [(_floats(self.scene.goal), "goal")]
        if not self._ensure_line_in_workspace():
            return Status.NO_VIRTUAL_GOAL, "the straight line leaves the workspace and no proper virtual goal was found"
        best, since_best = self._distance_to_target(), 0
        p = self.params
        while self.steps < self.max_steps:
            target, kind = self.targets[-1]
            if self.points[-1] == target:  # already there (start == goal, or a waypoint hit exactly)
                outcome = "arrived"
            else:
                self.steps += 1
                outcome = self._paper_step(target) if self.paper else self._corrected_step(target)
            if outcome == "arrived":
                self.targets.pop()
                if not self.targets:
                    return Status.REACHED, "goal reached"
                self.pending_events.append(f"{kind} reached")
                if not self._ensure_line_in_workspace():
                    return Status.NO_VIRTUAL_GOAL, "no proper virtual goal toward the next target"
                best, since_best = self._distance_to_target(), 0
                continue
            distance = self._distance_to_target()
            if distance < best - 0.5 * self.alpha_near:
                best, since_best = distance, 0
            else:
                since_best += 1
            if outcome == "blocked" or since_best >= self.stall_window:
                reason = "arm blocked" if outcome == "blocked" else "stall"
                self.pending_events.append(reason)
                if self.paper or not p.escape or self.escapes >= p.max_escapes or not self._escape():
                    status = Status.ARM_BLOCKED if outcome == "blocked" else Status.LOCAL_MINIMUM
                    return status, f"{reason} at step {self.steps} after {self.escapes} escapes"
                best, since_best = self._distance_to_target(), 0
        return Status.STEP_LIMIT, f"{self.max_steps} steps taken without reaching the goal"

    # ------------------------------------------- beyond the paper: completion
    def complete(self, status: Status, message: str) -> tuple[Status, str]:
        """Bridge a failed field to the goal (``bridge``), then shorten a reached path (corrected mode).

        The bridge answers the field's dead ends (a local minimum, a blocked
        arm, no virtual goal), not a spent ``max_steps`` budget, and runs only
        with ``escape`` on: ``escape=False`` is the bare field, as the paper
        describes it.
        """
        p = self.params
        dead_end = status in (Status.LOCAL_MINIMUM, Status.ARM_BLOCKED, Status.NO_VIRTUAL_GOAL)
        if dead_end and p.escape and p.bridge_iterations > 0:  # not STEP_LIMIT: that is the caller's budget
            poses = self._bridge()
            self.bridge_poses = poses
            if poses:
                self._event(f"field ended {status.value}: joint-space bridge of {poses} poses to the goal")
                message = f"goal reached through a joint-space bridge after the field ended {status.value} ({message})"
                status = Status.REACHED
            else:
                message += self._goal_out_of_reach()
        if status is Status.REACHED and p.shortcut:
            made = self._shortcut()
            if made:
                self._event(f"shortcut pass: {made} straight line(s)")
        return status, message

    def _goal_out_of_reach(self) -> str:
        """Why no proven motion can end at the goal, when that is why ("" otherwise).

        The scene admits a goal that merely clears the obstacles; the motion
        proof demands ``sweep_margin`` at every pose of a motion, its last included.
        """
        g, margin = self.geometry, self.sweep_margin
        goal = self.scene.goal
        q = g.ik_one(float(goal[0]), float(goal[1]), float(goal[2]))
        body = collision.body_one(g, q[0], q[1], q[2])
        for i, row in enumerate(self.rows):
            if collision.body_hits_one(body, row, margin, margin, margin):
                return (f"; the arm at the goal is within sweep_margin = {margin:g} mm of obstacle {i}, "
                        f"so no proven motion can end there: move the goal away from it")
        return ""

    def _bridge(self) -> int:
        """Join the field's path to the goal by RRT-Connect in joint space; the poses added (0: none found).

        The bridge may leave from any pose the field visited (its whole path
        seeds RRT-Connect's start tree); the field's path is kept up to there.
        """
        goal = self.scene.goal
        q_goal = self.arm.ik(goal)
        proof = bridge.Proof(self.margins, self.sweep_margin, self.sweep_spacing)
        chain = np.array(self.q)
        # Poses one field step apart, within bounds that keep the bridge's cost and size sane at any alpha_far.
        resolution = min(max(self.alpha_far, BRIDGE_RESOLUTION[0]), BRIDGE_RESOLUTION[1])
        path = bridge.rrt_connect(self.arm, self.obstacles, chain, q_goal, proof, self.rng,
                                  self.params.bridge_iterations, resolution=resolution)
        if path is None:
            return 0
        kept = 1
        while kept < min(len(path), len(chain)) and np.array_equal(path[kept], chain[kept]):
            kept += 1
        self.points, self.q = self.points[:kept], self.q[:kept]
        path = bridge.shortcut_joint_path(self.arm, path[kept - 1:], self.obstacles, proof, self.rng,
                                          BRIDGE_SHORTCUT_TRIES, resolution=resolution)
        dense = bridge.densify(self.arm, path, resolution)
        g = self.geometry
        for row in dense[1:].tolist():
            q: Joints = (float(row[0]), float(row[1]), float(row[2]))
            self.points.append(g.fk_one(q[0], q[1], q[2]))
            self.q.append(q)
        self.points[-1] = _floats(goal)
        return len(dense) - 1

    def _shortcut(self) -> int:
        """Replace runs of the finished path by straight lines, each proven clear; the number of lines.

        The path is reduced to its corners (``_corners``); from each corner the
        farthest later corner joined by a proven line (``_proven_line``) is
        taken, else the path to the next corner is kept as it was. At most
        ``MAX_SHORTCUT_TRIES`` lines are tested.
        """
        points, poses = self.points, self.q
        if len(points) < 3:
            return 0
        corners = _corners(points, SHORTCUT_TOLERANCE)
        out_points: list[Vec3] = [points[0]]
        out_poses: list[Joints] = [poses[0]]
        a, made, tries = 0, 0, 0
        while a < len(corners) - 1:
            line: tuple[list[Vec3], list[Joints]] | None = None
            b = len(corners) - 1
            while b > a + 1 and tries < MAX_SHORTCUT_TRIES:
                tries += 1
                line = self._proven_line(corners[a], corners[b])
                if line is not None:
                    break
                b -= 1
            if line is not None:
                out_points.extend(line[0][1:])
                out_poses.extend(line[1][1:])
                made += 1
                a = b
            else:
                i, j = corners[a], corners[a + 1]
                out_points.extend(points[i + 1: j + 1])
                out_poses.extend(poses[i + 1: j + 1])
                a += 1
        self.points, self.q = out_points, out_poses
        return made

    def _proven_line(self, i: int, j: int) -> tuple[list[Vec3], list[Joints]] | None:
        """Points and poses of the straight line from path point i to j, when it is proven clear; else None.

        The same standard as a field step: poses at most alpha_far apart keep
        the margins, every motion between them passes the motion proof, and the
        line stays in W. The end effector's own line is tested first: cheapest.
        """
        g = self.geometry
        a, b = self.points[i], self.points[j]
        d = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
        for row in self.rows:
            if collision.entry_one(a, d, row, self.ee_margin, self.ee_margin) is not None:
                return None
        if not g.segment_in_workspace(a, b, 2.0):
            return None
        count = max(1, int(math.ceil(math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / self.alpha_far)))
        f, f_z, f_ee = self.margins
        points: list[Vec3] = [a]
        poses: list[Joints] = [self.q[i]]
        for k in range(1, count):
            t = k / count
            q_ik = g.ik_one(a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2])
            q = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
            body = collision.body_one(g, q[0], q[1], q[2])
            for row in self.rows:
                if collision.body_hits_one(body, row, f, f_z, f_ee):
                    return None
            points.append(g.fk_one(q[0], q[1], q[2]))
            poses.append(q)
        points.append(b)
        poses.append(self.q[j])
        margin = self.sweep_margin
        for k in collision.suspect_motions(g, poses, self.rows, collision.hit_reach(margin, margin, margin)):
            if collision.motion_meets(g, poses[k], poses[k + 1], self.rows, margin, self.sweep_spacing):
                return None
        return points, poses

    # ------------------------------------------------------ corrected step
    # The inner loop runs on plain floats (collision.*_one, Arm.geometry): among a
    # handful of obstacles numpy's per-call overhead would cost ten times the maths.
    # Its types are exact so that mypyc can compile it (setup.py); it also runs as is.
    def _corrected_step(self, target: Vec3) -> str:
        a, q_h = self.points[-1], self.q[-1]
        d = (target[0] - a[0], target[1] - a[1], target[2] - a[2])  # attract vector P_h→P_g (eq. 6)
        distance = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        unit = (d[0] / distance, d[1] / distance, d[2] / distance)
        selected: list[int] = []
        repels: list[tuple[int, Vec3]] = []
        contacts: list[float] = []
        rx, ry, rz = unit  # resultant R (eq. 10), starting from the unit attract vector
        reach = self.rho + self.ee_margin  # an obstacle farther than this can neither repel nor shorten the step
        nearest = math.inf
        for i, gap in self._ee_near(a, reach):
            nearest = min(nearest, gap)
            row = self.rows[i]
            if not collision.cone_one(a, d, row, self.cone_half_angle, self.ee_margin):  # eq. (22)
                continue
            selected.append(i)
            entry = collision.entry_one(a, d, row, self.ee_margin, self.ee_margin)  # eq. (15)-(17), exact
            if entry is None:
                continue
            t, normal = entry
            d_a = t * distance  # eq. (9)
            contacts.append(d_a)
            nearest = min(nearest, d_a)
            if d_a <= self.rho:  # corrected eq. (7)-(8): along the normal, weight k_rep(rho/D_a - 1)
                w = self.k_rep * (self.rho / max(d_a, 1e-9) - 1.0)
                repels.append((i, (w * normal[0], w * normal[1], w * normal[2])))
                rx, ry, rz = rx + w * normal[0], ry + w * normal[1], rz + w * normal[2]
        alpha = self.alpha_near if nearest <= self.rho else self.alpha_far  # eq. (12)
        self._record(a, target, unit, repels, (rx, ry, rz), alpha, selected)
        length = math.sqrt(rx * rx + ry * ry + rz * rz)
        q_c: Joints | None = None
        candidate: Vec3 | None = target
        if distance <= alpha and not contacts:
            pass
        elif length < 1e-9:
            self._event("resultant vanished")
            return "stalled"
        else:  # eq. (11) with "+ P_h"
            stepped, q_stepped = self._saturate((a[0] + alpha * rx / length, a[1] + alpha * ry / length,
                                                 a[2] + alpha * rz / length))
            candidate, q_c = self._push_out(stepped, q_stepped)
        if candidate is None:
            return "blocked"
        return self._move_to(q_h, candidate, q_c, candidate == target)

    def _ee_near(self, a: Vec3, within: float) -> list[tuple[int, float]]:
        """(i, distance) of the obstacles within ``within`` of P_h = ``a``, in index order.

        The distance is to the solid cylinder, from above or the side; it moves
        by no more than P_h does, so the bounds kept in ``ee_bounds`` rule most
        obstacles out without measuring them.
        """
        near: list[tuple[int, float]] = []
        stored, odometer = self.ee_bounds.stored, self.ee_odometer
        for i in self.ee_bounds.suspects(odometer, within):
            x, y, radius, height = self.rows[i]
            gap_xy = hypot2(a[0] - x, a[1] - y) - radius
            above = a[2] - height
            gap = hypot2(gap_xy, above) if gap_xy > 0 and above > 0 else max(max(gap_xy, above), 0.0)
            stored[i] = gap + odometer
            if gap <= within:
                near.append((i, gap))
        return near

    def _move_to(self, q_h: Joints, candidate: Vec3, q_c: Joints | None, final: bool) -> str:
        """Take the step to ``candidate``, lifting or dropping q2 first when the arm would collide (eq. 21)."""
        g = self.geometry
        if q_c is None:
            q_ik = g.ik_one(candidate[0], candidate[1], candidate[2])
            q_c = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
        # The target itself was validated at zero margin; the margins are for the way there.
        margins = (0.0, 0.0, 0.0) if final else self.margins
        motion = collision.max_body_motion_one(g, q_h, q_c)
        odometer = self.body_odometer + motion
        body, gaps = self._body_gaps(q_c, odometer, max(self.hit_reach, 0.5 * motion + self.sweep_margin + motion))
        hit = -1
        for i, gap in gaps:
            if (gap <= self.hit_reach or not self.cull) and collision.body_hits_one(
                    body, self.rows[i], margins[0], margins[1], margins[2]):
                hit = i
                break
        if hit >= 0:
            stored = self.body_bounds.stored
            escape = collision.q2_escape_one(g, q_h, q_c, self.rows, self.q2_step, self.rng, self.margins,
                                             [s - odometer - motion for s in stored], [s - odometer for s in stored])
            if escape is None:
                self.body_odometer = odometer + motion  # there and back
                return "blocked"
            delta, i = escape
            sign = "+" if delta > 0 else "-"
            self._event(f"arm collision with obstacle {hit}: q2 {sign}{i}u")
            q_h = (q_h[0], q_h[1] + delta, q_h[2])
            self._append(g.fk_one(q_h[0], q_h[1], q_h[2]), q_h, odometer + motion + abs(delta))  # back from q_c, then the lift
            self.clearance_of_last = self.least_margin  # q2_escape checked the lifted pose with the margins
            q_c = (q_c[0], q_c[1] + delta, q_c[2])
            candidate = g.fk_one(q_c[0], q_c[1], q_c[2])
            final = False
            motion = collision.max_body_motion_one(g, q_h, q_c)
            odometer = self.body_odometer + motion
            body, gaps = self._body_gaps(q_c, odometer, 0.5 * motion + self.sweep_margin + motion)
        clear_by = min(min(margins[0], margins[1]), margins[2])  # both ends passed body_hits with at least this clearance
        if not self._motion_clear(q_h, q_c, motion, gaps, min(clear_by, self.clearance_of_last)):
            self.body_odometer = odometer + motion
            return "blocked"
        self._append(candidate, q_c, odometer)
        self.clearance_of_last = clear_by
        return "arrived" if final else "moved"

    def _body_gaps(self, q: Joints, odometer: float, within: float) -> tuple[Body, list[tuple[int, float]]]:
        """The body at q, and (i, distance) of the obstacles whose distance may be ≤ ``within``, measured.

        ``odometer`` is the body odometer at q; obstacles whose bound rules
        them out are left unmeasured.
        """
        body = collision.body_one(self.geometry, q[0], q[1], q[2])
        gaps: list[tuple[int, float]] = []
        stored = self.body_bounds.stored
        for i in self.body_bounds.suspects(odometer, within):
            gap = collision.body_gap_one(body, self.rows[i])
            stored[i] = gap + odometer
            gaps.append((i, gap))
        return body, gaps

    def _motion_clear(self, q_a: Joints, q_b: Joints, motion: float, gaps_b: list[tuple[int, float]],
                      known_clearance: float) -> bool:
        """Is the joint-space motion q_a→q_b clear? Cheap when both ends are far enough from everything.

        No body point moves more than ``motion`` (``max_body_motion``) along
        the way, so every intermediate pose is within half of it of an end
        pose: if both ends keep that much clearance (plus sweep_margin), the
        motion does. ``known_clearance`` is what the end poses are already known
        to keep. Otherwise the distances at q_b (``gaps_b``, every obstacle
        within needed + motion of it) are used, and at q_a measured where they
        could be short (an obstacle farther than needed + motion from q_b is
        farther than needed from q_a); failing that the body is sampled every
        sweep_spacing mm.
        """
        arm = self.arm
        needed = 0.5 * motion + self.sweep_margin
        if needed < known_clearance:
            return True
        body_a: Body | None = None
        for i, gap_b in gaps_b:
            if gap_b > needed + motion and self.cull:
                continue
            if body_a is None:
                body_a = collision.body_one(self.geometry, q_a[0], q_a[1], q_a[2])
            if gap_b <= needed or collision.body_gap_one(body_a, self.rows[i]) <= needed:
                return not collision.motion_hits(arm, np.array(q_a + (0.0,)), np.array(q_b + (0.0,)),
                                                 self.obstacles, self.sweep_margin, self.sweep_spacing)
        return True

    def _saturate(self, point: Vec3) -> tuple[Vec3, Joints]:
        """Field-pushed points can leave W anywhere; the paper never handles it: saturate the joints.

        Returns the point and its joints (q1, q2, q3).
        """
        g = self.geometry
        q_ik = g.ik_one(point[0], point[1], point[2])
        q = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
        return g.fk_one(q[0], q[1], q[2]), q

    def _push_out(self, point: Vec3, q: Joints) -> tuple[Vec3 | None, Joints | None]:
        """Move a point that landed inside a grown obstacle onto its surface (the nearer face).

        Returns the point and its joints, or (None, None) when it stays inside.
        """
        margin = self.params.ee_margin
        reach = math.sqrt(2.0) * margin + 1e-6  # inside the grown cylinder means within this of the solid one
        a = self.points[-1]
        for attempt in range(4):
            moved = distance3(point, a)
            inside = -1
            for i in self.ee_bounds.suspects(self.ee_odometer + moved, reach):
                if _inside(point, self.rows[i], margin):
                    inside = i
                    break
            if inside < 0:
                return point, q
            if attempt == 3:
                return None, None
            x, y, radius, height = self.rows[inside]
            radius, top = radius + margin + 1e-6, height + margin + 1e-6
            ox, oy = point[0] - x, point[1] - y
            d = hypot2(ox, oy)
            if top - point[2] < radius - d:
                point = (point[0], point[1], top)
            elif d > 1e-12:
                point = (x + ox / d * radius, y + oy / d * radius, point[2])
            else:
                point = (x + radius, y, point[2])
            point, q = self._saturate(point)
        return None, None

    # ---------------------------------------------------------- paper step
    def _paper_step(self, target) -> str:
        p, arm = self.params, self.arm
        p_h, target = np.array(self.points[-1]), np.array(target)
        v = vectors.attract(p_h, target)
        distance = float(np.linalg.norm(v))
        selected = np.flatnonzero(collision.ee_cone_select_paper(p_h, target, self.obstacles, p.cone_half_angle))
        detections: list = []
        for k in selected:
            row = self.obstacles[k]
            p_c = collision.foot_point(p_h, target, (row[0], row[1], 0.0))
            p_o = collision.walk_to_contact_paper(p_c, p_h, lambda x, row=row: bool(contains(row[None, :], x)[0]))
            if p_o is not None:
                detections.append((collision.projection_t(p_h, target, (row[0], row[1], 0.0)), int(k), p_o))
        repels: tuple = ()
        d_a = np.array([])
        if detections:
            _, i, p_o = min(detections, key=lambda d: d[0])  # the closest by eq. (23)
            d_a = np.array([vectors.contact_distance(p_h, p_o)])
            repels = ((i, vectors.repel_paper(p_h, p_o, p.rho)),)
        resultant = vectors.resultant(v, [vector for _, vector in repels])
        alpha = vectors.step_size(d_a, p.rho, p.alpha_near, p.alpha_far)
        self._record(p_h, target, v, repels, resultant, alpha, selected)
        if distance <= alpha:
            candidate = np.asarray(target, dtype=float)
        else:
            candidate = np.array(list(self._saturate(_floats(vectors.step(p_h, resultant, alpha)))[0]))
        q_c = self._joints(candidate)
        colliding = [i for i, row in enumerate(self.obstacles)
                     if collision.arm_distance_paper(arm, q_c, row, p.arm_margin, as_printed=True)["collides"]]
        if colliding:
            q_c = self._paper_q2_step(q_c)
            self._event(f"arm collision with obstacle {colliding[0]} (as printed)")
            candidate = arm.fk(q_c)
        self._append(_floats(candidate), _floats(q_c))
        return "arrived" if np.array_equal(candidate, target) else "moved"

    def _paper_q2_step(self, q_c):
        """Eq. (21) as printed: q2 ± i·u for i = 1 … m until the printed arm test is quiet."""
        p = self.params
        for i in range(1, p.paper_q2_tries + 1):
            for sign in self.rng.permutation([1.0, -1.0]):
                trial = q_c.copy()
                trial[1] += sign * i * p.q2_step
                trial = self.arm.clip(trial)
                if not any(collision.arm_distance_paper(self.arm, trial, row, p.arm_margin)["collides"]
                           for row in self.obstacles):
                    return trial
        return q_c

    # ---------------------------------------------------- virtual goals
    def _ensure_line_in_workspace(self) -> bool:
        """Insert a virtual goal when the line to the current target leaves W (§4-4)."""
        p_h, target = np.array(self.points[-1]), np.array(self.targets[-1][0])
        leaves = (virtual_goal.leaves_workspace_paper(self.arm, p_h, target) if self.paper
                  else not virtual_goal.segment_in_workspace(self.arm, p_h, target))
        if not leaves:
            return True
        v_g = virtual_goal.find_virtual_goal(self.arm, self.obstacles, p_h, target, _DeferredRng(self),
                                             self.params.margins, paper=self.paper, t_step=self.params.vg_t_step,
                                             random_tries=self.params.vg_random_tries)
        if v_g is None:
            return False
        self.targets.append((_floats(v_g), "virtual goal"))
        self.virtual_goals.append(v_g)
        self.pending_events.append("virtual goal set")
        return True

    # ------------------------------------------------------------- escape
    def _escape(self) -> bool:
        """Pick a waypoint around the blocker, over it, or at random nearby, reachable in a clear straight line."""
        p_h = np.array(self.points[-1])
        if self.targets[-1][1] == "escape waypoint":
            self.targets.pop()  # a waypoint that led into another stall is dropped
        goal = np.array(self.targets[-1][0])
        candidates = self._escape_candidates(p_h, goal)
        if len(candidates) == 0:
            return False
        order = np.argsort(np.linalg.norm(candidates - goal, axis=-1) + 0.25 * np.linalg.norm(candidates - p_h, axis=-1))
        for k in order:
            c = candidates[k]
            if self._straight_line_clear(p_h, c):
                self.escapes += 1
                self.used_waypoints.append(c)
                self.targets.append((_floats(c), "escape waypoint"))
                self.pending_events.append(f"escape waypoint {self.escapes} set")
                return True
        return False

    def _escape_candidates(self, p_h, goal) -> np.ndarray:
        p, arm = self.params, self.arm
        b = arm.workspace_bounds()
        groups = []
        if len(self.obstacles):
            gap = np.hypot(p_h[0] - self.obstacles[:, 0], p_h[1] - self.obstacles[:, 1]) - self.obstacles[:, 2]
            for i in np.argsort(gap)[:2]:
                x, y, radius, height = self.obstacles[i]
                angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
                over = height + max(p.ee_margin, p.arm_margin_z - arm.a3) + 10.0
                heights = {float(p_h[2]), float(goal[2])}
                if over <= b.z_max:
                    heights.add(float(over))
                for ring in (radius + p.ee_margin + 0.5 * p.rho, radius + p.ee_margin + 1.5 * p.rho):
                    for z in heights:
                        groups.append(np.column_stack([x + ring * np.cos(angles), y + ring * np.sin(angles),
                                                       np.full(angles.shape, z)]))
                if over <= b.z_max:
                    groups.append(np.array([[p_h[0], p_h[1], over]]))
        groups.append(p_h + self.rng.uniform(-250, 250, size=(48, 3)) * np.array([1.0, 1.0, 0.5]))
        candidates = np.concatenate(groups)
        keep = arm.in_workspace(candidates) & virtual_goal.clears_core(arm, p_h, candidates)
        if len(self.obstacles):
            keep &= ~collision.body_hits(arm, arm.ik(candidates, check=False), self.obstacles, *p.margins).any(axis=-1)
        keep &= np.linalg.norm(candidates - p_h, axis=-1) > 2 * p.alpha_far
        for used in self.used_waypoints:
            keep &= np.linalg.norm(candidates - used, axis=-1) > 20.0
        return candidates[keep]

    def _straight_line_clear(self, a, b) -> bool:
        """Can the end effector move from a to b in a straight line, inside W, with the arm clear all along?

        The tests run cheapest first: the end effector's own line against the
        grown obstacles, then the arm body every sweep_spacing mm along the
        line (stopping at the first hit), then W.
        """
        p, g = self.params, self.geometry
        a3, b3 = _floats(a), _floats(b)
        d = (b3[0] - a3[0], b3[1] - a3[1], b3[2] - a3[2])
        for row in self.rows:
            if collision.entry_one(a3, d, row, p.ee_margin, p.ee_margin) is not None:
                return False
        length = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        n = max(2, int(math.ceil(length / p.sweep_spacing)) + 1)
        f, f_z, f_ee = self.margins
        for j in range(n):
            t = j / (n - 1)
            q = g.ik_one(a3[0] + t * d[0], a3[1] + t * d[1], a3[2] + t * d[2])
            body = collision.body_one(g, q[0], q[1], q[2])
            for row in self.rows:
                if collision.body_hits_one(body, row, f, f_z, f_ee):
                    return False
        return g.segment_in_workspace(a3, b3, 2.0)

    # ------------------------------------------------------------ helpers
    def _joints(self, point) -> np.ndarray:
        q = np.zeros(4)
        q[:3] = self.arm.clip(self.arm.ik(point, check=False))
        return q

    def _append(self, point: Vec3, q: Joints, body_odometer: float = -1.0) -> None:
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

    def _distance_to_target(self) -> float:
        t, h = self.targets[-1][0], self.points[-1]
        return distance3(t, h)

    def _record(self, p_h, target, attract, repels, resultant, alpha: float, selected) -> None:
        # Tuples only: the garbage collector stops tracking tuples of plain values, lists it scans forever.
        self.trace.rows.append((self.steps, p_h, target, attract, tuple(repels), resultant, alpha, tuple(selected),
                                tuple(self.pending_events)))
        self.pending_events = []

    def _event(self, event: str) -> None:
        """Add an event to the last step's record (a plan that took no step has none: its message tells)."""
        if not self.trace.rows:
            return
        row = self.trace.rows[-1]
        self.trace.rows[-1] = row[:8] + (row[8] + (event,),)


class _DeferredRng:
    """The run's generator, made only when the virtual-goal search draws from it (most searches never do)."""

    def __init__(self, run: _Run):
        self.run = run

    def uniform(self, low: float, high: float) -> float:
        return float(self.run.rng.uniform(low, high))


_PARK_SLACK: Final = 60.0  # mm: how far beyond a query's reach an obstacle must be to be parked


class _Bounds:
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
            limit = odometer + within + _PARK_SLACK
            self.active = [i for i, s in enumerate(self.stored) if s <= limit]
            self.parked_from = min([s for s in self.stored if s > limit], default=math.inf)
        stored = self.stored
        return [i for i in self.active if stored[i] - odometer <= within]


def _corners(points: list[Vec3], tolerance: float) -> list[int]:
    """Indices of the points a polyline within ``tolerance`` mm of the path needs (Douglas–Peucker), in order."""
    n = len(points)
    keep = [False] * n
    keep[0] = keep[n - 1] = True
    stack: list[tuple[int, int]] = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = points[i], points[j]
        d = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
        length_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        worst, at = -1.0, i + 1
        for k in range(i + 1, j):
            p = points[k]
            t = 0.0
            if length_sq > 0.0:
                t = min(max(((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / length_sq, 0.0), 1.0)
            gap = distance3(p, (a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]))
            if gap > worst:
                worst, at = gap, k
        if worst > tolerance:
            keep[at] = True
            stack.append((i, at))
            stack.append((at, j))
    return [k for k in range(n) if keep[k]]


def _floats(v) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def _inside(point, row, margin: float) -> bool:
    """Eq. (31) with the floor, for one point and one obstacle grown by ``margin``."""
    x, y, radius, height = row
    dx, dy = point[0] - x, point[1] - y
    r = radius + margin
    return dx * dx + dy * dy <= r * r and 0.0 <= point[2] <= height + margin
