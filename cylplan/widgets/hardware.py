"""The hardware-connect cell of notebook 08 (§6, real mode)."""

from __future__ import annotations

import contextlib
import threading
import time

import ipywidgets as widgets

from ..errors import CylplanError, HardwareError
from .cell_states import MOVING, STATES, move
from .common import readout as _readout
from .hardware_view import dry_run_text, estopped_text, readout_html, stream_figure

__all__ = ["HardwareCell", "STATES"]

_MOVING = MOVING


class HardwareCell(widgets.VBox):
    """The hardware-connect cell (§6, real mode): a dry run until "the arm's workspace is clear" is ticked.

    ``url`` is any ``cylplan.hardware.connect`` URL. The stream runs in a
    background thread so that Pause, Resume, Stop and E-stop stay live while
    the arm moves; ``stream(wait=True)`` blocks until it ends. The joint sets
    are resampled so no joint exceeds its speed limit at ``rate_hz``, and
    checked against the limits before anything is sent.

    A state machine (``state``, one of ``STATES``; the moves it may make are
    ``cell_states.TRANSITIONS``, checked at every move), said in the readout
    (``hardware_view``):

    - **Stream** (``stream``): a dry run while the box is unticked (it connects,
      checks every set and sends nothing); once ticked, it moves the arm slowly
      to the first set and streams the plan. One stream at a time: Stream
      while one runs is refused.
    - **Pause** / **Resume** hold and continue a stream; **Stop** ends it after
      the set in flight.
    - **E-stop** stops the arm at once and unticks the box. Then nothing moves
      until **Clear e-stop**; after that, the box must be ticked again, and
      **Resume** continues after the last executed set (or **Stream** starts over).

    The box is never ticked by code, the test suite's included: a Run All,
    under test or not, shows the dry run a student sees.
    """

    def __init__(self, result, url: str = "cylplan://emulator", rate_hz: float = 50.0):
        from ..hardware.stream_sets import check_rate

        self.link, self._thread, self.state = None, None, "idle"  # what close() needs, whatever happens next
        super().__init__([])
        try:
            rate_hz = check_rate(rate_hz)
        except CylplanError:
            widgets.VBox.close(self)  # a widget made halfway is closed before the error leaves
            raise
        self.plan, self.url, self.rate_hz = result, url, rate_hz
        self.workspace_clear = widgets.Checkbox(value=False, description="the arm's workspace is clear", indent=False)
        names = ("Stream", "Pause", "Resume", "Stop", "E-stop", "Clear e-stop")
        self.buttons = {name: widgets.Button(description=name) for name in names}
        self.buttons["E-stop"].button_style = "danger"
        self.progress = widgets.IntProgress(value=0, min=0, max=1, description="sets")
        self.readout = _readout()
        self.run, self.error, self.sets, self.text = None, None, None, ""
        self._lock = threading.RLock()
        self._phase = None          # "approach" or "stream": what the thread was doing
        self._last_shown = 0.0
        for name, press in zip(names, (self.stream, self.pause, self.resume, self.stop, self.estop, self.clear_estop)):
            self.buttons[name].on_click(lambda _b, press=press: press())
        self.children = [self.workspace_clear, widgets.HBox(list(self.buttons.values())), self.progress, self.readout]
        self._say("idle", f"target: {url}. Press Stream for a dry run: nothing is sent until the box is ticked.")

    # ----------------------------------------------------------- readout
    def _say(self, state: str, text: str) -> None:
        self.state, self.text = move(self.state, state), text
        self.readout.value = readout_html(text)

    def summary(self) -> str:
        """What the cell is doing, as plain text (the readout without its markup)."""
        return self.text

    @property
    def _total(self) -> int:
        return 0 if self.sets is None else len(self.sets)

    def _done(self) -> int:
        return 0 if self.run is None else self.run.last_acknowledged + 1

    # ----------------------------------------------------------- connect
    def _connect(self):
        from ..hardware import check_stream, connect, resample

        if self.link is not None:
            try:
                self.link.status()  # still there? (an idle link may have been dropped)
            except HardwareError:
                self.link.close()
                self.link = None
        if self.link is None:
            self.link = connect(self.url)
        self.sets = resample(self.plan.joints, self.link.max_speed, self.rate_hz)
        check_stream(self.sets, self.link.limits, self.link.max_speed, self.rate_hz)
        self.progress.max = max(1, len(self.sets))
        return self.link

    def _prepare(self) -> bool:
        try:
            self._connect()
        except CylplanError as error:
            self.error = error
            self._say("refused" if self.link is not None else "failed",
                      f"{'refused' if self.link is not None else 'failed'}, nothing was sent: {error}")
            return False
        return True

    def dry_run(self) -> None:
        """Connect and check every set; send nothing, whatever the box says."""
        with self._lock:
            if self.state in _MOVING:
                self._say(self.state, f"{self.state}: a stream is running; the dry run waits until it ends")
                return
            if self.state == "e-stopped":
                self._estopped_text("Dry run refused: ")
                return
            self.error = None
            if self._prepare():
                self._say("dry run", dry_run_text(self._total, self.rate_hz, self.link.name))

    # ------------------------------------------------------------ stream
    def stream(self, wait: bool = False):
        """The Stream button: a dry run (box unticked) or a stream from set 0; returns the ``StreamRun`` when ``wait``."""
        with self._lock:
            if self.state in _MOVING:
                self._say(self.state, f"{self.state}: {self._done()} of {self._total} sets; one stream at a time, "
                          "so Stream is refused until this one ends (Stop or E-stop to end it)")
                return None
            if self.state == "e-stopped":
                self._say("e-stopped", f"e-stopped at set {self._done()} of {self._total}: the controller refuses "
                          "every set. Press Clear e-stop first, then tick the box again")
                return None
            self.error = None
            if not self._prepare():
                return None
            if not self.workspace_clear.value:
                self._say("dry run", dry_run_text(self._total, self.rate_hz, self.link.name))
                return None
            self._launch(resume_from=None)
        return self._wait(wait)

    start = stream  # the name of earlier versions

    def _launch(self, resume_from) -> None:
        from ..hardware import StreamRun

        if resume_from is None:
            self.run = StreamRun()
            self.progress.value = 0
        state = "approaching" if resume_from is None else "streaming"
        self._say(state, f"{state}: moving to the first set slowly" if resume_from is None else
                  f"streaming: resuming at set {resume_from} of {self._total}")
        self._thread = threading.Thread(target=self._run, args=(resume_from,), daemon=True)
        self._thread.start()

    def _wait(self, wait: bool):
        if wait and self._thread is not None:
            self._thread.join()
        return self.run if wait and self._thread is not None else None

    def _progress(self, done) -> None:
        now = time.monotonic()
        if done is None or (now - self._last_shown < 0.1 and done < self._total - (self.run.start if self.run else 0)):
            return
        self._last_shown = now
        k = self._done()
        self.progress.value = min(k, self.progress.max)
        if self.state == "streaming":
            self._say("streaming", f"streaming: {k} of {self._total} sets acknowledged")

    def _run(self, resume_from) -> None:
        link = self.link
        try:
            if resume_from is None:
                self._phase = "approach"
                approach = link.approach(self.sets[0], rate_hz=self.rate_hz, progress=False)
                if approach.status != "completed":
                    self._ended(approach.status)
                    return
                self._phase = "stream"
                with self._lock:
                    if self.state == "approaching":
                        self._say("streaming", f"streaming: 0 of {self._total} sets acknowledged")
                run = link.stream(self.sets, rate_hz=self.rate_hz, progress=self._progress, run=self.run)
            else:
                self._phase = "stream"
                run = link.stream(self.sets, rate_hz=self.rate_hz, start=resume_from, progress=self._progress,
                                  run=self.run)
            self.run = run
            self._ended(run.status)
        except CylplanError as error:
            self.error = error
            self._ended("failed", str(error))

    def _ended(self, status: str, reason: str = "") -> None:
        with self._lock:
            k, n = self._done(), self._total
            self.progress.value = min(k, self.progress.max)
            if self.state == "e-stopped" or status == "estopped":
                self._estopped_text()
            elif status == "completed":
                self._say("completed", f"completed: {k} of {n} sets acknowledged")
            elif status == "stopped":
                self._say("stopped", f"stopped at set {k} of {n} (Stop): the arm settles on the last set. "
                          "Stream starts again from set 0")
            else:
                self._say("failed", f"failed at set {k} of {n}: {reason}")

    # ----------------------------------------------------------- buttons
    def pause(self) -> None:
        with self._lock:
            if self.state not in ("approaching", "streaming"):
                self._say(self.state, f"{self.state}: nothing to pause")
                return
            self._paused_from = self.state
            self.link.pause()
            self._say("paused", f"paused at set {self._done()} of {self._total}: press Resume to continue, "
                      "Stop to end")

    def resume(self, wait: bool = False):
        """Continue a paused stream, or (box ticked again) one stopped by an e-stop that was cleared."""
        with self._lock:
            if self.state == "paused":
                self.link.resume()
                state = self._paused_from
                self._say(state, f"{state}: {self._done()} of {self._total} sets acknowledged")
                return self._wait(wait)
            if self.state == "e-stopped":
                self._estopped_text("Resume refused: ")
                return None
            if self.state != "e-stop cleared":
                self._say(self.state, f"{self.state}: nothing to resume" +
                          (" (press Stream to start)" if self.state not in _MOVING else ""))
                return None
            if not self.workspace_clear.value:
                self._say("e-stop cleared", f"e-stop cleared, stream held at set {self._done()} of {self._total}: "
                          "tick \"the arm's workspace is clear\" again, then press Resume")
                return None
            self._launch(resume_from=None if self._phase == "approach" else self._done())
        return self._wait(wait)

    def stop(self) -> None:
        with self._lock:
            if self.state not in _MOVING:
                self._say(self.state, f"{self.state}: nothing to stop")
                return
            self.link.stop()

    def _estopped_text(self, prefix: str = "") -> None:
        self._say("e-stopped", estopped_text(self._done(), self._total, prefix))

    def estop(self) -> None:
        """The E-stop button: works in any state, from any thread; unticks the box."""
        self.workspace_clear.value = False
        if self.link is None:
            self._say(self.state, f"{self.state}: not connected, nothing is moving (E-stop sent nothing)")
            return
        try:
            self.link.estop()
        except HardwareError as error:
            self.error = error
            with self._lock:
                self._say("e-stopped", f"e-stop could not be confirmed: {error}. USE THE ARM'S OWN E-STOP")
            return
        with self._lock:
            self._estopped_text()

    def clear_estop(self) -> None:
        """Clear e-stop: the controller accepts sets again; the box stays unticked until ticked again."""
        with self._lock:
            if self.state != "e-stopped":
                self._say(self.state, f"{self.state}: not e-stopped, nothing to clear")
                return
        if self._thread is not None:
            self._thread.join(timeout=10)
        try:
            self.link.clear_estop()
        except HardwareError as error:
            self.error = error
            self._say("e-stopped", f"e-stopped: clearing failed: {error}")
            return
        try:
            rehomed = self.link.status()["last"] == -1 and self._done() > 0
        except HardwareError:
            rehomed = False
        with self._lock:
            self.workspace_clear.value = False
            if rehomed:  # PROTOCOL.md, Homing: steppers stopped at speed may have lost steps
                self._say("e-stop cleared", "e-stop cleared: the controller homed its joints again (they may have "
                          "lost steps in the e-stop), so the arm is at home and the stream starts over: tick \"the "
                          "arm's workspace is clear\" again, then press Stream")
                return
            self._say("e-stop cleared", f"e-stop cleared, stream held at set {self._done()} of {self._total}: tick "
                      "\"the arm's workspace is clear\" again, then press Resume to continue or Stream to start over")

    # ------------------------------------------------------------ figure
    def figure(self):
        """Commanded against measured joints once a stream has run; until then the commanded path alone."""
        return stream_figure(self.plan, self.sets, self.run, self.rate_hz)

    def close(self) -> None:
        """Stop any stream, wait for it, close the link (and the emulator it started)."""
        if self.link is not None and self.state in _MOVING:
            with contextlib.suppress(HardwareError):  # a link already lost has nothing to stop
                self.link.stop()
        if self._thread is not None:
            self._thread.join(timeout=10)
        if self.link is not None:
            self.link.close()
            self.link = None
