"""Scene files and the command line against hostile input: every error one line, exit 2, nothing left behind.

Most cases run ``cylplan.__main__.main`` in this process (fast); the ones about
what reaches a terminal or could hang run ``python -m cylplan`` in a child
process with a timeout.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import cylplan
from cylplan.__main__ import clean, main
from cylplan.scene import MAX_SCENE_BYTES


def run(*args, timeout=60, **kwargs):
    return subprocess.run([sys.executable, "-m", "cylplan", *args], capture_output=True, timeout=timeout, **kwargs)


def one_error_line(capsys, code, expected_code=2):
    out = capsys.readouterr()
    assert code == expected_code, out
    lines = out.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out.err
    assert "Traceback" not in out.err
    return lines[0]


@pytest.fixture(scope="module")
def scene_data():
    return cylplan.Scene.example("paper-six-obstacles").to_dict()


def numeric_fields(data):
    """JSON paths (as key lists) of every number in a scene dict."""
    paths = []
    for key in ("d1", "a2", "a3", "d4"):
        paths.append(["arm", key])
    for key in ("q1_limits_deg", "q2_limits", "q3_limits"):
        paths += [["arm", key, 0], ["arm", key, 1]]
    for i, _ in enumerate(data["obstacles"]):
        paths += [["obstacles", i, k] for k in ("x", "y", "radius", "height")]
    paths += [[name, j] for name in ("start", "goal") for j in range(3)]
    return paths


def with_number(data, path, text):
    """Scene JSON text with the number at ``path`` written as ``text`` (any JSON number, however long)."""
    data = json.loads(json.dumps(data))
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = "@@NUMBER@@"
    return json.dumps(data).replace('"@@NUMBER@@"', text)


def test_huge_numbers_in_every_numeric_field_are_refused_naming_the_field(scene_data, tmp_path, capsys):
    rng = np.random.default_rng(11)
    paths = numeric_fields(scene_data)
    for trial, path in enumerate(paths):
        digits = int(rng.choice([400, 5000, int(rng.integers(20, 6000))]))
        sign = "-" if rng.random() < 0.3 else ""
        text = sign + "9" * digits + (".5" if rng.random() < 0.2 else "")
        scene_file = tmp_path / f"s{trial}.json"
        scene_file.write_text(with_number(scene_data, path, text))
        with pytest.raises(cylplan.SceneError) as caught:
            cylplan.Scene.load(scene_file)
        where = ".".join(str(p) for p in path).replace(".0", "[0]").replace(".1", "[1]").replace(".2", "[2]")
        assert caught.value.field.replace(".", "").replace("[", "").replace("]", "") == \
            where.replace(".", "").replace("[", "").replace("]", ""), (path, caught.value)
        assert "within" in caught.value.rule or "finite" in caught.value.rule
        line = one_error_line(capsys, main(["plan", str(scene_file)]))
        assert len(line) < 400


def test_huge_integers_given_from_python_are_bounded_before_float(scene_data):
    for value in (10**400, -(10**5000)):
        with pytest.raises(cylplan.SceneError, match="within"):
            cylplan.Scene(obstacles=[cylplan.Cylinder(value, 0, 10, 10)], start=(-450, 200, 300), goal=(-450, -200, 300))


def test_only_regular_files_are_read(tmp_path, capsys):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    for path in (fifo, "/dev/zero", tmp_path, tmp_path / ("x" * 5000), tmp_path / "missing.json", "bad\0name"):
        line = one_error_line(capsys, main(["plan", str(path)]))
        assert "(file) must be a readable" in line
    big = tmp_path / "big.json"
    with open(big, "wb") as handle:
        handle.truncate(MAX_SCENE_BYTES + 1)  # sparse: no disk used
    assert "more than" in one_error_line(capsys, main(["plan", str(big)]))
    for path in (fifo, "/dev/zero"):
        line = one_error_line(capsys, main(["verify", "paper-six-obstacles", str(path)]))
        assert "readable PLAN.json" in line


def test_a_fifo_does_not_hang_the_command_line(tmp_path):
    fifo = tmp_path / "scene.json"
    os.mkfifo(fifo)
    done = run("plan", str(fifo), timeout=60)  # nobody ever writes to it
    assert done.returncode == 2 and b"FIFO" in done.stderr and len(done.stderr.splitlines()) == 1


def test_names_are_printed_escaped(scene_data, tmp_path):
    rng = np.random.default_rng(5)
    nasty = ["a\nerror: fake", "\x1b[31mred\x1b[0m", "\udc80lone", "\u202eevil", "tab\there", "\r\rback",
             "\x9bcsi", "\u2028line", "\x00nul"]
    for k in range(6):
        name = "".join(rng.choice(nasty, size=3)) + "ok"
        scene_file = tmp_path / f"n{k}.json"
        scene_file.write_bytes(json.dumps({**scene_data, "name": name}).encode("ascii"))  # \u escapes in the file
        done = run("plan", str(scene_file), "--out", str(tmp_path / f"plan{k}.json"), timeout=120,
                   env={**os.environ, "PYTHONIOENCODING": "utf-8"})
        assert done.returncode == 0, done.stderr
        first = done.stdout.splitlines()[0].decode("utf-8")  # decodes: no lone surrogate written
        assert first.endswith("verify: clean") and first.count(": reached in ") == 1
        assert not any(ch in first for ch in "\x1b\x9b\n\r\t\x00\u202e\u2028")
        assert len(done.stdout.splitlines()) == 3 and not done.stderr
    assert clean("a\nerror: fake") == "a\\x0aerror: fake"
    assert clean("\udc80") == "\\udc80" and clean("\x1b[2J") == "\\x1b[2J"


def test_a_bad_file_name_in_an_error_is_printed_escaped(tmp_path):
    name = tmp_path / "a\nerror: fake \x1b[31m.json"
    done = run("plan", str(name))
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1 and b"\x1b" not in done.stderr


@pytest.fixture(scope="module")
def device_and_friends(tmp_path_factory):
    root = tmp_path_factory.mktemp("out")
    fifo = root / "fifo"
    os.mkfifo(fifo)
    (root / "folder").mkdir()
    target = root / "target.json"
    target.write_text("keep me\n")
    (root / "link.json").symlink_to(target)
    (root / "dangling.json").symlink_to(root / "nowhere.json")
    return root


@pytest.mark.parametrize("where, words", [
    ("/dev/null", "character device"), ("/dev/full", "character device"), ("fifo", "FIFO"),
    ("folder", "folder"), ("link.json", "symbolic link"), ("dangling.json", "symbolic link"),
    ("missing/plan.json", "existing folder"), ("target.json/plan.json", "must be in a folder"),
    ("x" * 5000, "cannot be written"), (".", "folder"),
])
def test_out_is_written_to_a_regular_file_only(device_and_friends, where, words, capsys):
    root = device_and_friends
    path = where if where.startswith("/dev/") else str(root / where)
    before = sorted(os.listdir(root))
    line = one_error_line(capsys, main(["plan", "paper-six-obstacles", "--out", path]))
    assert "--out" in line and words in line, line
    assert sorted(os.listdir(root)) == before  # nothing written, nothing replaced, no partial file
    assert (root / "target.json").read_text() == "keep me\n"
    assert os.path.islink(root / "link.json")
    if where.startswith("/dev/"):
        import stat
        assert stat.S_ISCHR(os.stat(where).st_mode)


def test_out_replaces_a_regular_file_whole_and_leaves_no_partial(tmp_path, capsys):
    out = tmp_path / "plan.json"
    out.write_text("old")
    assert main(["plan", "paper-six-obstacles", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["status"] == "reached"
    assert os.listdir(tmp_path) == ["plan.json"]
    capsys.readouterr()


def test_a_write_that_fails_midway_leaves_nothing(tmp_path, monkeypatch):
    from cylplan import files as files_module

    def broken_fsync(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files_module.os, "fsync", broken_fsync)
    with pytest.raises(cylplan.errors.PathError, match="No space left"):
        cylplan.Scene.example("paper-six-obstacles").save(tmp_path / "scene.json")
    assert os.listdir(tmp_path) == []


def test_verify_exit_codes_say_what_is_wrong(tmp_path):
    scene = cylplan.Scene.example("trap-near-core")
    stalled = cylplan.plan(scene, params=cylplan.PlannerParams(escape=False))
    good = cylplan.plan(scene)
    files = {}
    for name, result in (("stalled", stalled), ("good", good)):
        files[name] = tmp_path / f"{name}.json"
        result.save(files[name])
    data = json.loads(files["good"].read_text())
    half = {**data, "points": data["points"][: len(data["points"]) // 2],
            "joints": data["joints"][: len(data["joints"]) // 2]}
    empty = {**data, "points": [], "joints": []}
    for name, content in (("half", half), ("empty", empty)):
        files[name] = tmp_path / f"{name}.json"
        files[name].write_text(json.dumps(content))
    outcome = {name: run("verify", "trap-near-core", str(path)) for name, path in files.items()}
    assert outcome["good"].returncode == 0 and outcome["good"].stdout.startswith(b"clean: safe, joins start to goal")
    gap = np.linalg.norm(stalled.points[-1] - scene.goal)
    assert outcome["stalled"].returncode == 1
    assert outcome["stalled"].stdout.splitlines()[0].decode() == \
        f"safe, ends {gap:.1f} mm short of the goal (status local_minimum)"
    assert b"collision: none" in outcome["stalled"].stdout
    assert outcome["half"].returncode == 1 and b"status says reached" in outcome["half"].stdout
    assert outcome["empty"].returncode == 1 and outcome["empty"].stdout.startswith(b"INCOMPLETE")


def test_argument_errors_are_one_line(capsys):
    for argv in (["plan", "paper-six-obstacles", "--seed", "9" * 5000], ["plan", "paper-six-obstacles", "--seed", "-1"],
                 ["plan", "paper-six-obstacles", "--mode", "\x1b[31m"], ["nope"], ["plan"]):
        try:
            code = main(argv)
        except SystemExit as stop:
            code = stop.code
        line = one_error_line(capsys, code)
        assert "\x1b" not in line


# ------------------------------------------------------------------ bench --out and --workers, plan --out ''
def only_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_plan_refuses_an_empty_out(capsys):
    assert main(["plan", "paper-virtual-goal", "--out", ""]) == 2
    assert "--out must name a file, not an empty string" in only_error_line(capsys)


@pytest.mark.parametrize("where, words", [("/dev/null", "is a character device"), ("", "not an empty string"),
                                          ("missing/deeper", "must be in an existing folder")])
def test_bench_refuses_an_out_that_is_not_a_folder_before_it_runs(where, words, tmp_path, capsys):
    target = where if where.startswith("/") or not where else str(tmp_path / where)
    assert main(["bench", "--quick", "--no-progress", "--out", target]) == 2
    line = only_error_line(capsys)
    assert "--out" in line and words in line, line


@pytest.mark.parametrize("name", ["report.md", "report.json", "atlas.png"])
def test_bench_never_writes_through_a_link_in_its_folder(name, tmp_path, capsys):
    out, victim = tmp_path / "d", tmp_path / "victim"
    out.mkdir()
    victim.write_text("keep me")
    (out / name).symlink_to(victim)
    assert main(["bench", "--quick", "--no-progress", "--out", str(out)]) == 2
    assert f"--out ({name}) is a symbolic link" in only_error_line(capsys)
    assert victim.read_text() == "keep me" and sorted(p.name for p in out.iterdir()) == [name]


def test_bench_bounds_its_workers_by_the_cpu_count(capsys, tmp_path):
    most = 4 * (os.cpu_count() or 1)
    assert main(["bench", "--quick", "--workers", str(most + 1), "--out", str(tmp_path / "x")]) == 2
    assert f"[1, {most}]" in only_error_line(capsys)
    assert not (tmp_path / "x").exists()
