"""Small timing helpers shared by the benchmark scripts: best of several repeats, ratios in one run."""

from __future__ import annotations

import os
import time

#: Under the test switch (``CYLPLAN_RUNNING_AS_TEST=1``) every benchmark runs the same steps on less work, so
#: ``tests/test_benchmarks.py`` can run ``benchmarks/run.py`` as ``make bench`` does; its figures then mean nothing.
SHORT = os.environ.get("CYLPLAN_RUNNING_AS_TEST") == "1"


def sized(full: int, short: int) -> int:
    """``full`` for a measurement, ``short`` under the test switch."""
    return short if SHORT else full


def best_time(function, repeats: int = 7, number: int = 1) -> float:
    """Best wall time of ``number`` calls, over ``repeats`` runs, per call, in seconds."""
    repeats, number = sized(repeats, 1), sized(number, 1)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            function()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def row(name: str, seconds: float, baseline: float | None = None, unit: str = "ns", scale: float = 1e9) -> str:
    ratio = f"{seconds / baseline:8.2f}x baseline" if baseline else ""
    return f"  {name:<44s} {seconds * scale:12.1f} {unit}  {ratio}"
