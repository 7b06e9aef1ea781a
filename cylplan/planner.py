"""§6 The off-line path mode: one loop over the modules of §3–§5.

Each step: attract toward the current target (eq. 6), find the obstacles in
the cone (eq. 22), predict the end effector's contact with each (eq. 15–17),
add their repel vectors (eq. 7–10), take a step (eq. 11–12), check the arm at
the new point (eq. 18–20) and, if it would collide, lift or drop it with q2
(eq. 21). A virtual goal (eq. 24–27) is inserted first when the straight line
leaves the workspace, and the joint sets are solved at every point (§5-1).

This module is the loop (``field_loop``, Fig. 8) and its ends; each part it
calls is a module of its own, to be read beside the paper:

- ``corrected_step``: one step, each equation corrected, every motion proven
  clear before it is taken (``mode="corrected"``, the default);
- ``paper_step``: the printed pipeline with only the unavoidable fixes, to
  teach the errata (``mode="paper"``). Its path may run through obstacles;
  such a plan ends ``Status.COLLIDED``, a status the corrected mode never
  returns, and a path that steps outside the joint limits ends
  ``Status.LEFT_WORKSPACE``;
- ``escapes``: beyond the paper. The paper claims the vector method has no
  local minima; it has (``trap-near-core``). When progress stalls, the
  corrected planner escapes through a temporary waypoint around the blocking
  cylinder;
- ``postpass``: where the field still reaches a dead end, a joint-space
  RRT-Connect bridge (``bridge``) joins the path to the goal under the same
  margins and motion proof; a reached path is then shortened by proven-clear
  straight lines (``shortcut=False`` keeps the field's path; the trace always
  shows the field's steps);
- ``run_state``: the run's poses, targets and trace, and the per-obstacle
  distance bounds (a Verlet list) that rule most obstacles out of each step's
  tests without changing a decision;
- ``planner_params`` and ``plans``: the parameters, and the plan with its
  file format (PLAN.json).

Step-size unit (eq. 12): the paper's 0.2 and 1.2 have no unit. Read as
centimetres (2 mm near obstacles, 12 mm elsewhere) planning is 6–10× cheaper
than in millimetres and every motion is still proven clear, because the
motion check samples the arm body every 2 mm whatever the step. Read as inches
the steps jump into obstacles (errata item 13).
"""

from __future__ import annotations

import math
import time
from typing import Final, SupportsIndex

import numpy as np

from . import collision, escapes, postpass, reachability, virtual_goal
from .arm import Arm
from .collision import Joints, distance3
from .corrected_step import corrected_step
from .errors import OutOfWorkspace, ParameterError, shown
from .joints import exact_joint_solve
from .paper_step import paper_step
from .planner_params import MAX_Q2_TRIES, MAX_SEED, MAX_VG_ELEMENTS, PARAMETER_BOUNDS, PlannerParams, check_seed
from .plans import MAX_PLAN_BYTES, Plan, Status, StepRecord, Trace
from .run_state import DeferredRng, RunState, floats
from .scene import Scene

__all__ = ["plan", "field_at", "field_loop", "complete", "Plan", "PlannerParams", "Status", "StepRecord", "Trace",
           "PARAMETER_BOUNDS", "MAX_Q2_TRIES", "MAX_VG_ELEMENTS", "MAX_SEED", "MAX_PLAN_BYTES", "check_seed"]


