"""cylplan.bench.runner and report: real sweeps on small sets, the report's schema, the executors."""

import concurrent.futures as cf
import json
import os
import subprocess
import sys
import textwrap

import pytest

import cylplan
from cylplan import ParameterError
from cylplan.__main__ import main
from cylplan.bench import atlas, planners, report, runner, scenes

TINY = scenes.SetSizes(easy=1, hard=2, dense=1, thin_posts=0, arm_long_way=1, arm_compact=0, low_goals=1,
                       adversarial=4, examples=False)
FIELD_PLANNERS = ("paper", "field-no-escape", "corrected", "khatib")


@pytest.fixture(scope="module")
def tiny_run():
    return runner.run(runner.RunParams(sizes=TINY, workers=2, progress=False), executor=None)


def test_every_planner_and_set_has_a_row_with_exactly_the_issues_keys(tiny_run, tmp_path):
    report.write(tiny_run, tmp_path, "test")
    data = json.loads((tmp_path / "report.json").read_text())
    assert set(data) == {"machine", "results"}
    assert {(r["planner"], r["set"]) for r in data["results"]} == {
        (p, s) for p in planners.PLANNERS for s in ("easy", "hard", "dense", "arm-long-way", "low-goals", "adversarial")
        if not (s == "adversarial" and p in planners.RRT_PLANNERS)}
    for row in data["results"]:
        assert set(row) == set(report.RESULT_KEYS)
        assert sum(row["outcomes"].values()) == row["scenes"]
        assert 0 <= row["reached"] <= row["scenes"] and 0 <= row["verify_failures"] <= row["scenes"]
    for name in ("report.md", "success.png", "times.png", "lengths.png", "checks.json"):
        assert (tmp_path / name).stat().st_size > 100
    assert "## Targets of issue #13" in (tmp_path / "report.md").read_text()


def test_the_paper_pipeline_fails_verify_on_hard_scenes_and_the_corrected_does_not(tiny_run):
    by = {(r["planner"], r["set"]): r for r in tiny_run.results}
    assert by[("paper", "hard")]["verify_failures"] > 0
    assert all(by[("corrected", s)]["verify_failures"] == 0 for s in ("easy", "hard", "dense"))
    assert by[("corrected", "hard")]["reached"] == 2


def test_a_verify_failure_is_an_unsafe_returned_path_whatever_its_status(tiny_run):
    for o in tiny_run.outcomes:
        assert o.verify_failure == (o.returned_path and not o.safe)
        assert not (o.reached and not o.safe)
    paper = [o for o in tiny_run.outcomes if o.planner == "paper" and o.status == "collided"]
    assert paper and all(o.verify_failure for o in paper)


def test_targets_and_checks_are_reported(tiny_run):
    names = [t["target"] for t in tiny_run.checks["targets"]]
    assert any("zero verify failures" in n for n in names)
    assert any("99.5" in n for n in names)
    hard = next(t for t in tiny_run.checks["targets"] if "99.5" in t["target"])
    assert hard["holds"] is None  # two scenes, not the issue's 1000
    replan = tiny_run.checks["replan"]
    assert replan["status"] == "reached" and replan["vertical_reversals"] >= 0


def test_a_thread_pool_gives_the_same_outcomes_as_the_process_pool(tiny_run):
    sets = scenes.scene_sets(TINY)
    jobs = [j for j in runner.jobs_for(sets, FIELD_PLANNERS)]
    with cf.ThreadPoolExecutor(max_workers=2) as pool:
        threaded = runner.sweep(jobs, planners.Settings(), executor=pool, progress=False)
    pooled = [o for o in tiny_run.outcomes if o.planner in FIELD_PLANNERS]
    assert [(o.planner, o.set_name, o.index) for o in threaded] == [(o.planner, o.set_name, o.index) for o in pooled]
    # A plan its time budget ended may end elsewhere on another run (the wall scene's bridge runs close to it);
    # every other plan is the same for the same seed, whoever runs it.
    for a, b in zip(threaded, pooled):
        if "time_limit" not in (a.status, b.status):
            assert (a.status, a.safe, a.reached, a.length_ratio) == (b.status, b.safe, b.reached, b.length_ratio), a
        assert a.safe and b.safe or a.planner == "paper"


