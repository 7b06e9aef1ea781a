"""Every command the documents show is run by a test, as written, and the documents cannot drift from the code.

The documents (``DOCUMENTS``) are read for their commands: each line of a shell code block, each Python
code block, and each inline code span that starts with a command (``make``, ``python``, ``nbgrader``…).
``RUN_BY`` says, for every one of them, which test runs it; a command no entry covers, or an entry no
document shows any more, fails ``test_every_documented_command_is_run_by_a_named_test``. A few cannot run
here (no board on a USB port, no container engine, the suite itself); ``NOT_RUN`` says why, one by one.

The tests below take the commands from the documents themselves (never retyped) and run them in the
environment ``make lab`` builds, from a fresh folder, as a user who activated it (tests/doors.py).
"""

from __future__ import annotations

import ast
import json
import pathlib
import re
import subprocess
import sys
import time

import pytest

import cylplan
from cylplan.hardware import connect

from . import doors
from .conftest import INTEGRATION as INTEGRATION_FILES

pytestmark = pytest.mark.integration

ROOT = doors.ROOT
DOCUMENTS = ("README.md", "lessons/README.md", "lessons/INSTRUCTOR.md", "docs/deploy.md", "firmware/README.md")
SHELL_FENCES = ("", "sh", "bash", "shell", "console")
# A command word, then a space or the end: `jupyter lab` is a command, `jupyter-config/` a folder.
COMMAND_START = re.compile(r"^(make|python|python3|nbgrader|pip|sudo|apt-get|jupyter|helm|docker|cd|npm)(?=\s|$)")

# What runs each documented command: "file::test" (the test reads the command from the document).
RUN_BY = {
    "make -n bench": "test_benchmarks.py::test_make_bench_runs_every_benchmark_shortened",
    "make lab": "test_make_lab.py::test_make_lab_opens_the_welcome_notebook_at_the_url_it_prints_and_it_runs",
    "make lab PORT=9000": "test_make_lab.py::test_make_lab_opens_the_welcome_notebook_at_the_url_it_prints_and_it_runs",
    "python -m cylplan plan paper-virtual-goal --seed 0 --out plan.json":
        "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan verify paper-virtual-goal plan.json": "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan examples": "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan emulator --tcp 5000": "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan bench --quick --out my-bench": "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan emulator --tcp PORT": "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan bench": "test_documents.py::test_the_readme_shell_lines_run_as_written",
    "python -m cylplan demo [--out DIR]": "test_documents.py::test_make_demo_and_make_generate_run_in_a_clone",
    "make demo": "test_documents.py::test_make_demo_and_make_generate_run_in_a_clone",
    "make generate": "test_documents.py::test_make_demo_and_make_generate_run_in_a_clone",
    "make assignments": "test_course.py::test_the_instructor_flow_as_written",
    "make classroom-reset": "test_classroom.py::test_make_classroom_and_classroom_reset_as_a_student_types_them",
    "cd lessons": "test_course.py::test_the_instructor_flow_as_written",
    "nbgrader autograde lesson-01-kinematics": "test_course.py::test_the_instructor_flow_as_written",
    "nbgrader generate_feedback lesson-01-kinematics": "test_course.py::test_the_instructor_flow_as_written",
    "nbgrader export --to grades.csv": "test_course.py::test_the_instructor_flow_as_written",
    'nbgrader autograde "*"': "test_course.py::test_the_instructor_flow_as_written",
    'nbgrader generate_feedback "*"': "test_course.py::test_the_instructor_flow_as_written",
    "python -m pytest tests/test_lessons.py -k mistake": "test_documents.py::test_the_instructor_guide_commands_run",
    "make test-fast": "test_documents.py::test_make_test_fast_selects_only_unit_tests",
    "make -C firmware avr size": "test_firmware.py::test_the_firmware_readme_build_lines_run_as_written",
    "make -C firmware sketch": "test_firmware.py::test_the_firmware_readme_build_lines_run_as_written",
    "python -c \"import cylplan.hardware as h; l = h.connect('/dev/ttyACM0', timeout=0.5); print(l.name, l.status())\"":
        "test_firmware.py::test_the_power_on_handshake_line_answers_from_the_avr",
    "pip install -r requirements-bench.txt": "test_documents.py::test_the_bench_extra_installs_and_is_found",
    "python tools/build_notebooks.py": "test_documents.py::test_build_notebooks_rebuilds_a_notebook_as_committed",
    "README.md:python:import cylplan": "test_documents.py::test_the_readme_python_blocks_run_as_written",
    "README.md:python:from cylplan.viz.widget import Viewer": "test_documents.py::test_the_readme_python_blocks_run_as_written",
    "README.md:python:from cylplan.hardware import connect, resample":
        "test_documents.py::test_the_readme_python_blocks_run_as_written",
}

