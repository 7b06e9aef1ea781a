"""The real mode (§6): stream a plan's joint sets to a controller over a serial port or TCP.

``connect(url)`` takes any pyserial URL: a serial port (``/dev/ttyUSB0``), a
networked controller (``socket://host:port``, the only way a cloud kernel
reaches a real arm), or ``cylplan://emulator`` (optionally
``cylplan://emulator?drop=0.05&corrupt=0.01``), which starts the emulator
process on 127.0.0.1 for you. The protocol is in ``PROTOCOL.md``.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
import urllib.parse
from dataclasses import dataclass, field

import numpy as np

from ..arm import Arm
from ..errors import HardwareError
from ..units import to_degrees
from . import protocol as p

JOINT_NAMES = ("q1", "q2", "q3", "q4")


@dataclass
class StreamRun:
    """What a stream did: how far it got and what the encoders measured on the way."""

    status: str = "running"                 #: "completed", "stopped" or "estopped"
    start: int = 0                          #: the first index of this stream
    last_acknowledged: int = -1             #: the last set index the controller acknowledged
    retries: int = 0                        #: frames sent again after a timeout, NAK or damaged reply
    log: list = field(default_factory=list)  #: (index, commanded (4,), measured (4,), seconds since start)
    began: float = 0.0                      #: monotonic time the stream started

    @property
    def acknowledged(self) -> int:
        """How many sets of this stream the controller acknowledged, in order."""
        return len(self.log)

    @property
    def commanded(self) -> np.ndarray:
        return np.array([entry[1] for entry in self.log]).reshape(-1, 4)

    @property
    def measured(self) -> np.ndarray:
        return np.array([entry[2] for entry in self.log]).reshape(-1, 4)

    @property
    def times(self) -> np.ndarray:
        return np.array([entry[3] for entry in self.log])


def check_stream(joints, limits: np.ndarray, max_speed: np.ndarray, rate_hz: float, current=None) -> np.ndarray:
    """Refuse, before anything is sent, a set outside ``limits`` or a step faster than ``max_speed``.

    Raises ``HardwareError`` naming the set, the joint and the bound; returns
    the joint sets as an (N, 4) float array when all is well.
    """
    q = np.asarray(joints, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4 or not np.isfinite(q).all():
        raise HardwareError("joint sets must be a finite (N, 4) array [q1 rad, q2 mm, q3 mm, q4 rad]; nothing was sent")
    if rate_hz <= 0 or not np.isfinite(rate_hz):
        raise HardwareError(f"rate_hz must be > 0 (got {rate_hz}); nothing was sent")
    outside = (q < limits[:, 0] - 1e-9) | (q > limits[:, 1] + 1e-9)
    if outside.any():
        k, j = (int(v) for v in np.argwhere(outside)[0])
        value, low, high = q[k, j], limits[j, 0], limits[j, 1]
        if j in (0, 3):
            value, low, high = (float(to_degrees(v)) for v in (value, low, high))
        unit = "deg" if j in (0, 3) else "mm"
        raise HardwareError(f"set {k}: {JOINT_NAMES[j]} = {value:.3f} {unit} is outside [{low:.3f}, {high:.3f}] {unit}; "
                            "nothing was sent")
    steps = np.abs(np.diff(q if current is None else np.vstack([current, q]), axis=0)) * rate_hz
    fast = steps > max_speed + 1e-9
    if fast.any():
        k, j = (int(v) for v in np.argwhere(fast)[0])
        speed, limit = steps[k, j], max_speed[j]
        if j in (0, 3):
            speed, limit = float(to_degrees(speed)), float(to_degrees(limit))
        unit = "deg/s" if j in (0, 3) else "mm/s"
        first = k + 1 if current is None else k
        raise HardwareError(f"set {first}: {JOINT_NAMES[j]} would move at {speed:.1f} {unit}, above its limit "
                            f"{limit:.1f} {unit} at {rate_hz} Hz; lower rate_hz or resample the path; nothing was sent")
    return q


def resample(joints, max_speed, rate_hz: float, margin: float = 0.9) -> np.ndarray:
    """Subdivide each motion so no joint exceeds ``margin``·``max_speed`` at ``rate_hz``.

    The new sets lie on the joint-space lines between the old ones: the very
    motion ``cylplan.verify`` checked, only in smaller steps.
    """
    q = np.asarray(joints, dtype=float).reshape(-1, 4)
    if len(q) < 2:
        return q.copy()
    allowed = np.asarray(max_speed, dtype=float) * margin / rate_hz
    counts = np.maximum(1, np.ceil((np.abs(np.diff(q, axis=0)) / allowed).max(axis=1)).astype(int))
    pieces = [q[:1]]
    for a, b, n in zip(q[:-1], q[1:], counts):
        pieces.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(pieces)


class Link:
    """An open connection to a controller (see ``connect``)."""

    def __init__(self, port, *, arm: Arm | None = None, timeout: float = 0.05, retries: int = 30,
                 emulator: subprocess.Popen | None = None, url: str = ""):
        self.port = port
        self.arm = arm or Arm()
        self.timeout = timeout
        self.retries = retries
        self.emulator = emulator
        self.url = url
        self._seq = 0
        self._write_lock = threading.Lock()
        self._estop = threading.Event()
        self._pause = threading.Event()
        self._stop = threading.Event()
        self._estop_sent_at = None
        self._streaming = False
        self.name = self._handshake()
        self.limits, self.max_speed = self._query_limits()

    # -------------------------------------------------------------- wire
    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) % 65536
        return self._seq

    def _write(self, data: bytes) -> None:
        try:
            with self._write_lock:
                self.port.write(data)
                self.port.flush()
        except Exception as error:  # pyserial and sockets raise several kinds
            raise HardwareError(f"the link to {self.url or 'the controller'} failed while writing: {error}") from None

    def _read_frame(self, deadline: float):
        """The next frame before ``deadline``: a Frame, "damaged" for a line that does not parse, or None."""
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self.port.timeout = remaining
            try:
                line = self.port.read_until(b"\n")
            except Exception as error:
                raise HardwareError(f"the link to {self.url or 'the controller'} was lost: {error}") from None
            if not line:
                return None
            if not line.endswith(b"\n"):
                continue  # a partial line at the deadline
            try:
                return p.decode(line)
            except p.ProtocolError:
                return "damaged"

    def request(self, kind: str, *fields, expect: tuple = None, attempts: int | None = None):
        """Send one request and wait for its reply, sending it again on silence or damage."""
        expect = expect or (kind,)
        for attempt in range(attempts or self.retries):
            seq = self._next_seq()
            self._write(p.encode(seq, kind, *fields))
            deadline = time.monotonic() + self.timeout
            while True:
                frame = self._read_frame(deadline)
                if frame is None or frame == "damaged":
                    break  # silence or noise: send again
                if frame.seq != seq:
                    continue  # a late reply to an earlier attempt
                if frame.type == "NAK" and frame.fields[1:2] == ("checksum",):
                    break  # our frame was damaged on the way: send again
                if frame.type in expect or frame.type == "NAK":
                    return frame, attempt
        raise HardwareError(f"no answer to {kind} from {self.url or 'the controller'} after {attempts or self.retries} "
                            "attempts: is it connected and powered?")

    # ------------------------------------------------------- handshake
    def _handshake(self) -> str:
        frame, _ = self.request("HEL", p.VERSION, attempts=20)
        if frame.type != "HEL" or int(frame.fields[0]) != p.VERSION:
            raise HardwareError(f"the controller speaks protocol {frame.fields[:1]}, this host version {p.VERSION}")
        return frame.fields[1] if len(frame.fields) > 1 else "controller"

    def _query_limits(self):
        frame, _ = self.request("LIM")
        v = frame.ints()
        lows = p.joints_from_wire(v[0:8:2])
        highs = p.joints_from_wire(v[1:8:2])
        device = np.column_stack([lows, highs])
        ours = self.arm.limits
        limits = np.column_stack([np.maximum(device[:, 0], ours[:, 0]), np.minimum(device[:, 1], ours[:, 1])])
        return limits, np.array(p.joints_from_wire(v[8:12]))

    # ------------------------------------------------------------ status
    def status(self) -> dict:
        frame, _ = self.request("STA")
        v = frame.ints()
        return {"state": ("idle", "moving", "estopped")[v[0]], "last": v[1], "measured": p.joints_from_wire(v[2:6])}

    def estopped_on_device(self) -> bool:
        return self.status()["state"] == "estopped"

    def approach(self, q_target, rate_hz: float = 50.0, speed_fraction: float = 0.5, progress=None) -> StreamRun:
        """Move slowly from where the encoders say the arm is to ``q_target`` (before streaming a plan)."""
        current = np.array(self.status()["measured"])
        target = np.asarray(q_target, dtype=float)
        step_time = np.abs(target - current) / (self.max_speed * speed_fraction)
        n = max(1, int(np.ceil(step_time.max() * rate_hz)))
        ramp = current + np.linspace(0.0, 1.0, n + 1)[1:, None] * (target - current)
        check_stream(np.vstack([current, ramp]), self.limits, self.max_speed, rate_hz)
        return self.stream(ramp, rate_hz=rate_hz, progress=progress)

    def estop(self) -> None:
        """Emergency stop, now, from any thread: the controller stops and refuses sets until ``resume``."""
        self._estop.set()
        self._estop_sent_at = time.monotonic()
        self._write(p.encode(self._next_seq(), "EST"))
        if not self._streaming:
            self.request("EST")

    def clear_estop(self) -> None:
        """Clear an e-stop on the controller (RES); the stream must then be started again."""
        self._estop.clear()
        self.request("RES")

    def pause(self) -> None:
        self._pause.set()

    def resume(self) -> None:
        """Continue a paused stream."""
        self._pause.clear()

    def stop(self) -> None:
        """Stop the stream after the set in flight (no e-stop: the arm settles on that set)."""
        self._stop.set()

    # ------------------------------------------------------------ stream
    def stream(self, joints, rate_hz: float = 50.0, start: int = 0, progress=None, run: StreamRun | None = None) -> StreamRun:
        """Send joint sets ``joints[start:]`` in order at ``rate_hz``, each acknowledged before the next.

        Blocks until done. Checks every set against the limits and the joint
        speeds first and raises ``HardwareError`` without sending anything if
        one fails. A lost link raises ``HardwareError`` whose
        ``last_acknowledged`` says where to resume: ``stream(joints, start=e.last_acknowledged + 1)``.
        """
        q = check_stream(joints, self.limits, self.max_speed, rate_hz)
        run = run or StreamRun(start=start)
        run.began = run.began or time.monotonic()
        self._stop.clear()
        start = self._begin(q, start, run)
        bar = _progress(progress, len(q) - start)
        if self.estopped_on_device():
            raise HardwareError("the controller is e-stopped: call link.clear_estop() first", run.last_acknowledged)
        self._streaming = True
        began = time.monotonic()
        try:
            for k in range(start, len(q)):
                if self._estop.is_set():
                    run.status = "estopped"
                    return run
                while self._pause.is_set() and not (self._stop.is_set() or self._estop.is_set()):
                    time.sleep(0.01)
                if self._stop.is_set():
                    run.status = "stopped"
                    return run
                due = began + (k - start) / rate_hz
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                try:
                    self._send_set(k, q[k], run)
                except HardwareError as error:
                    if error.last_acknowledged is not None:
                        raise
                    raise HardwareError(f"{error}; last acknowledged set: {run.last_acknowledged}. Resume with "
                                        f"stream(joints, start={run.last_acknowledged + 1})",
                                        last_acknowledged=run.last_acknowledged) from None
                if run.status == "estopped":
                    return run
                bar(k - start + 1)
            run.status = "completed"
            return run
        finally:
            self._streaming = False
            bar(None)

    def _begin(self, q: np.ndarray, start: int, run: StreamRun) -> int:
        """Open a new stream (start 0), or resume one after the controller's own last set."""
        if start == 0:
            self.request("BEG")
            return 0
        last = self.status()["last"]
        if last < start - 1:
            raise HardwareError(f"cannot resume at set {start}: the controller's last set is {last}; "
                                "start the stream again from 0", last_acknowledged=last)
        run.last_acknowledged = max(run.last_acknowledged, last)
        return last + 1  # sets up to `last` were executed even if their ACK was lost

    def _send_set(self, k: int, q_k: np.ndarray, run: StreamRun) -> None:
        wire = p.joints_to_wire(q_k)
        for attempt in range(self.retries):
            if attempt:
                run.retries += 1
            seq = self._next_seq()
            self._write(p.encode(seq, "SET", k, *wire))
            deadline = time.monotonic() + self.timeout
            while True:
                frame = self._read_frame(deadline)
                if frame is None or frame == "damaged":
                    break
                if frame.type == "EST":
                    run.status = "estopped"
                    return
                if frame.seq != seq:
                    continue  # a late reply to an earlier attempt
                if frame.type == "ACK" and int(frame.fields[0]) == k:
                    run.last_acknowledged = k
                    run.log.append((k, q_k.copy(), np.array(p.joints_from_wire(frame.fields[1:5])),
                                    time.monotonic() - run.began))
                    return
                if frame.type == "NAK":
                    reason = frame.fields[1] if len(frame.fields) > 1 else "?"
                    if reason == "estop":
                        run.status = "estopped"
                        return
                    if reason == "checksum":
                        break  # damaged on the way: send again at once
                    raise HardwareError(f"the controller refused set {k} ({reason}); stream stopped",
                                        last_acknowledged=run.last_acknowledged)
        raise HardwareError(f"the controller stopped answering at set {k}; last acknowledged set: "
                            f"{run.last_acknowledged}. Resume with stream(joints, start={run.last_acknowledged + 1})",
                            last_acknowledged=run.last_acknowledged)

    # ------------------------------------------------------------- close
    def close(self) -> None:
        try:
            self.port.close()
        finally:
            if self.emulator is not None and self.emulator.poll() is None:
                self.emulator.terminate()
                self.emulator.wait(timeout=10)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _progress(progress, total: int):
    """A progress callback: an ipywidgets bar in a notebook, text on stderr elsewhere, or nothing."""
    if progress is False or total <= 0:
        return lambda done: None
    if callable(progress):
        return progress
    try:
        from IPython import get_ipython

        in_kernel = get_ipython() is not None and "IPKernelApp" in get_ipython().config
    except ImportError:
        in_kernel = False
    if in_kernel:
        import ipywidgets as widgets
        from IPython.display import display

        bar = widgets.IntProgress(value=0, min=0, max=total, description="streaming")
        display(bar)

        def update(done):
            if done is not None:
                bar.value = done
        return update
    marks = {int(total * f / 10) for f in range(1, 11)}

    def text(done):
        if done in marks:
            print(f"streamed {done}/{total} sets", file=sys.stderr)
    return text