def test_without_ompl_rrt_connect_is_reported_not_installed(tmp_path):
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(textwrap.dedent("""
        import sys
        class _NoOmpl:
            def find_spec(self, name, path=None, target=None):
                if name == "ompl" or name.startswith("ompl."):
                    raise ImportError("ompl hidden for the test")
        sys.meta_path.insert(0, _NoOmpl())
    """))
    code = textwrap.dedent(f"""
        import json
        from cylplan.bench import report, runner, scenes
        sizes = scenes.SetSizes(easy=1, hard=1, dense=0, thin_posts=0, arm_long_way=0, arm_compact=0,
                                low_goals=0, adversarial=0, examples=False)
        run = runner.run(runner.RunParams(sizes=sizes, workers=1, progress=False,
                                          planners=("corrected", "rrt-connect-strict")))
        report.write(run, {str(tmp_path / 'out')!r})
    """)
    env = dict(os.environ, PYTHONPATH=str(blocker))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    data = json.loads((tmp_path / "out" / "report.json").read_text())
    rrt = [r for r in data["results"] if r["planner"] == "rrt-connect-strict"]
    assert rrt and all(r["outcomes"] == {"not_installed": r["scenes"]} and r["time_median_ms"] is None for r in rrt)
    assert data["machine"]["ompl"] == "not installed"
    text = (tmp_path / "out" / "report.md").read_text()
    assert "not installed" in text and "requirements-bench.txt" in text


def test_a_dask_cluster_runs_the_sweep():
    distributed = pytest.importorskip("distributed")
    sets = scenes.scene_sets(scenes.SetSizes(easy=1, hard=1, dense=0, thin_posts=0, arm_long_way=0,
                                             arm_compact=0, low_goals=0, adversarial=0, examples=False))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster, distributed.Client(cluster) as client:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")  # loopback only
        done = runner.sweep(runner.jobs_for(sets, ("corrected",)), planners.Settings(),
                            executor=client.get_executor(), progress=False)
    assert [o.reached for o in done] == [True, True]


def test_bad_run_parameters_are_refused_by_name():
    with pytest.raises(ParameterError, match="planner"):
        runner.RunParams(planners=("astar",))
    with pytest.raises(ParameterError, match="workers"):
        runner.RunParams(workers=0)


def test_the_cli_refuses_bad_workers_in_one_line(capsys):
    assert main(["bench", "--quick", "--workers", "0", "--out", "/nonexistent-never-written"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "workers" in err[0]


def test_the_atlas_marks_the_papers_unsafe_paths_and_the_corrected_planners_reach():
    grid = atlas.build(atlas.AtlasParams(cells=5, planners=("paper", "corrected")))
    counts = grid.counts()
    assert sum(counts["corrected"].values()) == sum(counts["paper"].values()) > 0
    assert counts["corrected"].get("reached", 0) >= counts["paper"].get("reached", 0)
    assert all(v in (atlas.NO_GOAL, "reached", atlas.UNSAFE) or isinstance(v, str)
               for v in grid.outcomes["paper"].ravel())
    figure = atlas.atlas_figure(grid)
    assert len(figure.axes) == 2


def test_the_atlas_refuses_a_bad_grid():
    with pytest.raises(ParameterError, match="cells"):
        atlas.AtlasParams(cells=1)
    with pytest.raises(ParameterError, match="scene"):
        atlas.AtlasParams(scene="nowhere")


def test_the_same_seed_gives_the_same_outcome():
    scene = cylplan.random_scene(11, hard=True)
    job = runner.Job("corrected", "hard", 11, scene, 11)
    first, second = runner.run_job(job, planners.Settings()), runner.run_job(job, planners.Settings())
    assert (first.status, first.length_ratio, first.min_clearance) == (second.status, second.length_ratio,
                                                                        second.min_clearance)


def test_the_run_reports_the_cpu_tail_and_judges_the_adversarial_set(tiny_run):
    rows = [r for r in tiny_run.results if r["planner"] == "corrected"]
    assert all(r["cpu_median_ms"] <= r["cpu_p99_ms"] <= r["cpu_max_ms"] for r in rows)
    assert tiny_run.checks["adversarial"] == {"scenes": 4, "wrong_status": [], "unsafe": []}
    named = {t["target"] for t in tiny_run.checks["targets"]}
    assert {"adversarial set: every plan ends with its kind's status, safe",
            "corrected: CPU time p99 ≤ 50 ms on every set, the adversarial one included"} <= named
    assert "CPU median / p99 / max ms" in report.results_table(tiny_run.results)
