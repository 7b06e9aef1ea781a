"""`make bench`: every benchmark, each compared with a baseline measured in the same run."""

from __future__ import annotations

import os
import pathlib
import platform
import sys

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import bench_kinematics  # noqa: E402
import bench_planner  # noqa: E402
import bench_viz  # noqa: E402
import bench_browser  # noqa: E402
import bench_streaming  # noqa: E402


def main() -> None:
    print(f"cylplan benchmarks on {platform.machine()} Python {platform.python_version()}, {os.cpu_count()} cores")
    for module in (bench_kinematics, bench_planner, bench_viz, bench_browser, bench_streaming):
        module.main()
        print()


if __name__ == "__main__":
    main()
