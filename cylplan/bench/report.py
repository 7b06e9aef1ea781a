"""The benchmark's outputs: report.json (the issue's schema), checks.json, report.md and PNG plots.

report.json holds exactly ``{"machine": {...}, "results": [...]}``; the
targets, the completeness check, the replan check and the run's settings go
to checks.json and report.md. Figures are ``matplotlib.figure.Figure``
objects (no pyplot), as in ``cylplan.viz.figures``.
"""

from __future__ import annotations

import io
import json
import pathlib
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from ..errors import FieldError
from . import planners as planner_set
from .rrt_connect import INSTALL_HINT

RESULT_KEYS = ("planner", "set", "scenes", "reached", "verify_failures", "outcomes", "time_median_ms",
               "time_p95_ms", "cpu_median_ms", "cpu_p99_ms", "cpu_max_ms", "length_ratio_median", "length_ratio_p95",
               "min_clearance_mm")
COLOURS = {"paper": "#9467bd", "field-no-escape": "#ff7f0e", "corrected": "#2ca02c", "khatib": "#8c564b",
           "rrt-connect-default": "#7f7f7f", "rrt-connect-strict": "#1f77b4"}


def report_json(machine: dict, results: list[dict]) -> dict:
    return {"machine": machine, "results": [{k: row[k] for k in RESULT_KEYS} for row in results]}


#: The files ``write`` puts in its folder.
OUTPUT_NAMES = ("report.json", "checks.json", "atlas.json", "report.md", "success.png", "times.png", "lengths.png",
                "atlas.png")


def check_folder(out, field_name: str = "out") -> None:
    """Refuse, before a run, a folder ``write`` could not write into (or a link, device or FIFO in it)."""
    from ..files import check_output_folder, check_output_path

    out = check_output_folder(out, field_name, create=False)
    if out.is_dir():
        for name in OUTPUT_NAMES:
            check_output_path(out / name, f"{field_name} ({name})")


def write(run, out, label: str = "", atlas=None, field_name: str = "out") -> list[pathlib.Path]:
    """Write every output of ``run`` (a ``runner.BenchRun``) into folder ``out``; returns the paths.

    Each file is written as ``plan --out`` writes: atomically, to a new name or a regular file only (a
    symbolic link, device or FIFO in the folder is refused with a ``PathError`` naming ``field_name``).
    """
    from ..files import check_output_folder, check_output_path, write_bytes_file, write_text_file

    out = check_output_folder(out, field_name)
    files = {"report.json": json.dumps(report_json(run.machine, run.results), indent=1) + "\n",
             "checks.json": json.dumps(run.checks, indent=1, default=str) + "\n"}
    figures = {"success.png": success_figure(run.results), "times.png": time_figure(run.results),
               "lengths.png": length_figure(run.results)}
    if atlas is not None:
        from .atlas import atlas_figure

        figures["atlas.png"] = atlas_figure(atlas)
        files["atlas.json"] = json.dumps(atlas.to_dict()) + "\n"
    files["report.md"] = markdown(run.machine, run.results, run.checks, label, atlas is not None)
    for name in [*files, *figures]:  # every target checked before any is written
        check_output_path(out / name, f"{field_name} ({name})")
    written = []
    for name, figure in figures.items():
        picture = io.BytesIO()
        figure.savefig(picture, format="png", dpi=100, bbox_inches="tight")
        written.append(write_bytes_file(out / name, picture.getvalue(), f"{field_name} ({name})"))
    for name, text in files.items():
        written.append(write_text_file(out / name, text, f"{field_name} ({name})"))
    return written


def load(folder) -> tuple[dict, dict]:
    """(report.json, checks.json) of a written report."""
    folder = pathlib.Path(folder)
    return (json.loads((folder / "report.json").read_text()), json.loads((folder / "checks.json").read_text()))


# ---------------------------------------------------------------- tables
def _cell(value, unit: str = "") -> str:
    return "–" if value is None else f"{value:g}{unit}" if isinstance(value, (int, float)) else str(value)


def _installed(row: dict) -> bool:
    return planner_set.NOT_INSTALLED not in row["outcomes"]


