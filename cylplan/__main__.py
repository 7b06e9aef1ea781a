"""Command line: ``python -m cylplan plan|verify|demo|emulator|examples|bench``.

Bad input prints the typed error's message (which names the field and the
fix) on one line and exits with code 2, without a traceback. Whatever the
command prints from its input (scene names, file names, error values) goes
through ``clean``: control characters, escapes and lone surrogates are
written as backslash escapes, so a name cannot fake a line or colour the
terminal. ``verify`` exits 0 only for a safe path joining the scene's start
to its goal, 1 otherwise, and its first line says which.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import unicodedata

from .errors import CylplanError
from .planner import Plan, PlannerParams, plan
from .files import check_output_folder, check_output_path, write_text_file
from .scene import Scene
from .verify import verify

EXIT_BAD_INPUT = 2
EXIT_NOT_REACHED = 1


def clean(text, limit: int = 2000) -> str:
    """``text`` safe to print on one terminal line.

    Control characters (ANSI escapes, newlines), format characters
    (bidirectional overrides), line separators, private and unassigned code
    points and lone surrogates are written as backslash escapes; what the
    terminal's encoding cannot show too. Longer than ``limit``: shortened.
    """
    text = str(text)
    if len(text) > limit:
        text = text[: limit - 61] + "…" + text[-60:]
    out = []
    for ch in text:
        if unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
            code = ord(ch)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}")
        else:
            out.append(ch)
    result = "".join(out)
    encoding = getattr(sys.stdout, "encoding", None) or "utf-8"
    try:
        return result.encode(encoding, "backslashreplace").decode(encoding, "replace")
    except LookupError:
        return result.encode("ascii", "backslashreplace").decode("ascii")


def say(*parts, file=None) -> None:
    """Print one line of user-influenced text, cleaned."""
    print(clean(" ".join(str(p) for p in parts)), file=file or sys.stdout)


def _load_scene(path: str) -> Scene:
    if path in Scene.examples() and not os.path.lexists(path):
        return Scene.example(path)
    return Scene.load(path)


def cmd_plan(args) -> int:
    if args.out is not None:
        check_output_path(args.out, "--out")  # refused before planning, and checked again when written
    scene = _load_scene(args.scene)
    params = PlannerParams(mode=args.mode)
    result = plan(scene, params=params, seed=args.seed)
    report = verify(result, scene)
    say(f"{scene.name or args.scene}: {result.status.value} in {result.steps} steps, "
        f"{len(result.points)} points, {len(result.virtual_goals)} virtual goal(s), "
        f"path {result.length:.1f} mm; verify: {'clean' if report.ok else report.verdict}")
    if result.message:
        say(f"  {result.message}")
    if args.out is not None:
        write_text_file(args.out, result.dumps(), "--out")
        say(f"  wrote {args.out}")
    return 0 if result.reached else EXIT_NOT_REACHED


def cmd_verify(args) -> int:
    scene = _load_scene(args.scene)
    result = Plan.load(args.plan)
    report = verify(result, scene)
    for line in report.summary().splitlines():
        say(line)
    if args.json:
        say(json.dumps(report.to_dict()))
    return 0 if report.ok else EXIT_NOT_REACHED


def cmd_demo(args) -> int:
    """The paper's two experiments (Fig. 9) as HTML viewers and PNG figures."""
    from .viz import figures
    from .viz.html import plan_html

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in ("paper-six-obstacles", "paper-virtual-goal"):
        scene = Scene.example(name)
        result = plan(scene, seed=args.seed)
        report = verify(result, scene)
        print(f"{name}: {result.status.value}, {len(result.virtual_goals)} virtual goal(s), "
              f"verify {'clean' if report.ok else 'PROBLEMS FOUND'}")
        plan_html(scene, result, out / f"{name}.html")
        written.append(out / f"{name}.html")
        drawn = {"top": figures.top_view(scene, result).figure,
                 "heights": figures.heights_figure(scene, result).figure,
                 "joints": figures.joints_figure(result)}
        for suffix, figure in drawn.items():
            path = out / f"{name}-{suffix}.png"
            figure.savefig(path, dpi=110)
            written.append(path)
    path = out / "workspace.png"
    figures.workspace_figure(Scene.example("paper-six-obstacles").arm).savefig(path, dpi=90)
    written.append(path)
    for path in written:
        print(f"  wrote {path}")
    return 0


