"""The Hub fixture leaves no process behind: when its test fails, gets SIGINT or SIGTERM, or is killed outright.

Four test processes (``tests/hub_child.py``) each run a Hub with one user's server and a kernel,
at once; then one raises, one gets SIGINT, one SIGTERM and one SIGKILL (there the watchdog ends
the Hub). Every process each had, the Hub, its proxy, the single-user server, the kernel and the
watchdog, must be gone within 45 s.
"""

from __future__ import annotations

import json
import os
import pathlib
import select
import signal
import subprocess
import sys
import time

import psutil
import pytest

from .hub_fixture import require_hub

ROOT = pathlib.Path(__file__).resolve().parent.parent
MODES = ("fail", "SIGINT", "SIGTERM", "SIGKILL")


@pytest.fixture(scope="module")
def children(tmp_path_factory):
    """The four test processes, each with its Hub up and its kernel running: mode -> (Popen, processes)."""
    require_hub()
    started = {}
    try:
        for mode in MODES:
            root = tmp_path_factory.mktemp(f"hub-{mode}")
            started[mode] = subprocess.Popen([sys.executable, "-m", "tests.hub_child", str(root), mode], cwd=ROOT,
                                             stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                             stderr=subprocess.PIPE, text=True)
        ready = {}
        deadline = time.monotonic() + 120
        for mode, child in started.items():
            line = ""
            if select.select([child.stdout], [], [], max(0.0, deadline - time.monotonic()))[0]:
                line = child.stdout.readline()
            if not line:
                child.kill()
                raise AssertionError(f"the {mode} child's Hub never came up: {child.communicate()[1][-3000:]}")
            report = json.loads(line)
            processes = [psutil.Process(pid) for pid in report["processes"] + [report["watchdog"]]]
            assert any("ipykernel_launcher" in c for c in report["commands"]), report["commands"]
            assert any("configurable-http-proxy" in c for c in report["commands"]), report["commands"]
            ready[mode] = (child, processes)
        yield ready
    finally:
        for child in started.values():
            if child.poll() is None:
                child.send_signal(signal.SIGTERM)
        for child in started.values():
            try:
                child.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                child.kill()
                child.communicate()


@pytest.mark.parametrize("mode", MODES)
def test_the_hub_and_all_under_it_end_with_the_test(children, mode):
    child, processes = children[mode]
    if mode != "fail":
        os.kill(child.pid, getattr(signal, mode))
    try:
        _, stderr = child.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        child.kill()
        raise AssertionError(f"the {mode} test process did not end") from None
    if mode == "fail":
        assert child.returncode == 1 and "RuntimeError: a failing test" in stderr, stderr[-2000:]
    elif mode == "SIGKILL":
        assert child.returncode == -signal.SIGKILL
    else:
        assert child.returncode != 0 and "KeyboardInterrupt" in stderr, stderr[-2000:]
    _, left = psutil.wait_procs(processes, timeout=45)
    alive = [(p.pid, " ".join(p.cmdline())[:100]) for p in left if p.is_running()]
    for p in left:
        p.kill()
    assert not alive, f"after {mode}, left behind: {alive}"
