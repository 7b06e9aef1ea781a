"""The planner's time budget: CPU seconds of the planning thread, and a flag the caller may raise to cancel.

A plan's clock is the CPU time of the thread that plans (``time.thread_time``),
not the wall clock: a busy machine, or a kernel serving other cells, slows a
plan down without using up its budget. Reading that clock is a system call
(about 1 µs), so ``Budget.spent`` reads it on every 8th call only; callers ask
once per field step, bridge iteration or shortcut line, so a plan overruns its
budget by at most a few of those.
"""

from __future__ import annotations

import math
import time

#: Calls to ``Budget.spent`` between two readings of the clock.
CLOCK_STRIDE = 8
#: The share of the budget the search may spend: the rest is kept for what follows it (the joint solve, the
#: last guard over the path), so that the whole plan ends within its budget.
SEARCH_SHARE = 0.9


class Budget:
    """When a run must stop: ``seconds`` of the thread's CPU time from now, or as soon as ``cancel`` is set.

    The search stops at ``SEARCH_SHARE`` of ``seconds``, leaving the rest to finish the plan.

    ``cancel`` is anything with an ``is_set()`` method (a ``threading.Event``),
    or None. ``reason`` is "" while the run may go on, then "time" or "cancelled".
    """

    def __init__(self, seconds: float, cancel: object = None):
        self.seconds: float = seconds
        self.started: float = time.thread_time()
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
        elif time.thread_time() >= self.until:
            self.reason = "time"
        return bool(self.reason)

    def used(self) -> float:
        """CPU seconds of the thread since the budget started."""
        return time.thread_time() - self.started

    def why(self, where: str) -> str:
        """The message of a run stopped by this budget, ``where`` saying how far it had got."""
        if self.reason == "cancelled":
            return f"cancelled by the caller {where}"
        return f"the time budget ({self.seconds:g} s of CPU) ran out {where}"