def cmd_bench(args) -> int:
    """The planner benchmark of issue #13 (``cylplan.bench``): report.md, report.json and plots in --out."""
    from .bench import atlas, khatib, report, runner, scenes

    out = pathlib.Path(args.out)
    if args.tune_khatib:
        rows = khatib.tune(scenes.tuning_scenes(40))
        out = check_output_folder(args.out, "--out")
        write_text_file(out / "khatib-tuning.md", report.tuning_markdown(rows), "--out")
        say(f"best: eta {rows[0]['eta']:g}, rho0 {rows[0]['rho0']:g} ({rows[0]['reached']}/{rows[0]['scenes']}); "
            f"wrote {out / 'khatib-tuning.md'}")
        return 0
    size = "quick" if args.quick else args.size
    params = runner.RunParams(sizes=scenes.SetSizes.named(size), workers=args.workers, progress=not args.no_progress)
    report.check_folder(args.out, "--out")  # refused before the run, and checked again when written
    result = runner.run(params)
    atlas_params = atlas.AtlasParams.quick() if size == "quick" else atlas.AtlasParams()
    with runner.process_pool(args.workers) as pool:
        grid = atlas.build(atlas_params, pool)
    label = f"{size} run" + ("" if size == "full" else " (a smaller run than the issue's: see the scene counts)")
    for path in report.write(result, out, label, grid, field_name="--out"):
        say(f"  wrote {path}")
    for target in result.checks["targets"]:
        mark = {True: "holds", False: "FAILS", None: "not judged"}[target["holds"]]
        say(f"  {mark}: {target['target']} ({target['detail']})")
    return 0


def cmd_examples(args) -> int:
    for name in Scene.examples():
        scene = Scene.example(name)
        say(f"{name}: {scene.description}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors on one line (no usage block) and exit 2."""

    def error(self, message):
        say(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m cylplan", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a path for a scene file (or a shipped example's name)")
    p.add_argument("scene")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mode", choices=["corrected", "paper"], default="corrected")
    p.add_argument("--out", help="write PLAN.json here")
    p.set_defaults(run=cmd_plan)
    v = sub.add_parser("verify", help="check a PLAN.json against a scene, independently of the planner")
    v.add_argument("scene")
    v.add_argument("plan")
    v.add_argument("--json", action="store_true", help="also print the report as JSON")
    v.set_defaults(run=cmd_verify)
    d = sub.add_parser("demo", help="plan the paper's two experiments; write HTML viewers and PNG figures")
    d.add_argument("--out", default="demo")
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(run=cmd_demo)
    sub.add_parser("emulator", add_help=False,
                   help="a controller that speaks the hardware protocol (--tcp PORT | --pty; --help for options)")
    b = sub.add_parser("bench", help="benchmark the planners against Khatib's field and RRT-Connect (report.md)")
    b.add_argument("--quick", action="store_true", help="a small run (same as --size quick): about 15 s on two cores "
                   "without OMPL, about 3 min with it (RRT-Connect spends 5 s on each scene it cannot solve)")
    b.add_argument("--size", choices=["quick", "medium", "full"], default="full")
    b.add_argument("--out", default="bench-report", help="folder for report.md, report.json and the plots")
    b.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.add_argument("--tune-khatib", action="store_true", help="rerun the Khatib gains' grid search only")
    b.set_defaults(run=cmd_bench)
    e = sub.add_parser("examples", help="list the shipped scenes")
    e.set_defaults(run=cmd_examples)
    return parser


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["emulator"]:
        from .hardware import emulator

        return emulator.main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (CylplanError, OSError) as error:  # every typed error; OSError: demo's folder, a closed stdout
        say(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (RecursionError, MemoryError) as error:
        say(f"error: the input is too large or too deeply nested ({type(error).__name__})", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        say("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
