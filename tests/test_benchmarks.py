"""`make bench`'s first step, `benchmarks/run.py`, as the Makefile runs it, shortened by the test switch.

The benchmarks are the README's measurements; nothing else runs them, so an import they lost (as
`bench_browser.py` once lost `run_notebook`) or a trajectory too fast for a shorter stream would stay hidden
until someone measures. The switch gives each the same steps on less work (``benchmarks/common.sized``);
the figures it prints then mean nothing, and no figure is checked here.
"""

from __future__ import annotations

import os
import re
import subprocess

from tests import doors

ROOT = doors.ROOT
SECTIONS = ("Forward kinematics", "Planner (", "hard random scenes", "Viewer (Python side", "SceneEditor: one slider",
            "SceneEditor in JupyterLab, headless Chromium", "Streaming: sets per second")


def the_makefile_line() -> str:
    """The line `make bench` runs for ``benchmarks/run.py``, with make's variables filled in (``make -n``)."""
    planned = subprocess.run(["make", "-n", "bench"], cwd=ROOT, capture_output=True, text=True, timeout=60, check=True)
    lines = [line for line in planned.stdout.splitlines() if "benchmarks/run.py" in line]
    assert len(lines) == 1, planned.stdout
    return lines[0]


def test_make_bench_runs_every_benchmark_shortened():
    line = the_makefile_line()
    done = doors.shell(line, ROOT, doors.user_env(test_switch=True), timeout=900)
    assert done.returncode == 0, f"{line}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    out = done.stdout
    for section in SECTIONS:
        assert section in out, f"no {section!r} in:\n{out}"
    assert re.search(r"drag, last move to last redraw +[0-9.]+ ms", out) or "skipped" in out, out
    assert "not measured" not in out, out  # its e-stops on a loaded machine are waited out and measured again
    if os.environ.get("CI"):  # CI installs Chromium and the firmware tools (not roboticstoolbox: make bench does)
        assert "SceneEditor in JupyterLab, headless Chromium:\n  skipped" not in out, out
        assert re.search(r"AVR firmware in simavr, pty +[0-9]+ sets/s", out), out
