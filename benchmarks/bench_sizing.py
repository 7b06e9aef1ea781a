"""`make sizing`: what one student costs a JupyterHub, and how N students share one machine.

Measured, not estimated, on the machine it runs on:

1. **The series, as JupyterLab runs it**: each notebook 00-09 in its own kernel (nbclient), the
   kernels kept alive as a student who never shuts one down leaves them. Per notebook: wall and
   CPU seconds of its kernel, its resident (RSS) and proportional (PSS) memory after it ran. Also
   one kernel that ran all ten in turn.
2. **The single-user server**: a JupyterLab server at rest, RSS and PSS.
3. **N students at once** (default 1, 5, 10, 20): N kernels each holding 07-planner's
   SceneEditor, every student dragging the goal slider nonstop for the same seconds, at the same
   time (the worst case: a class that all drags at once). The replan latency is measured in
   each kernel from the slider's new value to the replan drawn (``SceneEditor.settle``), as a
   browser's comm message would set it; the browser's round trip is not in it.

It prints the figures and the sizing table (memory guarantee and limit per user, students per
core), and writes them as JSON with ``--json``. ``CYLPLAN_RUNNING_AS_TEST=1`` is set in the
kernels so that 08-real-mode's stream really streams to the emulator, as a student who ticks the
box does.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import platform
import queue
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

import psutil

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.browser import end_process, free_port  # noqa: E402
NOTEBOOKS = sorted((ROOT / "notebooks").glob("0[0-9]-*.ipynb"))  # the series 00-09
MIB = 1024 * 1024
LATENCY_BUDGET = 0.25  # seconds: a p95 replan above this no longer feels like dragging

SETUP = """
import json, time
import cylplan
from cylplan.widgets import SceneEditor
editor = SceneEditor(cylplan.Scene.example("paper-six-obstacles"))
slider = editor.goal["y"]
start_y = slider.value
values = [start_y + d for d in (-60.0, -30.0, 0.0, 30.0, 60.0)]
for v in values:  # warm up: every goal once
    slider.value = v
    editor.settle()
"""

DRAG = """
while time.time() < {start!r}:
    time.sleep(0.001)
latencies, k = [], 0
while time.time() < {start!r} + {seconds!r}:
    k += 1
    slider.value = values[k % len(values)]
    t0 = time.perf_counter()
    editor.settle()
    latencies.append(time.perf_counter() - t0)
with open({out!r}, "w") as f:
    json.dump(latencies, f)
"""


def memory(pid: int) -> tuple[float, float]:
    """(RSS, PSS) of one process, MiB."""
    info = psutil.Process(pid).memory_full_info()
    return info.rss / MIB, info.pss / MIB


def cpu_seconds(pid: int) -> float:
    t = psutil.Process(pid).cpu_times()
    return t.user + t.system + t.children_user + t.children_system


def kernel_env() -> dict:
    return dict(os.environ, CYLPLAN_RUNNING_AS_TEST="1", MPLBACKEND="module://matplotlib_inline.backend_inline")


def start_kernel(cwd: pathlib.Path):
    from jupyter_client import KernelManager

    manager = KernelManager(kernel_name="python3")
    manager.start_kernel(cwd=str(cwd), env=kernel_env())
    client = manager.client()
    client.start_channels()
    client.wait_for_ready(timeout=120)
    return manager, client


def run_cells(client, nb, timeout: float = 300) -> None:
    """Execute every code cell of ``nb`` in ``client``'s kernel; raise on the first error."""
    for cell in nb.cells:
        if cell.cell_type != "code" or not cell.source.strip():
            continue
        reply = client.execute_interactive(cell.source, timeout=timeout, output_hook=lambda msg: None, store_history=True)
        if reply["content"]["status"] != "ok":
            raise RuntimeError(f"a cell failed: {reply['content'].get('ename')}: {reply['content'].get('evalue')}"
                               f"\n{cell.source[:300]}")


