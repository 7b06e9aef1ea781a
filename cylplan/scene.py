"""Scenes: obstacles, a start and a goal; JSON files, validation, random benchmark scenes.

A scene file is JSON following ``data/scene.schema.json``. It is parsed with
``json`` and checked field by field, never evaluated; every problem raises
``SceneError`` naming the field, the value and the rule.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import secrets
import stat
from dataclasses import dataclass, field

import numpy as np

from . import obstacles as obs
from .arm import Arm
from .errors import FieldError, OutOfWorkspace, PathError, SceneError
from .obstacles import Cylinder
from .units import to_radians

DATA = pathlib.Path(__file__).with_name("data")
EXAMPLES = DATA / "scenes"
SCHEMA = DATA / "scene.schema.json"

#: Largest magnitude any scene number may have, in mm: far beyond any arm, small enough for float maths.
MAX_COORDINATE = 1e6
#: Largest scene file read, in bytes (about 150 000 obstacles): a bigger file is refused before it is read.
MAX_SCENE_BYTES = 16 * 2**20
#: Integers in a JSON file with more digits than this are not converted at all (see ``_HugeNumber``).
_MAX_INT_DIGITS = 40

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
            raise SceneError("(scene)", _short(data), "must be a JSON object with obstacles, start and goal")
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
            raise SceneError("obstacles", _short(data["obstacles"]), "must be a list of cylinder objects")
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
            raise SceneError("(file)", _short(text), f"must be valid JSON ({json_problem(error)})") from None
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


# ------------------------------------------------------------ files and JSON
class _HugeNumber:
    """An integer too long to convert: JSON's ``parse_int`` returns this in its place, and every check refuses it.

    (Python refuses to convert integers of more than 4300 digits, and float()
    overflows at about 309; neither is a useful answer to a scene file.)
    """

    def __init__(self, digits: int, sign: str = ""):
        self.digits, self.sign = digits, sign

    @classmethod
    def of(cls, value: int) -> "_HugeNumber":
        return cls(max(1, math.ceil(abs(value).bit_length() * math.log10(2))), "-" if value < 0 else "")

    def __repr__(self) -> str:
        return f"<{self.sign}integer of about {self.digits} digits>"


def _parse_int(text: str):
    digits = len(text.lstrip("-"))
    return int(text) if digits <= _MAX_INT_DIGITS else _HugeNumber(digits, "-" if text.startswith("-") else "")


def parse_json(text: str):
    """``json.loads`` for untrusted files: huge integers become ``_HugeNumber``; errors are ``ValueError``."""
    try:
        return json.loads(text, parse_int=_parse_int)
    except RecursionError:
        raise ValueError("nested too deeply") from None


def json_problem(error: ValueError) -> str:
    """What is wrong with a JSON text, from the error ``parse_json`` raised, in a few words."""
    if isinstance(error, json.JSONDecodeError):
        return f"{error.msg} at line {error.lineno} column {error.colno}"
    return str(error)[:120]


def short_path(path) -> str:
    """A path as text, shortened in the middle when very long (a 5000-character name is one line, not a page)."""
    text = os.fsdecode(path) if isinstance(path, (str, bytes, os.PathLike)) else repr(path)
    return text if len(text) <= 200 else text[:120] + "…" + text[-60:]


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISLNK, "a symbolic link"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _reason(error: BaseException) -> str:
    return getattr(error, "strerror", None) or str(error)[:120] or type(error).__name__


def read_text_file(path, limit: int, fail) -> str:
    """The UTF-8 text of ``path``, which must be a regular file of at most ``limit`` bytes.

    FIFOs, devices (``/dev/zero``), folders and sockets are refused before a
    byte is read, so nothing blocks or fills memory; a file growing while read
    stops at ``limit`` + 1 bytes. ``fail(rule)`` makes the error raised.
    """
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise fail(f"it is {_kind(info.st_mode)}, and only regular files are read")
        if info.st_size > limit:
            raise fail(f"it has {info.st_size} bytes, more than the {limit} read")
        flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
        fd = os.open(path, flags)  # non-blocking: a FIFO swapped in after the stat cannot make open wait
    except FieldError:
        raise
    except (OSError, ValueError, TypeError) as error:  # ValueError: a NUL in the name; TypeError: not a path
        raise fail(_reason(error)) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise fail("it is not a regular file, and only regular files are read")
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:
            raise fail(f"it has more than the {limit} bytes read")
    except OSError as error:
        raise fail(_reason(error)) from None
    finally:
        os.close(fd)
    try:
        return b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError as error:
        raise fail(f"it is not UTF-8 text ({error.reason} at byte {error.start})") from None


def _output_path(path, field_name: str, kind: str) -> pathlib.Path:
    """``path`` as a ``Path``; an empty name (which ``Path`` would read as ".") or a non-path is a PathError."""
    if isinstance(path, str) and not path.strip():
        raise PathError(field_name, path, f"must name a {kind}, not an empty string")
    try:
        return pathlib.Path(path)
    except TypeError:
        raise PathError(field_name, _short(path), f"must be a {kind} path") from None


def check_output_path(path, field_name: str = "path") -> pathlib.Path:
    """``path`` as a ``Path`` if ``write_text_file`` may write there, else a ``PathError`` naming ``field_name``.

    Allowed: a new name in an existing folder, or an existing regular file
    (replaced). Refused: devices, FIFOs, sockets, folders, symbolic links, a
    missing folder, a name the system cannot take.
    """
    path = _output_path(path, field_name, "file")
    shown = short_path(path)
    folder = path.parent
    try:
        if path.name in ("", ".", ".."):
            raise PathError(field_name, shown, "must name a file, not a folder")
        folder_info = os.stat(folder)
        if not stat.S_ISDIR(folder_info.st_mode):
            raise PathError(field_name, shown, f"must be in a folder, but {short_path(folder)} is {_kind(folder_info.st_mode)}")
        try:
            info = os.lstat(path)
        except FileNotFoundError:
            return path
        if stat.S_ISLNK(info.st_mode):
            raise PathError(field_name, shown, "is a symbolic link: give the file itself (a link would be replaced by a file)")
        if not stat.S_ISREG(info.st_mode):
            raise PathError(field_name, shown, f"is {_kind(info.st_mode)}: only a regular file or a new name is written")
    except FieldError:
        raise
    except FileNotFoundError as error:
        raise PathError(field_name, shown, f"must be in an existing folder ({_reason(error)}: {short_path(folder)})") from None
    except (OSError, ValueError) as error:
        raise PathError(field_name, shown, f"cannot be written ({_reason(error)})") from None
    return path


def check_output_folder(path, field_name: str = "path", create: bool = True) -> pathlib.Path:
    """``path`` as a ``Path`` to a folder files may be written into (made if ``create`` and it is a new name in
    an existing folder), else a ``PathError`` naming ``field_name``. Refused: an empty name, a symbolic link,
    a file, a device or FIFO, a missing parent folder."""
    path = _output_path(path, field_name, "folder")
    shown = short_path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except (OSError, ValueError) as error:
        raise PathError(field_name, shown, f"cannot be used ({_reason(error)})") from None
    if info is not None:
        if stat.S_ISLNK(info.st_mode):
            raise PathError(field_name, shown, "is a symbolic link: give the folder itself")
        if not stat.S_ISDIR(info.st_mode):
            raise PathError(field_name, shown, f"is {_kind(info.st_mode)}: give a folder, or a new name for one")
        return path
    try:
        parent = os.stat(path.parent)
    except (OSError, ValueError) as error:
        raise PathError(field_name, shown, f"must be in an existing folder ({_reason(error)}: "
                        f"{short_path(path.parent)})") from None
    if not stat.S_ISDIR(parent.st_mode):
        raise PathError(field_name, shown, f"must be in a folder, but {short_path(path.parent)} is {_kind(parent.st_mode)}")
    if create:
        try:
            os.mkdir(path)
        except OSError as error:
            raise PathError(field_name, shown, f"cannot be made ({_reason(error)})") from None
    return path


def write_text_file(path, text: str, field_name: str = "path") -> pathlib.Path:
    """Write ``text`` to ``path`` atomically, if ``check_output_path`` allows it.

    The text goes to a hidden temporary file beside the target, which is
    renamed over it only when complete (a rename replaces a link swapped in
    meanwhile, never what it points to), and is removed on any failure: no
    partial file is ever left.
    """
    try:
        data = text.encode("utf-8")
    except UnicodeEncodeError as error:
        raise PathError(field_name, short_path(pathlib.Path(path)), f"could not be written ({_reason(error)})") from None
    return write_bytes_file(path, data, field_name)


def write_bytes_file(path, data: bytes, field_name: str = "path") -> pathlib.Path:
    """Write ``data`` to ``path`` atomically, as ``write_text_file`` does (a PNG, say)."""
    path = check_output_path(path, field_name)
    partial = path.parent / f".{path.name[:60]}.{secrets.token_hex(6)}.partial"
    try:
        fd = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
    except OSError as error:
        raise PathError(field_name, short_path(path), f"cannot be written ({_reason(error)})") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(partial, path)
    except BaseException as error:
        try:
            os.unlink(partial)
        except OSError:
            pass
        if isinstance(error, (OSError, UnicodeEncodeError)):
            raise PathError(field_name, short_path(path), f"could not be written ({_reason(error)})") from None
        raise
    return path


# ------------------------------------------------------------------ checks
def body_touches(arm: Arm, obstacle_array: np.ndarray, p_h, clearance: float = 0.0) -> np.ndarray:
    """(…, N): is the arm body at end-effector point p_h within ``clearance`` of each obstacle?"""
    q = arm.ik(p_h, check=False)
    p_o2, p_rh, p_h = arm.body(q)
    return (obs.horizontal_segment_touches(obstacle_array, p_o2, p_rh, clearance)
            | obs.vertical_segment_touches(obstacle_array, p_h, arm.a3, clearance))


def _short(value, limit: int = 60):
    try:
        text = repr(value)
    except (ValueError, RecursionError, OverflowError):  # a 5000-digit int, a structure nested too deep
        return f"<unprintable {type(value).__name__}>"
    return value if len(text) <= limit else text[:limit] + "…"


def _no_unknown_keys(data: dict, allowed: set, prefix: str) -> None:
    for key in data:
        if key not in allowed:
            where = f"{prefix}.{key}" if prefix else str(key)
            raise SceneError(where, data[key] if not isinstance(data[key], (dict, list)) else _short(data[key]),
                             f"is not a known key: use one of {sorted(allowed)}")


def _string(value, where: str) -> str:
    if not isinstance(value, str):
        raise SceneError(where, _short(value), "must be a string")
    return value


def _number(value, where: str) -> float:
    bound = f"must lie within ±{MAX_COORDINATE:.0f} mm (scenes are arm-sized)"
    if isinstance(value, _HugeNumber):
        raise SceneError(where, value, bound)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(where, _short(value), "must be a number")
    if isinstance(value, int) and abs(value) > MAX_COORDINATE:  # bounded before float() could overflow
        raise SceneError(where, _HugeNumber.of(value), bound)
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(where, value, "must be finite (not NaN or infinity)")
    if abs(value) > MAX_COORDINATE:
        raise SceneError(where, value, f"must lie within ±{MAX_COORDINATE:.0f} mm (scenes are arm-sized)")
    return value


def _pair(value, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise SceneError(where, _short(value), "must be a list of two numbers [low, high]")
    low, high = (_number(v, f"{where}[{i}]") for i, v in enumerate(value))
    if not low < high:
        raise SceneError(where, [low, high], "must have low < high")
    return low, high


def _point(value, where: str) -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise SceneError(where, _short(value), "must be a point [x, y, z] of three numbers in mm")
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
        raise SceneError(where, _short(data), "must be an object {x, y, radius, height}")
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
        raise SceneError("arm", _short(data), "must be an object with d1, a2, a3, d4 and optional limits")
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