def connect(url: str, *, arm: Arm | None = None, timeout: float = 0.05, retries: int = 30, baudrate: int = 115200) -> Link:
    """Open a link: ``/dev/ttyUSB0``, ``socket://host:port``, or ``cylplan://emulator[?option=value&…]``."""
    import serial

    emulator = None
    target = url
    if url.startswith("cylplan://emulator"):
        options = urllib.parse.parse_qs(urllib.parse.urlparse(url).query)
        emulator, target = start_emulator({k: v[-1] for k, v in options.items()})
    try:
        port = serial.serial_for_url(target, baudrate=baudrate, timeout=timeout)
    except (serial.SerialException, ValueError, OSError) as error:
        if emulator is not None:
            emulator.terminate()
        raise HardwareError(f"cannot open {url}: {error}") from None
    try:
        return Link(port, arm=arm, timeout=timeout, retries=retries, emulator=emulator, url=url)
    except HardwareError:
        port.close()
        if emulator is not None:
            emulator.terminate()
        raise


def start_emulator(options: dict | None = None, transport: str = "tcp") -> tuple[subprocess.Popen, str]:
    """Start ``python -m cylplan emulator`` (TCP on 127.0.0.1, or a pty); returns the process and a pyserial URL."""
    command = [sys.executable, "-u", "-m", "cylplan", "emulator"]
    command += ["--tcp", "0"] if transport == "tcp" else ["--pty"]
    for key, value in (options or {}).items():
        command += [f"--{key.replace('_', '-')}", str(value)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    line = process.stdout.readline().strip()
    if line.startswith("listening on "):
        return process, "socket://" + line.removeprefix("listening on ")
    if line.startswith("pty "):
        return process, line.removeprefix("pty ")
    process.terminate()
    raise HardwareError(f"the emulator did not start (it said {line!r})")
