"""Scenes: obstacles, a start and a goal; JSON files, validation, random benchmark scenes.

A scene file is JSON following ``data/scene.schema.json``. It is parsed with
``json`` and checked field by field, never evaluated; every problem raises
``SceneError`` naming the field, the value and the rule.
"""

from __future__ import annotations

import json
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np

from . import obstacles as obs
from .arm import Arm
from .errors import OutOfWorkspace, SceneError
from .files import HugeNumber, json_problem, parse_json, read_text_file, short_path, shortened, write_text_file
from .obstacles import Cylinder
from .units import to_radians

DATA = pathlib.Path(__file__).with_name("data")
EXAMPLES = DATA / "scenes"
SCHEMA = DATA / "scene.schema.json"

#: Largest magnitude any scene number may have, in mm: far beyond any arm, small enough for float maths.
MAX_COORDINATE = 1e6
#: Largest scene file read, in bytes (about 150 000 obstacles): a bigger file is refused before it is read.
MAX_SCENE_BYTES = 16 * 2**20

_TOP_KEYS = {"name", "description", "units", "arm", "obstacles", "start", "goal"}
_ARM_KEYS = {"d1", "a2", "a3", "d4", "q1_limits_deg", "q2_limits", "q3_limits"}
_OBSTACLE_KEYS = {"x", "y", "radius", "height", "name"}


