"""The classic meshcat ``Visualizer`` in its own browser tab, for local use only.

The notebook viewer (``cylplan.viz.widget.Viewer``) is the one that works
everywhere; this outlet is for a desktop with a browser on the same machine.
Its server binds 127.0.0.1 only and dies with the process that started it,
however that process ends and whichever thread started the server: the server
watches its parent's pid and reads a pipe from it until end of file (the Linux
parent-death signal would fire when the starting *thread* ends, so it is not
used). A killed kernel leaves no orphan holding ports.
"""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import time


def _readline(fd: int, timeout: float) -> str:
    """One line from ``fd`` within ``timeout`` seconds ("" if none), reading byte by byte (nothing left buffered)."""
    deadline = time.monotonic() + timeout
    data = b""
    while not data.endswith(b"\n") and len(data) < 4096:
        ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
        chunk = os.read(fd, 1) if ready else b""
        if not chunk:
            break
        data += chunk
    return data.decode("utf-8", "replace")


class Server:
    """A running loopback meshcat server: ``zmq_url``, ``web_url``, ``stop()``."""

    def __init__(self, timeout: float = 20.0):
        self.timeout = timeout
        # stdin is the lifeline: the server exits when it reads end of file, i.e. when this process is gone.
        self.process = subprocess.Popen([sys.executable, "-u", "-m", "cylplan.viz._meshcat_server",
                                         "--parent-pid", str(os.getpid())],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                        bufsize=0)
        self.zmq_url = self._read("zmq_url")
        self.web_url = self._read("web_url")

    def _read(self, key: str) -> str:
        line = _readline(self.process.stdout.fileno(), self.timeout)
        match = re.match(rf"{key}=(\S+)", line)
        if not match:
            self.stop()
            raise RuntimeError(f"the meshcat server did not report its {key} (got {line!r})")
        return match.group(1)

    def stop(self) -> None:
        try:
            self.process.stdin.close()
        except OSError:
            pass
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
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
