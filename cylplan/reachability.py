"""Beyond the paper: a proof that no path exists, for the scenes no search can solve.

The paper's planner, its escapes and the bridge can only fail to find a path;
none of them can tell "no path found" from "no path exists", so a search of a
hopeless scene runs until its iterations or its time budget are spent. For a
cylindrical arm among upright cylinders the question has an exact answer that
costs a millisecond, because the arm's height q2 never hurts on the way up:

* **Raising the arm frees it.** The horizontal arm meets an obstacle only
  while it runs no higher than the obstacle's top plus F_z, and the gripper
  drop only while its lower end P_h is no higher than the top plus F_ee
  (corrected eq. 18–20, ``collision.body_hits_one``). So a pose that keeps
  the margins still keeps them with q2 at its upper limit, q1 and q3 unchanged.
* **So the top height decides.** Take any motion from the start to the goal
  that keeps the margins and replace its q2 by the upper limit throughout: it
  still keeps them. Start and goal are joined in the whole joint space if and
  only if they are joined in the plane (q1, q3) at the top height. (q4 turns
  the gripper about its own axis and moves no body point.)
* **That plane is cut into columns** of q1. Within a column a body point at
  radius ρ from the base axis moves at most ρ·h across when q1 moves by h
  from the column's middle, so where the body at the middle angle comes
  within R + F − ρ·h of an obstacle's axis, it comes within R + F at every
  angle of the column. For each obstacle that reaches the arm's top height
  this blocks one interval of q3 in the column, computed exactly: the arm's
  segment reaches the obstacle from some q3 on (the arm only grows as q3 does),
  and the drop passes over it for a band of q3. Where nothing is certainly
  blocked the pose may be free.
* **Regions of the plane are then joined** where free intervals of
  neighbouring columns overlap (touching counts). If the start's region and
  the goal's are still apart, no motion between them keeps the margins: not
  the field's, not the bridge's, not any planner's.

The proof is one-sided: "apart" is certain, "joined" only means the search
may succeed, and a column's shrink loses a sliver of free space, so a scene
is tried at 4 mm, then 1 mm of the largest body motion a column allows
(``RESOLUTIONS_MM``). It needs the arm never to go below the
floor (d1 + q2's lower limit ≥ 0), since below it eq. (18)–(20) test nothing
and raising the arm would no longer only free it. The claim is about motions
that keep the margins all the way; the planner proves its motions with
``sweep_margin`` between poses that keep the margins, a little less, so on a
gap narrower than the margins it could once squeeze through (measured: one
thin-posts scene in 500, at 9.9 mm of a 10 mm margin). It no longer tries.

``separation`` is run by the planner at the field's first dead end, at 4 mm
only (``FIRST_RESOLUTION_MM``, before any escape: ``planner.field_loop``), and
again at 4 and 1 mm where the field ends in a dead end, before the bridge
(``planner.complete``); the plan then ends ``NO_PATH`` with the field's path
and the obstacles that wall the start in.
"""

from __future__ import annotations

import math
from typing import Final

from mypy_extensions import mypyc_attr

from . import collision
from .arm import ArmGeometry
from .collision import Joints, Row

#: mm: the largest sideways motion of a body point within one column of q1, tried in turn until one proves.
#: (A failed proof costs about 0.3 ms at 4 mm and 1.3 ms at 1 mm, compiled; 0.25 mm would cost 5 ms more and
#: proved no scene the two did not, over 500 thin-posts and 200 adversarial scenes.)
RESOLUTIONS_MM: tuple[float, ...] = (4.0, 1.0)
#: The coarse proof the field loop tries at its first dead end, before any escape.
FIRST_RESOLUTION_MM: tuple[float, ...] = (4.0,)
#: Columns at most, whatever the q1 range and reach: bounds the proof's cost (about 1 ms per 1000 columns compiled).
MAX_COLUMNS: Final = 20_000
#: The smallest fraction of the margins a proof is made at: below it the start or goal nearly touches an obstacle.
MIN_FRACTION: Final = 1.0 / 64.0
#: mm: every certainly-blocked interval is shrunk by this much more, against rounding.
ROUNDING_MM: Final = 1e-6

# A blocked interval of q3 in a column: (low, high, obstacle index); high may be +inf (the arm's segment).
Blocked = tuple[float, float, int]


@mypyc_attr(native_class=False)  # a plain Python class even when compiled: read by the planner and the tests
class Separation:
    """What ``separation`` proved: the start's and goal's regions of the joint space are apart."""

    def __init__(self, walls: list[int], columns: int, resolution: float, margins: tuple[float, float, float]):
        self.walls = walls            #: obstacle indices that bound the start's region, in order
        self.columns = columns        #: q1 columns of the proof that succeeded
        self.resolution = resolution  #: mm, the largest sideways body motion within one of them
        self.margins = margins        #: (F, F_z, F_ee) no motion keeps: the planner's, or the share start and goal keep

    def __repr__(self) -> str:
        return (f"Separation(walls={self.walls}, columns={self.columns}, resolution={self.resolution}, "
                f"margins={self.margins})")