# Commands the suite cannot run here, each with the reason.
NOT_RUN = {
    "make test": "the suite itself: CI (.ci/run) runs it on a fresh clone",
    "make test-loaded": "the suite itself with two CPU hogs beside it; run before every stop (README, Tests)",
    "python": "the word in prose (write `.venv/bin/python` for `python`), not a command line",
    "make bench": "the 15-minute measurement that writes docs/bench/ and the README's tables: its first step "
                  "(benchmarks/run.py) runs shortened by the test switch in tests/test_benchmarks.py, its "
                  "second as `python -m cylplan bench --quick` above",
    "make sizing": "the Hub sizing measurement (minutes of N simulated students); its notebooks run in the suite",
    "make screens": "re-runs tests/test_pages_browser.py and test_viz_browser.py, which the suite runs",
    "make": "the word in prose (`make` installs …), not a command line",
    "pip install": "the word in prose, not a command line",
    "pip install -e .": "part of make's install, which builds the environment the suite runs in",
    "make -C firmware flash PORT=/dev/ttyACM0": "needs an Arduino Mega on a USB port; the same binary runs in simavr",
    "sudo apt-get install gcc-avr avr-libc avrdude      # Debian / Ubuntu":
        "installs Debian packages as root; .ci/run installs the same ones",
    "sudo apt-get install gcc-avr avr-libc avrdude": "installs Debian packages as root; .ci/run installs them",
    "apt-get install chromium": "installs a Debian package as root; .ci/run installs it",
}


def blocks(text: str) -> list[tuple[str, str]]:
    """(fence language, body) of every fenced code block."""
    found, body, language, indent = [], None, "", 0
    for line in text.splitlines():
        if line.lstrip().startswith("```"):  # also inside a list item, indented
            if body is None:
                body, language, indent = [], line.strip()[3:].strip(), len(line) - len(line.lstrip())
            else:
                found.append((language, "\n".join(body)))
                body = None
        elif body is not None:
            body.append(line[indent:] if line[:indent].strip() == "" else line)
    assert body is None, "an unclosed code block"
    return found


def command_of(line: str) -> str:
    """A shell line without its aligned trailing comment (two spaces or more, then #)."""
    return re.split(r"\s{2,}#", line, maxsplit=1)[0].strip()


def shell_lines(path: str) -> list[str]:
    lines = []
    for language, body in blocks((ROOT / path).read_text()):
        if language in SHELL_FENCES:
            lines += [command_of(line) for line in body.splitlines() if line.strip() and not line.startswith("#")]
    return lines


def python_blocks(path: str) -> dict[str, str]:
    return {f"{path}:python:{body.splitlines()[0]}": body for language, body in blocks((ROOT / path).read_text())
            if language == "python"}


def inline_commands(path: str) -> list[str]:
    text = (ROOT / path).read_text()
    outside = re.sub(r"```.*?```", "", text, flags=re.S)
    return [span for span in re.findall(r"`([^`\n]+)`", outside) if COMMAND_START.match(span)]


def documented() -> set[str]:
    found = set()
    for path in DOCUMENTS:
        if path == "docs/deploy.md":
            continue  # its recipes (Dockerfile, helm, config.yaml) are tests/test_deploy.py's
        found |= set(shell_lines(path)) | set(inline_commands(path)) | set(python_blocks(path))
    return found


def test_every_documented_command_is_run_by_a_named_test():
    commands = documented()
    unaccounted = sorted(c for c in commands if c not in RUN_BY and c not in NOT_RUN)
    assert not unaccounted, f"documented commands that no test runs (add one, and list it in RUN_BY): {unaccounted}"
    stale = sorted(c for c in RUN_BY if c not in commands)
    assert not stale, f"RUN_BY lists commands no document shows any more: {stale}"
    for command, where in RUN_BY.items():
        file, test = where.split("::")
        assert f"def {test}(" in (ROOT / "tests" / file).read_text(), f"{command!r}: no test {where}"


# ------------------------------------------------------------------ README: the shell lines


def readme_cli() -> list[str]:
    return [line for line in shell_lines("README.md") if line.startswith("python -m cylplan")]