@dataclass(frozen=True)
class Scene:
    """Static cylinders, a start and a goal end-effector point (mm), and the arm they are for."""

    obstacles: tuple = ()
    start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    goal: np.ndarray = field(default_factory=lambda: np.zeros(3))
    name: str = ""
    description: str = ""
    arm: Arm = field(default_factory=Arm)

    def __post_init__(self):
        cylinders = tuple(self.obstacles)
        for i, c in enumerate(cylinders):
            if not isinstance(c, Cylinder):
                raise SceneError(f"obstacles[{i}]", c, "must be a cylplan.Cylinder")
            _check_cylinder(c, f"obstacles[{i}]")
        object.__setattr__(self, "obstacles", cylinders)
        object.__setattr__(self, "start", _point(self.start, "start"))
        object.__setattr__(self, "goal", _point(self.goal, "goal"))
        if not isinstance(self.arm, Arm):
            raise SceneError("arm", self.arm, "must be a cylplan.Arm")
        self._check_geometry()

    # ------------------------------------------------------------------ views
    @property
    def obstacle_array(self) -> np.ndarray:
        """(N, 4) array [x, y, radius, height] of the obstacles."""
        return obs.as_array(self.obstacles)

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed, validated again."""
        values = dict(obstacles=self.obstacles, start=self.start, goal=self.goal,
                      name=self.name, description=self.description, arm=self.arm)
        values.update(changes)
        return Scene(**values)

    # ------------------------------------------------------------ validation
    def _check_geometry(self) -> None:
        for i, c in enumerate(self.obstacles):
            if math.hypot(c.x, c.y) <= c.radius:
                raise SceneError(
                    f"obstacles[{i}]", c.to_dict(),
                    "must not enclose the base axis x = y = 0 (the column stands there): move it or make it smaller",
                )
        for name in ("start", "goal"):
            point = getattr(self, name)
            try:
                self.arm.ik(point)
            except OutOfWorkspace as error:
                raise SceneError(name, point.tolist(), f"must be inside the workspace, but {error}") from None
            touched = body_touches(self.arm, self.obstacle_array, point)
            if touched.size and touched.any():
                i = int(np.argmax(touched))
                raise SceneError(
                    name, point.tolist(),
                    f"puts the arm body (gripper drop or horizontal arm) into obstacles[{i}]: move the point or the obstacle",
                )

    # ------------------------------------------------------------------- JSON
    def to_dict(self) -> dict:
        """The scene as the JSON object of ``scene.schema.json``."""
        out = {}
        if self.name:
            out["name"] = self.name
        if self.description:
            out["description"] = self.description
        out["units"] = "mm"
        out["arm"] = self.arm.to_dict()
        out["obstacles"] = [c.to_dict() for c in self.obstacles]
        out["start"] = [float(v) for v in self.start]
        out["goal"] = [float(v) for v in self.goal]
        return out

    @classmethod
    def from_dict(cls, data) -> "Scene":
        """A validated scene from parsed JSON; raises ``SceneError`` naming the field."""
        if not isinstance(data, dict):
            raise SceneError("(scene)", shortened(data), "must be a JSON object with obstacles, start and goal")
        _no_unknown_keys(data, _TOP_KEYS, "")
        for key in ("obstacles", "start", "goal"):
            if key not in data:
                raise SceneError(key, None, "is required: add it to the scene file")
        if "units" in data and data["units"] != "mm":
            raise SceneError("units", data["units"], 'must be "mm" (cylplan works in millimetres)')
        name = _string(data.get("name", ""), "name")
        description = _string(data.get("description", ""), "description")
        arm = _arm_from(data.get("arm", {}))
        if not isinstance(data["obstacles"], list):
            raise SceneError("obstacles", shortened(data["obstacles"]), "must be a list of cylinder objects")
        cylinders = [_cylinder_from(o, f"obstacles[{i}]") for i, o in enumerate(data["obstacles"])]
        return cls(obstacles=tuple(cylinders), start=_point(data["start"], "start"),
                   goal=_point(data["goal"], "goal"), name=name, description=description, arm=arm)

    @classmethod
    def loads(cls, text: str) -> "Scene":
        """A validated scene from JSON text (integers of more than 40 digits are refused, never converted)."""
        if not isinstance(text, (str, bytes, bytearray)):
            raise SceneError("(file)", type(text).__name__, "must be JSON text (a str or bytes): "
                             "Scene.load(path) reads a file, Scene.from_dict(data) takes parsed JSON")
        try:
            data = parse_json(text)
        except ValueError as error:  # json.JSONDecodeError is one
            raise SceneError("(file)", shortened(text), f"must be valid JSON ({json_problem(error)})") from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path) -> "Scene":
        """Read and validate a scene file: a regular file of at most ``MAX_SCENE_BYTES``, UTF-8 JSON."""
        text = read_text_file(path, MAX_SCENE_BYTES,
                              lambda rule: SceneError("(file)", short_path(path), f"must be a readable UTF-8 JSON file: {rule}"))
        return cls.loads(text)

    def dumps(self) -> str:
        """The scene as JSON text."""
        return json.dumps(self.to_dict(), indent=2) + "\n"

    def save(self, path) -> pathlib.Path:
        """Write the scene as JSON to a regular file (see ``write_text_file``): replaced whole or not at all."""
        return write_text_file(path, self.dumps(), "path")

    # --------------------------------------------------------------- examples
    @staticmethod
    def examples() -> list[str]:
        """Names of the scenes shipped with cylplan."""
        return sorted(p.stem for p in EXAMPLES.glob("*.json"))

    @classmethod
    def example(cls, name: str) -> "Scene":
        """One of the shipped scenes, by name (see ``Scene.examples()``)."""
        if not isinstance(name, str) or name not in cls.examples():
            raise SceneError("name", name, f"must be one of the shipped examples {cls.examples()}")
        return cls.load(EXAMPLES / f"{name}.json")


def body_touches(arm: Arm, obstacle_array: np.ndarray, p_h, clearance: float = 0.0) -> np.ndarray:
    """(…, N): is the arm body at end-effector point p_h within ``clearance`` of each obstacle?"""
    q = arm.ik(p_h, check=False)
    p_o2, p_rh, p_h = arm.body(q)
    return (obs.horizontal_segment_touches(obstacle_array, p_o2, p_rh, clearance)
            | obs.vertical_segment_touches(obstacle_array, p_h, arm.a3, clearance))


def _no_unknown_keys(data: dict, allowed: set, prefix: str) -> None:
    for key in data:
        if key not in allowed:
            where = f"{prefix}.{key}" if prefix else str(key)
            raise SceneError(where, data[key] if not isinstance(data[key], (dict, list)) else shortened(data[key]),
                             f"is not a known key: use one of {sorted(allowed)}")


def _string(value, where: str) -> str:
    if not isinstance(value, str):
        raise SceneError(where, shortened(value), "must be a string")
    return value


def _number(value, where: str) -> float:
    bound = f"must lie within ±{MAX_COORDINATE:.0f} mm (scenes are arm-sized)"
    if isinstance(value, HugeNumber):
        raise SceneError(where, value, bound)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(where, shortened(value), "must be a number")
    if isinstance(value, int) and abs(value) > MAX_COORDINATE:  # bounded before float() could overflow
        raise SceneError(where, HugeNumber.of(value), bound)
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(where, value, "must be finite (not NaN or infinity)")
    if abs(value) > MAX_COORDINATE:
        raise SceneError(where, value, f"must lie within ±{MAX_COORDINATE:.0f} mm (scenes are arm-sized)")
    return value


def _pair(value, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(where, shortened(value), "must be a list of two numbers [low, high]")
    low, high = (_number(v, f"{where}[{i}]") for i, v in enumerate(value))
    if not low < high:
        raise SceneError(where, [low, high], "must have low < high")
    return low, high


def _point(value, where: str) -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise SceneError(where, shortened(value), "must be a point [x, y, z] of three numbers in mm")
    return np.array([_number(v, f"{where}[{i}]") for i, v in enumerate(value)])


def _check_cylinder(c: Cylinder, where: str) -> None:
    for key in ("x", "y", "radius", "height"):
        _number(getattr(c, key), f"{where}.{key}")
    if not c.radius > 0:
        raise SceneError(f"{where}.radius", c.radius, "must be > 0")
    if not c.height > 0:
        raise SceneError(f"{where}.height", c.height, "must be > 0")


def _cylinder_from(data, where: str) -> Cylinder:
    if not isinstance(data, dict):
        raise SceneError(where, shortened(data), "must be an object {x, y, radius, height}")
    _no_unknown_keys(data, _OBSTACLE_KEYS, where)
    for key in ("x", "y", "radius", "height"):
        if key not in data:
            raise SceneError(f"{where}.{key}", None, "is required")
    values = {k: _number(data[k], f"{where}.{k}") for k in ("x", "y", "radius", "height")}
    cylinder = Cylinder(**values, name=_string(data.get("name", ""), f"{where}.name"))
    _check_cylinder(cylinder, where)
    return cylinder


def _arm_from(data) -> Arm:
    if not isinstance(data, dict):
        raise SceneError("arm", shortened(data), "must be an object with d1, a2, a3, d4 and optional limits")
    _no_unknown_keys(data, _ARM_KEYS, "arm")
    kwargs = {k: _number(data[k], f"arm.{k}") for k in ("d1", "a2", "a3", "d4") if k in data}
    if "q1_limits_deg" in data:
        low, high = _pair(data["q1_limits_deg"], "arm.q1_limits_deg")
        kwargs["q1_limits"] = (float(to_radians(low)), float(to_radians(high)))
    for key in ("q2_limits", "q3_limits"):
        if key in data:
            kwargs[key] = _pair(data[key], f"arm.{key}")
    return Arm(**kwargs)


# ----------------------------------------------------------- random scenes
def random_scene(seed: int, hard: bool = False, arm: Arm | None = None, max_tries: int = 10_000) -> Scene:
    """A seeded benchmark scene: 3–8 cylinders and a start and goal in free space.

    Cylinders have radius 20–80 mm and height 100–600 mm; their footprints lie
    inside the workspace annulus and sector and do not overlap. Start and goal
    are at least 200 mm apart and 25 mm clear of every obstacle (arm body
    included). With ``hard=True`` only scenes whose straight start→goal motion
    collides are kept. The same seed gives the same scene.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2 ** 63:
        raise SceneError("seed", seed, "must be a whole number in [0, 2**63)")
    if not isinstance(hard, (bool, np.bool_)):
        raise SceneError("hard", hard, "must be True or False")
    if arm is not None and not isinstance(arm, Arm):
        raise SceneError("arm", arm, "must be a cylplan.Arm or None")
    if isinstance(max_tries, bool) or not isinstance(max_tries, (int, np.integer)) or not 1 <= max_tries <= 10 ** 7:
        raise SceneError("max_tries", max_tries, "must be a whole number in [1, 10**7]")
    arm = arm or Arm()
    rng = np.random.default_rng(int(seed))
    for _ in range(int(max_tries)):
        scene = _try_random_scene(rng, arm, bool(hard))
        if scene is not None:
            return scene.replace(name=f"random-{'hard-' if hard else ''}{seed}")
    raise SceneError("max_tries", max_tries, f"found no scene for seed {seed}: allow more tries or take another seed")


