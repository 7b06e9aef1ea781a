"""The mypyc-compiled planner (setup.py) is the Python source's program: same plans, and an edit always runs."""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import cylplan

PACKAGE = pathlib.Path(cylplan.__file__).parent
REPORT = """
import json, sys
import cylplan
out = {"kernel": cylplan.KERNEL, "compiled": cylplan.COMPILED, "planner": cylplan.planner.__file__, "plans": []}
for seed in range(int(sys.argv[1])):
    scene = cylplan.random_scene(seed, hard=True)
    for mode in ("corrected", "paper") if seed < 3 else ("corrected",):
        plan = cylplan.plan(scene, params=cylplan.PlannerParams(mode=mode, time_budget=600.0), seed=seed)  # the same search
        out["plans"].append({"status": plan.status.value, "steps": plan.steps, "points": plan.points.tolist(),
                             "events": plan.events, "message": plan.message})
print(json.dumps(out))
"""


def run_report(count: int, env_extra: dict, cwd=None, pythonpath=None) -> dict:
    env = {key: value for key, value in os.environ.items() if key != "CYLPLAN_PURE_PYTHON"}
    env.update(env_extra)
    if pythonpath:
        env["PYTHONPATH"] = str(pythonpath)
    done = subprocess.run([sys.executable, "-c", REPORT, str(count)], env=env, cwd=cwd, capture_output=True,
                          text=True, timeout=300, check=True)
    return json.loads(done.stdout)


def test_the_test_suite_runs_the_compiled_planner_when_make_test_says_so():
    if os.environ.get("CYLPLAN_EXPECT_COMPILED") != "1":
        pytest.skip("only `make test` promises a compiled install")
    assert cylplan.COMPILED, cylplan.KERNEL
    assert cylplan.planner.__file__.endswith(".so") and cylplan.collision.__file__.endswith(".so")


@pytest.mark.skipif(not cylplan.COMPILED, reason="cylplan is installed as plain Python here")
def test_compiled_and_plain_python_plan_the_same_paths_bit_for_bit():
    compiled = run_report(25, {})
    plain = run_report(25, {"CYLPLAN_PURE_PYTHON": "1"})
    assert compiled["compiled"] and not plain["compiled"]
    assert plain["planner"].endswith("planner.py") and plain["kernel"] == "plain Python: CYLPLAN_PURE_PYTHON=1"
    assert len(compiled["plans"]) == len(plain["plans"]) == 28
    for a, b in zip(compiled["plans"], plain["plans"]):
        assert (a["status"], a["steps"], a["events"]) == (b["status"], b["steps"], b["events"])
        np.testing.assert_array_equal(np.array(a["points"]), np.array(b["points"]))


@pytest.mark.skipif(not cylplan.COMPILED, reason="cylplan is installed as plain Python here")
def test_an_edited_source_runs_as_source_until_the_next_install(tmp_path):
    """A student who edits planner.py sees the edit run, not the stale compiled file."""
    copy = tmp_path / "cylplan"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    for shared in PACKAGE.parent.glob("cylplan_compiled__mypyc*"):
        shutil.copy2(shared, tmp_path)
    as_installed = run_report(1, {}, cwd=tmp_path, pythonpath=tmp_path)
    assert as_installed["compiled"] and as_installed["planner"].startswith(str(copy))
    planner = copy / "planner.py"
    planner.write_text(planner.read_text().replace('return Status.REACHED, "goal reached"',
                                                   'return Status.REACHED, "goal reached (edited)"'))
    edited = run_report(1, {}, cwd=tmp_path, pythonpath=tmp_path)
    assert not edited["compiled"] and edited["planner"] == str(planner)
    assert edited["kernel"].startswith("plain Python: planner edited since the install")
    assert as_installed["plans"][0]["message"] == "goal reached"
    assert edited["plans"][0]["message"] == "goal reached (edited)"


def test_without_compiled_files_the_package_runs_as_plain_python(tmp_path):
    shutil.copytree(PACKAGE, tmp_path / "cylplan", ignore=shutil.ignore_patterns("__pycache__", "*.so"))
    report = run_report(1, {}, cwd=tmp_path, pythonpath=tmp_path)
    assert not report["compiled"] and report["planner"] == str(tmp_path / "cylplan" / "planner.py")
    assert report["kernel"].startswith("plain Python: not compiled")
    assert report["plans"][0]["message"] == "goal reached"


def test_a_failed_assert_on_a_compiled_method_says_what_failed(tmp_path):
    """pytest showed a bound method in a failed assert by its ``__name__``, which mypyc's methods lack: its
    AttributeError replaced the assertion's message (tests/conftest.py shows them by their repr)."""
    (tmp_path / "test_shown.py").write_text("import numpy as np\nimport cylplan\n\n\ndef test_fk():\n"
                                            "    assert cylplan.Arm().fk(np.zeros(3)).sum() == 1\n")
    done = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-p", "tests.conftest",
                           str(tmp_path / "test_shown.py")], cwd=PACKAGE.parent, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 1, done.stdout[-2000:]
    assert "AttributeError" not in done.stdout and "assert np.float64(340.0) == 1" in done.stdout, done.stdout[-2000:]