def results_table(results: list[dict]) -> str:
    """One markdown row per planner and set."""
    lines = ["| set | planner | scenes | reached | verify failures | time median / p95 ms "
             "| CPU median / p99 / max ms | length ratio median / p95 | min clearance mm | outcomes |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in results:
        if not _installed(r):
            lines.append(f"| {r['set']} | {r['planner']} | {r['scenes']} | not installed | | | | | | |")
            continue
        cpu = " / ".join(_cell(r.get(k)) for k in ("cpu_median_ms", "cpu_p99_ms", "cpu_max_ms"))
        outcomes = ", ".join(f"{k} {v}" for k, v in r["outcomes"].items())
        lines.append(f"| {r['set']} | {r['planner']} | {r['scenes']} | {r['reached']} "
                     f"({100 * r['reached'] / r['scenes']:.0f} %) | {r['verify_failures']} "
                     f"| {_cell(r['time_median_ms'])} / {_cell(r['time_p95_ms'])} | {cpu} "
                     f"| {_cell(r['length_ratio_median'])} / {_cell(r['length_ratio_p95'])} "
                     f"| {_cell(r['min_clearance_mm'])} | {outcomes} |")
    return "\n".join(lines)


def headline_table(results: list[dict]) -> str:
    """Reached (%) per planner (rows) and set (columns), verify failures in brackets when any."""
    sets = list(dict.fromkeys(r["set"] for r in results))
    names = list(dict.fromkeys(r["planner"] for r in results))
    by = {(r["planner"], r["set"]): r for r in results}
    lines = ["| planner | " + " | ".join(sets) + " |", "|---|" + "---:|" * len(sets)]
    for name in names:
        cells = []
        for s in sets:
            r = by.get((name, s))
            if r is None:
                cells.append("")
            elif not _installed(r):
                cells.append("not installed")
            else:
                fail = f" ({r['verify_failures']} unsafe)" if r["verify_failures"] else ""
                cells.append(f"{100 * r['reached'] / r['scenes']:.1f} %{fail}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def targets_table(targets: list[dict]) -> str:
    lines = ["| target | holds | detail |", "|---|---|---|"]
    for t in targets:
        holds = {True: "yes", False: "**no**", None: "not judged"}[t["holds"]]
        lines.append(f"| {t['target']} | {holds} | {t['detail']} |")
    return "\n".join(lines)


def markdown(machine: dict, results: list[dict], checks: dict, label: str = "", atlas: bool = False) -> str:
    counts = ", ".join(f"{k} {v}" for k, v in machine.get("scene_counts", {}).items())
    estimate = checks.get("estimate", {})
    replan = checks.get("replan", {})
    completeness = checks.get("completeness") or {}
    khatib = checks.get("khatib", {})
    parts = [
        f"# cylplan benchmark{' — ' + label if label else ''}",
        "",
        f"Scene counts: {counts}. Machine: {machine.get('platform')}, {machine.get('cpus')} CPUs, "
        f"{machine.get('workers')} worker processes, Python {machine.get('python')}, OMPL "
        f"{machine.get('ompl')}, planner {machine.get('cylplan_kernel')}; {machine.get('date')}. "
        f"This run took {checks.get('wall_seconds')} s; the full run is estimated at "
        f"{estimate.get('sweep_minutes')} min of sweep plus at most "
        f"{estimate.get('completeness_minutes_at_most')} min of completeness check on "
        f"{estimate.get('workers')} workers.",
        "",
        "Every path of every planner is judged by `cylplan.verify`: *reached* is a safe path joining "
        "the scene's start to its goal; a *verify failure* is a returned path that is unsafe (a collision, "
        "or a joint set beyond the limits or outside W), whatever its status. Times are the planner's own "
        "(verify excluded); length ratios are over reached plans, along the returned task-space points "
        "(RRT-Connect's path interpolated to 2 mm of body motion first).",
        "",
        "## Reached, per planner and set",
        "",
        headline_table(results),
        "",
        "## Targets of issue #13",
        "",
        targets_table(checks.get("targets", [])),
        "",
        "## All measures",
        "",
        results_table(results),
        "",
        "![reached per set](success.png)",
        "",
        "![plan times](times.png)",
        "",
        "![path length over straight line](lengths.png)",
        "",
        "## Completeness check",
        "",
        f"Scenes the corrected planner fails: {len(completeness.get('failed_scenes', []))}"
        + (": " + ", ".join(completeness["failed_scenes"]) if completeness.get("failed_scenes") else "") + ".",
        "",
        ("RRT-Connect at cylplan's margins (strict resolution), seeds "
         f"{completeness.get('seeds')}, {completeness.get('time_limit_s')} s each, solves: "
         + (", ".join(completeness["solved_by_rrt"]) or "none") + " (each one a target failure)."
         if completeness.get("solved_by_rrt") is not None else
         completeness.get("note", "Not run.")),
        "",
        "## The interactive replan",
        "",
        f"`{replan.get('scene')}`, corrected planner: median {replan.get('time_median_ms')} ms "
        f"(max {replan.get('time_max_ms')} ms) over {replan.get('replans')} replans, status "
        f"{replan.get('status')}; the end effector's z reverses direction {replan.get('vertical_reversals')} "
        "times by more than 1 mm (`cylplan.bench.metrics.vertical_reversals`, hysteresis 1 mm; target ≤ 6).",
        "",
        "## How the baselines were set up",
        "",
        f"- **Khatib**: gradient descent on ½·k_att·|P_h − P_g|² + Σ ½·η·(1/d − 1/ρ0)² over the horizontal "
        f"arm and the gripper drop of every obstacle (grown by the planner's margins), in joint coordinates "
        f"(q1·R, q2, q3), fixed step {khatib.get('step')} mm. Gains k_att = {khatib.get('k_att')}, "
        f"η = {khatib.get('eta'):g}, ρ0 = {khatib.get('rho0')} mm, chosen by a grid search over "
        "η ∈ {1e4, 1e5, 1e6, 1e7} × ρ0 ∈ {20, 50, 100, 200} mm on 40 tuning scenes (random, 3 hard : 1 easy, "
        "seeds 1000000–1000039, disjoint from every benchmark set): see `khatib-tuning.md`."
        if khatib.get("eta") is not None else "- Khatib: not run.",
        f"- **RRT-Connect** (OMPL {machine.get('ompl')}): state (q1·R, q2, q3), R the outer radius "
        "(q4 moves no body point and is held at 0); valid when within the joint limits and "
        "`collision.body_hits` at the planner's margins (F, F_z, F_ee) = (10, 10, 5) mm finds nothing; "
        "5 s time limit, path simplification on. `rrt-connect-default`: OMPL's default motion-check "
        f"resolution (1 % of the extent); `rrt-connect-strict`: {checks.get('rrt_strict_resolution')}.",
        "",
    ]
    if atlas:
        parts += ["## Local-minimum atlas", "", "![atlas](atlas.png)", ""]
    if any(not _installed(r) for r in results):
        parts += [f"RRT-Connect was not installed for this run: {INSTALL_HINT}.", ""]
    return "\n".join(parts)


# ---------------------------------------------------------------- figures
def _grouped(results: list[dict]):
    sets = list(dict.fromkeys(r["set"] for r in results))
    names = list(dict.fromkeys(r["planner"] for r in results if _installed(r)))
    by = {(r["planner"], r["set"]): r for r in results}
    return sets, names, by


def _bar_frame(results: list[dict]):
    """A figure, its axes, the sets, planners and results, the bar width, and each planner's bar positions."""
    sets, names, by = _grouped(results)
    fig = Figure(figsize=(11, 4.2))
    ax = fig.add_subplot()
    width = 0.8 / max(1, len(names))
    positions = [np.arange(len(sets)) + (k - (len(names) - 1) / 2) * width for k in range(len(names))]
    return fig, ax, sets, names, by, width, positions


def success_figure(results: list[dict]) -> Figure:
    """Share of scenes reached, per set, one bar per planner; unsafe paths marked in red."""
    fig, ax, sets, names, by, width, positions = _bar_frame(results)
    for k, (name, x) in enumerate(zip(names, positions)):
        rate = [100 * by[(name, s)]["reached"] / by[(name, s)]["scenes"] if (name, s) in by else 0 for s in sets]
        unsafe = [100 * by[(name, s)]["verify_failures"] / by[(name, s)]["scenes"] if (name, s) in by else 0
                  for s in sets]
        ax.bar(x, rate, width, label=name, color=COLOURS.get(name))
        ax.bar(x, unsafe, width, bottom=rate, color="#d62728", hatch="//", edgecolor="white",
               label="unsafe path (verify failure)" if k == 0 else None)
    ax.set_xticks(np.arange(len(sets)), sets, fontsize=8)
    ax.set_ylabel("scenes reached, %")
    ax.set_ylim(0, 105)
    ax.set_title("Reached (safe, start to goal) per scene set")
    ax.legend(ncol=4, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), frameon=False)
    ax.grid(axis="y", alpha=0.3)
    return fig


def time_figure(results: list[dict]) -> Figure:
    """Median (bar) and 95th percentile (tick) plan time per set and planner, log scale."""
    fig, ax = _median_and_p95_bars(results, "time_median_ms", "time_p95_ms", bottom=0.0)
    ax.set_yscale("log")
    ax.set_ylabel("plan time, ms (log)")
    ax.set_title("Plan time per scene set: median (bar), 95th percentile (tick)")
    ax.grid(axis="y", alpha=0.3, which="both")
    return fig


def length_figure(results: list[dict]) -> Figure:
    """Median and 95th percentile path length over straight line, over reached plans."""
    fig, ax = _median_and_p95_bars(results, "length_ratio_median", "length_ratio_p95", bottom=1.0)
    ax.set_ylabel("path length / straight line")
    ax.set_title("Path length over the straight line (reached plans): median (bar), 95th percentile (tick)")
    ax.grid(axis="y", alpha=0.3)
    return fig


def _median_and_p95_bars(results: list[dict], median_key: str, p95_key: str, bottom: float):
    """A bar per planner and set from ``bottom`` to the median, and a tick at the 95th percentile."""
    fig, ax, sets, names, by, width, positions = _bar_frame(results)
    for k, (name, x) in enumerate(zip(names, positions)):
        median = [by[(name, s)][median_key] or np.nan if (name, s) in by else np.nan for s in sets]
        p95 = [by[(name, s)][p95_key] or np.nan if (name, s) in by else np.nan for s in sets]
        ax.bar(x, np.array(median, dtype=float) - bottom, width, bottom=bottom, label=name, color=COLOURS.get(name))
        ax.scatter(x, p95, marker="_", s=120, color="black", zorder=3, label="95th percentile" if k == 0 else None)
    ax.set_xticks(np.arange(len(sets)), sets, fontsize=8)
    ax.legend(ncol=4, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), frameon=False)
    return fig, ax