def separation(g: ArmGeometry, rows: list[Row], margins: tuple[float, float, float], q_start: Joints,
               q_goal: Joints, resolutions: tuple[float, ...] = RESOLUTIONS_MM) -> Separation | None:
    """A proof that no motion from q_start to q_goal keeps ``margins`` (F, F_z, F_ee), or None (none found).

    Where the start or the goal itself lies nearer an obstacle than the
    margins (the planner lets a start be as near as ``sweep_margin``), the
    proof is about the largest fraction of the margins both keep
    (``Separation.margins``): no motion keeps even those.

    None means only that the search may succeed: the scene is joined at the
    finest resolution tried, or the proof does not apply (an arm that can go
    below the floor, or a start or goal touching an obstacle).
    """
    if g.d1 + g.q2_low < 0.0:
        return None
    kept = _fraction_kept(g, rows, margins, q_start, q_goal)
    if kept < MIN_FRACTION:
        return None
    proof_margins = (margins[0] * kept, margins[1] * kept, margins[2] * kept)
    span = g.q1_high - g.q1_low
    for resolution in resolutions:
        columns = min(MAX_COLUMNS, max(1, int(math.ceil(span * g.r_outer / (2.0 * resolution)))))
        walls = _apart(g, rows, proof_margins, q_start, q_goal, columns)
        if walls is not None:
            return Separation(walls, columns, resolution, proof_margins)
        if columns == MAX_COLUMNS:
            break
    return None


def _fraction_kept(g: ArmGeometry, rows: list[Row], margins: tuple[float, float, float], q_start: Joints,
                   q_goal: Joints) -> float:
    """The largest fraction (to 1/1024) of ``margins`` that the arm keeps at both q_start and q_goal; 1 if all of them."""
    if _both_keep(g, rows, margins, 1.0, q_start, q_goal):
        return 1.0
    low, high = 0.0, 1.0  # both keep ``low``·margins, not ``high``·margins (keeping a margin keeps every smaller one)
    for _ in range(10):
        middle = 0.5 * (low + high)
        if _both_keep(g, rows, margins, middle, q_start, q_goal):
            low = middle
        else:
            high = middle
    return low


def _both_keep(g: ArmGeometry, rows: list[Row], margins: tuple[float, float, float], fraction: float, q_a: Joints,
               q_b: Joints) -> bool:
    scaled = (margins[0] * fraction, margins[1] * fraction, margins[2] * fraction)
    return _keeps(g, rows, scaled, q_a) and _keeps(g, rows, scaled, q_b)


def _keeps(g: ArmGeometry, rows: list[Row], margins: tuple[float, float, float], q: Joints) -> bool:
    """Does the arm at pose q keep the margins from every obstacle (the ends of the motions the proof is about)?"""
    body = collision.body_one(g, q[0], q[1], q[2])
    for row in rows:
        if collision.body_hits_one(body, row, margins[0], margins[1], margins[2]):
            return False
    return True


def blocked_q3(g: ArmGeometry, rows: list[Row], margins: tuple[float, float, float], angle: float,
               half_width: float) -> list[Blocked]:
    """The q3 intervals where the arm at the top height is certainly within ``margins`` of an obstacle,
    at every q1 within ``half_width`` of ``angle``.

    For each obstacle the arm's top height reaches (its horizontal arm at
    d1 + q2_high, its hand a3 lower), in top view: the arm's segment runs
    from the carriage C (a2 from the axis) along u, the hand at distance
    L = d4 + q3 along it. A disc of radius r about the obstacle's axis P
    covers the part t ± w of the line, t = (P − C)·u, w = √(r² − d⊥²): the
    segment [0, L] meets it from L = t − w on, the hand while L ∈ [t − w, t + w].
    r is the grown radius less ρ·half_width, ρ the farthest body point that
    can be within it.
    """
    f, f_z, f_ee = margins
    c, s = math.cos(angle), math.sin(angle)
    carriage_x, carriage_y = g.a2 * c, g.a2 * s
    ux, uy = -s, c  # the arm's direction (q1 = 0 points along +y)
    arm_z = g.d1 + g.q2_high
    hand_z = arm_z - g.a3
    out: list[Blocked] = []
    for k in range(len(rows)):
        x, y, radius, height = rows[k]
        px, py = x - carriage_x, y - carriage_y
        t = px * ux + py * uy
        across = abs(px * uy - py * ux)
        farthest = math.sqrt(x * x + y * y) + radius + max(f, f_ee)
        if arm_z <= height + f_z:
            w = _half_chord(radius + f - farthest * half_width, across)
            if w >= 0.0 and t + w >= 0.0:
                out.append((t - w - g.d4, math.inf, k))
        if hand_z <= height + f_ee:
            w = _half_chord(radius + f_ee - farthest * half_width, across)
            if w >= 0.0:
                out.append((t - w - g.d4, t + w - g.d4, k))
    return out


