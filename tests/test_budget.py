"""The planner's time budget: thread CPU time, read every few calls, and a cancel flag."""

import gc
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


def collected_seconds() -> float:
    """Thread CPU seconds of one generation-2 collection."""
    began = time.thread_time()
    gc.collect()
    return time.thread_time() - began


def heap_collected_in_more_than(seconds: float) -> list:
    """Lists kept on the heap (as by a kernel that has kept much) until one full collection of it takes more
    than ``seconds`` of CPU here: a million take about 0.1 s on these machines."""
    kept: list = []
    while len(kept) < 16_000_000:
        kept.extend([i] for i in range(max(500_000, len(kept))))
        if collected_seconds() > seconds:
            return kept
    raise AssertionError(f"no heap of 16 million lists took {seconds} s to collect: the test shows nothing here")


def test_a_full_collection_of_the_heap_uses_none_of_the_budget():
    """Python collects its oldest objects in whichever thread's allocation set it off: in a kernel that has
    kept many objects that takes longer than a plan, and it is not the plan's work."""
    kept = heap_collected_in_more_than(0.04)
    budget = Budget(0.02)
    assert collected_seconds() > 0.02
    assert not any(budget.spent() for _ in range(2 * CLOCK_STRIDE)) and budget.used() < 0.02
    busy(0.03)  # the thread's own work still counts
    assert any(budget.spent() for _ in range(CLOCK_STRIDE)) and budget.reason == "time"
    del kept


def test_a_plan_during_which_the_heap_is_collected_keeps_its_whole_budget():
    import cylplan

    scene = cylplan.Scene.example("paper-six-obstacles")
    params = cylplan.PlannerParams(time_budget=0.05)
    kept = heap_collected_in_more_than(0.1)

    class CollectsOnce:
        """The plan's cancel flag, asked between steps: the first time, the heap is collected."""
        took = 0.0

        def is_set(self) -> bool:
            if not self.took:
                self.took = collected_seconds()
            return False

    cancel = CollectsOnce()
    result = cylplan.plan(scene, params=params, cancel=cancel)
    assert cancel.took > 0.05 and result.status is cylplan.Status.REACHED, (cancel.took, result.message)
    assert result.cpu_seconds < 0.05
    del kept
