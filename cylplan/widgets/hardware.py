"""The hardware-connect cell of notebook 08 (§6, real mode)."""

from __future__ import annotations

import html

import ipywidgets as widgets

from ..errors import CylplanError
from ..units import to_degrees
from .common import readout as _readout

class HardwareCell(widgets.VBox):
    """The hardware-connect cell (§6, real mode): a dry run until "the arm's workspace is clear" is ticked.

    ``url`` is any ``cylplan.hardware.connect`` URL. The stream runs in a
    background thread so that Pause, Resume, Stop and E-stop stay live while
    the arm moves; ``start(wait=True)`` blocks until it ends. The joint sets are
    resampled so no joint exceeds its speed limit at ``rate_hz``, and checked
    against the limits before anything is sent.
    """

    def __init__(self, result, url: str = "cylplan://emulator", rate_hz: float = 50.0):
        import threading

        self.plan, self.url, self.rate_hz = result, url, rate_hz
        self.workspace_clear = widgets.Checkbox(value=False, description="the arm's workspace is clear", indent=False)
        self.buttons = {name: widgets.Button(description=name) for name in ("Stream", "Pause", "Resume", "Stop", "E-stop")}
        self.buttons["E-stop"].button_style = "danger"
        self.progress = widgets.IntProgress(value=0, min=0, max=1, description="sets")
        self.readout = _readout()
        self.link = None
        self.run = None
        self.error = None
        self.sets = None
        self._thread = None
        self._lock = threading.Lock()
        self.buttons["Stream"].on_click(lambda _b: self.start())
        self.buttons["Pause"].on_click(lambda _b: self.link and self.link.pause())
        self.buttons["Resume"].on_click(lambda _b: self.link and self.link.resume())
        self.buttons["Stop"].on_click(lambda _b: self.link and self.link.stop())
        self.buttons["E-stop"].on_click(lambda _b: self.estop())
        super().__init__([self.workspace_clear, widgets.HBox(list(self.buttons.values())), self.progress, self.readout])
        self.readout.value = f"target: {html.escape(url)}. Dry run until the box is ticked."

    def _connect(self):
        from ..hardware import connect

        if self.link is None:
            self.link = connect(self.url)
        return self.link

    def start(self, wait: bool = False):
        """Dry run (box unticked) or stream (box ticked); returns the ``StreamRun`` when ``wait``."""
        import threading

        from ..hardware import check_stream, resample

        self.error = None
        try:
            link = self._connect()
            self.sets = resample(self.plan.joints, link.max_speed, self.rate_hz)
            check_stream(self.sets, link.limits, link.max_speed, self.rate_hz)
        except CylplanError as error:
            self.error = error
            self.readout.value = f"<b>refused, nothing was sent:</b> {html.escape(str(error))}"
            return None
        if not self.workspace_clear.value:
            self.readout.value = (f"<b>dry run:</b> {len(self.sets)} joint sets at {self.rate_hz:g} Hz would be sent to "
                                  f"{html.escape(link.name)}; all inside the limits and speeds. Nothing was sent: "
                                  "tick the box when the arm's workspace is clear.")
            return None
        self.progress.max = len(self.sets)
        self._thread = threading.Thread(target=self._stream, daemon=True)
        self._thread.start()
        if wait:
            self._thread.join()
            return self.run
        return None

    def _stream(self) -> None:
        try:
            if self.link.estopped_on_device():
                self.link.clear_estop()
            self.link.approach(self.sets[0], rate_hz=self.rate_hz, progress=False)
            self.run = self.link.stream(self.sets, rate_hz=self.rate_hz,
                                        progress=lambda done: done is not None and setattr(self.progress, "value", done))
            self.readout.value = (f"<b>{self.run.status}</b>: {self.run.acknowledged} of {len(self.sets)} sets "
                                  f"acknowledged, {self.run.retries} resent")
        except CylplanError as error:
            self.error = error
            self.readout.value = f"<b>stopped:</b> {html.escape(str(error))}"

    def estop(self) -> None:
        if self.link is not None:
            self.link.estop()
            self.readout.value = "<b>E-STOP</b> sent: the controller refuses every set until resumed."

    def figure(self):
        """Commanded against measured joints, per set."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=(10, 6))
        axes = fig.subplots(2, 2, sharex=True)
        if self.run is None or not self.run.log:
            return fig
        names = ("q1 (deg)", "q2 (mm)", "q3 (mm)", "q4 (deg)")
        for j, (ax, name) in enumerate(zip(axes.flat, names)):
            scale = (lambda v: to_degrees(v)) if j in (0, 3) else (lambda v: v)
            ax.plot(self.run.times, scale(self.run.commanded[:, j]), label="commanded")
            ax.plot(self.run.times, scale(self.run.measured[:, j]), label="measured (encoders)")
            ax.set_ylabel(name)
        axes[0, 0].legend(fontsize=8)
        for ax in axes[1]:
            ax.set_xlabel("time (s)")
        fig.suptitle("real mode: commanded against measured joints")
        return fig

    def close(self) -> None:
        if self._thread is not None:
            self._thread.join(timeout=10)
        if self.link is not None:
            self.link.close()
            self.link = None