def test_the_readme_shell_lines_run_as_written(tmp_path):
    env = doors.user_env(home=tmp_path / "home", test_switch=True)  # the switch only shortens bench --quick
    folder = tmp_path / "work"
    folder.mkdir()
    lines = readme_cli()
    assert [line.split()[3] for line in lines] == ["plan", "verify", "examples", "emulator", "bench"]
    for line in lines:
        if " emulator " in line:
            check_emulator_line(line, folder, env)
            continue
        done = doors.shell(line, folder, env, timeout=900)
        assert done.returncode == 0, f"{line}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
        if " verify " in line:
            first = done.stdout.splitlines()[0]
            assert first == "clean: safe, joins start to goal (status reached)", first
            assert f"`{first}`" in (ROOT / "README.md").read_text(), "the README quotes verify's first line"
        if " examples" in line:
            assert [l.split(":")[0] for l in done.stdout.splitlines()] == list(cylplan.Scene.examples())
    assert (folder / "plan.json").is_file()
    report = json.loads((folder / "my-bench" / "report.json").read_text())
    rrt = [r for r in report["results"] if r["planner"].startswith("rrt-connect")]
    assert rrt and report["machine"]["ompl"] == "not installed"  # the environment students get has no OMPL
    assert all(r["outcomes"] == {"not_installed": r["scenes"]} for r in rrt)
    assert {r["planner"] for r in report["results"]} >= {"paper", "corrected", "khatib"}
    assert not (ROOT / "plan.json").exists() and not (ROOT / "my-bench").exists()