def _random_workspace_points(rng, arm: Arm, n: int) -> np.ndarray:
    limits = arm.limits[:3]
    q = rng.uniform(limits[:, 0], limits[:, 1], size=(n, 3))
    return arm.fk(q)


def _footprint_inside(arm: Arm, x: float, y: float, radius: float) -> bool:
    b = arm.workspace_bounds()
    r = math.hypot(x, y)
    if r - radius < b.r_inner or r + radius > b.r_outer:
        return False
    angles = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    rim = np.stack([x + radius * np.cos(angles), y + radius * np.sin(angles),
                    np.full_like(angles, b.z_min)], axis=-1)
    return bool(arm.in_workspace(rim).all() and arm.in_workspace(np.array([x, y, b.z_min])))


def _try_random_scene(rng, arm: Arm, hard: bool) -> Scene | None:
    start, goal = _random_workspace_points(rng, arm, 2)
    if np.linalg.norm(goal - start) < 200.0:
        return None
    count = int(rng.integers(3, 9))
    rows = []
    for _ in range(200):
        if len(rows) == count:
            break
        radius = float(rng.uniform(20, 80))
        height = float(rng.uniform(100, 600))
        if hard and rng.random() < 0.5:
            # Put some obstacles near the straight line so hard scenes are common.
            centre = start + rng.uniform(0.2, 0.8) * (goal - start) + rng.normal(0, 60, 3)
        else:
            centre = _random_workspace_points(rng, arm, 1)[0]
        x, y = float(centre[0]), float(centre[1])
        if not _footprint_inside(arm, x, y, radius):
            continue
        if any(math.hypot(x - r[0], y - r[1]) < radius + r[2] for r in rows):
            continue
        rows.append((x, y, radius, height))
    if len(rows) < 3:
        return None
    array = np.array(rows)
    for point in (start, goal):
        clear = body_touches(arm, array, point, 25.0)
        if clear.any():
            return None
    if hard and not straight_motion_collides(arm, array, start, goal):
        return None
    cylinders = tuple(Cylinder(*(round(v, 3) for v in r)) for r in rows)
    return Scene(obstacles=cylinders, start=np.round(start, 3), goal=np.round(goal, 3), arm=arm)


def straight_motion_collides(arm: Arm, obstacle_array: np.ndarray, start, goal, spacing: float = 1.0) -> bool:
    """Does the arm body touch an obstacle anywhere along the straight end-effector line start→goal?

    Only the part of the line inside the workspace is checked (outside it no
    motion exists at all).
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    n = max(2, int(np.ceil(np.linalg.norm(goal - start) / spacing)) + 1)
    points = start + np.linspace(0, 1, n)[:, None] * (goal - start)
    points = points[arm.in_workspace(points)]
    return bool(body_touches(arm, obstacle_array, points).any()) if len(points) else False