def series(workdir: pathlib.Path) -> dict:
    """Each notebook in its own kernel, all kept alive; then one kernel that runs all ten in turn."""
    import nbformat

    rows, kernels = [], []
    try:
        for path in NOTEBOOKS:
            nb = nbformat.read(path, as_version=4)
            manager, client = start_kernel(workdir)
            kernels.append((manager, client))
            pid = manager.provisioner.process.pid
            cpu0, t0 = cpu_seconds(pid), time.perf_counter()
            run_cells(client, nb)
            wall, cpu = time.perf_counter() - t0, cpu_seconds(pid) - cpu0
            rss, pss = memory(pid)
            rows.append({"notebook": path.stem, "wall_s": wall, "cpu_s": cpu, "rss_mib": rss, "pss_mib": pss})
            print(f"  {path.stem:<18s} wall {wall:6.1f} s  cpu {cpu:6.1f} s  RSS {rss:6.0f} MiB  PSS {pss:6.0f} MiB",
                  flush=True)
        pids = [m.provisioner.process.pid for m, _ in kernels]
        all_pss = sum(memory(pid)[1] for pid in pids)
    finally:
        for manager, client in kernels:
            client.stop_channels()
            manager.shutdown_kernel(now=True)
    manager, client = start_kernel(workdir)
    try:
        pid = manager.provisioner.process.pid
        cpu0 = cpu_seconds(pid)
        peak = 0.0
        for path in NOTEBOOKS:
            run_cells(client, nbformat.read(path, as_version=4))
            peak = max(peak, memory(pid)[0])
        one_rss, one_pss = memory(pid)
        one_cpu = cpu_seconds(pid) - cpu0
    finally:
        client.stop_channels()
        manager.shutdown_kernel(now=True)
    print(f"  ten kernels alive: PSS {all_pss:.0f} MiB in all; one kernel after all ten: RSS {one_rss:.0f} MiB, "
          f"PSS {one_pss:.0f} MiB (peak RSS {peak:.0f}), cpu {one_cpu:.1f} s", flush=True)
    return {"notebooks": rows, "ten_kernels_pss_mib": all_pss, "one_kernel_rss_mib": one_rss,
            "one_kernel_pss_mib": one_pss, "one_kernel_peak_rss_mib": peak, "one_kernel_cpu_s": one_cpu}


def server_memory(workdir: pathlib.Path) -> dict:
    """A JupyterLab server on 127.0.0.1 at rest, after serving /lab once: RSS and PSS."""
    port, token = free_port(), "sizing"
    command = [str(pathlib.Path(sys.executable).with_name("jupyter")), "lab", "--no-browser", "--ip=127.0.0.1",
               f"--port={port}", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={workdir}"]
    if os.geteuid() == 0:
        command.append("--allow-root")
    env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(workdir / ".runtime"))
    process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/lab?token={token}", timeout=5).read()
                break
            except OSError:
                if process.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("jupyter lab did not start") from None
                time.sleep(0.3)
        time.sleep(2.0)
        rss, pss = memory(process.pid)
    finally:
        end_process(process)
    print(f"  JupyterLab server at rest: RSS {rss:.0f} MiB, PSS {pss:.0f} MiB", flush=True)
    return {"rss_mib": rss, "pss_mib": pss}


def students(n: int, seconds: float, workdir: pathlib.Path) -> dict:
    """N kernels with a SceneEditor each, all dragging the goal at once for ``seconds``."""
    kernels = []
    try:
        for _ in range(n):
            kernels.append(start_kernel(workdir))
        for _, client in kernels:
            reply = client.execute_interactive(SETUP, timeout=300, output_hook=lambda msg: None)
            assert reply["content"]["status"] == "ok", reply["content"]
        start = time.time() + 2.0
        outs = [workdir / f"latency-{n}-{k}.json" for k in range(n)]
        ids = [client.execute(DRAG.format(start=start, seconds=seconds, out=str(out)))
               for (_, client), out in zip(kernels, outs)]
        psutil.cpu_percent(None)
        for (_, client), msg_id in zip(kernels, ids):
            while True:
                try:
                    reply = client.get_shell_msg(timeout=seconds + 120)
                except queue.Empty:
                    raise RuntimeError("a student's drag never finished") from None
                if reply["parent_header"].get("msg_id") == msg_id:
                    assert reply["content"]["status"] == "ok", reply["content"]
                    break
        busy = psutil.cpu_percent(None)
        latencies = [x for out in outs for x in json.loads(out.read_text())]
    finally:
        for manager, client in kernels:
            client.stop_channels()
            manager.shutdown_kernel(now=True)
    latencies.sort()
    p = lambda q: latencies[min(len(latencies) - 1, int(q * len(latencies)))]  # noqa: E731
    row = {"students": n, "replans": len(latencies), "replans_per_s": len(latencies) / seconds,
           "p50_ms": 1000 * statistics.median(latencies), "p95_ms": 1000 * p(0.95), "max_ms": 1000 * latencies[-1],
           "machine_cpu_percent": busy}
    print(f"  {n:3d} students: {row['replans']:5d} replans ({row['replans_per_s']:.0f}/s), p50 {row['p50_ms']:6.1f} ms,"
          f" p95 {row['p95_ms']:6.1f} ms, max {row['max_ms']:6.0f} ms; machine CPU {busy:.0f} %", flush=True)
    return row


def round_up(mib: float, step: int) -> int:
    return int(math.ceil(mib / step) * step)


