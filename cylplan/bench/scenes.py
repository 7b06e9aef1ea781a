"""The benchmark's scene sets, each built from seeds by a function of the package.

Sets: ``easy`` and ``hard`` (``cylplan.random_scene``), ``dense`` (12–25
cylinders), ``thin-posts`` (thin tall posts close to the inner radius),
``arm-long-way`` (``Arm(d1=200, a2=80, a3=100, d4=150)``, q1 in [−20°, 250°],
starts and goals whose short way round leaves the workspace),
``arm-compact`` (a second, smaller arm), ``low-goals`` (goals just above short
obstacles) and ``examples`` (the shipped scenes). The same seed always gives
the same scene. The Khatib field is tuned on ``TUNING_SEED_BASE`` seeds and
up, never used by a benchmark set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Final

import numpy as np

from ..arm import Arm
from ..errors import ParameterError, SceneError
from ..obstacles import Cylinder
from ..scene import Scene, body_touches, random_scene
from ..units import to_radians

#: Benchmark scenes use seeds below this; Khatib's tuning set starts here, so the two never meet.
TUNING_SEED_BASE = 1_000_000

LONG_WAY_ARM = Arm(d1=200.0, a2=80.0, a3=100.0, d4=150.0,
                   q1_limits=(float(to_radians(-20.0)), float(to_radians(250.0))))
COMPACT_ARM = Arm(d1=320.0, a2=20.0, a3=40.0, d4=90.0, q1_limits=(0.0, float(to_radians(300.0))),
                  q2_limits=(0.0, 350.0), q3_limits=(0.0, 420.0))

#: Start and goal: this far (mm) clear of every obstacle, arm body included, as ``random_scene`` does.
CLEARANCE = 25.0


@dataclass(frozen=True)
class SetSizes:
    """Scenes per set; 0 leaves a set out. ``examples`` is all the shipped scenes or none."""

    easy: int = 500
    hard: int = 1000
    dense: int = 500
    thin_posts: int = 500
    arm_long_way: int = 300
    arm_compact: int = 300
    low_goals: int = 500
    adversarial: int = 200
    examples: bool = True

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "examples":
                if not isinstance(value, bool):
                    raise ParameterError(f.name, value, "must be True or False")
            elif isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 100_000:
                raise ParameterError(f.name, value, "must be a whole number of scenes in [0, 100000]")

    @classmethod
    def named(cls, size: str) -> "SetSizes":
        """``"quick"`` (30 scenes a set, under two minutes on 2 cores), ``"medium"`` (a few minutes) or ``"full"``.

        Under cylplan's test switch (``cylplan.RUNNING_AS_TEST``) ``"quick"`` is shortened to one scene
        per set, the same work on fewer scenes: the suite runs the quick run as a student types it.
        """
        import cylplan

        quick = (cls(easy=1, hard=1, dense=1, thin_posts=1, arm_long_way=1, arm_compact=1, low_goals=1,
                     adversarial=4, examples=False)
                 if cylplan.RUNNING_AS_TEST else
                 cls(easy=30, hard=30, dense=30, thin_posts=30, arm_long_way=30, arm_compact=30, low_goals=30,
                     adversarial=32))
        sizes = {"quick": quick,
                 "medium": cls(easy=50, hard=100, dense=50, thin_posts=50, arm_long_way=50, arm_compact=50,
                               low_goals=50, adversarial=60),
                 "full": cls()}
        if size not in sizes:
            raise ParameterError("size", size, f"must be one of {sorted(sizes)}")
        return sizes[size]


def scene_sets(sizes: SetSizes) -> dict[str, list[Scene]]:
    """Every set with at least one scene, by name, in the report's order."""
    builders = {"easy": (sizes.easy, lambda s: random_scene(s, hard=False)),
                "hard": (sizes.hard, lambda s: random_scene(s, hard=True)),
                "dense": (sizes.dense, dense_scene),
                "thin-posts": (sizes.thin_posts, thin_posts_scene),
                "arm-long-way": (sizes.arm_long_way, long_way_scene),
                "arm-compact": (sizes.arm_compact, lambda s: random_scene(s, hard=True, arm=COMPACT_ARM)
                                .replace(name=f"arm-compact-{s}")),
                "low-goals": (sizes.low_goals, low_goal_scene),
                "adversarial": (sizes.adversarial, adversarial_scene)}
    sets = {name: [build(seed) for seed in range(count)] for name, (count, build) in builders.items() if count}
    if sizes.examples:
        sets["examples"] = [Scene.example(name) for name in Scene.examples()]
    return sets


