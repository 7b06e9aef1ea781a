"""The real mode (§6): stream a plan's joint sets to a controller over a serial port or TCP.

``connect(url)`` takes a serial port (``/dev/ttyUSB0``, ``COM3``), a networked
controller (``socket://host:port``, the only way a cloud kernel reaches a real
arm), or ``cylplan://emulator`` (optionally
``cylplan://emulator?drop=0.05&corrupt=0.01``; the options are the fixed set in
``EMULATOR_OPTIONS``), which starts the emulator process on 127.0.0.1 for you.
The protocol is in ``PROTOCOL.md``.

Whatever the other end sends, the link raises ``HardwareError`` and nothing
else; every refusal (a ``NAK``) is a refusal; a stream can be stopped or
e-stopped at any moment and takes effect before the next set is sent.
"""

from __future__ import annotations

import math
import re
import threading
import time

import numpy as np

from ..arm import Arm
from ..errors import HardwareError
from . import protocol as p
from .stream_sets import JOINT_NAMES, StreamRun, check_number, check_rate, check_stream
from .streaming import run_stream
from .wire import Malformed, Wire, ints


class Link:
    """An open connection to a controller (see ``connect``)."""

    def __init__(self, port, *, arm: Arm | None = None, timeout: float = 0.05, retries: int = 30,
                 on_close=None, url: str = ""):
        self.port = port
        self.arm = arm or Arm()
        self.timeout = check_number("timeout", timeout, 0.001, 10.0)
        self.retries = check_number("retries", retries, 1, 1000, int)
        self.on_close = on_close  #: called once the port is closed (``connect`` stops the emulator it started)
        self.url = url
        self.wire = Wire(port, url or "the controller", self.timeout, self.retries)
        self._estop = threading.Event()
        self._pause = threading.Event()
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._estop_sent_at = None
        self._streaming = False
        self.name = self._handshake()
        self.limits, self.max_speed = self._query_limits()
        self.wait_while_homing()  # a board that homes at power-on: opening a Mega's port resets it (DTR)

    @property
    def where(self) -> str:
        return self.url or "the controller"

    # -------------------------------------------------------------- wire
    # -------------------------------------------------------------- wire
    def window(self, late: int = 0) -> float:
        """How long to wait for a reply, s (``Wire.window``)."""
        return self.wire.window(late)

    def request(self, kind: str, *fields, parse=None, attempts: int | None = None):
        """Send one request and return ``parse(reply)`` (``Wire.request``: resends, refusals, noise)."""
        return self.wire.request(kind, *fields, parse=parse, attempts=attempts)

    # ------------------------------------------------------- handshake
    def _handshake(self) -> str:
        def parse(frame):
            if len(frame.fields) != 2 or not p.is_text(frame.fields[1]):
                raise Malformed(f"HEL with fields {list(frame.fields)[:3]}, expected <version>,<name>")
            try:
                return p.parse_int(frame.fields[0]), frame.fields[1]
            except p.ProtocolError as error:
                raise Malformed(f"HEL: {error}") from None

        # A board that resets when its port opens (an Arduino's DTR) starts answering after its bootloader, ~1-2 s.
        boot = BOOT_SECONDS if _resets_on_open(self.url) else 0.0
        version, name = self.request("HEL", p.VERSION, parse=parse,
                                     attempts=max(20, self.retries, math.ceil(boot / self.timeout)))
        if version != p.VERSION:
            raise HardwareError(f"{self.where} speaks protocol version {version}, this host version {p.VERSION}")
        return name

    def _query_limits(self):
        v = self.request("LIM", parse=lambda frame: ints(frame, 12))
        device = np.column_stack([p.joints_from_wire(v[0:8:2]), p.joints_from_wire(v[1:8:2])])
        speed = np.array(p.joints_from_wire(v[8:12]))
        for j, name in enumerate(JOINT_NAMES):
            if not device[j, 0] < device[j, 1]:
                raise HardwareError(f"{self.where} reports {name} limits {v[2 * j]}..{v[2 * j + 1]}: the low one must "
                                    "be below the high one")
            if not speed[j] > 0:
                raise HardwareError(f"{self.where} reports a {name} speed limit of {v[8 + j]}: it must be > 0")
        ours = self.arm.limits
        limits = np.column_stack([np.maximum(device[:, 0], ours[:, 0]), np.minimum(device[:, 1], ours[:, 1])])
        if np.any(limits[:, 0] >= limits[:, 1]):
            j = int(np.argmax(limits[:, 0] >= limits[:, 1]))
            raise HardwareError(f"{self.where}'s {JOINT_NAMES[j]} limits do not overlap this arm's")
        return limits, speed

    # ------------------------------------------------------------ status
    def status(self) -> dict:
        def parse(frame):
            v = ints(frame, 6)
            if v[0] not in (0, 1, 2) or v[1] < -1:
                raise Malformed(f"STA state {v[0]}, last {v[1]}")
            return v

        v = self.request("STA", parse=parse)
        return {"state": ("idle", "moving", "estopped")[v[0]], "last": v[1], "measured": p.joints_from_wire(v[2:6])}

    def estopped_on_device(self) -> bool:
        return self.status()["state"] == "estopped"

    def diagnostics(self) -> dict | None:
        """What the controller counted (DIA): bytes its receiver lost, replies it dropped, the joints homed, and
        why it is e-stopped ("none", "est", "homing", "home_q3_never_closed", ...); None from a controller
        that does not take DIA (it answers NAK unknown)."""
        def parse(frame):
            if len(frame.fields) != 4 or not p.is_text(frame.fields[3]):
                raise Malformed(f"DIA with fields {list(frame.fields)[:5]}, expected <rx>,<tx>,<homed>,<reason>")
            try:
                rx, tx, homed = (p.parse_int(f) for f in frame.fields[:3])
            except p.ProtocolError as error:
                raise Malformed(f"DIA: {error}") from None
            if min(rx, tx) < 0 or not 0 <= homed <= 15:
                raise Malformed(f"DIA counts {rx},{tx},{homed}")
            return {"rx_lost": rx, "tx_dropped": tx, "homed": [bool(homed >> j & 1) for j in range(4)],
                    "reason": frame.fields[3]}

        try:
            return self.request("DIA", parse=parse)
        except HardwareError as error:
            if error.refused == "unknown":
                return None
            raise

    def estop_reason(self) -> str:
        """Why the controller is e-stopped, in words (from DIA)."""
        reason = (self.diagnostics() or {}).get("reason", "unknown")
        words = {"est": "an EST: link.clear_estop() resumes", "none": "it says it is not",
                 "homing": "it is homing its joints; wait until link.status() says idle",
                 "unknown": "this controller does not say why"}
        match = re.fullmatch(r"home_q([1-4])_(never_closed|never_opened|no_retouch)", reason)
        if match:
            joint, what = match.groups()
            told = {"never_closed": "its home switch never closed over the whole range (check its wiring "
                                    "and CYL_HOME_ACTIVE_LEVEL)",
                    "never_opened": "its home switch never opened on the back-off (stuck, or wired to another "
                                    "joint)",
                    "no_retouch": "its home switch did not close again on the slow touch"}[what]
            return f"homing q{joint} failed: {told}; link.clear_estop() homes again"
        return words.get(reason, reason)

    def wait_while_homing(self, timeout: float = 60.0) -> None:
        """Wait until the controller is not homing (DIA), up to ``timeout`` s; a controller without DIA never is."""
        deadline = time.monotonic() + timeout
        while (self.diagnostics() or {}).get("reason") == "homing":
            if time.monotonic() > deadline:
                raise HardwareError(f"{self.where} was still homing after {timeout:g} s")
            time.sleep(0.2)

    def approach(self, q_target, rate_hz: float = 50.0, speed_fraction: float = 0.5, progress=None) -> StreamRun:
        """Move slowly from where the encoders say the arm is to ``q_target`` (before streaming a plan)."""
        rate_hz = check_rate(rate_hz)
        speed_fraction = check_number("speed_fraction", speed_fraction, 0.01, 1.0)
        current = np.array(self.status()["measured"])
        target = np.asarray(q_target, dtype=float)
        step_time = np.abs(target - current) / (self.max_speed * speed_fraction)
        n = max(1, int(np.ceil(step_time.max() * rate_hz)))
        ramp = current + np.linspace(0.0, 1.0, n + 1)[1:, None] * (target - current)
        check_stream(np.vstack([current, ramp]), self.limits, self.max_speed, rate_hz)
        return self.stream(ramp, rate_hz=rate_hz, progress=progress)

    def _last_of(self, frame) -> int:
        v = ints(frame, 1)
        if v[0] < -1:
            raise Malformed(f"{frame.type} last {v[0]}")
        return v[0]

    def estop(self) -> None:
        """Emergency stop, now, from any thread: the controller stops and refuses sets until ``clear_estop``.

        The EST frame is written at once, even while a set is in flight; then
        it is confirmed (sent again until answered), by this thread or, during
        a stream, by the streaming thread before ``stream`` returns.
        """
        self._estop.set()
        self._wake.set()
        self._estop_sent_at = time.monotonic()
        self.wire.write(p.encode(self.wire.next_seq(), "EST"))
        if self.wire.reader.acquire(blocking=False) or (not self._streaming and self.wire.reader.acquire(timeout=2.0)):
            try:
                if not self._streaming:
                    self.request("EST", parse=self._last_of)
            finally:
                self.wire.reader.release()

    def clear_estop(self) -> None:
        """Clear an e-stop on the controller (RES); the stream must then be started again or resumed.

        A controller whose steppers may have lost steps in the e-stop (PROTOCOL.md) homes its joints again
        first and forgets the stream (RES answers -1): this waits for the homing, and then the arm is at
        home, so plan and stream again from there (``stream(…, start=k)`` is refused)."""
        self.request("RES", parse=self._last_of)
        self._estop.clear()
        self.wait_while_homing()
        if self.estopped_on_device():
            raise HardwareError(f"{self.where} is still e-stopped after RES: {self.estop_reason()}")

    def pause(self) -> None:
        """Hold the stream before its next set (the set in flight completes)."""
        self._pause.set()
        self._wake.set()

    def resume(self) -> None:
        """Continue a paused stream."""
        self._pause.clear()
        self._wake.set()

    def stop(self) -> None:
        """Stop the stream before its next set (no e-stop: the arm settles on the last set)."""
        self._stop.set()
        self._wake.set()

    def _halted(self) -> bool:
        return self._stop.is_set() or self._estop.is_set()

    # ------------------------------------------------------------ stream
    def stream(self, joints, rate_hz: float = 50.0, start: int = 0, progress=None, run: StreamRun | None = None) -> StreamRun:
        """Send joint sets ``joints[start:]`` in order at ``rate_hz``, each acknowledged before the next.

        Blocks until done; one stream at a time per link. Checks every set
        against the limits and the joint speeds first and raises
        ``HardwareError`` without sending anything if one fails. ``stop``,
        ``pause`` and ``estop`` from another thread take effect before the
        next set. A lost link raises ``HardwareError`` whose
        ``last_acknowledged`` says where to resume: ``stream(joints, start=e.last_acknowledged + 1)``.
        """
        rate_hz = check_rate(rate_hz)
        q = check_stream(joints, self.limits, self.max_speed, rate_hz)
        start = check_number("start", start, 0, max(0, len(q)), int)
        if not self.wire.reader.acquire(blocking=False):
            raise HardwareError("a stream is already running on this link: one stream at a time")
        try:
            return run_stream(self, q, rate_hz, start, progress, run)
        finally:
            self.wire.reader.release()

    # ------------------------------------------------------------- close
    def close(self) -> None:
        try:
            self.port.close()
        finally:
            if self.on_close is not None:
                self.on_close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


BOOT_SECONDS = 3.0


def _resets_on_open(url: str) -> bool:
    """A USB serial port of an Arduino-class board (opening it pulls DTR, which resets the board): a name
    like ``/dev/ttyACM0``, ``/dev/ttyUSB0`` (also a link of that name), ``/dev/cu.usbmodem1101`` or ``COM3``."""
    return isinstance(url, str) and bool(re.search(r"(^|/)(tty(ACM|USB)\d+|cu\.\S+)$|^COM\d+$", url))
