"""What a stream sends: joint sets checked against the arm's limits and speeds, resampled to the stream's rate,
and the record of one stream (``StreamRun``). No I/O: ``link`` sends what these functions return.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..errors import FieldError, HardwareError
from ..units import to_degrees

JOINT_NAMES = ("q1", "q2", "q3", "q4")
#: The stream rate's range: the longest frame period is 1 / MIN_RATE_HZ = 10 s.
MIN_RATE_HZ, MAX_RATE_HZ = 0.1, 1000.0
#: A stream ends in "the line is too noisy" when this many of the last NOISE_WINDOW attempts failed.
NOISE_WINDOW, NOISE_FAILURES = 200, 180
#: The most joint sets ``resample`` makes.
MAX_SETS = 10**6
#: A reply window grows up to this many times ``timeout`` while a controller answers late (a slow
#: controller, or a simulator running slower than real time), like TCP's retransmission timer.
MAX_WINDOW_FACTOR = 64.0


class HardwareSettingError(HardwareError, FieldError):
    """A link setting (``rate_hz``, ``timeout``, a URL option, ...) that breaks its rule; nothing was sent."""

    def __init__(self, field: str, value, rule: str):
        self.field, self.value, self.rule = field, value, rule
        self.last_acknowledged = None
        Exception.__init__(self, f"{field} {rule} (got {value!r}); nothing was sent")


def check_number(name: str, value, low: float, high: float, kind=float):
    """``value`` as ``kind`` if it is a real number (an int for ``int``) in [low, high]; else HardwareSettingError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real if kind is float else numbers.Integral):
        raise HardwareSettingError(name, value, f"must be {'a number' if kind is float else 'an integer'} "
                                   f"in [{low:g}, {high:g}]")
    if not (low <= value <= high and math.isfinite(value)):  # the range first: 10**400 is no float
        raise HardwareSettingError(name, value, f"must be in [{low:g}, {high:g}]")
    return kind(value)


def check_rate(rate_hz) -> float:
    """``rate_hz`` as a float in [MIN_RATE_HZ, MAX_RATE_HZ] (a frame period of at most 10 s)."""
    return check_number("rate_hz", rate_hz, MIN_RATE_HZ, MAX_RATE_HZ)


#: A stream's status -> the statuses it may move to (staying is allowed): one table, no I/O, as h11 keeps its
#: protocol's (``StreamRun.to`` checks every move). A stopped or e-stopped stream may run again (a resume).
STREAM_TRANSITIONS = {"running": frozenset({"completed", "stopped", "estopped"}),
                      "stopped": frozenset({"running"}), "estopped": frozenset({"running"}),
                      "completed": frozenset()}


@dataclass
class StreamRun:
    """What a stream did: how far it got and what the encoders measured on the way."""

    status: str = "running"                 #: "completed", "stopped" or "estopped"
    start: int = 0                          #: the first index of this stream
    last_acknowledged: int = -1             #: the last set index the controller acknowledged
    retries: int = 0                        #: frames sent again after a timeout, NAK or damaged reply
    log: list = field(default_factory=list)  #: (index, commanded (4,), measured (4,), seconds since start)
    began: float = 0.0                      #: monotonic time the stream started

    def to(self, status: str) -> None:
        """Move to ``status`` if ``STREAM_TRANSITIONS`` allows it from this one; else a ``HardwareError`` (a bug)."""
        if status != self.status and status not in STREAM_TRANSITIONS.get(self.status, ()):
            raise HardwareError(f"a stream cannot go from {self.status!r} to {status!r}",
                                last_acknowledged=self.last_acknowledged)
        self.status = status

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
    try:
        q = np.asarray(joints, dtype=float)
    except (TypeError, ValueError):
        q = np.empty((0, 0))
    if q.ndim != 2 or q.shape[1] != 4 or not np.isfinite(q).all():
        raise HardwareError("joint sets must be a finite (N, 4) array [q1 rad, q2 mm, q3 mm, q4 rad]; nothing was sent")
    rate_hz = check_rate(rate_hz)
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
    rate_hz = check_rate(rate_hz)
    try:
        q = np.asarray(joints, dtype=float).reshape(-1, 4)
    except (TypeError, ValueError):
        raise HardwareError("joint sets must be a finite (N, 4) array [q1 rad, q2 mm, q3 mm, q4 rad]; "
                            "nothing was sent") from None
    if not np.isfinite(q).all():
        raise HardwareError("joint sets must be finite; nothing was sent")
    if len(q) < 2:
        return q.copy()
    allowed = np.asarray(max_speed, dtype=float) * margin / rate_hz
    if not (np.all(np.isfinite(allowed)) and np.all(allowed > 0)):
        raise HardwareError(f"max_speed must be finite and > 0 for every joint (got {list(max_speed)}); "
                            "nothing was sent")
    ratio = (np.abs(np.diff(q, axis=0)) / allowed).max(axis=1)
    if ratio.sum() > MAX_SETS:
        raise HardwareError(f"resampling would need about {ratio.sum():.3g} sets (more than {MAX_SETS}): "
                            "raise rate_hz or check the speed limits; nothing was sent")
    counts = np.maximum(1, np.ceil(ratio).astype(int))
    pieces = [q[:1]]
    for a, b, n in zip(q[:-1], q[1:], counts):
        pieces.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(pieces)
