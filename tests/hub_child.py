"""A test process that runs a Hub with one user's server and kernel, then ends as told (tests/test_hub_cleanup.py).

``python -m tests.hub_child ROOT MODE``: prints one JSON line, the pids of the Hub, everything
under it and its watchdog, once the kernel runs; then ``fail`` raises inside the Hub's block, and
any other mode waits to be signalled.
"""

from __future__ import annotations

import json
import pathlib
import sys
import time

from .hub_fixture import jupyterhub, wait_for


def main() -> None:
    root, mode = pathlib.Path(sys.argv[1]), sys.argv[2]
    with jupyterhub(root, ["ada"]) as hub:
        hub.start_server("ada")
        hub.api("POST", "/user/ada/api/kernels", {})
        wait_for(lambda: any("ipykernel_launcher" in " ".join(p.cmdline()) for p in hub.processes()), 60,
                 "no kernel started")
        pids = [p.pid for p in hub.processes()]
        print(json.dumps({"processes": pids, "watchdog": hub.watchdog.pid, "commands": [" ".join(p.cmdline())[:80] for p in hub.processes()]}),
              flush=True)
        if mode == "fail":
            raise RuntimeError("a failing test")
        time.sleep(600)


if __name__ == "__main__":
    main()
