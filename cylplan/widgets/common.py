"""What every explorer shares: sliders that never move a value by themselves, readouts, rounded messages, figures.

A slider's frontend snaps its value to ``min + k·step``. ``slider`` puts that
grid through the starting value, so showing a widget never moves the scene;
``regrid`` does the same when a slider is pointed at another value (another
obstacle). From the student's first move on, the grid is the whole steps
(``StepSlider``), so a typed −160 stays −160. Messages round every long
number, so a student reads "-359.8 mm", not "-359.80000000000001".
"""

from __future__ import annotations

import html
import math
import re

import ipywidgets as widgets
import numpy as np

from ..errors import CylplanError, FieldError

LAYOUT = {"width": "95%"}


def _grid(value: float, low: float, high: float, step: float) -> tuple[float, float]:
    """(min, max) of a slider whose grid min + k·step passes through ``value`` and spans [low, high]."""
    below = math.ceil(max(value - low, 0.0) / step - 1e-9)
    above = math.ceil(max(high - value, 0.0) / step - 1e-9)
    return value - below * step, value + above * step


class StepSlider(widgets.FloatSlider):
    """A FloatSlider on a grid through its exact starting value until the student moves it, then on whole steps.

    The scene's own numbers (an obstacle at x = −359.8 mm) are shown unmoved.
    The frontend can only send values on its grid, so once the student moves
    the slider (a drag, a key, a typed number) the grid becomes the multiples
    of ``step`` within the range, and the value the frontend sent is rounded
    onto it: a typed −160 arrives as −160.2 on the old grid and is kept as −160.
    """

    bounds: tuple[float, float] | None = None  #: the range asked for, before the grid was put through a value

    def set_state(self, sync_data):
        if "value" in sync_data and not self.on_whole_steps():
            low, high = self.bounds or (self.min, self.max)
            step = float(self.step)
            lo, hi = math.ceil(low / step - 1e-9) * step, math.floor(high / step + 1e-9) * step
            _move_grid(self, min(max(round(float(sync_data["value"]) / step) * step, lo), hi), lo, hi)
            sync_data = {k: v for k, v in sync_data.items() if k != "value"}
        super().set_state(sync_data)

    def on_whole_steps(self) -> bool:
        """Is the grid min + k·step the multiples of ``step`` (a student moved it since it was last pointed)?"""
        return abs(self.min / self.step - round(self.min / self.step)) < 1e-9


def slider(description: str, value, low, high, step, fmt: str = ".1f") -> StepSlider:
    """A slider whose grid passes through ``value`` (``StepSlider``): the frontend shows it without snapping it."""
    value = float(value)
    lo, hi = _grid(value, float(low), float(high), float(step))
    control = StepSlider(value=value, min=lo, max=hi, step=step, description=description,
                         readout_format=fmt, continuous_update=True, style={"description_width": "10em"},
                         layout=widgets.Layout(**LAYOUT))
    control.bounds = (float(low), float(high))
    return control


def regrid(control: widgets.FloatSlider, value: float, low: float, high: float) -> None:
    """Point a slider at another value, moving its grid so that the value is on it."""
    _move_grid(control, float(value), *_grid(float(value), float(low), float(high), float(control.step)))
    if isinstance(control, StepSlider):
        control.bounds = (float(low), float(high))


def _move_grid(control: widgets.FloatSlider, value: float, lo: float, hi: float) -> None:
    """Set a slider to ``value`` on the range [lo, hi] in one notification."""
    with control.hold_trait_notifications():
        control.min = min(lo, control.min)  # widen first: setting min above the old value would clamp it
        control.max = max(hi, control.max)
        control.value = value
        control.min, control.max = lo, hi


def readout() -> widgets.HTML:
    return widgets.HTML(layout=widgets.Layout(width="100%"))


def table(rows) -> str:
    cells = "".join(f"<tr><td style='padding-right:1em;vertical-align:top'>{html.escape(str(k))}</td>"
                    f"<td>{html.escape(str(v))}</td></tr>" for k, v in rows)
    return f"<table>{cells}</table>"


_LONG_NUMBER = re.compile(r"-?\d+\.\d{2,}(?:e[-+]?\d+)?")


def rounded(text: str, digits: int = 1) -> str:
    """Every number with two or more decimals in ``text`` rounded to ``digits``."""
    return _LONG_NUMBER.sub(lambda m: f"{float(m.group()):.{digits}f}", text)


def mm(value) -> str:
    """A length or a point in mm, rounded for reading: '12.3 mm' or '(-359.8, 100.0, 300.0) mm'."""
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if values.size == 1:
        return f"{float(values[0]):.1f} mm"
    return "(" + ", ".join(f"{v:.1f}" for v in values) + ") mm"


def describe(error: CylplanError) -> str:
    """A refusal in words with rounded numbers and units: what is wrong, where, and the value found."""
    if isinstance(error, FieldError):
        value = error.value
        try:
            shown = mm(value) if np.asarray(value, dtype=float).size in (1, 3) else rounded(str(value))
        except (TypeError, ValueError):
            shown = rounded(str(value))
        rule = rounded(error.rule)
        if shown.removesuffix(" mm") in rule:  # the rule names the value already: say it once
            return f"{error.field} {rule}"
        return f"{error.field} {rule} (got {shown})"
    return rounded(str(error))


def figure_html(fig) -> str:
    """A matplotlib figure as an ``<img>`` with its text alternative, for an ``ipywidgets.HTML`` that redraws in
    place (ipywidgets' ``Image`` has no alt text, and setting its tooltip breaks its view in ipywidgets 8.1)."""
    from ..viz.figures import image_html

    return image_html(png(fig), fig, style="width:100%")


def png(fig) -> bytes:
    """A matplotlib figure as PNG bytes, for an ``ipywidgets.Image`` that redraws in place."""
    from io import BytesIO

    buffer = BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    return buffer.getvalue()


def vector_toggle(value: bool = True) -> widgets.Checkbox:
    return widgets.Checkbox(value=value, description="show vectors", indent=False)
