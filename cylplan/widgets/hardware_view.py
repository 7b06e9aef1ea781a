"""What the hardware-connect cell shows: its readout sentences and its figure (no state, no I/O).

``HardwareCell`` (``hardware.py``) decides; these functions say it in words
and draw it. Each sentence starts with the cell's state, so the readout's
first words are always where the cell is.
"""

from __future__ import annotations

import html

import numpy as np

from ..units import to_degrees


def readout_html(text: str) -> str:
    """The readout of ``text``: its state (up to the first colon) in bold."""
    head, _, rest = text.partition(":")
    return f"<b>{html.escape(head)}</b>:{html.escape(rest)}" if rest else html.escape(text)


def dry_run_text(total: int, rate_hz: float, name: str) -> str:
    return (f"dry run: {total} joint sets at {rate_hz:g} Hz would be sent to {name}; all inside the limits and "
            "speeds. Nothing was sent. To stream: tick \"the arm's workspace is clear\" once it is, then press "
            "Stream (or run this cell again).")


def estopped_text(done: int, total: int, prefix: str = "") -> str:
    return (f"{prefix}e-stopped at set {done} of {total}: the controller refuses every set. Press Clear e-stop; "
            "then tick the box again and press Resume to continue, or Stream to start over")


def stream_figure(plan, sets, run, rate_hz: float):
    """Commanded against measured joints once a stream has run; until then the commanded path alone."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 6))
    axes = fig.subplots(2, 2, sharex=True)
    names = ("q1 (deg)", "q2 (mm)", "q3 (mm)", "q4 (deg)")
    streamed = run is not None and bool(run.log)
    if streamed:
        times, commanded, measured = run.times, run.commanded, run.measured
        xlabel = "time (s)"
    elif sets is not None:
        commanded, measured = sets, None
        times = np.arange(len(commanded)) / rate_hz
        xlabel = f"time at {rate_hz:g} Hz (s)"
    else:
        commanded, measured = plan.joints, None
        times = np.arange(len(commanded))
        xlabel = "joint set"
    for j, (ax, name) in enumerate(zip(axes.flat, names)):
        scale = (lambda v: to_degrees(v)) if j in (0, 3) else (lambda v: v)
        ax.plot(times, scale(commanded[:, j]), label="commanded")
        if measured is not None:
            ax.plot(times, scale(measured[:, j]), label="measured (encoders)")
        ax.set_ylabel(name)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel(xlabel)
    fig.suptitle("real mode: commanded against measured joints" if streamed else
                 "real mode: the commanded path (nothing streamed yet)")
    return fig
