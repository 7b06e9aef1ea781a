"""Ends a test's JupyterHub and everything under it when the test is done, or gone.

``python tests/hub_watchdog.py HUB_PID TEST_PID``, started by ``tests/hub_fixture.py`` with a
pipe on its standard input. While the pipe is open and the test process lives, it records every
process under the Hub (the proxy, single-user servers in their own sessions, their kernels and
whatever those start), every quarter second, so that a process whose parent died is still known.
At end of file on the pipe (the fixture is done, or the test process was killed outright and the
kernel closed its end) or when the test process is gone, it sends the Hub SIGTERM (the Hub then
stops the servers and the proxy itself), waits, and ends whatever is left: SIGTERM, then SIGKILL.
It prints one JSON line: the pids it knew, the ones still there after the Hub's grace
(``ended``) and the ones it had to SIGKILL.
"""

from __future__ import annotations

import json
import os
import select
import sys
import time

import psutil

GRACE = 25.0  # seconds the Hub has to stop its servers and its proxy


def known_tree(known: dict[int, psutil.Process]) -> None:
    """Add every live descendant of every known process to ``known``.

    One pass over the process table a call: ``Process.children`` reads the whole table for each
    process asked, and asked for each of a Hub's fifteen or so, four times a second, that was a
    sixth of a core for the length of a Hub test.
    """
    children: dict[int, list[psutil.Process]] = {}
    for process in psutil.process_iter(["ppid"]):
        children.setdefault(process.info["ppid"], []).append(process)
    unvisited = list(known)
    while unvisited:
        for child in children.get(unvisited.pop(), ()):
            if child.pid not in known:
                known[child.pid] = child
                unvisited.append(child.pid)


def alive(known: dict[int, psutil.Process]) -> list[psutil.Process]:
    out = []
    for process in known.values():
        try:
            if process.is_running() and process.status() != psutil.STATUS_ZOMBIE:
                out.append(process)
        except psutil.Error:
            pass
    return out


def main() -> None:
    hub_pid, test_pid = int(sys.argv[1]), int(sys.argv[2])
    try:
        hub = psutil.Process(hub_pid)
    except psutil.NoSuchProcess:
        print(json.dumps({"known": [], "ended": [], "killed": []}), flush=True)
        return
    known = {hub_pid: hub}
    print("watching", flush=True)
    while True:
        known_tree(known)
        ready, _, _ = select.select([sys.stdin], [], [], 0.25)
        if ready and not os.read(sys.stdin.fileno(), 4096):
            break  # end of file: the fixture closed the pipe, or its process is gone
        if not psutil.pid_exists(test_pid):
            break
    known_tree(known)
    try:
        hub.terminate()
    except psutil.Error:
        pass
    deadline = time.monotonic() + GRACE
    while time.monotonic() < deadline and hub in alive(known):
        known_tree(known)
        time.sleep(0.2)
    killed = []
    left = alive(known)
    ended = [process.pid for process in left]
    for process in left:
        try:
            process.terminate()
        except psutil.Error:
            pass
    _, left = psutil.wait_procs(left, timeout=3)
    for process in left:
        try:
            process.kill()
            killed.append(process.pid)
        except psutil.Error:
            pass
    psutil.wait_procs(left, timeout=3)
    print(json.dumps({"known": sorted(known), "ended": ended, "killed": killed}), flush=True)


if __name__ == "__main__":
    main()
