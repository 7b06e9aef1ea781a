"""The classic meshcat ``Visualizer`` in its own browser tab, for local use only.

The notebook viewer (``cylplan.viz.widget.Viewer``) is the one that works
everywhere; this outlet is for a desktop with a browser on the same machine.
Its server binds 127.0.0.1 only and dies with the process that started it
(Linux PR_SET_PDEATHSIG), so a killed kernel leaves no orphan holding ports.
"""

from __future__ import annotations

import ctypes
import re
import signal
import subprocess
import sys

PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:  # not Linux: the server is still stopped at exit by ``stop``
        pass


class Server:
    """A running loopback meshcat server: ``zmq_url``, ``web_url``, ``stop()``."""

    def __init__(self, timeout: float = 20.0):
        self.process = subprocess.Popen([sys.executable, "-u", "-m", "cylplan.viz._meshcat_server"],
                                        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                        preexec_fn=_die_with_parent, text=True)
        self.zmq_url = self._read("zmq_url")
        self.web_url = self._read("web_url")

    def _read(self, key: str) -> str:
        line = self.process.stdout.readline()
        match = re.match(rf"{key}=(\S+)", line)
        if not match:
            self.stop()
            raise RuntimeError(f"the meshcat server did not report its {key} (got {line!r})")
        return match.group(1)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=10)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def visualizer(server: Server | None = None):
    """A ``meshcat.Visualizer`` connected to a loopback server (started if not given) and that server."""
    import meshcat

    server = server or Server()
    return meshcat.Visualizer(zmq_url=server.zmq_url), server


def send(vis, commands) -> None:
    """Send cylplan's meshcat command objects (``cylplan.viz.meshcat_scene``) to a classic Visualizer."""
    for command in commands:
        vis.window.send(command)