def dense_scene(seed: int, arm: Arm | None = None) -> Scene:
    """12–25 cylinders (radius 15–45 mm, height 100–600 mm), start and goal ≥ 200 mm apart."""
    arm = arm or Arm()
    rng = np.random.default_rng([seed, 1])
    for _ in range(1000):
        rows = _scattered_cylinders(rng, arm, int(rng.integers(12, 26)), (15.0, 45.0), (100.0, 600.0))
        scene = _with_start_and_goal(rng, arm, rows, f"dense-{seed}")
        if scene is not None:
            return scene
    raise SceneError("seed", seed, "gave no dense scene in 1000 tries: use another seed")


def thin_posts_scene(seed: int, arm: Arm | None = None) -> Scene:
    """6–12 posts of radius 5–12 mm and height 500–700 mm within 120 mm of the inner radius.

    Posts above 692 mm are too tall for the default arm to pass over (its
    horizontal arm rises to 682 mm, and keeps F_z = 10 mm over a top).

    Start and goal lie in the inner part of the workspace too, so the way
    between them runs among the posts, close to the column.
    """
    arm = arm or Arm()
    rng = np.random.default_rng([seed, 2])
    inner = arm.workspace_bounds().r_inner
    for _ in range(1000):
        rows: list[tuple[float, float, float, float]] = []
        count = int(rng.integers(6, 13))
        low, high = arm.q1_limits
        for _ in range(300):
            if len(rows) == count:
                break
            radius = float(rng.uniform(5.0, 12.0))
            r = float(rng.uniform(inner + radius + 3.0, inner + 120.0))
            angle = float(rng.uniform(low, high)) + math.pi / 2  # the arm's q1 = 0 points along +y
            _add_if_free(rows, arm, (r * math.cos(angle), r * math.sin(angle), radius, float(rng.uniform(500, 700))))
        if len(rows) < 4:
            continue
        scene = _with_start_and_goal(rng, arm, rows, f"thin-posts-{seed}", reach=(0.0, 220.0))
        if scene is not None:
            return scene
    raise SceneError("seed", seed, "gave no thin-posts scene in 1000 tries: use another seed")


def long_way_scene(seed: int) -> Scene:
    """``LONG_WAY_ARM``: start at q1 in [200°, 245°] just outside the core, goal at q1 in [−15°, 30°], 3–6 cylinders.

    The short way between them crosses q1's gap (250° to 340°), outside the
    workspace: the path must turn the long way round, through 220° or more.
    """
    arm = LONG_WAY_ARM
    rng = np.random.default_rng([seed, 3])
    (q2_low, q2_high), (q3_low, q3_high) = arm.q2_limits, arm.q3_limits
    for _ in range(1000):
        rows = _scattered_cylinders(rng, arm, int(rng.integers(3, 7)), (20.0, 70.0), (100.0, 500.0))
        ends = []
        # The start just outside the core, where one virtual goal cannot see round it; the goal anywhere.
        for (low, high), (near, far) in (((200.0, 245.0), (0.0, 0.15)), ((-15.0, 30.0), (0.2, 1.0))):
            q = np.array([float(to_radians(rng.uniform(low, high))), rng.uniform(q2_low, q2_high),
                          rng.uniform(q3_low + near * (q3_high - q3_low), q3_low + far * (q3_high - q3_low))])
            ends.append(np.round(arm.fk(q), 3))
        if _clear(arm, rows, ends[0]) and _clear(arm, rows, ends[1]):
            return _scene(rows, ends[0], ends[1], arm, f"arm-long-way-{seed}")
    raise SceneError("seed", seed, "gave no long-way scene in 1000 tries: use another seed")


