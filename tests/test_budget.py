"""The planner's time budget: thread CPU time, read every few calls, and a cancel flag."""

import threading
import time

from cylplan.budget import CLOCK_STRIDE, Budget


def busy(seconds: float) -> None:
    until = time.thread_time() + seconds
    while time.thread_time() < until:
        pass


def test_a_budget_runs_out_only_after_its_cpu_seconds_and_then_stays_spent():
    budget = Budget(0.02)
    assert not any(budget.spent() for _ in range(3 * CLOCK_STRIDE))
    busy(0.03)
    assert any(budget.spent() for _ in range(CLOCK_STRIDE)) and budget.reason == "time"
    assert budget.spent() and "0.02 s of CPU) ran out at step 3" in budget.why("at step 3")


def test_sleeping_uses_none_of_the_budget():
    budget = Budget(0.05)
    time.sleep(0.1)  # wall time passes, the thread's CPU time does not
    assert not any(budget.spent() for _ in range(2 * CLOCK_STRIDE)) and budget.used() < 0.05


def test_another_thread_s_work_is_not_counted():
    budget = Budget(0.05)
    worker = threading.Thread(target=busy, args=(0.1,))
    worker.start()
    worker.join()
    assert not any(budget.spent() for _ in range(2 * CLOCK_STRIDE))


def test_a_set_cancel_ends_the_budget_as_cancelled():
    cancel = threading.Event()
    budget = Budget(100.0, cancel)
    assert not any(budget.spent() for _ in range(2 * CLOCK_STRIDE))
    cancel.set()
    assert any(budget.spent() for _ in range(CLOCK_STRIDE)) and budget.reason == "cancelled"
    assert budget.why("at step 9") == "cancelled by the caller at step 9"
