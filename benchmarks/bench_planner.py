"""Planner: per-step and per-plan cost, against a plain numpy version of the same step, in one run.

Also measures what the local-minimum escape buys on the hard random scenes.
"""

from __future__ import annotations

import collections
import statistics
import time

import numpy as np

import cylplan
from cylplan import collision, vectors

from common import row


def numpy_step(arm, params, obstacles, p_h, q_h, target):
    """One corrected planner step written with the vectorised (numpy) functions: the baseline."""
    distance = float(np.linalg.norm(target - p_h))
    selected = np.flatnonzero(collision.ee_cone_select(p_h, target, obstacles, params.cone_half_angle, params.ee_margin))
    t, _, normal = collision.segment_entry(p_h, target, obstacles[selected], params.ee_margin)
    hit = np.isfinite(t)
    d_a = t[hit] * distance
    repel = vectors.repel_normal(normal[hit], d_a, params.rho, params.k_rep)
    r = vectors.resultant(vectors.attract(p_h, target) / distance, repel)
    alpha = vectors.step_size(d_a, params.rho, params.alpha_near, params.alpha_far)
    candidate = arm.fk(arm.clip(arm.ik(vectors.step(p_h, r, alpha), check=False)))
    q_c = np.append(arm.ik(candidate, check=False), 0.0)
    collision.body_hits(arm, q_c, obstacles, *params.margins).any()
    collision.motion_hits(arm, q_h, q_c, obstacles, params.sweep_margin, params.sweep_spacing)
    return candidate


def per_step_baseline(scene, plan_result, params) -> float:
    """Seconds per step of ``numpy_step`` replayed on the states the planner visited."""
    arm, obstacles = scene.arm, scene.obstacle_array
    states = [(r.point, r.target) for r in plan_result.trace]
    joints = {tuple(p): np.append(arm.ik(p, check=False), 0.0) for p, _ in states}
    start = time.perf_counter()
    for p_h, target in states:
        numpy_step(arm, params, obstacles, p_h, joints[tuple(p_h)], target)
    return (time.perf_counter() - start) / len(states)


def median_plan_time(scene, repeats=9) -> tuple[float, cylplan.Plan]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = cylplan.plan(scene, seed=0)
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def main() -> dict:
    params = cylplan.PlannerParams()
    out = {}
    print("Planner, example scenes (median of 9 plans; per step against the numpy version of the same step):")
    for name in cylplan.Scene.examples():
        scene = cylplan.Scene.example(name)
        seconds, result = median_plan_time(scene)
        baseline = per_step_baseline(scene, result, params)
        per_step = seconds / result.steps
        print(row(f"{name}: plan ({result.steps} steps, {result.status.value})", seconds, unit="ms", scale=1e3))
        print(row("  per step [numpy step = baseline]", per_step, baseline, unit="us", scale=1e6))
        out[name] = {"plan_ms": seconds * 1e3, "step_us": per_step * 1e6, "step_ratio": per_step / baseline}
    scenes = [cylplan.random_scene(seed, hard=True) for seed in range(300)]
    steps, baseline_time, counts, no_escape = 0, 0.0, collections.Counter(), collections.Counter()
    start = time.perf_counter()
    results = [cylplan.plan(s, seed=k) for k, s in enumerate(scenes)]
    total = time.perf_counter() - start
    for scene, result in zip(scenes[:30], results[:30]):
        baseline_time += per_step_baseline(scene, result, params) * result.steps
    steps30 = sum(r.steps for r in results[:30])
    for r in results:
        steps += r.steps
        counts[r.status.value] += 1
    plain = params.replace(escape=False)
    for k, s in enumerate(scenes):
        no_escape[cylplan.plan(s, params=plain, seed=k).status.value] += 1
    print(f"300 hard random scenes (one core): {total:.2f} s in all, {steps} steps")
    print(row("  per step [numpy step = baseline, first 30 scenes]", total / steps, baseline_time / steps30,
              unit="us", scale=1e6))
    print(f"  with escape:    {dict(counts)}")
    print(f"  without escape: {dict(no_escape)}")
    out["hard300_s"] = total
    out["hard300_reached"] = counts["reached"]
    out["hard300_reached_no_escape"] = no_escape["reached"]
    return out


if __name__ == "__main__":
    main()
