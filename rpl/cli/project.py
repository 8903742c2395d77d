"""Project a plan: run it in the pybullet simulation and report its tasks and outcome.

The world is `--world FILE` or the plan file's `(use-world "FILE")`; `--set NAME.KEY=VALUE`
changes it (e.g. `--set cup-2.y=-0.3`). Exit 0 if every top-level task is done, 1 if the plan
failed, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import os

from rpl.cli import EXIT_FAILED, EXIT_OK
from rpl.sexp import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl project`."""
    parser.add_argument("plan_file", metavar="PLAN", help="plan file (.rpl)")
    parser.add_argument("--plan", metavar="NAME", help="plan to run (default: the file's first def-plan)")
    parser.add_argument("--arg", action="append", default=[], metavar="TERM", dest="args",
                        help="an argument of the plan, as an s-expression, e.g. "
                             "'(an object (name cup-1))' (repeatable, in order)")
    parser.add_argument("--world", metavar="W", help="world file (default: the plan's use-world)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of all noise (default 0)")
    parser.add_argument("--set", action="append", default=[], metavar="K=V", dest="overrides",
                        help="override a world value, e.g. cup-2.y=0.35 (repeatable)")
    parser.add_argument("--trace-out", metavar="T.jsonl", help="write the execution trace here")
    parser.add_argument("--snapshot", metavar="P.png", help="write a picture of the final scene here")


def output_path(path: str | None) -> None:
    """Raise unless a file can be written at `path` (checked before the run, so nothing is half done)."""
    if path is None:
        return
    if os.path.isdir(path):
        raise InputError(f"cannot write {path}: it is a directory")
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise InputError(f"cannot write {path}: no such directory")


def world_path(args: argparse.Namespace, forms) -> str:
    """The world file to project in."""
    from projection.worldfile import used_world

    path = args.world or used_world(forms)
    if path is None:
        raise InputError(f"{args.plan_file}: no world: give --world FILE or put "
                         '(use-world "FILE") in the plan file')
    return path


def run(args: argparse.Namespace) -> int:
    """Project the plan and print what happened."""
    from projection.worldfile import load_world
    from rpl.program import program_from_forms
    from rpl.projector import project
    from rpl.sexp import read, read_file

    forms = read_file(args.plan_file)
    program = program_from_forms(forms)
    plan = program.plan(args.plan) if args.plan is not None else program.main_plan()
    path = world_path(args, forms)
    spec = load_world(path, args.overrides)
    plan_args = [read(text, f"--arg {i + 1}") for i, text in enumerate(args.args)]
    if len(plan_args) != len(plan.params):
        raise InputError(f"plan '{plan.name.name}' takes {len(plan.params)} argument(s) "
                         f"(give each with --arg), given {len(plan_args)}")
    output_path(args.trace_out)
    output_path(args.snapshot)
    with project(program, spec, args.seed, args.plan,
                 {"plan_file": args.plan_file, "world_file": path}, args=plan_args) as projection:
        if args.trace_out:
            projection.trace.save(args.trace_out)
        if args.snapshot:
            from projection.render import save_snapshot

            save_snapshot(projection.world, args.snapshot)
    report = summary(projection, args)
    print(json.dumps(report, indent=2) if args.json else human(report))
    return EXIT_OK if report["success"] else EXIT_FAILED


def summary(projection, args: argparse.Namespace) -> dict:
    """The JSON report of a projection."""
    from rpl.sexp import to_text

    result = projection.result
    failure = result.failure
    return {
        "success": result.success,
        "duration_s": round(projection.duration, 6),
        "wall_time_s": round(projection.wall_time, 3),
        "seed": args.seed,
        "world": projection.trace.meta.get("world"),
        "failure": None if failure is None else {"class": failure.kind, "message": failure.message},
        "tasks": [
            {"id": t.id, "parent": t.parent.id if t.parent else None, "goal": to_text(t.goal),
             "status": t.status,
             "started_at": t.time_of("running"), "ended_at": t.time_of(t.status),
             "path": to_text(t.path)}
            for t in result.tree.tasks()
        ],
        "trace": args.trace_out,
        "snapshot": args.snapshot,
    }


def human(report: dict) -> str:
    """The report as a task table for people."""
    failure = report["failure"]
    head = "done" if report["success"] else \
        f"FAILED ({failure['class']}{': ' + failure['message'] if failure['message'] else ''})"
    lines = [f"{head}: {report['duration_s']:.1f} s simulated, {report['wall_time_s']:.1f} s wall, "
             f"seed {report['seed']}, world {report['world']}"]
    depth: dict[int | None, int] = {None: -1}
    for t in report["tasks"]:
        depth[t["id"]] = depth[t["parent"]] + 1
        lines.append(f"{t['status']:>6} {t['started_at']:7.1f} {t['ended_at']:7.1f}  "
                     f"{'  ' * depth[t['id']]}{shorten(t['goal'])}")
    if report["trace"]:
        lines.append(f"trace: {report['trace']}")
    return "\n".join(lines)


def shorten(text: str, width: int = 110) -> str:
    """One goal, shortened to `width` characters."""
    return text if len(text) <= width else text[: width - 3] + "..."
