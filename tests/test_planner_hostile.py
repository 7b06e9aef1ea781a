"""The planner's budget: every parameter bounded, every seed accepted or refused, every run ends with a Status.

Parameters come from our own seeded generator (boundary values and random
values inside the bounds); the extremes also run in a child process so that
an abort of the compiled planner (a signal, not an exception) would show.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import cylplan
from cylplan import ParameterError, PlannerParams, Status
from cylplan.planner import MAX_Q2_TRIES, PARAMETER_BOUNDS


@pytest.fixture(scope="module")
def scenes():
    wall = cylplan.Scene(obstacles=[cylplan.Cylinder(-330, 0, 40, 700)], start=(-450, 150, 300), goal=(-450, -150, 300))
    return [cylplan.Scene.example("paper-six-obstacles"), cylplan.Scene.example("trap-near-core"), wall,
            cylplan.random_scene(2, hard=True)]


def check_ended(result, params):
    assert isinstance(result.status, Status)
    assert np.isfinite(result.points).all() and np.isfinite(result.joints).all()
    assert len(result.trace) <= params.max_steps and result.steps <= params.max_steps
    assert len(result.points) <= 2 * result.steps + 1 + result.bridge_poses
    if params.mode == "corrected":
        assert not cylplan.verify(result, result_scene(result)).collision


_scene_of = {}


def result_scene(result):
    return _scene_of[id(result)]


def plan(scene, params, seed=0):
    result = cylplan.plan(scene, params=params, seed=seed)
    _scene_of[id(result)] = scene
    return result


@pytest.mark.parametrize("name", sorted(PARAMETER_BOUNDS))
def test_each_parameter_at_its_bounds_ends_with_a_status(name, scenes):
    low, high = PARAMETER_BOUNDS[name]
    default = getattr(PlannerParams(), name)
    for value in (low, high):
        if value == 0 and name not in ("k_rep", "arm_margin", "arm_margin_z", "ee_margin", "max_escapes"):
            value = type(value)(1e-3) if isinstance(value, float) else 1
        changes = {name: value}
        if name == "alpha_near":
            changes["alpha_far"] = max(value, PlannerParams().alpha_far)
        if name == "alpha_far":
            changes["alpha_near"] = min(value, PlannerParams().alpha_near)
        if name == "sweep_spacing":
            changes["sweep_margin"] = max(0.51 * value, PlannerParams().sweep_margin)
        if name == "sweep_margin" and value <= PlannerParams().sweep_spacing / 2:
            changes["sweep_spacing"] = 1.9 * value
        if name == "q2_step":
            changes[name] = max(value, 431.8 / MAX_Q2_TRIES)
        try:
            params = PlannerParams(**changes)
        except ParameterError as error:
            assert error.field in changes, error
            continue
        for scene in scenes[:2]:
            check_ended(plan(scene, params), params)
    assert low <= default <= high


BEYOND = [("q2_step", 1e-5), ("alpha_near", 1e-6), ("max_steps", 10**9), ("vg_t_step", 1e-9), ("ee_margin", 1e308),
          ("rho", 10**400), ("k_rep", 1e300), ("max_escapes", 10**6), ("stall_window", 10**400),
          ("sweep_spacing", 1e-3), ("paper_q2_tries", 10**5), ("vg_random_tries", 10**7), ("arm_margin", -1.0),
          ("cone_half_angle", 4.0), ("alpha_far", math.inf), ("rho", math.nan), ("max_steps", 1.0)]


@pytest.mark.parametrize("name, value", BEYOND)
def test_parameters_beyond_the_budget_are_refused_naming_them(name, value):
    changes = {name: value}
    if name == "alpha_near":
        changes["alpha_far"] = 12.0
    with pytest.raises(ParameterError) as caught:
        PlannerParams(**changes)
    assert caught.value.field == name
    assert len(str(caught.value)) < 300 and "\n" not in str(caught.value)


def test_bounds_that_depend_on_the_arm_and_the_scene(scenes):
    scene = scenes[0]
    fine = PlannerParams(q2_step=0.1)  # allowed by itself; too fine for q2's 431.8 mm in 2000 tries
    with pytest.raises(ParameterError, match="q2's range") as caught:
        cylplan.plan(scene, params=fine)
    assert caught.value.field == "q2_step"
    short_arm = cylplan.Arm(q2_limits=(0.0, 100.0))
    small = scene.replace(arm=short_arm, start=short_arm.fk([2.0, 50, 300]), goal=short_arm.fk([2.5, 50, 300]),
                          obstacles=())
    assert isinstance(cylplan.plan(small, params=fine).status, Status)  # 100 mm / 0.1 = 1000 tries: allowed
    rows = [cylplan.Cylinder(3000 + 3 * k, 0, 1, 1) for k in range(20_000)]
    crowd = scene.replace(obstacles=rows)
    with pytest.raises(ParameterError) as caught:
        cylplan.plan(crowd, params=PlannerParams(vg_t_step=1e-3))
    assert caught.value.field == "vg_t_step" and "20000 obstacles" in str(caught.value)
    with pytest.raises(ParameterError):
        cylplan.field_at(scene, scene.start, params=fine)


@pytest.mark.parametrize("seed", [-1, 2**128, 1.5, "3", None, True, [1], float("nan")])
def test_bad_seeds_are_refused_with_a_parameter_error(seed, scenes):
    with pytest.raises(ParameterError) as caught:
        cylplan.plan(scenes[1], seed=seed)
    assert caught.value.field == "seed"
    with pytest.raises(ParameterError):
        cylplan.field_at(scenes[1], scenes[1].start, seed=seed)


def test_every_seed_in_range_is_accepted_on_a_scene_that_draws_random_numbers(scenes):
    scene = scenes[1]  # trap-near-core escapes through random waypoints
    for seed in (0, 1, 2**32, 2**63, 2**128 - 1, np.int64(7), np.uint64(2**64 - 1)):
        result = cylplan.plan(scene, seed=seed)
        assert result.escapes >= 1 and isinstance(result.status, Status)
    assert cylplan.plan(scene, seed=np.int64(7)).points.tolist() == cylplan.plan(scene, seed=7).points.tolist()


def random_params(rng):
    """Random parameters inside the bounds: log-uniform lengths, boundary values one time in four."""
    changes = {"mode": "paper" if rng.random() < 0.2 else "corrected"}
    for name in rng.choice(sorted(PARAMETER_BOUNDS), size=int(rng.integers(1, 5)), replace=False):
        low, high = PARAMETER_BOUNDS[name]
        if isinstance(low, int):
            value = int(rng.choice([low, high, rng.integers(low, high + 1)]))
        else:
            floor = max(low, 1e-3)
            value = float(np.exp(rng.uniform(np.log(floor), np.log(high)))) if rng.random() < 0.75 else \
                float(rng.choice([floor, high]))
        changes[str(name)] = value
    if "q2_step" in changes:
        changes["q2_step"] = max(changes["q2_step"], 431.8 / MAX_Q2_TRIES)
    return changes


def test_random_parameters_inside_the_bounds_always_end(scenes):
    rng = np.random.default_rng(2024)
    ran = 0
    for trial in range(60):
        changes = random_params(rng)
        try:
            params = PlannerParams(**changes)
        except ParameterError as error:
            assert error.field in changes or error.field in ("alpha_near", "sweep_margin"), error
            continue
        scene = scenes[int(rng.integers(len(scenes)))]
        check_ended(plan(scene, params, seed=int(rng.integers(2**62))), params)
        ran += 1
    assert ran >= 25


EXTREMES = """
import json, sys, cylplan
P = cylplan.PlannerParams
six = cylplan.Scene.example("paper-six-obstacles")
trap = cylplan.Scene.example("trap-near-core")
cases = [(six, P(alpha_near=0.05, alpha_far=0.05, max_steps=100_000)),
         (trap, P(alpha_near=0.05, alpha_far=0.05, stall_window=100_000, max_steps=100_000, time_budget=3600.0)),
         (six, P(ee_margin=1000.0, arm_margin=1000.0, arm_margin_z=1000.0, rho=10_000.0, k_rep=1e6)),
         (trap, P(sweep_spacing=0.1, sweep_margin=0.06, max_escapes=1000)),
         (six, P(mode="paper", alpha_near=0.05, alpha_far=0.05, max_steps=100_000, paper_q2_tries=1000))]
out = []
for scene, params in cases:
    r = cylplan.plan(scene, params=params, seed=2**128 - 1)
    out.append([r.status.value, r.steps, len(r.trace)])
print(json.dumps({"compiled": cylplan.COMPILED, "runs": out}))
"""


def test_the_extremes_end_in_a_child_process_without_an_abort():
    done = subprocess.run([sys.executable, "-c", EXTREMES], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]  # a compiled abort or a segfault is a negative code
    report = json.loads(done.stdout)
    assert report["compiled"] == cylplan.COMPILED
    for status, steps, rows in report["runs"]:
        assert status in {s.value for s in Status} and steps <= 100_000 and rows <= 100_000
    assert report["runs"][1][0] == "step_limit"  # with the time to take all 100 000 steps