def plan(scene: object, arm: object = None, params: object = None, seed: SupportsIndex = 0,
         cancel: object = None) -> Plan:
    """Plan a path for ``scene``: always terminates, with a ``Status``; the same seed gives the same path.

    Parameters outside their bounds (``PARAMETER_BOUNDS``, ``PlannerParams.check_for``)
    and seeds outside [0, 2**128 - 1] raise ``ParameterError``, as does an argument of
    the wrong kind (the arguments are typed ``object`` so that the compiled module's
    own type check does not answer with a bare TypeError first).

    Every plan ends within ``params.time_budget`` seconds of the planning
    thread's CPU time (plus at most a few steps): a plan that runs out ends
    ``Status.TIME_LIMIT`` with the path found so far, every motion of it proven
    clear. ``cancel``, anything with an ``is_set()`` method (a
    ``threading.Event``), ends the plan ``Status.CANCELLED`` once it is set: a
    live editor cancels the replan a new drag has made stale. The same seed
    gives the same path, except where the budget or a cancel ends the run.
    """
    checked_seed = check_seed(seed)
    if not isinstance(scene, Scene):
        raise ParameterError("scene", shown(scene), "must be a cylplan.Scene (Scene.example(name), Scene.load(path) "
                                                     "or random_scene(seed))")
    if arm is not None and not isinstance(arm, Arm):
        raise ParameterError("arm", shown(arm), "must be a cylplan.Arm or None (then the scene's arm)")
    if params is not None and not isinstance(params, PlannerParams):
        raise ParameterError("params", shown(params), "must be a cylplan.PlannerParams or None (the defaults)")
    the_arm = arm if isinstance(arm, Arm) else scene.arm
    the_params = params if isinstance(params, PlannerParams) else PlannerParams()
    the_params.check_for(scene, the_arm)
    if cancel is not None and not callable(getattr(cancel, "is_set", None)):
        raise ParameterError("cancel", shown(cancel), "must be None or have an is_set() method (a threading.Event)")
    return _plan(scene, the_arm, the_params, checked_seed, cull=True, cancel=cancel)


def _plan(scene: Scene, arm: Arm, params: PlannerParams, seed: int, cull: bool, cancel: object = None) -> Plan:
    """``plan``; with ``cull=False`` every test is computed, none ruled out by a distance bound."""
    started = time.perf_counter()
    run = RunState(scene, arm, params, seed, cull, cancel)
    status, message = field_loop(run)
    for event in run.pending_events:  # what the last dead end said ("arm blocked", …): no step follows to carry it
        run.event(event)
    run.pending_events = []
    if not run.paper:
        status, message = complete(run, status, message)
    points = np.array(run.points)
    solved = solved_joints(run)
    try:
        joints = np.array(solved) if solved is not None else exact_joint_solve(arm, points)
    except OutOfWorkspace:  # only the printed pipeline steps outside W: its path is kept for study
        status, message, joints = _left_workspace(arm, points)
    status, message, points, joints = _guard(arm, scene, params, status, message, points, joints)
    return Plan(status=status, points=points, joints=joints, virtual_goals=run.virtual_goals,
                trace=run.trace, steps=run.steps, seconds=time.perf_counter() - started,
                mode=params.mode, message=message, escapes=run.escapes, bridge_poses=run.bridge_poses,
                cpu_seconds=run.budget.used())


def solved_joints(run: RunState) -> list[tuple[float, float, float, float]] | None:
    """``joints.exact_joint_solve`` of the path (§5-1: the exact solve, not eq. 28–30) on plain floats, q4 = 0.

    None where a point lies outside W: the numpy solve then says which and why.
    """
    g = run.geometry
    out: list[tuple[float, float, float, float]] = []
    for p in run.points:
        if not g.in_workspace_one(p[0], p[1], p[2]):
            return None
        q = g.ik_one(p[0], p[1], p[2])
        q1, q2, q3 = g.clip_one(q[0], q[1], q[2])  # a point on W's edge lands exactly on the limit
        out.append((q1, q2, q3, 0.0))
    return out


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
    run = RunState(scene, scene.arm, params, check_seed(seed))
    run.append(floats(p_h), floats(scene.arm.ik(p_h)))
    run.steps = 1
    if params.mode == "paper":
        paper_step(run, floats(target))
    else:
        corrected_step(run, floats(target))
    return run.trace[-1]


