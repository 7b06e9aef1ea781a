"""What a plan is: its ``Status``, its path and joint sets, its step-by-step ``Trace``, and PLAN.json.

The planner (``planner``) makes a ``Plan``; this module only holds it, reads it
and writes it. ``Plan.load`` and ``Plan.from_dict`` check every field of a
PLAN.json and name the one that is wrong (``FieldError``).
"""

from __future__ import annotations

import functools
import json
import math
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Final

import numpy as np

from .errors import FieldError, shown
from .files import json_problem, parse_json, read_text_file, short_path, write_text_file


class Status(str, Enum):
    """How a plan ended."""

    REACHED = "reached"                  # the path ends at the goal
    LOCAL_MINIMUM = "local_minimum"      # progress stalled and no escape worked
    ARM_BLOCKED = "arm_blocked"          # no q2 lift or drop clears the arm, and no escape worked
    NO_VIRTUAL_GOAL = "no_virtual_goal"  # the line leaves W and no proper virtual goal exists
    STEP_LIMIT = "step_limit"            # max_steps taken without reaching the goal
    TIME_LIMIT = "time_limit"            # time_budget spent: the path so far, proven clear
    CANCELLED = "cancelled"              # the caller cancelled the run (plan's ``cancel``): the path so far
    START_BLOCKED = "start_blocked"      # the arm at the start is within sweep_margin of an obstacle: no motion can leave
    GOAL_BLOCKED = "goal_blocked"        # the arm at the goal is within sweep_margin of an obstacle: no motion can end there
    NO_PATH = "no_path"                  # proven (reachability): no motion from the start to the goal keeps the margins
    COLLIDED = "collided"                # paper mode only: its path runs through an obstacle
    LEFT_WORKSPACE = "left_workspace"    # paper mode only: its printed pipeline stepped outside the joint limits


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
    cpu_seconds: float = 0.0  #: CPU time of the planning thread (what ``time_budget`` counts)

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
            raise FieldError("(plan)", shown(type(data).__name__), "must be a JSON object")
        for key in data:
            if key not in _PLAN_KEYS:
                raise FieldError(str(key)[:60], "(present)", f"is not a PLAN.json key: use one of {sorted(_PLAN_KEYS)}")
        for key in ("status", "points", "joints"):
            if key not in data:
                raise FieldError(key, None, "is required in PLAN.json")
        raw_status = data["status"]
        if not isinstance(raw_status, str) or raw_status not in _STATUS_VALUES:
            raise FieldError("status", shown(raw_status), f"must be one of {list(_STATUS_VALUES)}")
        points = _array_of_rows(data["points"], 3, "points", "[x, y, z] in mm")
        joints = _array_of_rows(data["joints"], 4, "joints", "[q1 rad, q2 mm, q3 mm, q4 rad]")
        if len(points) != len(joints):
            raise FieldError("joints", len(joints), f"must have one set per point ({len(points)} points)")
        goals = _array_of_rows(data.get("virtual_goals", []), 3, "virtual_goals", "[x, y, z] in mm", _MAX_VIRTUAL_GOALS)
        steps = data.get("steps", 0)
        if isinstance(steps, bool) or not isinstance(steps, int) or not 0 <= steps <= _MAX_PLAN_ROWS:
            raise FieldError("steps", shown(steps), f"must be a whole number in [0, {_MAX_PLAN_ROWS}]")
        seconds = data.get("seconds", 0.0)
        if (isinstance(seconds, bool) or not isinstance(seconds, (int, float))
                or not 0 <= seconds <= 1e9):  # NaN fails both comparisons
            raise FieldError("seconds", shown(seconds), "must be a number of seconds in [0, 1e9]")
        mode = data.get("mode", "corrected")
        if not isinstance(mode, str) or mode not in ("corrected", "paper"):
            raise FieldError("mode", shown(mode), 'must be "corrected" or "paper"')
        message = data.get("message", "")
        if not isinstance(message, str) or len(message) > 10_000:
            raise FieldError("message", shown(message), "must be a text of at most 10000 characters")
        return cls(status=Status(raw_status), points=points, joints=joints, virtual_goals=list(goals),
                   steps=steps, seconds=float(seconds), mode=mode, message=message)

    def dumps(self) -> str:
        """PLAN.json's text."""
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def save(self, path) -> pathlib.Path:
        """Write PLAN.json to a regular file (``cylplan.files.write_text_file``): replaced whole or not at all."""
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
        raise FieldError(field_name, shown(type(value).__name__), f"must be a list of {form} rows of numbers")
    if len(value) > max_rows:
        raise FieldError(field_name, f"{len(value)} rows", f"must have at most {max_rows} rows")
    for k, row in enumerate(value):
        if not isinstance(row, list) or len(row) != width:
            raise FieldError(f"{field_name}[{k}]", shown(row if isinstance(row, list) and len(row) < 10 else type(row).__name__),
                             f"must be a row of {width} numbers {form}")
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise FieldError(f"{field_name}[{k}][{j}]", shown(v), "must be a number")
            if isinstance(v, int) and abs(v) > 10**15:  # bounded before float() could overflow
                raise FieldError(f"{field_name}[{k}][{j}]", shown(v), "must lie within ±1e15")
            if isinstance(v, float) and not math.isfinite(v):
                raise FieldError(f"{field_name}[{k}][{j}]", v, "must be a finite number")
    if not value:
        return np.zeros((0, width))
    return np.array(value, dtype=float).reshape(len(value), width)
