"""Path measures for the benchmark: length ratio, vertical reversals, robust percentiles."""

from __future__ import annotations

import math

import numpy as np

from ..errors import FieldError


def path_length(points) -> float:
    """Length in mm of the polyline through ``points`` (N, 3)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(points, axis=0), axis=-1).sum())


def length_ratio(points, start, goal) -> float:
    """Path length over the straight start→goal distance (1.0: the straight line)."""
    straight = float(np.linalg.norm(np.asarray(goal, float) - np.asarray(start, float)))
    if straight == 0.0:
        return 1.0
    return path_length(points) / straight


def vertical_reversals(points, threshold: float = 1.0) -> int:
    """How often the z coordinate along ``points`` changes direction by more than ``threshold`` mm.

    Hysteresis: a direction counts only once z has moved more than
    ``threshold`` from the last extreme, so jitter below it never counts. A
    path that rises then falls has one reversal; a monotone path none.
    """
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not threshold >= 0:
        raise FieldError("threshold", threshold, "must be a number of mm >= 0")
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise FieldError("points", f"shape {points.shape}", "must be rows of [x, y, z] in mm")
    z = points[:, 2]
    if len(z) == 0:
        return 0
    direction, low, high, count = 0, z[0], z[0], 0
    for value in z[1:]:
        if direction == 0:
            low, high = min(low, value), max(high, value)
            if value - low > threshold:
                direction, high = 1, value
            elif high - value > threshold:
                direction, low = -1, value
        elif direction == 1:
            if value > high:
                high = value
            elif high - value > threshold:
                direction, low, count = -1, value, count + 1
        else:
            if value < low:
                low = value
            elif value - low > threshold:
                direction, high, count = 1, value, count + 1
    return count


def percentile(values, q: float) -> float | None:
    """The q-th percentile of the finite values, or None when there are none."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.percentile(finite, q)) if finite else None