# ------------------------------------------------------------ the loop (Fig. 8)
def field_loop(run: RunState) -> tuple[Status, str]:
    """The off-line path mode's loop (§6, Fig. 8): step, detect, escape, until a status."""
    start = run.scene.start
    run.append(floats(start), floats(run.arm.ik(start)))
    run.targets = [(floats(run.scene.goal), "goal")]
    if not run.paper and run.points[-1] != run.targets[-1][0]:
        known = known_impossible(run)
        if known is not None:
            return known
    if not ensure_line_in_workspace(run):
        return Status.NO_VIRTUAL_GOAL, "the straight line leaves the workspace and no proper virtual goal was found"
    best, since_best = run.distance_to_target(), 0
    p = run.params
    goal = run.targets[0][0]
    closest = distance3(goal, run.points[-1])  # the nearest the end effector has come to the goal
    closest_at_dead_ends: list[float] = []
    while run.steps < run.max_steps:
        if run.budget.spent():
            return stopped(run, f"at step {run.steps}")
        target, kind = run.targets[-1]
        if run.points[-1] == target:  # already there (start == goal, or a waypoint hit exactly)
            outcome = "arrived"
        else:
            run.steps += 1
            outcome = paper_step(run, target) if run.paper else corrected_step(run, target)
        if outcome == "arrived":
            run.targets.pop()
            if not run.targets:
                return Status.REACHED, "goal reached"
            run.pending_events.append(f"{kind} reached")
            if not ensure_line_in_workspace(run):
                return Status.NO_VIRTUAL_GOAL, "no proper virtual goal toward the next target"
            best, since_best = run.distance_to_target(), 0
            continue
        closest = min(closest, distance3(goal, run.points[-1]))
        distance = run.distance_to_target()
        if distance < best - 0.5 * run.alpha_near:
            best, since_best = distance, 0
        else:
            since_best += 1
        if outcome == "blocked" or since_best >= run.stall_window:
            reason = "arm blocked" if outcome == "blocked" else "stall"
            run.pending_events.append(reason)
            if run.escapes == 0 and not run.paper and p.escape and p.bridge_iterations > 0:
                proof = no_path(run, reachability.FIRST_RESOLUTION_MM)  # no escape can get round a wall
                if proof is not None:
                    status = Status.ARM_BLOCKED if outcome == "blocked" else Status.LOCAL_MINIMUM
                    run.event(f"{reason}: no path exists ({len(proof.walls)} obstacle(s) wall the start in)")
                    return Status.NO_PATH, _no_path_message(run, proof, status,
                                                            f"{reason} at step {run.steps}, before any escape")
            closest_at_dead_ends.append(closest)
            if not run.paper and p.escape and p.bridge_iterations > 0 and escapes_futile(closest_at_dead_ends,
                                                                                         run.alpha_far):
                status = Status.ARM_BLOCKED if outcome == "blocked" else Status.LOCAL_MINIMUM
                run.pending_events.append(f"{FUTILE_ESCAPES} escapes brought the arm less than {run.alpha_far:g} mm "
                                          "nearer the goal")
                return status, (f"{reason} at step {run.steps} after {run.escapes} escapes, the last "
                                f"{FUTILE_ESCAPES} no nearer the goal")
            if run.paper or not p.escape or run.escapes >= p.max_escapes or not escapes.escape(run):
                status = Status.ARM_BLOCKED if outcome == "blocked" else Status.LOCAL_MINIMUM
                return status, f"{reason} at step {run.steps} after {run.escapes} escapes"
            best, since_best = run.distance_to_target(), 0
    return Status.STEP_LIMIT, f"{run.max_steps} steps taken without reaching the goal"


#: Escapes in a row that may bring the end effector no nearer the goal before the bridge takes over.
FUTILE_ESCAPES: Final = 3


def escapes_futile(closest_at_dead_ends: list[float], progress: float) -> bool:
    """Have the last ``FUTILE_ESCAPES`` escapes failed to bring the end effector ``progress`` mm nearer the goal?

    ``closest_at_dead_ends[k]`` is the nearest the end effector had come to
    the goal at the k-th dead end. Where escape after escape leads to a dead
    end no nearer than before (thin posts round the core), more waypoints
    seldom help and each costs a walk of the field: the bridge is then
    quicker.
    """
    n = len(closest_at_dead_ends)
    return n > FUTILE_ESCAPES and closest_at_dead_ends[-1] > closest_at_dead_ends[n - 1 - FUTILE_ESCAPES] - progress


