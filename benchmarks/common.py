"""Small timing helpers shared by the benchmark scripts: best of several repeats, ratios in one run."""

from __future__ import annotations

import time


def best_time(function, repeats: int = 7, number: int = 1) -> float:
    """Best wall time of ``number`` calls, over ``repeats`` runs, per call, in seconds."""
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