def low_goal_scene(seed: int, arm: Arm | None = None) -> Scene:
    """2–5 cylinders plus one short one (height 200–320 mm) with the goal 8–25 mm above its top."""
    arm = arm or Arm()
    rng = np.random.default_rng([seed, 4])
    for _ in range(1000):
        short = _scattered_cylinders(rng, arm, 1, (30.0, 60.0), (200.0, 320.0))
        if not short:
            continue
        x, y, radius, height = short[0]
        offset = rng.uniform(0.0, 0.5 * radius) * np.array([math.cos(a := rng.uniform(0, 2 * math.pi)), math.sin(a)])
        goal = np.round(np.array([x + offset[0], y + offset[1], height + rng.uniform(8.0, 25.0)]), 3)
        if not arm.in_workspace(goal):
            continue
        others = _scattered_cylinders(rng, arm, int(rng.integers(2, 6)), (20.0, 70.0), (100.0, 600.0), taken=short)
        if not _clear(arm, others[1:] if others[:1] == short else others, goal):
            continue
        rows = short + [r for r in others if r not in short]
        start = _free_point(rng, arm, rows, goal)
        if start is not None:
            return _scene(rows, start, goal, arm, f"low-goals-{seed}")
    raise SceneError("seed", seed, "gave no low-goal scene in 1000 tries: use another seed")


#: The adversarial set's kinds, in turn by seed, and the status each must end with (every one within the budget).
#: Rings and walls cut the joint space in two: the planner proves it (``reachability``) rather than search.
ADVERSARIAL_KINDS: Final = {
    "ring": ("no_path",),  # posts all round the base, taller than the arm rises
    "wall": ("no_path",),  # a wall of posts across q1's sector
    "goal-in-margin": ("goal_blocked",),   # the arm at the goal 0.5 mm beside a post taller than the arm
    "boxed-start": ("start_blocked",),     # a post taller than the arm 0.5 mm beside the arm at the start
}


def adversarial_scene(seed: int) -> Scene:
    """Scenes no plan may solve, or must refuse at once: rings of posts, walls, goals in a margin, boxed-in starts.

    The kind goes by ``seed`` in ``ADVERSARIAL_KINDS``' order and is in the
    scene's name (``adversarial-<kind>-<seed>``); ``ADVERSARIAL_KINDS`` says
    the statuses a planner may answer it with.
    """
    arm = Arm()
    kind = list(ADVERSARIAL_KINDS)[seed % len(ADVERSARIAL_KINDS)]
    rng = np.random.default_rng([seed, 5])
    name = f"adversarial-{kind}-{seed}"
    low, high = arm.q1_limits
    for _ in range(1000):
        if kind == "ring":  # posts taller than the arm rises, across the inner radius: each sector a closed cell
            count, radius = int(rng.integers(4, 7)), float(rng.uniform(20.0, 30.0))
            r = arm.workspace_bounds().r_inner + radius - float(rng.uniform(3.0, 10.0))  # no reach passes inside
            turn = float(rng.uniform(0.0, 2 * math.pi))
            rows = [(r * math.cos(turn + 2 * math.pi * k / count), r * math.sin(turn + 2 * math.pi * k / count),
                     radius, 900.0) for k in range(count)]
            sector = 2 * math.pi / count  # start and goal in different cells
            q_a = float(rng.uniform(low, high - sector))
            q_b = float(rng.uniform(q_a + sector, high))
        elif kind == "wall":  # overlapping posts along a radial line between start and goal, taller than the arm
            q_a = float(rng.uniform(low, low + 0.3 * (high - low)))
            q_b = float(rng.uniform(low + 0.7 * (high - low), high))
            angle = (q_a + q_b) / 2 + math.pi / 2  # the arm's q1 = 0 points along +y
            b = arm.workspace_bounds()
            radius = float(rng.uniform(10.0, 14.0))
            rows = [(d * math.cos(angle), d * math.sin(angle), radius, 2000.0)
                    for d in np.arange(b.r_inner - 30.0, b.r_outer + 40.0, 1.6 * radius)]
        else:
            q_a = float(rng.uniform(low, low + 0.4 * (high - low)))
            q_b = float(rng.uniform(low + 0.6 * (high - low), high))
            rows = []
        q2 = float(rng.uniform(0.3, 0.7) * arm.q2_limits[1])
        q3 = float(rng.uniform(0.4, 0.9) * arm.q3_limits[1])
        start, goal = np.array([q_a, q2, q3, 0.0]), np.array([q_b, q2, q3, 0.0])
        if kind == "goal-in-margin":
            rows = [_post_beside_the_arm(arm, goal, 0.5, float(rng.uniform(15.0, 30.0)), 2000.0)]
        elif kind == "boxed-start":
            rows = [_post_beside_the_arm(arm, start, 0.5, float(rng.uniform(15.0, 30.0)), 2000.0)]
        try:
            return _scene([tuple(round(v, 6) for v in row) for row in rows], arm.fk(start), arm.fk(goal), arm, name)
        except SceneError:
            continue  # a post the draw put where the scene's own rules refuse it: draw again
    raise SceneError("seed", seed, f"gave no {kind} scene in 1000 tries: use another seed")