def complete(run: RunState, status: Status, message: str) -> tuple[Status, str]:
    """Bridge a failed field to the goal (``bridge``), then shorten a reached path (corrected mode).

    The bridge answers the field's dead ends (a local minimum, a blocked
    arm, no virtual goal), not a spent ``max_steps`` budget, and runs only
    with ``escape`` on: ``escape=False`` is the bare field, as the paper
    describes it.
    """
    p = run.params
    dead_end = status in (Status.LOCAL_MINIMUM, Status.ARM_BLOCKED, Status.NO_VIRTUAL_GOAL)
    if dead_end and p.escape and p.bridge_iterations > 0:  # not STEP_LIMIT: that is the caller's budget
        proof = no_path(run)
        if proof is not None:
            run.event(f"field ended {status.value}: no path exists ({len(proof.walls)} obstacle(s) wall the start in)")
            return Status.NO_PATH, _no_path_message(run, proof, status, message)
        poses = postpass.bridge_to_goal(run)
        run.bridge_poses = poses
        if poses:
            run.event(f"field ended {status.value}: joint-space bridge of {poses} poses to the goal")
            message = f"goal reached through a joint-space bridge after the field ended {status.value} ({message})"
            status = Status.REACHED
        elif run.budget.reason:
            return stopped(run, f"in the joint-space bridge, after the field ended {status.value} ({message})")
    if status is Status.REACHED and p.shortcut:
        made = postpass.shortcut(run)
        if made:
            run.event(f"shortcut pass: {made} straight line(s)")
        cut = postpass.smooth(run)
        if cut:
            run.event(f"smoothing: {cut} corner(s) cut by proven chords")
        if run.budget.reason:
            run.event("shortcut pass cut short by the time budget")
    return status, message


def no_path(run: RunState, resolutions: tuple[float, ...] = reachability.RESOLUTIONS_MM) -> reachability.Separation | None:
    """The proof that no motion from the start to the goal keeps the margins (``reachability``), or None.

    The answer depends on the scene alone, so a resolution at which it
    already failed in this run is not tried again.
    """
    untried = tuple(r for r in resolutions if r not in run.proofs_tried)
    if not untried:
        return None
    run.proofs_tried.extend(untried)
    goal = run.scene.goal
    q_goal = run.geometry.ik_one(float(goal[0]), float(goal[1]), float(goal[2]))
    return reachability.separation(run.geometry, run.rows, run.margins, run.q[0], q_goal, untried)


def _no_path_message(run: RunState, proof: reachability.Separation, status: Status, message: str) -> str:
    f, f_z, f_ee = proof.margins
    walls = proof.walls
    shown_walls = [str(k) for k in walls[:5]] + ([f"{len(walls) - 5} more"] if len(walls) > 6 else
                                                   [str(k) for k in walls[5:]])
    named = (f"obstacle {walls[0]} walls" if len(walls) == 1
             else "obstacles " + ", ".join(shown_walls[:-1]) + f" and {shown_walls[-1]} wall")
    kept = (f"no motion from the start to the goal keeps the margins (F = {f:g}, F_z = {f_z:g}, F_ee = {f_ee:g} mm)"
            if proof.margins == run.margins else
            f"the start and goal keep only {f / run.margins[0]:.0%} of the margins, and no motion between them keeps "
            f"even that (F = {f:.2g}, F_z = {f_z:.2g}, F_ee = {f_ee:.2g} mm)")
    return (f"no path exists: {kept}, not even at the arm's top height, where {named} the start in; the field ended "
            f"{status.value} ({message}). Move one of them, or lower the margins")


def stopped(run: RunState, where: str) -> tuple[Status, str]:
    """The status and message of a run its budget ended: out of time, or cancelled by the caller."""
    status = Status.CANCELLED if run.budget.reason == "cancelled" else Status.TIME_LIMIT
    return status, run.budget.why(where)


