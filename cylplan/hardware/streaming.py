"""The real mode's stream (§6): joint sets sent in order at a rate, each acknowledged before the next.

``run_stream`` is ``Link.stream``'s loop: it opens the stream (``BEG``) or
resumes it after the controller's own last set, keeps the schedule (a pause
restarts it), and sends each set with its own resends (``_send_set``: an ACK
of that set to any attempt answers it; ``NAK,estop`` or an EST seen while
e-stopping ends the stream). ``stop``, ``pause`` and ``estop`` from another
thread take effect before the next set. A lost link raises ``HardwareError``
whose ``last_acknowledged`` says where to resume. The wire below it
(``wire``) knows nothing of streams; the ``Link`` above it owns the
controller's state and the stream's controls.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..errors import HardwareError
from . import protocol as p
from .stream_sets import StreamRun
from .wire import Malformed, ints, parse_nak


def run_stream(link, q, rate_hz, start, progress, run) -> StreamRun:
    run = run or StreamRun(start=start)
    run.to("running")
    run.began = run.began or time.monotonic()
    link._stop.clear()
    link._pause.clear()
    if link.estopped_on_device():
        raise HardwareError(f"the controller is e-stopped ({link.estop_reason()}): call link.clear_estop() first",
                            run.last_acknowledged)
    link._estop.clear()
    start = _begin(link, q, start, run)
    bar = progress_reporter(progress, len(q) - start)
    link._streaming = True
    began = time.monotonic()
    try:
        for k in range(start, len(q)):
            while link._pause.is_set() and not link._halted():
                link._wake.wait(0.05)
                link._wake.clear()
                began = time.monotonic() - (k - start) / rate_hz  # the schedule restarts after a pause
            _wait_until(link, began + (k - start) / rate_hz)
            if link._halted():
                break
            try:
                _send_set(link, k, q[k], run)
            except HardwareError as error:
                if error.last_acknowledged is not None:
                    raise
                raise HardwareError(f"{error}; last acknowledged set: {run.last_acknowledged}. Resume with "
                                    f"stream(joints, start={run.last_acknowledged + 1})",
                                    last_acknowledged=run.last_acknowledged) from None
            if run.status == "estopped" or run.last_acknowledged != k:
                break  # e-stopped, or stopped while set k was being resent: it was not acknowledged
            bar(k - start + 1)
        else:
            run.to("completed")
            return run
        if link._estop.is_set() or run.status == "estopped":
            run.to("estopped")
            link._streaming = False
            link.request("EST", parse=link._last_of)  # make sure the controller heard it
        else:
            run.to("stopped")
        return run
    finally:
        link._streaming = False
        bar(None)

def _begin(link, q: np.ndarray, start: int, run: StreamRun) -> int:
    """Open a new stream (start 0), or resume one after the controller's own last set."""
    if start == 0:
        def parse(frame):
            if ints(frame, 1) != [-1]:
                raise Malformed(f"BEG,{frame.fields[0]}: a new stream's last index is -1")
        link.request("BEG", parse=parse)
        run.last_acknowledged = -1
        return 0
    last = link.status()["last"]
    if last < start - 1 or last >= len(q):
        raise HardwareError(f"cannot resume at set {start}: the controller's last set is {last}; "
                            "start the stream again from 0", last_acknowledged=last)
    run.last_acknowledged = max(run.last_acknowledged, last)
    return last + 1  # sets up to `last` were executed even if their ACK was lost

def _send_set(link, k: int, q_k: np.ndarray, run: StreamRun) -> None:
    wire = p.joints_to_wire(q_k)
    damaged = late = silent = 0
    malformed = None
    began = time.monotonic()
    sent: dict[int, float] = {}  # every attempt sends set k: an ACK of k to any of them is the answer
    for attempt in range(link.retries):
        if link._halted():
            return  # stop or e-stop while this set was being resent: the caller reports it
        if attempt:
            run.retries += 1
        seq = link.wire.next_seq()
        sent[seq] = time.monotonic()
        link.wire.write(p.encode(seq, "SET", k, *wire))
        deadline = time.monotonic() + link.window(late)
        while True:
            frame = link.wire.read_frame(deadline)
            if frame is None:
                late, silent = (late + 1, silent) if link.wire.partial else (late, silent + 1)
                break
            if frame == "damaged":
                damaged += 1
                break
            if frame.type == "EST" and link._estop.is_set():
                run.to("estopped")
                return
            if frame.seq not in sent:
                continue  # a late reply to an earlier set
            try:
                if frame.type == "ACK":
                    v = ints(frame, 5)
                    if v[0] != k:
                        raise Malformed(f"ACK of set {v[0]} in reply to set {k}")
                    link.wire.measured(sent[frame.seq])
                    link.wire.attempt_failed(False, f"set {k}", run)
                    run.last_acknowledged = k
                    run.log.append((k, q_k.copy(), np.array(p.joints_from_wire(v[1:5])),
                                    time.monotonic() - run.began))
                    return
                if frame.type == "NAK":
                    reason = parse_nak(frame)
                    if reason == "estop":
                        run.to("estopped")
                        return
                    if reason == "checksum":
                        damaged += 1
                        break  # damaged on the way: send again at once
                    link.wire.refused(f"set {k}", reason, run.last_acknowledged)
                raise Malformed(f"{frame.type} in reply to SET")
            except Malformed as error:
                malformed = str(error)
                damaged += 1
                break
        link.wire.attempt_failed(True, f"set {k}", run)
    waited = time.monotonic() - began
    why = (f"the line is too noisy for the protocol: {damaged} of {link.retries} replies damaged"
           if damaged else f"the controller stopped answering: no answer in {waited:.1f} s")
    detail = f" (last bad reply: {malformed})" if malformed else ""
    raise HardwareError(f"{why} at set {k} ({damaged} damaged, {silent + late} unanswered in {link.retries} "
                        "attempts)"
                        f"{detail}; last acknowledged set: {run.last_acknowledged}. Resume with "
                        f"stream(joints, start={run.last_acknowledged + 1})",
                        last_acknowledged=run.last_acknowledged)


def _wait_until(link, due: float) -> None:
    """Sleep until ``due`` or until stop/e-stop, whichever comes first."""
    while not link._halted():
        remaining = due - time.monotonic()
        if remaining <= 0:
            return
        link._wake.wait(min(remaining, 0.05))
        link._wake.clear()


def progress_reporter(progress, total: int):
    """A progress callback: an ipywidgets bar in a notebook, text on stderr elsewhere, or nothing."""
    if progress is False or total <= 0:
        return lambda done: None
    if callable(progress):
        return progress
    try:
        from IPython import get_ipython

        in_kernel = get_ipython() is not None and "IPKernelApp" in get_ipython().config
    except ImportError:
        in_kernel = False
    if in_kernel:
        import ipywidgets as widgets
        from IPython.display import display

        bar = widgets.IntProgress(value=0, min=0, max=total, description="streaming")
        display(bar)

        def update(done):
            if done is not None:
                bar.value = done
        return update
    marks = {int(total * f / 10) for f in range(1, 11)}

    def text(done):
        if done in marks:
            print(f"streamed {done}/{total} sets", file=sys.stderr)
    return text
