"""What the firmware and conformance tests share: building the firmware, and starting each controller.

Three controllers speak the protocol on a pty: the Python emulator, the C core compiled for this machine
(``firmware/host``) and the ATmega2560 build running in simavr (``firmware/sim``). Without the tools (a C
compiler, Debian's gcc-avr, avr-libc, libsimavr-dev, libsimavrparts1, libelf-dev) their tests are skipped with
the reason, except under CI (``CI`` set), where a missing tool is a failure.
"""

from __future__ import annotations

import os
import pathlib
import queue
import shutil
import subprocess
import sys
import threading
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FIRMWARE = ROOT / "firmware"
BUILD = FIRMWARE / "build"  # ignored by git (build/)
DEBIAN = "gcc-avr avr-libc simavr libsimavr-dev libsimavrparts1 libelf-dev"


def missing(reason: str):
    """Skip, or fail under CI, for a tool that is not installed."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI installs it: .ci/run)")
    pytest.skip(reason)


def need_host_cc():
    if not shutil.which("cc") or not shutil.which("make"):
        missing("no C compiler or make on this machine")


def need_avr():
    need_host_cc()
    for tool in ("avr-gcc", "avr-size", "avr-objcopy"):
        if not shutil.which(tool):
            missing(f"{tool} is not installed (apt-get install {DEBIAN})")
    if not (pathlib.Path("/usr/lib/avr/include/avr/io.h").exists() or pathlib.Path("/usr/avr/include/avr/io.h").exists()):
        missing(f"avr-libc is not installed (apt-get install {DEBIAN})")


def need_simavr():
    need_avr()
    if subprocess.run(["pkg-config", "--exists", "simavr", "simavrparts"]).returncode != 0 \
            or not pathlib.Path("/usr/include/simavr/parts/uart_pty.h").exists():
        missing(f"libsimavr-dev / libsimavrparts1 are not installed (apt-get install {DEBIAN})")


def make(*targets: str) -> None:
    """Build firmware targets into firmware/build (make is incremental: the first test pays)."""
    done = subprocess.run(["make", "-s", "-C", str(FIRMWARE), f"BUILD={BUILD}", *targets],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"make {' '.join(targets)} failed:\n{done.stdout}\n{done.stderr}"


class Controller:
    """A controller process on a pty: its URL, and for simavr its counted pulses (``dump``)."""

    def __init__(self, kind: str, command: list[str], timeout: float = 30.0):
        self.kind = kind
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True, cwd=ROOT)
        self.config = {}
        self.lines = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        deadline = time.monotonic() + timeout
        while True:
            line = self._line(deadline)
            if line.startswith("config "):
                self.config = {k: [int(x) for x in v.split(",")] for k, v in
                               (item.split("=") for item in line.split()[1:])}
            if line.startswith("pty "):
                self.url = line.split()[1]
                return

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.put(line)
        self.lines.put("")

    def _line(self, deadline: float) -> str:
        try:
            line = self.lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            line = ""
        if not line:
            self.close()
            raise AssertionError(f"the {self.kind} controller did not start (or stopped)")
        return line

    def dump(self) -> dict:
        """simavr only: where each joint is (steps, from the counted pulses), its extremes, pulse counts."""
        self.process.stdin.write("dump\n")
        self.process.stdin.flush()
        deadline = time.monotonic() + 10
        while True:
            line = self._line(deadline)
            if line.startswith("dump "):
                out = {}
                for item in line.split()[1:]:
                    key, value = item.split("=")
                    out[key] = [int(x) for x in value.split(",")] if "," in value else int(value)
                return out

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self.process.stdin.close()  # its lifeline: each controller exits at end of file
            except OSError:
                pass
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5)


def start(kind: str, *sim_args: str) -> Controller:
    """Start one controller on a pty: "emulator", "host" or "avr" (skips or fails without its tools); for the
    AVR, ``sim_args`` go to the simulator (a start offset, ``--never-closes J``)."""
    if kind == "emulator":
        return Controller(kind, [sys.executable, "-u", "-m", "cylplan", "emulator", "--pty",
                                 "--parent-pid", str(os.getpid())])
    if kind == "host":
        need_host_cc()
        make("host")
        return Controller(kind, [str(BUILD / "host" / "cylplan-host")])
    if kind == "avr":
        need_simavr()
        make("avr", "sim")
        return Controller(kind, [str(BUILD / "sim" / "cylplan-sim"), str(BUILD / "mega2560" / "cylplan.elf"),
                                 *sim_args])
    raise ValueError(kind)
