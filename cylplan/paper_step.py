"""§3–§4 as printed: the paper's step, with only the fixes without which it cannot run (``mode="paper"``).

Kept apart from the corrected step so that each reads as its own pipeline:
the printed attract vector (eq. 6), the printed cone (eq. 22), the contact
found by walking from the foot point (eq. 15–17 as printed), the closest
obstacle by eq. (23), the printed repel vector (eq. 7–8) and step (eq. 11–12),
the printed arm test (eq. 18–20) and the printed q2 search (eq. 21). Its path
may run through obstacles or leave W; ``planner`` keeps it whole for study.
"""

from __future__ import annotations

import numpy as np

from . import collision, vectors
from .obstacles import contains
from .run_state import RunState, floats


def paper_step(run: RunState, target) -> str:
    """One printed step toward ``target``: "arrived" or "moved" (the printed pipeline never blocks)."""
    p, arm = run.params, run.arm
    p_h, target = np.array(run.points[-1]), np.array(target)
    v = vectors.attract(p_h, target)
    distance = float(np.linalg.norm(v))
    selected = np.flatnonzero(collision.ee_cone_select_paper(p_h, target, run.obstacles, p.cone_half_angle))
    detections: list = []
    for k in selected:
        row = run.obstacles[k]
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
    run.record(p_h, target, v, repels, resultant, alpha, selected)
    if distance <= alpha:
        candidate = np.asarray(target, dtype=float)
    else:
        candidate = np.array(list(run.saturate(floats(vectors.step(p_h, resultant, alpha)))[0]))
    q_c = clipped_joints(run, candidate)
    colliding = [i for i, row in enumerate(run.obstacles)
                 if collision.arm_distance_paper(arm, q_c, row, p.arm_margin, as_printed=True)["collides"]]
    if colliding:
        q_c = paper_q2_step(run, q_c)
        run.event(f"arm collision with obstacle {colliding[0]} (as printed)")
        candidate = arm.fk(q_c)
    run.append(floats(candidate), floats(q_c))
    return "arrived" if np.array_equal(candidate, target) else "moved"


def paper_q2_step(run: RunState, q_c):
    """Eq. (21) as printed: q2 ± i·u for i = 1 … m until the printed arm test is quiet."""
    p = run.params
    for i in range(1, p.paper_q2_tries + 1):
        for sign in run.rng.permutation([1.0, -1.0]):
            trial = q_c.copy()
            trial[1] += sign * i * p.q2_step
            trial = run.arm.clip(trial)
            if not any(collision.arm_distance_paper(run.arm, trial, row, p.arm_margin)["collides"]
                       for row in run.obstacles):
                return trial
    return q_c


def clipped_joints(run: RunState, point) -> np.ndarray:
    """(q1, q2, q3, 0) at ``point``, clipped to the joint limits (the printed pipeline may step outside W)."""
    q = np.zeros(4)
    q[:3] = run.arm.clip(run.arm.ik(point, check=False))
    return q