def sizing(figures: dict) -> dict:
    """The Hub administrator's figures, from the measurements (the rules are printed with them)."""
    server = figures["server"]
    kernels = sorted((r["pss_mib"] for r in figures["series"]["notebooks"]), reverse=True)
    guarantee = round_up(server["pss_mib"] + kernels[0] + kernels[1], 64)
    limit = round_up(server["rss_mib"] + figures["series"]["ten_kernels_pss_mib"], 128)
    cores = os.cpu_count() or 1
    fine = [r["students"] for r in figures["students"] if r["p95_ms"] <= 1000 * LATENCY_BUDGET]
    per_core = (max(fine) / cores) if fine else 0.0
    return {"memory_guarantee_mib": guarantee, "memory_limit_mib": limit, "students_per_core": per_core,
            "cores": cores, "lower_bound": bool(fine) and max(fine) == max(r["students"] for r in figures["students"])}


def table(figures: dict) -> str:
    s, size = figures["series"], figures["sizing"]
    cpu_series = sum(r["cpu_s"] for r in s["notebooks"])
    per_notebook = ", ".join(f"{r['notebook'][:2]}: {r['cpu_s']:.1f}" for r in s["notebooks"])
    lines = [f"| figure (2 cores shared with other work: load average {figures['machine']['load_average_before']:.1f}"
             " before the run) | measured |", "|---|---|",
             f"| single-user server (JupyterLab) at rest | RSS {figures['server']['rss_mib']:.0f} MiB, "
             f"PSS {figures['server']['pss_mib']:.0f} MiB |",
             "| one notebook's kernel after it ran (smallest to largest) | "
             f"PSS {min(r['pss_mib'] for r in s['notebooks']):.0f}-{max(r['pss_mib'] for r in s['notebooks']):.0f} MiB, "
             f"RSS {min(r['rss_mib'] for r in s['notebooks']):.0f}-{max(r['rss_mib'] for r in s['notebooks']):.0f} MiB |",
             f"| the ten kernels of 00-09 left running | PSS {s['ten_kernels_pss_mib']:.0f} MiB in all |",
             f"| one kernel that ran all of 00-09 | RSS {s['one_kernel_rss_mib']:.0f} MiB, "
             f"PSS {s['one_kernel_pss_mib']:.0f} MiB |",
             f"| CPU for the whole series 00-09 | {cpu_series:.0f} s "
             f"({per_notebook}) |"]
    for r in figures["students"]:
        lines.append(f"| {r['students']} student{'s' if r['students'] > 1 else ''} dragging the SceneEditor's goal"
                     f" at once | replan p50 {r['p50_ms']:.0f} ms, p95 {r['p95_ms']:.0f} ms, max {r['max_ms']:.0f} ms"
                     f" ({r['replans_per_s']:.0f} replans/s, machine CPU {r['machine_cpu_percent']:.0f} %) |")
    lines += [f"| **memory guarantee per user** | **{size['memory_guarantee_mib']} MiB** (server PSS + the two "
              "largest kernels' PSS, rounded up to 64 MiB) |",
              f"| **memory limit per user** | **{size['memory_limit_mib']} MiB** (server RSS + all ten kernels' PSS, "
              "rounded up to 128 MiB) |",
              f"| **students per core** | **{size['students_per_core']:g}**{' or more' if size.get('lower_bound') else ''}"
              f" (the most students tested whose p95 replan stays under {LATENCY_BUDGET * 1000:.0f} ms while all drag"
              f" at once, per core of {size['cores']}) |"]
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--students", default="1,5,10,20", help="comma-separated numbers of simultaneous students")
    parser.add_argument("--seconds", type=float, default=10.0, help="how long every student drags (s)")
    parser.add_argument("--json", type=pathlib.Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    counts = [int(x) for x in args.students.split(",")]
    print(f"cylplan sizing on {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average before {os.getloadavg()[0]:.1f}", flush=True)
    with tempfile.TemporaryDirectory(prefix="cylplan-sizing-") as tmp:
        workdir = pathlib.Path(tmp)
        for path in NOTEBOOKS:
            shutil.copy(path, workdir / path.name)
        figures = {"machine": {"cores": os.cpu_count(), "python": platform.python_version(),
                               "load_average_before": os.getloadavg()[0]}}
        print("The series, one kernel per notebook:", flush=True)
        figures["series"] = series(workdir)
        figures["server"] = server_memory(workdir)
        print(f"Students dragging at once, {args.seconds:g} s each:", flush=True)
        figures["students"] = [students(n, args.seconds, workdir) for n in counts]
    figures["sizing"] = sizing(figures)
    print()
    print(table(figures))
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")


if __name__ == "__main__":
    main()
