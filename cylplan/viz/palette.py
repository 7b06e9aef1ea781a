"""One palette for every view: the same colour for the same thing, distinct for colour-blind readers too.

The hues follow Okabe and Ito's colour-blind-safe set (2008), darkened where
needed so that every legend swatch, arrow and path keeps a contrast of at
least 3:1 (WCAG 2.1, 1.4.11) against white and against the viewer's floor.
Within every legend cylplan draws, every two colours stay distinct (CIELAB
ΔE ≥ ``MIN_DELTA_E``) in normal vision and in simulated deuteranopia and
protanopia (Machado, Oliveira and Fernandes, 2009, severity 1);
``tests/test_palette.py`` holds every legend to both. Colour is never the
only carrier: markers differ in shape (start ●, goal ★, virtual goal ◆) and
the 3-D views label obstacles and points in words.

Roles, as the notebooks name them:

* ``obstacle`` red; ``start`` (P_h) green; ``goal`` (P_g) blue; ``virtual_goal`` purple;
* ``path`` black; ``field_path`` (the field's own steps, before the post-passes) grey;
* the vectors of §3: ``attract`` orange, ``repel`` wine, ``resultant`` indigo, ``step`` steel blue;
* the errata: ``printed`` (what the paper prints) dark orange, ``corrected`` (cylplan's) steel blue,
  the step's colour, since the corrected step is what cylplan takes.
"""

from __future__ import annotations

import numpy as np

#: Every colour cylplan draws, as 0xRRGGBB.
COLOURS = {
    "obstacle": 0xC0392B, "start": 0x00734F, "goal": 0x0072B2, "virtual_goal": 0xA7508A,
    "path": 0x000000, "field_path": 0x6E6E6E,
    "attract": 0xA56A00, "repel": 0x882255, "resultant": 0x332288, "step": 0x357E98,
    "printed": 0xCC5500, "corrected": 0x357E98,
    # the scene itself: never in a legend, never the only carrier of a meaning. The arm is sand, lighter than
    # every vector and path, so that an arrow drawn beside it (attract's orange) never reads as part of it;
    # its edges are dark sand, 3:1 and more against white, the floor and the sand, so its shape reads too.
    "column": 0x8C8C8C, "carriage": 0x6E6E6E, "arm": 0xDDCC77, "drop": 0xBBAA55, "arm_edges": 0x524410,
    "gripper": 0x2F2F2F,
    "workspace": 0x8C8C8C, "floor": 0xE4E4E4, "floor_grid": 0xB4B4B4,
}
#: The backgrounds legend swatches, arrows and paths are seen against: a legend's white, the viewer's floor.
BACKGROUNDS = {"white": 0xFFFFFF, "floor": COLOURS["floor"]}
#: Smallest CIELAB distance (ΔE*ab) between two colours of one legend, in every simulated vision.
MIN_DELTA_E = 10.0
#: WCAG 2.1's contrast for graphical objects (1.4.11).
MIN_CONTRAST = 3.0

# Machado et al. (2009), severity 1.0, applied to linear RGB.
_VISION = {
    "normal": np.eye(3),
    "deuteranopia": np.array([[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413],
                              [-0.011820, 0.042940, 0.968881]]),
    "protanopia": np.array([[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216],
                            [-0.003882, -0.048116, 1.051998]]),
}
VISIONS = tuple(_VISION)


def css(colour: int) -> str:
    """0xRRGGBB as a CSS colour."""
    return f"#{colour:06x}"


def mpl(role: str) -> str:
    """A role's colour for matplotlib."""
    return css(COLOURS[role])


def rgb(colour: int | str) -> np.ndarray:
    """0xRRGGBB or "#rrggbb" as 0–255 floats."""
    value = int(colour.lstrip("#"), 16) if isinstance(colour, str) else colour
    return np.array([(value >> 16) & 255, (value >> 8) & 255, value & 255], dtype=float)


def _linear(srgb: np.ndarray) -> np.ndarray:
    c = srgb / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _gamma(linear: np.ndarray) -> np.ndarray:
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055) * 255.0


def luminance(colour: int | str) -> float:
    """WCAG 2.1's relative luminance."""
    r, g, b = _linear(rgb(colour))
    return float(0.2126 * r + 0.7152 * g + 0.0722 * b)


def contrast(a: int | str, b: int | str) -> float:
    """WCAG 2.1's contrast ratio, 1 to 21."""
    high, low = sorted((luminance(a), luminance(b)), reverse=True)
    return (high + 0.05) / (low + 0.05)


def seen_as(colour: int | str, vision: str) -> np.ndarray:
    """The colour (0–255 sRGB) as a reader with ``vision`` (one of ``VISIONS``) sees it."""
    return _gamma(_VISION[vision] @ _linear(rgb(colour)))


def _lab(srgb: np.ndarray) -> np.ndarray:
    xyz = _linear(srgb) @ np.array([[0.4124, 0.2126, 0.0193], [0.3576, 0.7152, 0.1192], [0.1805, 0.0722, 0.9505]])
    t = xyz / np.array([0.95047, 1.0, 1.08883])
    f = np.where(t > 0.008856, np.cbrt(t), 7.787 * t + 16 / 116)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def delta_e(a: int | str, b: int | str, vision: str = "normal") -> float:
    """CIELAB ΔE*ab between two colours as a reader with ``vision`` sees them."""
    return float(np.linalg.norm(_lab(seen_as(a, vision)) - _lab(seen_as(b, vision))))


def figure(roles=None):
    """A matplotlib Figure of the palette's roles as normal vision, deuteranopia and protanopia see them."""
    from matplotlib.figure import Figure

    roles = list(roles or [k for k in COLOURS if k not in ("floor", "floor_grid", "column", "carriage", "gripper",
                                                              "workspace", "arm", "drop", "arm_edges")])
    fig = Figure(figsize=(7.5, 0.32 * len(roles) + 0.9), layout="constrained")
    ax = fig.subplots()
    for column, vision in enumerate(VISIONS):
        for row, role in enumerate(roles):
            shade = seen_as(COLOURS[role], vision) / 255.0
            ax.add_patch(_rectangle(column, len(roles) - 1 - row, tuple(float(v) for v in shade)))
    ax.set_xlim(-0.05, len(VISIONS))
    ax.set_ylim(-0.1, len(roles))
    ax.set_xticks([k + 0.45 for k in range(len(VISIONS))], list(VISIONS))
    ax.set_yticks([len(roles) - 1 - k + 0.4 for k in range(len(roles))], [r.replace("_", " ") for r in roles])
    ax.tick_params(length=0)
    for side in ax.spines.values():
        side.set_visible(False)
    ax.set_title("cylplan's palette as three kinds of vision see it (Machado et al. 2009)", fontsize=10)
    fig.cylplan_alt = ("Every role's colour in normal vision, deuteranopia and protanopia: within each legend "
                       f"cylplan draws, every two stay at least ΔE {MIN_DELTA_E:g} apart in all three.")
    return fig


def _rectangle(x: float, y: float, colour):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), 0.9, 0.8, facecolor=colour, edgecolor="#333333", linewidth=0.6)
