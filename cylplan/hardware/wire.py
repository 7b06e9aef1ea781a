"""The real mode's wire (§6): frames written and read, their round trips timed, requests sent again.

Everything here is about one request and its answer, and nothing about a
stream: ``Wire.request`` sends a request, reads until the answer to it (or to
any earlier attempt of it) arrives, and sends it again on silence, damage and
``NAK,checksum``, waiting longer each time the controller is late (``window``,
after TCP's retransmission timer). ``read_frame`` reads at most one frame's
length at a time and keeps a line cut by its deadline for the next read.
``attempt_failed`` counts the frames lost or damaged and declares the line too
noisy for the protocol. The stream's own resends (``streaming``) use the same
pieces. Every failure is a ``HardwareError`` that names the controller.
"""

from __future__ import annotations

import threading
import time
from collections import deque

from ..errors import HardwareError
from . import protocol as p
from .stream_sets import MAX_WINDOW_FACTOR, NOISE_FAILURES, NOISE_WINDOW


class Malformed(Exception):
    """A reply with a good checksum whose content breaks the protocol (noise that passed the CRC, or a lying controller)."""


def ints(frame: p.Frame, count: int) -> list[int]:
    if len(frame.fields) != count:
        raise Malformed(f"{frame.type} with {len(frame.fields)} fields, expected {count}")
    try:
        return frame.ints()
    except p.ProtocolError as error:
        raise Malformed(f"{frame.type}: {error}") from None


def parse_nak(frame: p.Frame) -> str:
    if len(frame.fields) != 2 or not p.is_text(frame.fields[1]):
        raise Malformed(f"NAK with fields {list(frame.fields)[:3]}, expected <index>,<reason>")
    try:
        p.parse_int(frame.fields[0])
    except p.ProtocolError as error:
        raise Malformed(f"NAK: {error}") from None
    return frame.fields[1]