def check_emulator_line(line: str, folder: pathlib.Path, env: dict) -> None:
    """A long-running line: start it as written, wait for it to listen, stream to it, stop it as Ctrl-C does."""
    port = int(line.split("--tcp")[1].split()[0])
    process = subprocess.Popen(["bash", "-c", f"exec {line}"], cwd=folder, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        first = process.stdout.readline().strip()
        assert first == f"listening on 127.0.0.1:{port}", first
        with connect(f"socket://127.0.0.1:{port}", timeout=0.5) as link:
            assert link.name == "cylplan-emulator"
            scene = cylplan.Scene.example("paper-six-obstacles")
            run = link.stream(cylplan.plan(scene, seed=0).joints[:5], rate_hz=50)
            assert run.acknowledged == 5
    finally:
        left = doors.end_group(process, grace=10)
    assert not left and process.returncode is not None


# ------------------------------------------------------------------ README: the Python blocks


def test_the_readme_python_blocks_run_as_written(tmp_path):
    """The three Python blocks, in order, in one interpreter (they build on each other), each expression
    line printed as a notebook would show it; the hardware block's URL is the emulator's (the block's own
    comment names it: no arm answers at 192.168.1.20 here)."""
    found = python_blocks("README.md")
    assert len(found) == 3
    code = []
    for body in found.values():
        body = body.replace('"socket://192.168.1.20:5000"', '"cylplan://emulator"')
        code.append(body)
    script = tmp_path / "readme.py"
    script.write_text("\n".join(code) + "\nprint('DONE', run.acknowledged, len(q))\n")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=doors.user_env(home=tmp_path / "h"),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    assert lines[0].startswith("clean: safe, joins start to goal"), lines[0]
    acknowledged, sets = map(int, lines[-1].split()[1:])
    assert lines[-1].startswith("DONE") and acknowledged == sets > 10


def test_verifys_quoted_first_lines_come_from_runs():
    """The three first lines the README quotes are what verify says of a clean, a short and an unsafe plan."""
    text = (ROOT / "README.md").read_text()
    clean_scene = cylplan.Scene.example("paper-virtual-goal")
    trap = cylplan.Scene.example("trap-near-core")
    six = cylplan.Scene.example("paper-six-obstacles")
    firsts = [cylplan.verify(cylplan.plan(clean_scene, seed=0), clean_scene).summary().splitlines()[0],
              cylplan.verify(cylplan.plan(trap, seed=0, params=cylplan.PlannerParams(escape=False)), trap)
              .summary().splitlines()[0],
              cylplan.verify(cylplan.plan(six, seed=0, params=cylplan.PlannerParams(mode="paper")), six).summary().splitlines()[0]]
    for first in firsts:
        assert f"`{first}`" in text, f"the README should quote verify's line {first!r}"


# ------------------------------------------------------------------ other make targets


def test_make_demo_and_make_generate_run_in_a_clone(tmp_path):
    repo = doors.clone(tmp_path / "clone")
    env = doors.user_env(home=tmp_path / "home")
    done = doors.shell("make demo", repo, env, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    written = {p.name for p in (repo / "demo").iterdir()}
    assert {n for n in written if n.endswith(".html")} and {n for n in written if n.endswith(".png")}
    before = (repo / "cylplan" / "_kinematics.py").read_text()
    done = doors.shell("make generate", repo, env, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert (repo / "cylplan" / "_kinematics.py").read_text() == before, "the committed kinematics are not sympy's"


def test_make_test_fast_selects_only_unit_tests():
    """`make test-fast` is what its name says: its marker leaves out every test file that starts a browser, a
    Hub, a simulator, a server, a subprocess or a copy of the checkout (conftest marks them "integration",
    and this finds every such file by what it imports or calls), OMPL and the statistics. Its tests run in
    `make test`; here make shows its line."""
    line = subprocess.run(["make", "-n", "test-fast"], cwd=ROOT, capture_output=True, text=True, timeout=60).stdout
    pytest_line = next(part for part in line.splitlines() if "pytest" in part)
    assert pytest_line.split('-m "', 1)[1].split('"', 1)[0] == "not slow and not integration and not ompl"
    assert pytest_line.rstrip().endswith(" tests")
    heavy = re.compile(r"\b(subprocess|Popen|from \.browser|from \. import doors|firmware_helpers|hub_fixture|"
                       r"connect\(|sync_playwright|NotebookClient|jupyter_lab)\b")
    for path in sorted((ROOT / "tests").glob("test_*.py")):
        if path.name in INTEGRATION_FILES:
            continue
        text = path.read_text()
        for node in ast.parse(text).body:
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_"):
                marks = [ast.get_source_segment(text, d) for d in node.decorator_list]
                if heavy.search(ast.get_source_segment(text, node)) and "pytest.mark.integration" not in marks:
                    pytest.fail(f"{path.name}: {node.name} starts processes or servers: mark it "
                                "@pytest.mark.integration, or list its file in INTEGRATION (tests/conftest.py)")


def test_the_bench_extra_installs_and_is_found(tmp_path):
    """`pip install -r requirements-bench.txt` (as make test does, into a target folder): OMPL is then found."""
    target = tmp_path / "extra"
    done = doors.shell(f"pip install --quiet --no-deps --target {target} -r {ROOT / 'requirements-bench.txt'}",
                       tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    found = subprocess.run([sys.executable, "-c", "import ompl, sys; print(ompl.__file__)"], capture_output=True,
                           text=True, env=doors.user_env(PYTHONPATH=str(target)), timeout=120)
    assert found.returncode == 0 and str(target) in found.stdout, found.stderr[-1000:]


def test_the_instructor_guide_commands_run(tmp_path):
    """The guide's pytest line, as written; `make test` leaves the tests it selects (marked guide) to it."""
    line = next(c for c in inline_commands("lessons/INSTRUCTOR.md") if c.startswith("python -m pytest"))
    done = doors.shell(line + " -p no:cacheprovider", ROOT, doors.user_env(home=tmp_path / "home"), timeout=600)
    assert done.returncode == 0 and " passed" in done.stdout, done.stdout[-2000:]
    ran = int(re.search(r"(\d+) passed", done.stdout).group(1))
    import cylplan.lessons

    assert ran >= len(cylplan.lessons.exercises()) + 1, done.stdout[-500:]  # every exercise's mistakes
    marked = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", "guide", "-p",
                             "no:cacheprovider", "tests/test_lessons.py"], cwd=ROOT, capture_output=True, text=True,
                            timeout=120)
    assert f"{ran}/" in marked.stdout or f"{ran} tests collected" in marked.stdout or \
        marked.stdout.count("::") == ran, marked.stdout[-500:]  # what make test leaves out, the guide's line runs


def test_build_notebooks_rebuilds_a_notebook_as_committed(tmp_path):
    """`python tools/build_notebooks.py`, given one notebook's name (all of them take minutes; the suite checks
    every notebook's cells against its source in test_notebooks.py and its kept outputs with nbval)."""
    line = next(c for c in inline_commands("README.md") if c.startswith("python tools/build_notebooks.py"))
    repo = doors.clone(tmp_path / "clone")
    (repo / "notebooks" / "00-welcome.ipynb").unlink()
    done = doors.shell(f"{line} 00-welcome", repo, doors.user_env(home=tmp_path / "home"), timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (repo / "notebooks" / "00-welcome.ipynb").read_text() == (ROOT / "notebooks" / "00-welcome.ipynb").read_text()
