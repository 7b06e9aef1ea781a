"""The controller line protocol (``PROTOCOL.md`` beside this file): framing, checksum, units.

Pure functions, shared by the host link and the emulator. Parsing is strict
and total: ``decode`` either returns a ``Frame`` or raises ``ProtocolError``,
whatever the bytes; ``check_fields`` does the same for a frame's fields.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

VERSION = 1
#: The longest line, counting everything up to and including its ``\n`` (and a ``\r`` before it).
MAX_FRAME = 120
SEQ_MAX = 65535
#: Integer fields fit a 32-bit signed ``long`` (``strtol`` on an Arduino).
INT_MIN, INT_MAX = -(2**31), 2**31 - 1
TYPES = {"HEL", "LIM", "BEG", "SET", "ACK", "NAK", "STA", "EST", "RES", "DIA"}
#: Every reason a controller may give in ``NAK,<n>,<reason>``.
NAK_REASONS = ("checksum", "format", "unknown", "limits", "gap", "estop", "busy")

_SEQ = re.compile(rb"0|[1-9][0-9]{0,4}")
_INT = re.compile(r"0|-?[1-9][0-9]{0,9}")
_TEXT = re.compile(r"[A-Za-z0-9_.-]{1,32}")
_TYPE = re.compile(rb"[A-Z]{3}")
_HEX = re.compile(rb"[0-9A-F]{4}")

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
        """Every field as an integer (strict syntax, 32-bit range); raises ProtocolError."""
        return [parse_int(f) for f in self.fields]


def parse_int(text) -> int:
    """A decimal integer as the protocol writes it: ``0`` or ``-?[1-9][0-9]*``, within 32 bits.

    No ``+``, no ``_``, no spaces, no leading zeros: what ``int()`` accepts
    beyond that (``"+11"``, ``"1_2"``, ``" 5"``) is refused with ProtocolError.
    """
    if not isinstance(text, str) or not _INT.fullmatch(text):
        raise ProtocolError(f"field {text!r} is not a decimal integer (0 or -?[1-9][0-9]*, at most 10 digits)")
    value = int(text)
    if not INT_MIN <= value <= INT_MAX:
        raise ProtocolError(f"field {text} is outside the 32-bit range [{INT_MIN}, {INT_MAX}]")
    return value


def is_text(text) -> bool:
    """A text field (a controller's name, a NAK reason): 1–32 of ``A-Z a-z 0-9 _ . -``."""
    return isinstance(text, str) and bool(_TEXT.fullmatch(text))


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
    """One frame, newline included; raises ProtocolError for anything the protocol cannot carry."""
    if kind not in TYPES:
        raise ProtocolError(f"unknown frame type {kind!r}")
    if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq <= SEQ_MAX:
        raise ProtocolError(f"sequence number {seq!r} is outside 0-{SEQ_MAX}")
    texts = []
    for f in fields:
        if isinstance(f, bool):
            raise ProtocolError(f"field {f!r} is a bool, not an integer")
        if isinstance(f, int):
            if not INT_MIN <= f <= INT_MAX:
                raise ProtocolError(f"field {f} is outside the 32-bit range")
            texts.append(str(f))
        elif is_text(f):
            texts.append(f)
        else:
            raise ProtocolError(f"field {f!r} is neither a 32-bit integer nor a text field [A-Za-z0-9_.-]{{1,32}}")
    body = ",".join([str(seq), kind, *texts]).encode("ascii")
    frame = b"$" + body + b"*" + f"{checksum(body):04X}".encode("ascii") + b"\n"
    if len(frame) > MAX_FRAME:
        raise ProtocolError(f"frame of {len(frame)} bytes exceeds {MAX_FRAME}")
    return frame


def decode(line: bytes) -> Frame:
    """Parse one line (with or without its newline); raises ProtocolError, never anything else."""
    if not isinstance(line, (bytes, bytearray)):
        raise ProtocolError("a line is bytes")
    line = bytes(line)
    if len(line) > MAX_FRAME:
        raise ProtocolError(f"line of {len(line)} bytes exceeds {MAX_FRAME}")
    if line.endswith(b"\n"):
        line = line[:-1]
    if line.endswith(b"\r"):
        line = line[:-1]
    start = line.find(b"$")
    if start < 0:
        raise ProtocolError("no '$' in the line")
    line = line[start + 1:]
    if len(line) < 6 or line[-5:-4] != b"*":
        raise ProtocolError("no '*CCCC' checksum at the end")
    body, ck = line[:-5], line[-4:]
    if not _HEX.fullmatch(ck):
        raise ProtocolError("checksum is not four upper-case hex digits")
    if checksum(body) != int(ck, 16):
        raise ProtocolError("checksum mismatch")
    parts = body.split(b",")
    if len(parts) < 2 or not _SEQ.fullmatch(parts[0]) or int(parts[0]) > SEQ_MAX:
        raise ProtocolError(f"bad sequence number (0-{SEQ_MAX}, no sign or leading zero)")
    if not _TYPE.fullmatch(parts[1]):
        raise ProtocolError("bad type (three capital letters)")
    try:
        fields = tuple(part.decode("ascii") for part in parts[2:])
    except UnicodeDecodeError:
        raise ProtocolError("a field is not ASCII") from None
    return Frame(int(parts[0]), parts[1].decode("ascii"), fields)


def seq_of(line: bytes) -> int | None:
    """The sequence number of a damaged frame, if it can still be read (for a NAK): 0-65535 or None."""
    start = line.find(b"$")
    if start < 0:
        return None
    end = line.find(b",", start + 1)
    if end < 0:
        return None
    text = line[start + 1:end]
    if not _SEQ.fullmatch(text) or int(text) > SEQ_MAX:
        return None
    return int(text)


def joints_to_wire(q) -> list[int]:
    """[q1 rad, q2 mm, q3 mm, q4 rad] -> [mdeg, um, um, mdeg]."""
    scale = (MDEG_PER_RAD, UM_PER_MM, UM_PER_MM, MDEG_PER_RAD)
    return [int(round(float(q[j]) * scale[j])) for j in range(4)]


def joints_from_wire(values) -> list[float]:
    """[mdeg, um, um, mdeg] -> [q1 rad, q2 mm, q3 mm, q4 rad]."""
    v = [x if isinstance(x, int) else parse_int(x) for x in values]
    return [v[0] / MDEG_PER_RAD, v[1] / UM_PER_MM, v[2] / UM_PER_MM, v[3] / MDEG_PER_RAD]
