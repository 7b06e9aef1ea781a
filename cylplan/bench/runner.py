"""The benchmark sweep: every planner on every scene of every set, each path judged by ``cylplan.verify``.

Jobs run through any ``concurrent.futures`` executor: by default a process
pool of ``workers`` processes; a Dask client's ``get_executor()`` runs the
same sweep on a cluster. A job's seed is its scene's index in its set, so a
run is the same whoever runs it (RRT-Connect's time limit aside: a solve cut
short by the clock depends on the machine). ``run`` adds the issue's checks:
the completeness check (RRT-Connect at cylplan's margins, three seeds, on
every scene the corrected planner fails) and the interactive replan of
``paper-six-obstacles`` (time and vertical reversals).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..planner import PlannerParams, plan
from ..scene import Scene
from ..verify import verify
from . import planners as planner_set
from . import rrt_connect
from .metrics import length_ratio, percentile, vertical_reversals
from .scenes import ADVERSARIAL_KINDS, SetSizes, scene_sets

#: Seeds of the completeness check's RRT-Connect runs (one past the sweep's seeds, so they are new draws).
COMPLETENESS_SEEDS = (1001, 1002, 1003)
#: Replans of paper-six-obstacles timed for the interactive check.
REPLANS = 20


@dataclass(frozen=True)
class Job:
    planner: str
    set_name: str
    index: int
    scene: Scene
    seed: int


@dataclass(frozen=True)
class Outcome:
    """One planner on one scene, as verify judged it."""

    planner: str
    set_name: str
    index: int
    scene: str
    status: str                   #: the planner's own status (a ``.value`` string)
    returned_path: bool           #: the planner returned at least one point
    safe: bool                    #: verify: no collision, within the limits and W
    reached: bool                 #: safe and joining the scene's start to its goal
    seconds: float                #: planning time (verify not included)
    verify_seconds: float
    length_ratio: float | None    #: path length over the straight line, for reached plans
    min_clearance: float | None   #: mm, verify's smallest clearance along the returned path
    verdict: str
    cpu_seconds: float = 0.0      #: process CPU time of the plan (verify not included)
    bridged: bool = False         #: reached through the corrected planner's joint-space bridge

    @property
    def verify_failure(self) -> bool:
        """A returned path that is unsafe, whatever its status."""
        return self.returned_path and not self.safe


@dataclass(frozen=True)
class RunParams:
    """What to run: the scene counts, the planners, their settings, the workers."""

    sizes: SetSizes = field(default_factory=SetSizes)
    planners: tuple = planner_set.PLANNERS
    settings: planner_set.Settings = field(default_factory=planner_set.Settings)
    workers: int = 2
    progress: bool = True
    completeness: bool = True

    def __post_init__(self):
        for name in self.planners:
            planner_set.check_planner(name)
        check_workers(self.workers)


@dataclass
class BenchRun:
    """Everything a run measured: per-scene outcomes, per planner-and-set results, the checks."""

    outcomes: list
    results: list
    machine: dict
    checks: dict


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """The default executor: ``workers`` processes (checked like ``RunParams.workers``)."""
    return cf.ProcessPoolExecutor(max_workers=check_workers(workers))


#: At most this many worker processes per CPU: each holds a planner and its scenes (about 60 MB).
WORKERS_PER_CPU = 4


def check_workers(workers) -> int:
    """``workers`` if it is a whole number of processes in [1, WORKERS_PER_CPU × the CPU count], else ParameterError."""
    most = WORKERS_PER_CPU * (os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= most:
        raise ParameterError("workers", workers, f"must be a whole number of processes in [1, {most}] "
                             f"({WORKERS_PER_CPU} per CPU of this machine's {os.cpu_count() or 1})")
    return workers


def run_job(job: Job, settings: planner_set.Settings) -> Outcome:
    """Plan one scene with one planner and verify the path (runs in a worker)."""
    tried = planner_set.attempt(job.planner, job.scene, settings, job.seed)
    begin = time.perf_counter()
    report = verify(tried, job.scene)
    verify_seconds = time.perf_counter() - begin
    returned = len(tried.points) > 0
    reached = bool(returned and report.safe and report.complete)
    ratio = length_ratio(tried.points, job.scene.start, job.scene.goal) if reached else None
    clearance = report.min_clearance if returned and math.isfinite(report.min_clearance) else None
    return Outcome(job.planner, job.set_name, job.index, job.scene.name, tried.status, returned,
                   bool(report.safe), reached, tried.seconds, verify_seconds, ratio, clearance, report.verdict,
                   tried.cpu_seconds, reached and "joint-space bridge" in tried.message)


def jobs_for(sets: dict, names) -> list[Job]:
    """Every planner on every scene; the adversarial set (known answers, no path to find) without RRT-Connect."""
    return [Job(p, set_name, k, scene, k) for p in names for set_name, scenes in sets.items()
            for k, scene in enumerate(scenes) if not (set_name == "adversarial" and p in planner_set.RRT_PLANNERS)]


def sweep(jobs: list[Job], settings: planner_set.Settings, executor: cf.Executor | None = None, workers: int = 2,
          progress: bool = True, label: str = "bench") -> list[Outcome]:
    """Run ``jobs`` through ``executor`` (default: a pool of ``workers`` processes), with a progress bar."""
    from tqdm import tqdm

    own = executor is None
    executor = executor or process_pool(workers)
    try:
        futures = [executor.submit(run_job, job, settings) for job in jobs]
        done = []
        for future in tqdm(cf.as_completed(futures), total=len(futures), desc=label, disable=not progress,
                           unit="plan", smoothing=0.05):
            done.append(future.result())
    finally:
        if own:
            executor.shutdown()
    order = {name: k for k, name in enumerate(planner_set.PLANNERS)}
    return sorted(done, key=lambda o: (order[o.planner], o.set_name, o.index))


def summarize(outcomes: list[Outcome], set_order=None) -> list[dict]:
    """report.json's ``results``: one row per planner and set."""
    groups: dict[tuple[str, str], list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault((o.planner, o.set_name), []).append(o)
    set_rank = {name: k for k, name in enumerate(set_order or [])}
    plan_rank = {name: k for k, name in enumerate(planner_set.PLANNERS)}
    rows = []
    for (planner, set_name), group in sorted(groups.items(), key=lambda kv: (plan_rank[kv[0][0]],
                                                                              set_rank.get(kv[0][1], 99), kv[0][1])):
        installed = not all(o.status == planner_set.NOT_INSTALLED for o in group)
        outcomes_by_status: dict[str, int] = {}
        for o in group:
            outcomes_by_status[o.status] = outcomes_by_status.get(o.status, 0) + 1
        times = [o.seconds * 1e3 for o in group] if installed else []
        cpu = [o.cpu_seconds * 1e3 for o in group] if installed else []
        ratios = [o.length_ratio for o in group if o.length_ratio is not None]
        clearances = [o.min_clearance for o in group if o.min_clearance is not None]
        rows.append({"planner": planner, "set": set_name, "scenes": len(group),
                     "reached": sum(o.reached for o in group),
                     "verify_failures": sum(o.verify_failure for o in group),
                     "outcomes": dict(sorted(outcomes_by_status.items())),
                     "time_median_ms": _rounded(percentile(times, 50)),
                     "time_p95_ms": _rounded(percentile(times, 95)),
                     "cpu_median_ms": _rounded(percentile(cpu, 50)), "cpu_p99_ms": _rounded(percentile(cpu, 99)),
                     "cpu_max_ms": _rounded(max(cpu) if cpu else None),
                     "length_ratio_median": _rounded(percentile(ratios, 50), 4),
                     "length_ratio_p95": _rounded(percentile(ratios, 95), 4),
                     "min_clearance_mm": _rounded(min(clearances) if clearances else None, 3)})
    return rows


def machine_info(params: RunParams) -> dict:
    import cylplan

    ompl_version = None
    if rrt_connect.available():
        from importlib.metadata import PackageNotFoundError, version
        try:
            ompl_version = version("ompl")
        except PackageNotFoundError:
            ompl_version = "unknown"
    return {"platform": platform.platform(), "machine": platform.machine(), "python": platform.python_version(),
            "cpus": os.cpu_count(), "workers": params.workers, "numpy": np.__version__,
            "ompl": ompl_version or "not installed", "cylplan_kernel": cylplan.KERNEL,
            "date": time.strftime("%Y-%m-%d"),
            "scene_counts": {k: v for k, v in params.sizes.__dict__.items()}}


def run(params: RunParams | None = None, executor: cf.Executor | None = None) -> BenchRun:
    """The whole benchmark: the sweep, the results, the completeness check and the replan check."""
    params = params or RunParams()
    begin = time.perf_counter()
    sets = scene_sets(params.sizes)
    outcomes = sweep(jobs_for(sets, params.planners), params.settings, executor, params.workers, params.progress)
    results = summarize(outcomes, list(sets))
    checks = {"completeness": completeness_check(outcomes, sets, params, executor) if params.completeness else None,
              "replan": replan_check(), "bridge": bridge_check(outcomes), "adversarial": adversarial_check(outcomes)}
    checks["targets"] = targets(results, checks, params)
    checks["wall_seconds"] = round(time.perf_counter() - begin, 1)
    checks["estimate"] = full_run_estimate(outcomes, params)
    checks["khatib"] = params.settings.khatib.__dict__ | {"margins": list(params.settings.khatib.margins)}
    checks["rrt_strict_resolution"] = rrt_connect.strict_resolution_note(Scene.example("paper-six-obstacles").arm)
    return BenchRun(outcomes, results, machine_info(params), checks)


def completeness_check(outcomes: list[Outcome], sets: dict, params: RunParams, executor) -> dict:
    """For every scene the corrected planner fails: does RRT-Connect at cylplan's margins solve it (3 seeds)?"""
    failed = [o for o in outcomes if o.planner == "corrected" and not o.reached and o.set_name != "adversarial"]
    if not rrt_connect.available():
        return {"failed_scenes": [o.scene for o in failed], "solved_by_rrt": None,
                "note": "RRT-Connect not installed: " + rrt_connect.INSTALL_HINT}
    jobs = [Job("rrt-connect-strict", o.set_name, o.index, sets[o.set_name][o.index], seed)
            for o in failed for seed in COMPLETENESS_SEEDS]
    tried = sweep(jobs, params.settings, executor, params.workers, params.progress, "completeness") if jobs else []
    solved = sorted({f"{o.set_name}/{o.scene}" for o in tried if o.reached})
    return {"failed_scenes": [f"{o.set_name}/{o.scene} ({o.status})" for o in failed],
            "solved_by_rrt": solved, "seeds": list(COMPLETENESS_SEEDS),
            "time_limit_s": params.settings.rrt_strict.time_limit}


def bridge_check(outcomes: list[Outcome]) -> dict:
    """The corrected planner's bridged plans against RRT-Connect (strict) on the same scenes: CPU time and length.

    A scene counts where the corrected planner reached the goal through its
    bridge and RRT-Connect reached it too; CPU is process time (a busy
    machine does not distort it), lengths are over the straight line.
    """
    strict = {(o.set_name, o.index): o for o in outcomes if o.planner == "rrt-connect-strict" and o.reached}
    pairs = [(o, strict[(o.set_name, o.index)]) for o in outcomes
             if o.planner == "corrected" and o.bridged and (o.set_name, o.index) in strict]
    bridged = sum(1 for o in outcomes if o.planner == "corrected" and o.bridged)

    def stat(values, q):
        return _rounded(percentile(values, q), 4) if values else None

    mine = [a.cpu_seconds * 1e3 for a, _ in pairs]
    theirs = [b.cpu_seconds * 1e3 for _, b in pairs]
    return {"bridged": bridged, "paired": len(pairs),
            "cpu_median_ms": stat(mine, 50), "rrt_cpu_median_ms": stat(theirs, 50),
            "cpu_max_ms": _rounded(max(mine), 3) if mine else None,
            "length_ratio_p95": stat([a.length_ratio for a, _ in pairs], 95),
            "rrt_length_ratio_p95": stat([b.length_ratio for _, b in pairs], 95)}


def adversarial_check(outcomes: list[Outcome]) -> dict:
    """The corrected planner on the adversarial set: each plan's status is one its kind allows, its path safe."""
    wrong, unsafe, count = [], [], 0
    for o in outcomes:
        if o.planner != "corrected" or o.set_name != "adversarial":
            continue
        count += 1
        kind = o.scene[len("adversarial-"):].rsplit("-", 1)[0]
        if o.status not in ADVERSARIAL_KINDS[kind]:
            wrong.append(f"{o.scene} ({o.status})")
        if o.returned_path and not o.safe:
            unsafe.append(o.scene)
    return {"scenes": count, "wrong_status": wrong, "unsafe": unsafe}


def replan_check() -> dict:
    """The corrected planner on paper-six-obstacles: median plan time and the end effector's vertical reversals."""
    scene = Scene.example("paper-six-obstacles")
    times, result = [], None
    for seed in range(REPLANS):
        begin = time.perf_counter()
        result = plan(scene, params=PlannerParams(), seed=seed)
        times.append((time.perf_counter() - begin) * 1e3)
    assert result is not None
    first = plan(scene, params=PlannerParams(), seed=0)
    return {"scene": scene.name, "replans": REPLANS, "time_median_ms": round(float(np.median(times)), 3),
            "time_max_ms": round(float(np.max(times)), 3), "status": first.status.value,
            "vertical_reversals": vertical_reversals(first.points, threshold=1.0)}


def targets(results: list[dict], checks: dict, params: RunParams) -> list[dict]:
    """The issue's targets, each with whether it holds (None: cannot be judged in this run)."""
    by = {(r["planner"], r["set"]): r for r in results}
    sets = [r["set"] for r in results if r["planner"] == "corrected"]
    rrt_ok = any(r["planner"] == "rrt-connect-strict" and "not_installed" not in r["outcomes"] for r in results)
    rrt_sets = [s for s in sets if ("rrt-connect-strict", s) in by]  # the adversarial set runs without RRT-Connect
    out = []

    def add(target: str, holds, detail: str):
        out.append({"target": target, "holds": holds, "detail": detail})

    failures = {s: by[("corrected", s)]["verify_failures"] for s in sets}
    add("corrected planner: zero verify failures on every set", all(v == 0 for v in failures.values()) if sets else None,
        ", ".join(f"{s} {v}" for s, v in failures.items()))
    if rrt_ok:
        worse = [s for s in rrt_sets if by[("corrected", s)]["reached"] < by[("rrt-connect-strict", s)]["reached"]]
        add("success ≥ RRT-Connect's (strict resolution) on every set", not worse,
            "below on: " + ", ".join(worse) if worse else "at or above on every set")
    else:
        add("success ≥ RRT-Connect's (strict resolution) on every set", None, "RRT-Connect not installed")
    hard = by.get(("corrected", "hard"))
    if hard:
        rate = hard["reached"] / hard["scenes"]
        full = hard["scenes"] >= 1000
        add("success ≥ 99.5 % on the 1000 hard random scenes", (rate >= 0.995) if full else None,
            f"{hard['reached']}/{hard['scenes']} = {100 * rate:.1f} %" + ("" if full else
                                                                          " (judged only on 1000 scenes)"))
    if rrt_ok:
        slow = []
        for s in rrt_sets:
            mine, theirs = by[("corrected", s)]["time_median_ms"], by[("rrt-connect-strict", s)]["time_median_ms"]
            if mine is None or theirs is None or mine > theirs / 5:
                slow.append(f"{s} ({mine} ms vs {theirs} ms)")
        add("median time per plan ≤ 1/5 of RRT-Connect's (strict) on every set", not slow,
            "too slow on: " + ", ".join(slow) if slow else "holds on every set")
        rrt_hard = by.get(("rrt-connect-strict", "hard"))
        if hard and rrt_hard and rrt_hard["length_ratio_median"] is not None:
            ok = (hard["length_ratio_median"] is not None
                  and hard["length_ratio_median"] <= rrt_hard["length_ratio_median"]
                  and hard["length_ratio_p95"] <= rrt_hard["length_ratio_p95"])
            add("path length ratio median and p95 ≤ RRT-Connect's (simplified) on the hard set", ok,
                f"corrected {hard['length_ratio_median']} / {hard['length_ratio_p95']}, "
                f"RRT-Connect {rrt_hard['length_ratio_median']} / {rrt_hard['length_ratio_p95']}")
    else:
        add("median time ≤ 1/5 of RRT-Connect's; length ratio ≤ RRT-Connect's", None, "RRT-Connect not installed")
    completeness = checks.get("completeness")
    if completeness and completeness.get("solved_by_rrt") is not None:
        solved = completeness["solved_by_rrt"]
        add("completeness: no scene the corrected planner fails is solved by RRT-Connect (3 seeds × 5 s)",
            not solved, f"{len(completeness['failed_scenes'])} failed; RRT-Connect solves: "
            + (", ".join(solved) if solved else "none"))
    budget_ms = PlannerParams().time_budget * 1e3
    tails = {s: by[("corrected", s)] for s in sets if by[("corrected", s)].get("cpu_p99_ms") is not None}
    over = [f"{s} ({r['cpu_p99_ms']} ms)" for s, r in tails.items() if r["cpu_p99_ms"] > 50.0]
    add("corrected: CPU time p99 ≤ 50 ms on every set, the adversarial one included", not over if tails else None,
        "above on: " + ", ".join(over) if over else ", ".join(f"{s} {r['cpu_p99_ms']}" for s, r in tails.items()))
    worst = {s: r["cpu_max_ms"] for s, r in tails.items()}
    add(f"corrected: no plan takes more CPU than the budget ({budget_ms:g} ms), on any set",
        all(v <= budget_ms for v in worst.values()) if worst else None,
        ", ".join(f"{s} {v}" for s, v in worst.items()))
    adversarial = checks.get("adversarial") or {}
    if adversarial.get("scenes"):
        bad = adversarial["wrong_status"] + [f"{s} (unsafe)" for s in adversarial["unsafe"]]
        add("adversarial set: every plan ends with its kind's status, safe", not bad,
            f"{adversarial['scenes']} scenes; " + ("wrong: " + ", ".join(bad[:8]) if bad else "all right"))
    bridge = checks.get("bridge") or {}
    if bridge.get("paired"):
        add("a successful bridge takes at most RRT-Connect's (strict) CPU time, same scenes (median)",
            bridge["cpu_median_ms"] <= bridge["rrt_cpu_median_ms"],
            f"{bridge['paired']} scenes: bridged {bridge['cpu_median_ms']} ms, RRT-Connect {bridge['rrt_cpu_median_ms']} ms")
        add("bridged paths no longer than RRT-Connect's (strict) at p95, same scenes",
            bridge["length_ratio_p95"] <= bridge["rrt_length_ratio_p95"],
            f"bridged {bridge['length_ratio_p95']}, RRT-Connect {bridge['rrt_length_ratio_p95']}")
    else:
        add("bridged plans against RRT-Connect (strict) on the same scenes", None,
            f"{bridge.get('bridged', 0)} bridged plans, none paired with an RRT-Connect solve in this run")
    replan = checks["replan"]
    add("paper-six-obstacles replans in under 20 ms", replan["time_median_ms"] < 20,
        f"median {replan['time_median_ms']} ms over {replan['replans']} replans")
    add("paper-six-obstacles: at most 6 vertical reversals (> 1 mm)", replan["vertical_reversals"] <= 6,
        f"{replan['vertical_reversals']} reversals")
    return out


def full_run_estimate(outcomes: list[Outcome], params: RunParams, full: SetSizes | None = None) -> dict:
    """Seconds the full run would take with ``params.workers`` workers, from this run's mean times per set."""
    full = full or SetSizes()
    count = {"easy": full.easy, "hard": full.hard, "dense": full.dense, "thin-posts": full.thin_posts,
             "arm-long-way": full.arm_long_way, "arm-compact": full.arm_compact, "low-goals": full.low_goals,
             "adversarial": full.adversarial}
    per_set: dict[str, list[float]] = {}
    scenes: dict[str, set] = {}
    for o in outcomes:
        per_set.setdefault(o.set_name, []).append(o.seconds + o.verify_seconds)
        scenes.setdefault(o.set_name, set()).add(o.index)
    total = 0.0
    for name, times in per_set.items():
        per_scene = sum(times) / max(1, len(scenes[name]))  # all planners on one scene
        total += per_scene * count.get(name, len(scenes[name]))
    failures = sum(1 for o in outcomes if o.planner == "corrected" and not o.reached and o.set_name != "adversarial")
    measured = sum(len(v) for v in scenes.values())
    full_scenes = sum(count.values())
    completeness = failures / max(1, measured) * full_scenes * len(COMPLETENESS_SEEDS) * 5.0
    return {"cpu_seconds": round(total, 1), "workers": params.workers,
            "sweep_minutes": round(total / params.workers / 60, 1),
            "completeness_minutes_at_most": round(completeness / params.workers / 60, 1)}


def _rounded(value, digits: int = 3):
    return None if value is None else round(float(value), digits)
