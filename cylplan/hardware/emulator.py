"""A controller that speaks the protocol, as a separate process: ``python -m cylplan emulator --tcp PORT | --pty``.

It behaves like the paper's control system (joint actuators, optical encoders,
a PC): each joint follows its target with a first-order servo response, the
encoders quantise what they report, replies can be delayed, and faults can be
injected (dropped frames, corrupted bytes, a stall, a disconnect), all from a
seeded random generator. It listens on 127.0.0.1 only. With ``--log FILE`` it
appends one line per set it executes (``set <index>``) and per e-stop
(``estop <monotonic time>``), so tests can check exactly-once delivery.
"""

from __future__ import annotations

import argparse
import math
import os
import select
import socket
import sys
import time

import numpy as np

from ..arm import Arm
from . import protocol as p

NAME = "cylplan-emulator"
ENCODER_STEP = (0.01 * math.pi / 180, 0.01, 0.01, 0.01 * math.pi / 180)  # rad, mm, mm, rad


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
        self.stall_until = 0.0
        self.disconnect_pending = False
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
    def handle(self, line: bytes) -> bytes | None:
        """The reply to one received line (None: stay silent)."""
        try:
            frame = p.decode(line)
        except p.ProtocolError:
            seq = p.seq_of(line)
            return None if seq is None else p.encode(seq, "NAK", seq, "checksum")
        seq, kind = frame.seq, frame.type
        if kind == "HEL":
            return p.encode(seq, "HEL", p.VERSION, NAME)
        if kind == "LIM":
            lows, highs = p.joints_to_wire(self.limits[:, 0]), p.joints_to_wire(self.limits[:, 1])
            pairs = [v for pair in zip(lows, highs) for v in pair]
            return p.encode(seq, "LIM", *pairs, *p.joints_to_wire(self.max_speed))
        if kind == "BEG":  # a new stream: its first set will be index 0
            self.last = -1
            return p.encode(seq, "BEG", self.last)
        if kind == "STA":
            state = 2 if self.estopped else (1 if np.abs(self.target - self.q).max() > 1e-6 else 0)
            return p.encode(seq, "STA", state, self.last, *self.measured())
        if kind == "EST":
            self.estopped = True
            self.target = self.q.copy()
            self._log(f"estop {time.monotonic():.6f}")
            return p.encode(seq, "EST", self.last)
        if kind == "RES":
            self.estopped = False
            self.clock = time.monotonic()
            return p.encode(seq, "RES", self.last)
        if kind == "SET":
            return self._set(seq, frame)
        return p.encode(seq, "NAK", seq, "unknown")

    def _set(self, seq: int, frame: p.Frame) -> bytes:
        try:
            values = frame.ints()
            index, wire = values[0], values[1:5]
            if len(values) != 5:
                raise ValueError
        except ValueError:
            return p.encode(seq, "NAK", seq, "format")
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
        """Flip each byte with probability --corrupt (7-bit noise)."""
        if self.args.corrupt <= 0:
            return data
        out = bytearray(data)
        for i in np.flatnonzero(self.rng.random(len(out)) < self.args.corrupt):
            out[i] = int(self.rng.integers(32, 127))
        return bytes(out)

    def dropped(self) -> bool:
        return self.args.drop > 0 and self.rng.random() < self.args.drop


def serve(device: Device, read_fd, write, close) -> None:
    """Serve one connection until it closes (or a disconnect is injected)."""
    buffer = b""
    while True:
        device.advance()
        ready, _, _ = select.select([read_fd], [], [], 0.002)
        if not ready:
            continue
        try:
            chunk = read_fd.recv(4096) if isinstance(read_fd, socket.socket) else os.read(read_fd, 4096)
        except OSError:
            return
        if not chunk:
            return
        buffer += device.damaged(chunk)
        while b"\n" in buffer:
            line, buffer = buffer.split(b"\n", 1)
            if time.monotonic() < device.stall_until or device.dropped():
                continue
            reply = device.handle(line)
            if device.disconnect_pending:
                device.disconnect_pending = False
                close()
                return
            if reply is not None:
                if device.args.latency > 0:
                    time.sleep(device.args.latency / 1000.0)
                try:
                    write(device.damaged(reply))
                except OSError:
                    return


def run_tcp(device: Device, port: int) -> None:
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", port))  # loopback only, never another interface
    server.listen(1)
    print(f"listening on 127.0.0.1:{server.getsockname()[1]}", flush=True)
    while True:
        connection, _ = server.accept()
        connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        serve(device, connection, connection.sendall, connection.close)
        try:
            connection.close()
        except OSError:
            pass


def run_pty(device: Device) -> None:
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    print(f"pty {os.ttyname(slave)}", flush=True)

    def write(data: bytes) -> None:
        os.write(master, data)

    serve(device, master, write, lambda: os.close(master))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m cylplan emulator", description=__doc__.splitlines()[0])
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--tcp", type=int, metavar="PORT", help="listen on 127.0.0.1:PORT (0: any free port)")
    where.add_argument("--pty", action="store_true", help="open a pseudo-terminal and print its path")
    parser.add_argument("--tau", type=float, default=0.05, help="servo time constant, s")
    parser.add_argument("--max-speed-deg", type=float, default=180.0, help="q1, q4 speed limit, deg/s")
    parser.add_argument("--max-speed-mm", type=float, default=600.0, help="q2, q3 speed limit, mm/s")
    parser.add_argument("--latency", type=float, default=0.0, help="delay before each reply, ms")
    parser.add_argument("--drop", type=float, default=0.0, help="probability of ignoring a received frame")
    parser.add_argument("--corrupt", type=float, default=0.0, help="probability of damaging each byte, both ways")
    parser.add_argument("--stall-after", type=int, default=None, help="go silent after accepting this many sets")
    parser.add_argument("--stall-seconds", type=float, default=1.0, help="how long the stall lasts")
    parser.add_argument("--disconnect-after", type=int, default=None, help="drop the link after this many sets")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--log", help="append executed sets and e-stops to this file")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    device = Device(args)
    try:
        if args.pty:
            run_pty(device)
        else:
            run_tcp(device, args.tcp)
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