def known_impossible(run: RunState) -> tuple[Status, str] | None:
    """What no search can get round, found before any (corrected mode): the arm at the start or the goal too close.

    The motion proof demands ``sweep_margin`` at every pose of a motion, its
    ends included, so where the arm at the goal lies nearer than that to an
    obstacle no proven motion can end there (``GOAL_BLOCKED``); where the arm
    at the start does, no proven motion can leave it, and only a pure q2 lift
    (eq. 21) could: when no q2 height at the start keeps the margins either,
    the start is boxed in (``START_BLOCKED``). "Nearer than sweep_margin" is
    tested as a hit of the cylinder grown by sweep_margin/√2, which lies
    wholly within that distance, so neither status is ever given to a scene
    the search could have solved.
    """
    g, margin = run.geometry, run.sweep_margin
    q_start = run.q[0]
    goal = run.scene.goal
    q_ik = g.ik_one(float(goal[0]), float(goal[1]), float(goal[2]))
    q_goal = g.clip_one(q_ik[0], q_ik[1], q_ik[2])
    near_goal = _nearer_than(run, q_goal, margin)
    if near_goal >= 0:
        return (Status.GOAL_BLOCKED,
                f"the arm at the goal is within sweep_margin = {margin:g} mm of obstacle {near_goal}, so no proven "
                f"motion can end there: move the goal away from it, or lower sweep_margin")
    near_start = _nearer_than(run, q_start, margin)
    if near_start >= 0 and not _some_lift_keeps_margins(run, q_start):
        return (Status.START_BLOCKED,
                f"the arm at the start is within sweep_margin = {margin:g} mm of obstacle {near_start} and no q2 "
                f"height there keeps the margins, so no proven motion can leave it: move the start away from it, "
                f"or lower the margins")
    return None


def _nearer_than(run: RunState, q: Joints, distance: float) -> int:
    """The first obstacle the arm at q is certainly nearer than ``distance`` to, or -1."""
    grown = distance * (1.0 - 1e-9) / math.sqrt(2.0)  # a hit of the box grown by this lies within ``distance``
    body = collision.body_one(run.geometry, q[0], q[1], q[2])
    for i, row in enumerate(run.rows):
        if collision.body_hits_one(body, row, grown, grown, grown):
            return i
    return -1


def _some_lift_keeps_margins(run: RunState, q: Joints) -> bool:
    """Is there a q2 height, at q's q1 and q3, where the arm keeps the planner's margins (eq. 21's search)?"""
    g = run.geometry
    f, f_z, f_ee = run.margins
    count = int(math.ceil((g.q2_high - g.q2_low) / run.q2_step))
    for i in range(1, count + 1):
        for delta in (i * run.q2_step, -i * run.q2_step):
            q2 = q[1] + delta
            if not g.q2_low <= q2 <= g.q2_high:
                continue
            body = collision.body_one(g, q[0], q2, q[2])
            clear = True
            for row in run.rows:
                if collision.body_hits_one(body, row, f, f_z, f_ee):
                    clear = False
                    break
            if clear:
                return True
    return False


def ensure_line_in_workspace(run: RunState) -> bool:
    """Insert a virtual goal when the line to the current target leaves W (§4-4)."""
    p_h, target = np.array(run.points[-1]), np.array(run.targets[-1][0])
    leaves = (virtual_goal.leaves_workspace_paper(run.arm, p_h, target) if run.paper
              else not virtual_goal.segment_in_workspace(run.arm, p_h, target))
    if not leaves:
        return True
    v_g = virtual_goal.find_virtual_goal(run.arm, run.obstacles, p_h, target, DeferredRng(run),
                                         run.params.margins, paper=run.paper, t_step=run.params.vg_t_step,
                                         random_tries=run.params.vg_random_tries)
    if v_g is None:
        return False
    run.targets.append((floats(v_g), "virtual goal"))
    run.virtual_goals.append(v_g)
    run.pending_events.append("virtual goal set")
    return True


# ------------------------------------------------------------ the ends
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