class Wire:
    """One controller's line: writes, reads, round-trip timing, resends and noise accounting."""

    def __init__(self, port, where: str, timeout: float, retries: int):
        self.port = port
        self.where = where            #: the controller, in words ("socket://…", or "the controller")
        self.timeout = timeout
        self.retries = retries
        self._seq = 0
        self._write_lock = threading.Lock()
        self.reader = threading.RLock()  # one reader at a time: a stream, or a request from another thread
        self._discarding = False
        self.partial = b""           # a line cut by a deadline: its tail comes with the next read
        self._srtt = None            # smoothed round-trip time of answered requests, s (None: none yet)
        self._rttvar = 0.0
        self._recent = deque(maxlen=NOISE_WINDOW)  # True for each failed attempt

    def next_seq(self) -> int:
        self._seq = (self._seq + 1) % (p.SEQ_MAX + 1)
        return self._seq

    def write(self, data: bytes) -> None:
        try:
            with self._write_lock:
                self.port.write(data)
                self.port.flush()
        except Exception as error:  # pyserial and sockets raise several kinds
            raise HardwareError(f"the link to {self.where} failed while writing: {error}") from None

    def window(self, late: int = 0) -> float:
        """How long to wait for a reply, s: ``timeout``, or longer for a controller that answers slowly.

        The window follows the round trips this link measured (smoothed RTT plus four deviations, as
        TCP's retransmission timer), and doubles for each attempt whose reply was still arriving when
        its window closed (``late``), up to ``MAX_WINDOW_FACTOR`` × ``timeout``. A slow controller is
        waited for; a silent one (not a byte) is declared silent after ``retries`` windows of ``timeout``.
        """
        base = self.timeout if self._srtt is None else max(self.timeout, self._srtt + 4 * self._rttvar)
        return min(base * 2.0 ** min(late, 16), MAX_WINDOW_FACTOR * self.timeout)

    def measured(self, sent_at: float) -> None:
        rtt = time.monotonic() - sent_at
        if self._srtt is None:
            self._srtt, self._rttvar = rtt, rtt / 2
        else:
            self._rttvar = 0.75 * self._rttvar + 0.25 * abs(self._srtt - rtt)
            self._srtt = 0.875 * self._srtt + 0.125 * rtt

    def read_frame(self, deadline: float):
        """The next frame before ``deadline``: a Frame, "damaged" for a line that does not parse, or None.

        Reads at most one frame's length at a time, so a controller that floods
        the line without newlines costs bounded memory; such a line is skipped.
        A line cut by the deadline is kept, and completed by the next read: a
        late reply is late, not damaged.
        """
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            try:
                self.port.timeout = remaining
                line = self.port.read_until(b"\n", p.MAX_FRAME - len(self.partial))
            except Exception as error:
                raise HardwareError(f"the link to {self.where} was lost: {error}") from None
            if not line:
                return None
            line, self.partial = self.partial + line, b""
            if not line.endswith(b"\n"):
                if len(line) >= p.MAX_FRAME:
                    self._discarding = True  # too long a line: skip it up to its newline
                else:
                    self.partial = line  # cut by the deadline: the rest comes later
                continue
            if self._discarding:
                self._discarding = False
                continue
            try:
                return p.decode(line)
            except p.ProtocolError:
                return "damaged"

    def attempt_failed(self, failed: bool, what: str, run=None) -> None:
        self._recent.append(failed)
        if failed and len(self._recent) == NOISE_WINDOW and sum(self._recent) >= NOISE_FAILURES:
            self._recent.clear()
            last = None if run is None else run.last_acknowledged
            raise HardwareError(f"the line to {self.where} is too noisy for the protocol: {NOISE_FAILURES} or more "
                                f"of the last {NOISE_WINDOW} frames were lost or damaged (during {what}); "
                                "check the cable, the baud rate and the ground", last_acknowledged=last)

    def request(self, kind: str, *fields, parse=None, attempts: int | None = None):
        """Send one request and return ``parse(reply)`` (the reply frame by default).

        Sends again on silence, on damage and on ``NAK,checksum``; any other
        ``NAK`` is a refusal and raises ``HardwareError`` at once, naming it.
        Every attempt is the same request, so a late reply to an earlier one is
        taken, and each window waits longer while the controller is late
        (``window``). A reply with a good checksum but bad content is treated as
        damage; if every attempt fails, the error says whether the controller
        was silent ("no answer in N s") or the line damaged what it sent ("too
        noisy: k of n frames damaged").
        """
        parse = parse or (lambda frame: frame)
        attempts = attempts or self.retries
        if not self.reader.acquire(timeout=max(2.0, 4 * self.timeout)):
            raise HardwareError(f"cannot send {kind}: a stream is using the link to {self.where}; stop it first")
        began = time.monotonic()
        try:
            damaged = late = silent = 0
            malformed = None
            sent: dict[int, float] = {}  # sequence number of each attempt: when it was sent
            for attempt in range(attempts):
                seq = self.next_seq()
                sent[seq] = time.monotonic()
                self.write(p.encode(seq, kind, *fields))
                deadline = time.monotonic() + self.window(late)
                while True:
                    frame = self.read_frame(deadline)
                    if frame is None:
                        late, silent = (late + 1, silent) if self.partial else (late, silent + 1)
                        break
                    if frame == "damaged":
                        damaged += 1
                        break
                    if frame.seq not in sent:
                        continue  # an answer to an earlier request, or noise that passed the CRC
                    try:
                        if frame.type == "NAK":
                            reason = parse_nak(frame)
                            if reason == "checksum":
                                damaged += 1
                                break  # our frame was damaged on the way: send again
                            self.refused(kind, reason)
                        if frame.type != kind:
                            raise Malformed(f"{frame.type} in reply to {kind}")
                        value = parse(frame)
                    except Malformed as error:
                        malformed = str(error)
                        damaged += 1
                        break
                    self.measured(sent[frame.seq])
                    self.attempt_failed(False, kind)
                    return value
                self.attempt_failed(True, kind)
        finally:
            self.reader.release()
        waited = time.monotonic() - began
        if malformed is not None and silent + late == 0:
            raise HardwareError(f"{self.where} answered {kind} {attempts} times with content that breaks the protocol "
                                f"(last: {malformed}): is it a cylplan protocol {p.VERSION} controller?")
        if damaged:
            raise HardwareError(f"no intact answer to {kind} from {self.where}: the line is too noisy for the "
                                f"protocol ({damaged} of {attempts} replies damaged, {silent + late} unanswered, "
                                f"in {waited:.1f} s)" + (f" (last bad reply: {malformed})" if malformed else ""))
        how = f"{late} replies still arriving when their window closed, {silent} silent" if late else "silent"
        raise HardwareError(f"no answer to {kind} from {self.where} in {waited:.1f} s ({attempts} attempts, {how}): "
                            "is it connected and powered, and at this baud rate?")

    def refused(self, kind: str, reason: str, last=None):
        if reason == "busy":
            raise HardwareError(f"{self.where} refused {kind} (busy): another host is in control of its stream; "
                                "close that link or wait for its idle timeout", last_acknowledged=last, refused=reason)
        raise HardwareError(f"{self.where} refused {kind} ({reason})", last_acknowledged=last, refused=reason)
