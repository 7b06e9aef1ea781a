"""Planner: per-step and per-plan cost, against a plain numpy version of the same step, in one run.

Also measures the same planner run as plain Python (CYLPLAN_PURE_PYTHON=1, in a
subprocess, because the compiled modules are already imported here), and what
the local-minimum escape buys on the hard random scenes.
"""

from __future__ import annotations

import collections
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import cylplan
from cylplan import collision, vectors

from common import row, sized

HARD_SCENES = sized(300, 6)
REPEATS = sized(5, 1)  # whole passes over the 300 hard scenes; the best and the median are reported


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


def median_plan_time(scene, repeats=sized(9, 1)) -> tuple[float, cylplan.Plan]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = cylplan.plan(scene, seed=0)
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def hard_scene_passes(repeats: int = REPEATS) -> dict:
    """Plan the hard scenes ``repeats`` times over: seconds per pass (best, median), steps, and the plans."""
    scenes = [cylplan.random_scene(seed, hard=True) for seed in range(HARD_SCENES)]
    passes = []
    for _ in range(repeats):
        start = time.perf_counter()
        results = [cylplan.plan(s, seed=k) for k, s in enumerate(scenes)]
        passes.append(time.perf_counter() - start)
    steps = sum(r.steps for r in results)
    return {"best_s": min(passes), "median_s": statistics.median(passes), "steps": steps,
            "kernel": cylplan.KERNEL, "scenes": scenes, "results": results}


def plain_python_passes() -> dict:
    """``hard_scene_passes`` in a fresh interpreter that loads cylplan's .py sources, not the compiled files."""
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); import bench_planner as b; "
            "r = b.hard_scene_passes(); print(json.dumps({k: r[k] for k in ('best_s', 'median_s', 'steps', 'kernel')}))")
    env = {**os.environ, "CYLPLAN_PURE_PYTHON": "1"}
    here = os.path.dirname(os.path.abspath(__file__))
    done = subprocess.run([sys.executable, "-c", code, here], env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def main() -> dict:
    params = cylplan.PlannerParams()
    out = {"kernel": cylplan.KERNEL}
    print(f"Planner ({cylplan.KERNEL}); example scenes, median of 9 plans; per step against the numpy step:")
    for name in cylplan.Scene.examples():
        scene = cylplan.Scene.example(name)
        seconds, result = median_plan_time(scene)
        baseline = per_step_baseline(scene, result, params)
        per_step = seconds / result.steps
        print(row(f"{name}: plan ({result.steps} steps, {result.status.value})", seconds, unit="ms", scale=1e3))
        print(row("  per step [numpy step = baseline]", per_step, baseline, unit="us", scale=1e6))
        out[name] = {"plan_ms": seconds * 1e3, "step_us": per_step * 1e6, "step_ratio": per_step / baseline}

    hard = hard_scene_passes()
    scenes, results, steps = hard["scenes"], hard["results"], hard["steps"]
    baseline_time = sum(per_step_baseline(s, r, params) * r.steps for s, r in zip(scenes[:30], results[:30]))
    baseline = baseline_time / sum(r.steps for r in results[:30])
    plain = plain_python_passes()
    assert plain["steps"] == steps, "the plain-Python planner took other steps"
    print(f"{HARD_SCENES} hard random scenes, one core, {REPEATS} passes, {steps} steps a pass:")
    print(row("  a pass, best", hard["best_s"], unit="ms", scale=1e3))
    print(row("  a pass, median", hard["median_s"], unit="ms", scale=1e3))
    print(row("  the numpy step, first 30 scenes [baseline]", baseline, unit="us", scale=1e6))
    print(row("  per step, best [numpy step = baseline]", hard["best_s"] / steps, baseline, unit="us", scale=1e6))
    print(row("  per step, median [numpy step = baseline]", hard["median_s"] / steps, baseline, unit="us", scale=1e6))
    print(row("  per step, best [plain Python = baseline]", hard["best_s"] / steps, plain["best_s"] / steps,
              unit="us", scale=1e6))
    print(row("  plain Python per step, best [numpy step]", plain["best_s"] / steps, baseline, unit="us", scale=1e6))

    counts, no_escape = collections.Counter(), collections.Counter()
    for r in results:
        counts[r.status.value] += 1
    plain_field = params.replace(escape=False)
    for k, s in enumerate(scenes):
        no_escape[cylplan.plan(s, params=plain_field, seed=k).status.value] += 1
    print(f"  with escape:    {dict(counts)}")
    print(f"  without escape: {dict(no_escape)}")
    out.update(hard300_best_s=hard["best_s"], hard300_median_s=hard["median_s"], hard300_steps=steps,
               step_us_best=hard["best_s"] / steps * 1e6, step_us_median=hard["median_s"] / steps * 1e6,
               numpy_step_us=baseline * 1e6, plain_python_step_us=plain["best_s"] / steps * 1e6,
               hard300_reached=counts["reached"], hard300_reached_no_escape=no_escape["reached"])
    return out


if __name__ == "__main__":
    main()