def tuning_markdown(rows: list[dict]) -> str:
    """khatib-tuning.md: the grid, the tuning set and what each (η, ρ0) reached, best first."""
    lines = ["# Khatib field: tuning", "",
             "Grid search over η × ρ0 (k_att = 1, step 4 mm) on 40 tuning scenes: `cylplan.bench.scenes."
             "tuning_scenes(40)`, random scenes 3 hard : 1 easy from seeds 1000000–1000039, which no benchmark "
             "set uses. Ranked by scenes reached, then median time; the first row is `KhatibParams`' default. "
             "Rerun with `python -m cylplan bench --tune-khatib --out docs/bench`.", "",
             "| η | ρ0 mm | reached | median ms |", "|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['eta']:g} | {r['rho0']:g} | {r['reached']}/{r['scenes']} | {r['time_median_ms']:.1f} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- notebook 10
#: Where ``make bench`` writes the committed report.
COMMITTED = pathlib.Path(__file__).resolve().parent.parent.parent / "docs" / "bench"


@dataclass
class Shown:
    """A report as notebook 10 shows it: its results, checks, machine, atlas and where it came from."""

    results: list
    checks: dict
    machine: dict
    atlas: object
    source: str


def committed(folder=COMMITTED) -> Shown:
    """The report written by ``make bench`` (or ``python -m cylplan bench --out FOLDER``)."""
    from .atlas import Atlas

    folder = pathlib.Path(folder)
    if not (folder / "report.json").is_file():
        raise FieldError("folder", str(folder), "must hold a report.json: run python -m cylplan bench --out FOLDER")
    data, checks = load(folder)
    grid = Atlas.from_dict(json.loads((folder / "atlas.json").read_text())) if (folder / "atlas.json").is_file() \
        else None
    return Shown(data["results"], checks, data["machine"], grid, f"the committed report in {folder.name}/")


def run_quick(workers: int = 2) -> Shown:
    """The quick benchmark, live: about 15 s on two cores without OMPL (its rows then say "not installed"),
    about three minutes with it (RRT-Connect spends its 5 s on each scene it cannot solve)."""
    from . import atlas, runner
    from .scenes import SetSizes

    run = runner.run(runner.RunParams(sizes=SetSizes.named("quick"), workers=workers, progress=False))
    with runner.process_pool(workers) as pool:
        grid = atlas.build(atlas.AtlasParams.quick(), pool)
    return Shown(run.results, run.checks, run.machine, grid, "the quick set, run just now")


def for_notebook() -> Shown:
    """What notebook 10 shows: the committed full report (``make bench``), the same under test and not."""
    return committed()