def _half_chord(r: float, across: float) -> float:
    """Half the chord a line ``across`` from a disc's centre cuts from the disc of radius r (rounding taken off); -1 if none."""
    r -= ROUNDING_MM
    if r <= 0.0 or across > r:
        return -1.0
    return math.sqrt(r * r - across * across)


def free_q3(blocked: list[Blocked], low: float, high: float) -> list[tuple[float, float, int, int]]:
    """The free intervals of [low, high] between ``blocked`` ones: (low, high, obstacle below, obstacle above; -1 none)."""
    ordered = sorted(blocked)
    out: list[tuple[float, float, int, int]] = []
    at, below = low, -1
    for lo, hi, k in ordered:
        if lo > at:
            out.append((at, min(lo, high), below, k if lo <= high else -1))
        if hi > at:
            at, below = hi, k
        if at >= high:
            return out
    out.append((at, high, below, -1))
    return out


def _apart(g: ArmGeometry, rows: list[Row], margins: tuple[float, float, float], q_start: Joints, q_goal: Joints,
           columns: int) -> list[int] | None:
    """With ``columns`` columns: the obstacles walling in the start's region if it is apart from the goal's, else None."""
    width = (g.q1_high - g.q1_low) / columns
    parent: list[int] = []
    spans: list[list[tuple[float, float, int, int]]] = []  # per column, its free intervals (lo, hi, below, above)
    firsts: list[int] = []  # per column, the index of its first free interval in ``parent``
    blocked_by_column: list[list[Blocked]] = []
    for j in range(columns):
        blocked = blocked_q3(g, rows, margins, g.q1_low + (j + 0.5) * width, 0.5 * width)
        free = free_q3(blocked, g.q3_low, g.q3_high)
        first = len(parent)
        for _ in free:
            parent.append(len(parent))
        if j > 0:
            _join(parent, spans[j - 1], firsts[j - 1], free, first)
        spans.append(free)
        firsts.append(first)
        blocked_by_column.append(blocked)
    start = _region(parent, spans, firsts, width, g.q1_low, q_start)
    goal = _region(parent, spans, firsts, width, g.q1_low, q_goal)
    if start < 0 or goal < 0 or start == goal:
        return None
    return _walls(parent, spans, firsts, blocked_by_column, start)


def _root(parent: list[int], a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


def _join(parent: list[int], left: list[tuple[float, float, int, int]], left_first: int,
          right: list[tuple[float, float, int, int]], right_first: int) -> None:
    """Join every free interval of a column with those of the next that it overlaps (both lists in order)."""
    a, b = 0, 0
    while a < len(left) and b < len(right):
        if left[a][0] <= right[b][1] and right[b][0] <= left[a][1]:
            ra, rb = _root(parent, left_first + a), _root(parent, right_first + b)
            if ra != rb:
                parent[ra] = rb
        if left[a][1] < right[b][1]:
            a += 1
        else:
            b += 1


def _region(parent: list[int], spans: list[list[tuple[float, float, int, int]]], firsts: list[int], width: float,
            q1_low: float, q: Joints) -> int:
    """The region (a root in ``parent``) of the free interval holding pose q, or -1 if q lies in none."""
    j = min(len(spans) - 1, max(0, int((q[0] - q1_low) / width)))
    for i in range(len(spans[j])):
        lo, hi, _, _ = spans[j][i]
        if lo - 1e-9 <= q[2] <= hi + 1e-9:
            return _root(parent, firsts[j] + i)
    return -1


def _walls(parent: list[int], spans: list[list[tuple[float, float, int, int]]], firsts: list[int],
           blocked_by_column: list[list[Blocked]], region: int) -> list[int]:
    """The obstacles whose blocked intervals bound ``region``: in its columns, or across from them in the next."""
    found: set[int] = set()
    for j in range(len(spans)):
        for i in range(len(spans[j])):
            lo, hi, below, above = spans[j][i]
            if _root(parent, firsts[j] + i) != region:
                continue
            for k in (below, above):
                if k >= 0:
                    found.add(k)
            for n in (j - 1, j + 1):
                if 0 <= n < len(spans):
                    for b_lo, b_hi, k in blocked_by_column[n]:
                        if b_lo <= hi and lo <= b_hi:
                            found.add(k)
    return sorted(found)
