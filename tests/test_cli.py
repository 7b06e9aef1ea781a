"""The command line, run as a user would, in a separate process."""

import json
import subprocess
import sys

import cylplan


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cylplan", *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_plan_then_verify(tmp_path):
    scene = tmp_path / "scene.json"
    cylplan.Scene.example("paper-virtual-goal").save(scene)
    out = tmp_path / "plan.json"
    done = run("plan", str(scene), "--seed", "3", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "reached" in done.stdout and "verify: clean" in done.stdout
    data = json.loads(out.read_text())
    assert set(data) >= {"status", "points", "joints", "virtual_goals", "steps", "seconds"}
    assert data["status"] == "reached" and len(data["virtual_goals"]) == 1
    checked = run("verify", str(scene), str(out))
    assert checked.returncode == 0 and checked.stdout.startswith("clean")


def test_verify_flags_the_paper_modes_path(tmp_path):
    out = tmp_path / "paper.json"
    done = run("plan", "paper-six-obstacles", "--mode", "paper", "--out", str(out))
    assert done.returncode == 1 and "collided" in done.stdout
    checked = run("verify", "paper-six-obstacles", str(out))
    assert checked.returncode == 1 and "collision: yes" in checked.stdout


def test_bad_scene_exits_2_with_the_field_and_no_traceback(tmp_path):
    data = cylplan.Scene.example("paper-six-obstacles").to_dict()
    data["obstacles"][2]["radius"] = -5
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    done = run("plan", str(bad))
    assert done.returncode == 2
    assert "obstacles[2].radius must be > 0 (got -5.0)" in done.stderr
    assert "Traceback" not in done.stderr
    missing = run("plan", str(tmp_path / "nope.json"))
    assert missing.returncode == 2 and "readable" in missing.stderr


def test_bad_plan_files_exit_2_naming_the_field(tmp_path):
    cases = {
        '{"status": "reached", "points": [[1, 2]], "joints": []}': "points[0] must be a row of 3 numbers",
        '{"status": "weird", "points": [], "joints": []}': "status must be one of",
        '{"points": [], "joints": []}': "status is required",
        "nope": "readable PLAN.json",
    }
    for k, (text, words) in enumerate(cases.items()):
        path = tmp_path / f"p{k}.json"
        path.write_text(text)
        done = run("verify", "paper-six-obstacles", str(path))
        assert done.returncode == 2 and words in done.stderr and "Traceback" not in done.stderr, done.stderr
