"""Command line: ``python -m cylplan plan|verify|examples``.

Bad input prints the typed error's message (which names the field and the
fix) and exits with code 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from .errors import FieldError, OutOfWorkspace
from .planner import Plan, PlannerParams, plan
from .scene import Scene
from .verify import verify

EXIT_BAD_INPUT = 2
EXIT_NOT_REACHED = 1


def _load_scene(path: str) -> Scene:
    path_obj = pathlib.Path(path)
    if not path_obj.exists() and path in Scene.examples():
        return Scene.example(path)
    return Scene.load(path_obj)


def cmd_plan(args) -> int:
    scene = _load_scene(args.scene)
    params = PlannerParams(mode=args.mode)
    result = plan(scene, params=params, seed=args.seed)
    report = verify(result, scene)
    print(f"{scene.name or args.scene}: {result.status.value} in {result.steps} steps, "
          f"{len(result.points)} points, {len(result.virtual_goals)} virtual goal(s), "
          f"path {result.length:.1f} mm; verify: {'clean' if report.ok else 'PROBLEMS FOUND'}")
    if result.message:
        print(f"  {result.message}")
    if args.out:
        result.save(args.out)
        print(f"  wrote {args.out}")
    return 0 if result.reached else EXIT_NOT_REACHED


def cmd_verify(args) -> int:
    scene = _load_scene(args.scene)
    result = Plan.load(args.plan)
    report = verify(result, scene)
    print(report.summary())
    if args.json:
        print(json.dumps(report.to_dict()))
    return 0 if report.ok else EXIT_NOT_REACHED


def cmd_examples(args) -> int:
    for name in Scene.examples():
        scene = Scene.example(name)
        print(f"{name}: {scene.description}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m cylplan", description=__doc__.splitlines()[0])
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
    e = sub.add_parser("examples", help="list the shipped scenes")
    e.set_defaults(run=cmd_examples)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (FieldError, OutOfWorkspace) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
