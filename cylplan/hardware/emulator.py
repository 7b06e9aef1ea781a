"""A controller that speaks the protocol, as a separate process: ``python -m cylplan emulator --tcp PORT | --pty``.

It behaves like the paper's control system (joint actuators, optical encoders,
a PC): each joint follows its target with a first-order servo response, the
encoders quantise what they report, replies can be delayed, and faults can be
injected (dropped frames, corrupted bytes, a stall, a disconnect), all from a
seeded random generator. It listens on 127.0.0.1 only.

It stands in for an arm, so it must never fall over: every line, whatever its
content or length, is answered as ``PROTOCOL.md`` says or ignored; lines are
cut at 120 bytes; every buffer is bounded; up to ``--max-clients`` TCP
clients are served at once, one of them in control of the stream at a time
(the others get ``NAK,<seq>,busy`` for ``BEG``/``SET``/``RES``); a client
that sends no valid frame for ``--idle-timeout`` seconds is disconnected and
loses the stream (bytes that make no valid frame, a trickle, do not count), and
when every place is taken a newcomer takes the place of the client longest
without a valid frame, if that is over ``EVICT_AFTER`` seconds. Started by
``cylplan.hardware.start_emulator`` it is given ``--parent-pid``: it exits as
soon as that process is gone, however it ended (it watches its parent's pid and
reads its stdin, a pipe from the parent, until end of file).

With ``--log FILE`` (command line and Python only, never a URL) it appends one
line per set it executes (``set <index>``) and per e-stop (``estop <monotonic
time>``), so tests can check exactly-once delivery.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import select
import socket
import sys
import time
import traceback
from collections import deque

import numpy as np

from ..arm import Arm
from . import protocol as p

NAME = "cylplan-emulator"
ENCODER_STEP = (0.01 * math.pi / 180, 0.01, 0.01, 0.01 * math.pi / 180)  # rad, mm, mm, rad
#: Replies queued for one client beyond this are not sent: that client is not reading, so it is dropped.
MAX_OUTPUT = 64 * 1024
CHUNK = 4096
TICK = 0.005  # s: the servo and the watchdogs run at least this often
#: A client with no valid frame for this long gives its place to a newcomer when every place is taken, s.
EVICT_AFTER = 2.0


class Device:
    """The emulated controller: servo state, limits, the exactly-once bookkeeping, faults."""

    def __init__(self, args):
        arm = Arm()
        self.limits = arm.limits
        self.max_speed = np.array([math.radians(args.max_speed_deg), args.max_speed_mm, args.max_speed_mm,
                                   math.radians(args.max_speed_deg)])
        self.tau = args.tau
        self.q = np.array([self.limits[0].mean(), self.limits[1].mean(), self.limits[2].mean(), 0.0])
        self.target = self.q.copy()
        self.last = -1
        self.estopped = False
        self.args = args
        self.rng = np.random.default_rng(args.seed)
        self.accepted = 0
        self.stall_until = time.monotonic() + (args.boot_seconds or 0.0)  # a board's bootloader after a reset
        self.disconnect_pending = False
        self.owner = None  # the client in control of the stream (BEG, SET, RES)
        self.log = open(args.log, "a", buffering=1) if args.log else None
        self.clock = time.monotonic()

    # ---------------------------------------------------------- physics
    def advance(self) -> None:
        now = time.monotonic()
        dt = now - self.clock
        self.clock = now
        if self.estopped or dt <= 0:
            return
        step = (self.target - self.q) * (1.0 - math.exp(-dt / self.tau))
        self.q += np.clip(step, -self.max_speed * dt, self.max_speed * dt)

    def measured(self) -> list[int]:
        quantised = np.round(self.q / ENCODER_STEP) * ENCODER_STEP
        return p.joints_to_wire(quantised)

    # ----------------------------------------------------------- frames
    def handle(self, line: bytes, client=None) -> bytes | None:
        """The reply to one received line (None: stay silent). Never raises."""
        try:
            return self._handle(line, client)
        except Exception:  # a bug here must not take the arm's stand-in down: report it, answer nothing
            sys.stderr.write(f"emulator: internal error on {line[:p.MAX_FRAME]!r}\n{traceback.format_exc()}")
            sys.stderr.flush()
            return None

    def _handle(self, line: bytes, client) -> bytes | None:
        try:
            frame = p.decode(line)
        except p.ProtocolError:
            seq = p.seq_of(line)
            return None if seq is None else p.encode(seq, "NAK", seq, "checksum")
        if client is not None:  # only a whole valid frame keeps a client (and its stream): a trickle does not
            client.heard = time.monotonic()
        seq, kind = frame.seq, frame.type
        if kind == "EST":  # whoever sends it and whatever its fields: stopping is always allowed
            self.estopped = True
            self.target = self.q.copy()
            self._log(f"estop {time.monotonic():.6f}")
            return p.encode(seq, "EST", self.last)
        if kind not in ("HEL", "LIM", "BEG", "STA", "RES", "SET", "DIA"):
            return p.encode(seq, "NAK", seq, "unknown")
        try:
            values = frame.ints()
        except p.ProtocolError:
            return p.encode(seq, "NAK", seq, "format")
        expected = {"HEL": 1, "SET": 5}.get(kind, 0)
        if len(values) != expected:
            return p.encode(seq, "NAK", seq, "format")
        if kind == "HEL":
            return p.encode(seq, "HEL", p.VERSION, NAME)
        if kind == "LIM":
            lows, highs = p.joints_to_wire(self.limits[:, 0]), p.joints_to_wire(self.limits[:, 1])
            pairs = [v for pair in zip(lows, highs) for v in pair]
            return p.encode(seq, "LIM", *pairs, *p.joints_to_wire(self.max_speed))
        if kind == "STA":
            state = 2 if self.estopped else (1 if np.abs(self.target - self.q).max() > 1e-6 else 0)
            return p.encode(seq, "STA", state, self.last, *self.measured())
        if kind == "DIA":  # nothing is lost on its wire, its joints need no homing
            return p.encode(seq, "DIA", 0, 0, 0x0F, "est" if self.estopped else "none")
        # BEG, SET, RES: only the client in control of the stream
        if client is not None and self.owner is not None and self.owner is not client and self.owner.in_control():
            return p.encode(seq, "NAK", seq, "busy")
        self.owner = client
        if kind == "BEG":  # a new stream: its first set will be index 0
            self.last = -1
            return p.encode(seq, "BEG", self.last)
        if kind == "RES":
            self.estopped = False
            self.clock = time.monotonic()
            return p.encode(seq, "RES", self.last)
        return self._set(seq, values)

    def _set(self, seq: int, values: list[int]) -> bytes | None:
        index, wire = values[0], values[1:5]
        if self.estopped:
            return p.encode(seq, "NAK", index, "estop")
        if index == self.last:  # the host missed our ACK: acknowledge again, move nothing
            return p.encode(seq, "ACK", index, *self.measured())
        if index != self.last + 1:
            return p.encode(seq, "NAK", index, "gap")
        q = np.array(p.joints_from_wire(wire))
        if np.any(q < self.limits[:, 0] - 1e-6) or np.any(q > self.limits[:, 1] + 1e-6):
            return p.encode(seq, "NAK", index, "limits")
        self.target = q
        self.last = index
        self.accepted += 1
        self._log(f"set {index}")
        if self.args.stall_after is not None and self.accepted == self.args.stall_after:
            self.stall_until = time.monotonic() + self.args.stall_seconds
        if self.args.disconnect_after is not None and self.accepted == self.args.disconnect_after:
            self.disconnect_pending = True
            return None  # the link goes down before the ACK leaves
        return p.encode(seq, "ACK", index, *self.measured())

    def _log(self, text: str) -> None:
        if self.log:
            self.log.write(text + "\n")

    # ------------------------------------------------------------ faults
    def damaged(self, data: bytes) -> bytes:
        """Replace each byte with probability --corrupt by a random printable one."""
        if self.args.corrupt <= 0:
            return data
        out = bytearray(data)
        for i in np.flatnonzero(self.rng.random(len(out)) < self.args.corrupt):
            out[i] = int(self.rng.integers(32, 127))
        return bytes(out)

    def dropped(self) -> bool:
        return self.args.drop > 0 and self.rng.random() < self.args.drop


class Client:
    """One connection: a bounded line buffer in, a bounded queue of (due time, bytes) out."""

    def __init__(self, device: Device, read_fd, write_fd=None, sock=None, idle_timeout=None):
        self.device = device
        self.sock = sock
        self.read_fd = read_fd
        self.write_fd = read_fd if write_fd is None else write_fd
        self.idle_timeout = idle_timeout
        self.line = bytearray()
        self.discarding = False  # inside a line already longer than MAX_FRAME: drop it up to its newline
        self.out = deque()
        self.queued = 0
        self.heard = time.monotonic()  # when its last valid frame came (or it connected)
        self.closed = False

    def fileno(self) -> int:
        return self.read_fd

    def in_control(self) -> bool:
        """Still holding the stream: connected, and a valid frame from it within the idle timeout."""
        return not self.closed and (self.idle_timeout is None or time.monotonic() - self.heard < self.idle_timeout)

    def lines(self, chunk: bytes):
        """The complete lines in ``chunk`` (with what came before); lines over MAX_FRAME are dropped whole."""
        data = chunk
        while data:
            i = data.find(b"\n")
            if i < 0:
                if not self.discarding:
                    self.line += data
                    if len(self.line) >= p.MAX_FRAME:  # with its newline it would exceed the limit
                        self.line.clear()
                        self.discarding = True
                return
            piece, data = data[:i + 1], data[i + 1:]
            if self.discarding:
                self.discarding = False
                continue
            line = bytes(self.line) + piece
            self.line.clear()
            if len(line) <= p.MAX_FRAME:
                yield line

    def receive(self) -> None:
        """Read what is there and answer each complete line."""
        try:
            chunk = self.sock.recv(CHUNK) if self.sock is not None else os.read(self.read_fd, CHUNK)
        except BlockingIOError:
            return
        except OSError:
            self.close()
            return
        if not chunk:
            self.close()
            return
        device = self.device
        for line in self.lines(device.damaged(chunk)):
            if time.monotonic() < device.stall_until or device.dropped():
                continue
            reply = device.handle(line, self)
            if device.disconnect_pending:
                device.disconnect_pending = False
                self.close()
                return
            if reply is not None:
                self.queue(device.damaged(reply))
            if self.closed:
                return

    def queue(self, data: bytes) -> None:
        if self.queued + len(data) > MAX_OUTPUT:
            self.close()  # a client that does not read its replies is not served
            return
        self.out.append([time.monotonic() + self.device.args.latency / 1000.0, data])
        self.queued += len(data)

    def due(self, now: float) -> bool:
        return bool(self.out) and self.out[0][0] <= now

    def next_due(self):
        return self.out[0][0] if self.out else None

    def flush(self, now: float) -> None:
        while self.out and self.out[0][0] <= now and not self.closed:
            entry = self.out[0]
            try:
                sent = self.sock.send(entry[1]) if self.sock is not None else os.write(self.write_fd, entry[1])
            except BlockingIOError:
                return
            except OSError:
                self.close()
                return
            self.queued -= sent
            if sent < len(entry[1]):
                entry[1] = entry[1][sent:]
                return
            self.out.popleft()

    def send_now(self, data: bytes) -> None:
        try:
            self.sock.send(data) if self.sock is not None else os.write(self.write_fd, data)
        except OSError:
            pass

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self.device.owner is self:
            self.device.owner = None
        try:
            if self.sock is not None:
                self.sock.close()
            else:
                os.close(self.read_fd)
        except OSError:
            pass


class Watchdog:
    """Exit when the process that started us is gone: its pid is no longer our parent, or our stdin pipe closed."""

    def __init__(self, parent_pid):
        self.parent_pid = parent_pid
        self.stdin = 0 if parent_pid is not None else None

    def fds(self) -> list:
        return [] if self.stdin is None else [self.stdin]

    def check(self, readable) -> None:
        if self.parent_pid is None:
            return
        if os.getppid() != self.parent_pid:
            os._exit(0)
        if self.stdin in readable:
            try:
                data = os.read(self.stdin, CHUNK)
            except OSError:
                data = b""
            if not data:
                os._exit(0)


def loop(device: Device, clients: list, watchdog: Watchdog, server: socket.socket | None = None,
         max_clients: int = 1, idle_timeout: float | None = None) -> None:
    """Serve every client until none is left (pty) or forever (TCP)."""
    while True:
        watchdog.check(())
        device.advance()
        now = time.monotonic()
        dues = [c.next_due() for c in clients if c.out]
        timeout = max(0.0, min([TICK, *(d - now for d in dues)]))
        readers = [c.read_fd for c in clients] + watchdog.fds() + ([server] if server is not None else [])
        writers = [c.write_fd for c in clients if c.due(now)]
        try:
            readable, _, _ = select.select(readers, writers, [], timeout)
        except (InterruptedError, ValueError, OSError):
            readable = []
        watchdog.check(readable)
        if server is not None and server in readable:
            accept(device, server, clients, max_clients, idle_timeout)
        for client in list(clients):
            if client.read_fd in readable and not client.closed:
                client.receive()
        now = time.monotonic()
        for client in clients:
            if not client.closed:
                client.flush(now)
            if not client.closed and client.idle_timeout is not None and now - client.heard > client.idle_timeout:
                client.close()
        clients[:] = [c for c in clients if not c.closed]
        if server is None and not clients:
            return


def accept(device: Device, server: socket.socket, clients: list, max_clients: int, idle_timeout) -> None:
    try:
        connection, _ = server.accept()
    except OSError:
        return
    connection.setblocking(False)
    try:
        connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    except OSError:
        pass
    client = Client(device, connection.fileno(), sock=connection, idle_timeout=idle_timeout)
    if len(clients) >= max_clients:
        quiet = min((c for c in clients if not c.closed), key=lambda c: c.heard, default=None)
        if quiet is not None and time.monotonic() - quiet.heard > EVICT_AFTER:
            quiet.close()  # its place goes to the newcomer: silent or trickling connections cannot hold them all
            clients.remove(quiet)
        else:  # say why, then hang up
            client.send_now(p.encode(0, "NAK", 0, "busy"))
            client.close()
            return
    clients.append(client)


def run_tcp(device: Device, port: int, watchdog: Watchdog, max_clients: int, idle_timeout: float) -> None:
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", port))  # loopback only, never another interface
    server.listen(64)
    server.setblocking(False)
    print(f"listening on 127.0.0.1:{server.getsockname()[1]}", flush=True)
    loop(device, [], watchdog, server, max_clients, idle_timeout)


def run_pty(device: Device, watchdog: Watchdog) -> None:
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    print(f"pty {os.ttyname(slave)}", flush=True)
    # We keep ``slave`` open ourselves, so the master never reads EIO between two hosts.
    loop(device, [Client(device, master)], watchdog)


def _number(kind, low, high, name):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a {kind.__name__} (got {text!r})") from None
        if not (low <= value <= high):  # also refuses NaN
            raise argparse.ArgumentTypeError(f"{name} must be in [{low}, {high}] (got {text!r})")
        return value
    return parse


#: The emulator's tunable options: name -> (type, smallest, largest, default, help). ``link.EMULATOR_OPTIONS`` reads this.
OPTIONS = {
    "tau": (float, 0.001, 10.0, 0.05, "servo time constant, s"),
    "max_speed_deg": (float, 1.0, 3600.0, 180.0, "q1, q4 speed limit, deg/s"),
    "max_speed_mm": (float, 1.0, 10000.0, 600.0, "q2, q3 speed limit, mm/s"),
    "latency": (float, 0.0, 1000.0, 0.0, "delay before each reply, ms"),
    "drop": (float, 0.0, 0.9, 0.0, "probability of ignoring a received frame"),
    "corrupt": (float, 0.0, 0.2, 0.0, "probability of damaging each byte, both ways"),
    "stall_after": (int, 1, 10**9, None, "go silent after accepting this many sets"),
    "stall_seconds": (float, 0.0, 60.0, 1.0, "how long the stall lasts, s"),
    "boot_seconds": (float, 0.0, 10.0, 0.0, "silent this long after starting, s (an Arduino's bootloader)"),
    "disconnect_after": (int, 1, 10**9, None, "drop the link after this many sets"),
    "seed": (int, 0, 2**32 - 1, 0, "seed of the fault generator"),
    "idle_timeout": (float, 0.1, 3600.0, 30.0, "disconnect a TCP client silent this long, s"),
    "max_clients": (int, 1, 64, 8, "TCP clients served at once; one more is told NAK,0,busy"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m cylplan emulator", description=__doc__.splitlines()[0])
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--tcp", type=_number(int, 0, 65535, "--tcp"), metavar="PORT",
                       help="listen on 127.0.0.1:PORT (0: any free port)")
    where.add_argument("--pty", action="store_true", help="open a pseudo-terminal and print its path")
    for name, (kind, low, high, default, text) in OPTIONS.items():
        flag = "--" + name.replace("_", "-")
        parser.add_argument(flag, type=_number(kind, low, high, flag), default=default, help=f"{text} [{low}, {high}]")
    parser.add_argument("--log", help="append executed sets and e-stops to this file")
    parser.add_argument("--parent-pid", type=_number(int, 1, 2**22, "--parent-pid"), default=None,
                        help="exit when this process is no longer the parent, or stdin reaches end of file")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    watchdog = Watchdog(args.parent_pid)
    watchdog.check(())
    device = Device(args)
    try:
        if args.pty:
            run_pty(device, watchdog)
        else:
            run_tcp(device, args.tcp, watchdog, args.max_clients, args.idle_timeout)
    except KeyboardInterrupt:
        pass
    except OSError as error:
        if error.errno in (errno.EADDRINUSE, errno.EACCES):
            print(f"error: cannot listen on 127.0.0.1:{args.tcp}: {error.strerror}", file=sys.stderr)
            return 2
        raise
    return 0


if __name__ == "__main__":
    sys.exit(main())