def _post_beside_the_arm(arm: Arm, q, gap: float, radius: float, height: float) -> tuple[float, float, float, float]:
    """A post of ``radius`` whose side lies ``gap`` mm from the horizontal arm at q, beside its middle."""
    carriage, hand, _ = (p[:2] for p in arm.body(q))
    mid = (carriage + hand) / 2
    across = np.array([-(hand[1] - carriage[1]), hand[0] - carriage[0]])
    x, y = mid + across / np.linalg.norm(across) * (radius + gap)
    return (float(x), float(y), radius, height)


# ------------------------------------------------------------------ helpers
def _scattered_cylinders(rng, arm: Arm, count: int, radii, heights, taken=()) -> list[tuple[float, float, float, float]]:
    rows = list(taken)
    for _ in range(400):
        if len(rows) == count + len(taken):
            break
        q = rng.uniform(arm.limits[:3, 0], arm.limits[:3, 1])
        centre = arm.fk(q)
        _add_if_free(rows, arm, (float(centre[0]), float(centre[1]), float(rng.uniform(*radii)),
                                 float(rng.uniform(*heights))))
    return [(round(x, 3), round(y, 3), round(r, 3), round(h, 3)) for x, y, r, h in rows]


def _add_if_free(rows: list, arm: Arm, row: tuple[float, float, float, float]) -> None:
    """Append ``row`` if its footprint lies in the workspace's top view and overlaps no other (5 mm apart)."""
    x, y, radius, _ = row
    b = arm.workspace_bounds()
    r = math.hypot(x, y)
    if r - radius < b.r_inner or r + radius > b.r_outer:
        return
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    rim = np.stack([x + radius * np.cos(angles), y + radius * np.sin(angles), np.full_like(angles, b.z_min)], axis=-1)
    if not arm.in_workspace(rim).all():
        return
    if any(math.hypot(x - o[0], y - o[1]) < radius + o[2] + 5.0 for o in rows):
        return
    rows.append(row)


def _clear(arm: Arm, rows, point) -> bool:
    if not len(rows):
        return True
    return not bool(body_touches(arm, np.array(rows, dtype=float), point, CLEARANCE).any())


def _free_point(rng, arm: Arm, rows, other, reach=None) -> np.ndarray | None:
    """A workspace point ≥ 200 mm from ``other`` and clear of ``rows``, or None after 200 tries."""
    for _ in range(200):
        q = rng.uniform(arm.limits[:3, 0], arm.limits[:3, 1])
        if reach is not None:
            q[2] = rng.uniform(*reach)
        point = np.round(arm.fk(q), 3)
        if (other is None or np.linalg.norm(point - other) >= 200.0) and _clear(arm, rows, point):
            return point
    return None


def _with_start_and_goal(rng, arm: Arm, rows, name: str, reach=None) -> Scene | None:
    start = _free_point(rng, arm, rows, None, reach)
    goal = None if start is None else _free_point(rng, arm, rows, start, reach)
    return None if goal is None else _scene(rows, start, goal, arm, name)


def _scene(rows, start, goal, arm: Arm, name: str) -> Scene:
    return Scene(obstacles=tuple(Cylinder(*r) for r in rows), start=start, goal=goal, arm=arm, name=name)


def tuning_scenes(count: int = 40) -> list[Scene]:
    """Khatib's tuning set: random scenes, three hard for one easy, from seeds no benchmark set uses."""
    return [random_scene(TUNING_SEED_BASE + k, hard=k % 4 != 0) for k in range(count)]
