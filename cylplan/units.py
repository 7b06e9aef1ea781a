"""Units at the human edges: the library works in mm and radians; people read degrees.

All degree/radian and millimetre/metre conversions go through here.
"""

from __future__ import annotations

import numpy as np

MM_PER_M = 1000.0


def to_degrees(radians):
    """Radians -> degrees, for labels and printed tables."""
    return np.degrees(radians)


def to_radians(degrees):
    """Degrees -> radians, for values typed by a person (widgets, scene files)."""
    return np.radians(degrees)


def mm_to_m(millimetres):
    """cylplan's millimetres -> meshcat's metres."""
    return np.asarray(millimetres, dtype=float) / MM_PER_M
