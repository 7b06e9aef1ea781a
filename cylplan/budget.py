"""The planner's time budget: CPU seconds of the planning thread, and a flag the caller may raise to cancel.

A plan's clock is the CPU time of the thread that plans (``time.thread_time``),
not the wall clock: a busy machine, or a kernel serving other cells, slows a
plan down without using up its budget. Nor does Python's collection of the
oldest objects (generation 2), which runs in whichever thread's allocation set
it off and goes through the whole heap: in a kernel that has kept many objects
it can take longer than a plan's whole budget, and it is the other cells' cost.
Reading the clock is a system call (about 1 µs), so ``Budget.spent`` reads it on
every 8th call only; callers ask once per field step, bridge iteration or
shortcut line, so a plan overruns its budget by at most a few of those.
"""

from __future__ import annotations

import gc
import math
import threading
import time

#: Calls to ``Budget.spent`` between two readings of the clock.
CLOCK_STRIDE = 8
#: The share of the budget the search may spend: the rest is kept for what follows it (the joint solve, the
#: last guard over the path), so that the whole plan ends within its budget.
SEARCH_SHARE = 0.9

#: CPU seconds each thread (by ``threading.get_ident``) has spent in collections of generation 2, and when
#: the one under way in it began.
_COLLECTING: dict[int, float] = {}
_COLLECTED: dict[int, float] = {}


def _time_full_collections(phase: str, info: dict) -> None:
    """A ``gc.callbacks`` entry: adds each generation-2 collection's CPU time to its thread's total."""
    if info.get("generation") != 2:
        return
    thread = threading.get_ident()
    if phase == "start":
        _COLLECTING[thread] = time.thread_time()
    elif thread in _COLLECTING:
        _COLLECTED[thread] = _COLLECTED.get(thread, 0.0) + time.thread_time() - _COLLECTING.pop(thread)


gc.callbacks.append(_time_full_collections)


def plan_clock() -> float:
    """The planning thread's CPU seconds, less those its generation-2 collections took."""
    return time.thread_time() - _COLLECTED.get(threading.get_ident(), 0.0)


class Budget:
    """When a run must stop: ``seconds`` of the thread's CPU time from now (``plan_clock``), or as soon as
    ``cancel`` is set.

    The search stops at ``SEARCH_SHARE`` of ``seconds``, leaving the rest to finish the plan.

    ``cancel`` is anything with an ``is_set()`` method (a ``threading.Event``),
    or None. ``reason`` is "" while the run may go on, then "time" or "cancelled".
    """

    def __init__(self, seconds: float, cancel: object = None):
        self.seconds: float = seconds
        self.started: float = plan_clock()
        self.until: float = self.started + SEARCH_SHARE * seconds if math.isfinite(seconds) else math.inf
        self.cancel: object = cancel
        self.calls: int = 0
        self.reason: str = ""

    def spent(self) -> bool:
        """True once the budget has run out or the caller has cancelled (and from then on)."""
        if self.reason:
            return True
        self.calls += 1
        if self.calls % CLOCK_STRIDE:
            return False
        if self.cancel is not None and self.cancel.is_set():  # type: ignore[attr-defined]
            self.reason = "cancelled"
        elif plan_clock() >= self.until:
            self.reason = "time"
        return bool(self.reason)

    def used(self) -> float:
        """CPU seconds of the thread since the budget started (``plan_clock``)."""
        return plan_clock() - self.started

    def why(self, where: str) -> str:
        """The message of a run stopped by this budget, ``where`` saying how far it had got."""
        if self.reason == "cancelled":
            return f"cancelled by the caller {where}"
        return f"the time budget ({self.seconds:g} s of CPU) ran out {where}"
