"""The controller line protocol (``PROTOCOL.md`` beside this file): framing, checksum, units.

Pure functions, shared by the host link and the emulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

VERSION = 1
MAX_FRAME = 120
TYPES = {"HEL", "LIM", "BEG", "SET", "ACK", "NAK", "STA", "EST", "RES"}

#: Integer units on the wire: millidegrees for q1, q4; micrometres for q2, q3.
MDEG_PER_RAD = 180_000.0 / math.pi
UM_PER_MM = 1000.0


class ProtocolError(ValueError):
    """A frame that does not parse or whose checksum is wrong."""


@dataclass(frozen=True)
class Frame:
    seq: int
    type: str
    fields: tuple = ()

    def ints(self) -> list[int]:
        return [int(f) for f in self.fields]


def checksum(body: bytes) -> int:
    """CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF) of every byte between '$' and '*'.

    A plain XOR would let two damaged bytes in one frame pass one time in 256;
    this CRC catches every burst of up to 16 bits and all but 1 in 65 536 others.
    """
    crc = 0xFFFF
    for b in body:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def encode(seq: int, kind: str, *fields) -> bytes:
    """One frame, newline included."""
    if kind not in TYPES:
        raise ProtocolError(f"unknown frame type {kind!r}")
    body = ",".join([str(seq % 65536), kind, *(str(f) for f in fields)]).encode("ascii")
    frame = b"$" + body + b"*" + f"{checksum(body):04X}".encode("ascii") + b"\n"
    if len(frame) > MAX_FRAME:
        raise ProtocolError(f"frame of {len(frame)} bytes exceeds {MAX_FRAME}")
    return frame


def decode(line: bytes) -> Frame:
    """Parse one line (with or without its newline); raises ProtocolError."""
    line = line.strip(b"\r\n")
    start = line.find(b"$")
    if start < 0:
        raise ProtocolError("no '$' in the line")
    line = line[start + 1:]
    if len(line) < 6 or line[-5:-4] != b"*":
        raise ProtocolError("no '*CCCC' checksum at the end")
    body, ck = line[:-5], line[-4:]
    try:
        expected = int(ck, 16)
    except ValueError:
        raise ProtocolError("checksum is not four hex digits") from None
    if checksum(body) != expected:
        raise ProtocolError("checksum mismatch")
    try:
        parts = body.decode("ascii").split(",")
        seq, kind = int(parts[0]), parts[1]
    except (UnicodeDecodeError, ValueError, IndexError):
        raise ProtocolError("bad sequence number or type") from None
    if kind not in TYPES:
        raise ProtocolError(f"unknown frame type {kind!r}")
    return Frame(seq, kind, tuple(parts[2:]))


def seq_of(line: bytes) -> int | None:
    """The sequence number of a damaged frame, if it can still be read (for a NAK)."""
    try:
        start = line.index(b"$") + 1
        return int(line[start:line.index(b",", start)])
    except ValueError:
        return None


def joints_to_wire(q) -> list[int]:
    """[q1 rad, q2 mm, q3 mm, q4 rad] -> [mdeg, um, um, mdeg]."""
    return [round(q[0] * MDEG_PER_RAD), round(q[1] * UM_PER_MM), round(q[2] * UM_PER_MM), round(q[3] * MDEG_PER_RAD)]


def joints_from_wire(values) -> list[float]:
    """[mdeg, um, um, mdeg] -> [q1 rad, q2 mm, q3 mm, q4 rad]."""
    v = [int(x) for x in values]
    return [v[0] / MDEG_PER_RAD, v[1] / UM_PER_MM, v[2] / UM_PER_MM, v[3] / MDEG_PER_RAD]
