"""Project a plan: run it in the pybullet simulation and report its tasks and outcome.

The world is `--world FILE` or the plan file's `(use-world "FILE")`; `--set NAME.KEY=VALUE`
changes it (e.g. `--set cup-2.y=-0.3`). The task tree is printed one task per line: status,
start and end in simulated seconds, and the task's goal indented by its depth (goals longer
than a line end in `...`; --json has them whole). A failed run still prints the tree as far
as it got, marks the task where it failed with `<-`, and writes the trace and the snapshot.

Exit 0 if every top-level task is done, 1 if the plan failed, 2 for bad input, including a
mistake in the plan found while it ran (such as an achieve that no def-goal matches).
What the run warns of (an object ARPlace has no place for, so that FIXED stands in; a table the
model's probabilities are not calibrated for) is printed first, one `warning:` line each on
stderr (--json: "warnings"), and kept in the trace meta.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from rpl.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, say
from rpl.cli.arguments import check_outputs, integer, output_file, seed
from rpl.sexp import InputError, ReadError

if TYPE_CHECKING:
    from rpl.runs import Run


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl project`."""
    parser.add_argument("plan_file", metavar="PLAN", help="plan file (.rpl)")
    parser.add_argument("--plan", metavar="NAME", help="plan to run (default: the file's first def-plan)")
    parser.add_argument("--arg", action="append", default=[], metavar="TERM", dest="args",
                        help="an argument of the plan, as an s-expression, e.g. "
                             "'(an object (name cup-1))' (repeatable, in order)")
    parser.add_argument("--world", metavar="W", help="world file (default: the plan's use-world)")
    parser.add_argument("--seed", type=seed, default=0, metavar="S",
                        help="seed of all noise, 0 to 2^63 - 1 (default 0)")
    parser.add_argument("--set", action="append", default=[], metavar="K=V", dest="overrides",
                        help="override a world value, e.g. cup-2.y=0.35 (repeatable)")
    parser.add_argument("--strategy", choices=("arplace", "fixed"), default="arplace",
                        help="how pick-up and put-down locations are resolved: with the learned ARPlace model "
                             "(default) or the paper's FIXED offset from the object")
    parser.add_argument("--model", metavar="M.npz", help="ARPlace model file (default: the shipped model)")
    parser.add_argument("--trace-out", type=output_file, metavar="T.jsonl", help="write the execution trace here")
    parser.add_argument("--snapshot", type=output_file, metavar="P.png", help="write a PNG picture of the final scene here")
    parser.add_argument("--html", type=output_file, metavar="RUN.html",
                        help="write a web page of the run here (as rpl view makes)")
    parser.add_argument("--video", type=output_file, metavar="RUN.mp4",
                        help="write a video of the run here (.mp4 or .gif), seen from behind the robot")
    parser.add_argument("--video-fps", type=integer(1, 30), default=4, metavar="N",
                        help="video frames per simulated second, 1 to 30 (default 4)")


def plan_arguments(texts: list[str]) -> list:
    """The terms of the --arg values, in order; a bad one names its --arg."""
    from rpl.sexp import read

    terms = []
    for i, text in enumerate(texts, start=1):
        try:
            terms.append(read(text, f"--arg {i}"))
        except ReadError as e:
            raise InputError(f"--arg {i} ({text!r}): {e.cause} at column {e.column}") from None
    return terms


def run(args: argparse.Namespace) -> int:
    """Project the plan and print what happened."""
    from rpl.runs import load_plan_in_world, location_strategy, run_plan

    loaded = load_plan_in_world(args.plan_file, args.plan, args.world, args.overrides)
    program, plan, path, spec = loaded.program, loaded.plan, loaded.world_file, loaded.spec
    plan_args = plan_arguments(args.args)
    if len(plan_args) != len(plan.params):
        raise InputError(f"plan '{plan.name.name}' takes {len(plan.params)} argument(s) "
                         f"(give each with --arg), given {len(plan_args)}")
    check_outputs([args.plan_file, path, args.model],
                  {"--trace-out": args.trace_out, "--snapshot": args.snapshot, "--html": args.html,
                   "--video": args.video}, {"--snapshot": ".png", "--html": ".html"})
    try:
        resolvers = location_strategy(args.strategy, args.model, spec.robot.model)
    except ValueError as e:  # a model file that does not load
        raise InputError(str(e)) from None
    meta = {**loaded.meta, "strategy": args.strategy}
    recording = video_recording(args, spec)
    try:
        with run_plan(program, spec, args.seed, plan.name.name, meta, args=plan_args,
                      resolvers=resolvers, world=recording and recording.world) as done:
            if args.trace_out:
                done.trace.save(args.trace_out)
            if args.snapshot:
                from projection.render import save_snapshot

                save_snapshot(done.world, args.snapshot)
        video = recording.write() if recording else None
    finally:
        if recording:
            recording.close()
    if args.html:
        from rpl.cli.view import page_model
        from rpl.view.page import run_page, write_page

        write_page(args.html, run_page(done.trace, spec, page_model(args.model, spec.robot.model), args.plan_file))
    report = {**summary(done, args), "html": args.html, "video": video}
    if not args.json:
        for line in done.warnings:
            say(f"warning: {line}", file=sys.stderr)
    say(json.dumps(report, indent=2) if args.json else human(report, done.result.why_failed()))
    if done.result.error is not None:
        return EXIT_BAD_INPUT
    return EXIT_OK if report["success"] else EXIT_FAILED


def video_recording(args: argparse.Namespace, spec):
    """The recording of the run's video if --video asks for one (its world runs the plan), else None."""
    if not args.video:
        return None
    from rpl.view.video import VideoRecording, video_format

    video_format(args.video)
    return VideoRecording(spec, args.seed, args.video, fps=args.video_fps)


def summary(run: "Run", args: argparse.Namespace) -> dict:
    """The JSON report of a plan run."""
    from rpl.recorder import value_term
    from rpl.sexp import to_text

    result = run.result
    failure, error = result.failure, result.error
    return {
        "ok": result.success,
        "success": result.success,
        "duration_s": round(run.duration, 6),
        "wall_time_s": round(run.wall_time, 3),
        "seed": args.seed,
        "world": run.trace.meta.get("world"),
        "failure": None if failure is None else {"class": failure.kind, "message": failure.message},
        "error": None if error is None else str(error),
        "value": to_text(value_term(result.value)) if result.success else None,
        **reported_tasks(list(result.tree.tasks()), MAX_REPORTED_TASKS if args.json else MAX_TABLE_LINES),
        "trace": args.trace_out,
        "snapshot": args.snapshot,
        "warnings": run.warnings,
    }


MAX_REPORTED_TASKS = 1000
"""Tasks a report lists (the failed ones where a failure started always among them); the rest
are counted in `tasks_left_out`. The trace file keeps every task."""

MAX_TABLE_LINES = 200
"""Task lines of the printed table; the rest are counted in one line."""

MAX_INDENT = 30
"""Depth to which the table indents goals; deeper tasks show their depth as `[N]`."""


def reported_tasks(tasks: list, most: int = MAX_REPORTED_TASKS) -> dict:
    """`tasks` (each as `task_json`) and `tasks_left_out`: the first `most` tasks, and every
    failed task none of whose children failed (the table shows MAX_TABLE_LINES, so it asks for
    no more: a task's path is as long as it is deep, and printing a thousand deep ones took
    half a minute)."""
    failed = {id(t) for t in tasks if t.status == "failed"}
    culprits = {id(t) for t in tasks if id(t) in failed} - {id(t.parent) for t in tasks if id(t) in failed}
    kept = [t for i, t in enumerate(tasks) if i < most or id(t) in culprits]
    return {"tasks": [{**task_json(t), "failed_here": id(t) in culprits} for t in kept],
            "tasks_left_out": len(tasks) - len(kept)}


def _depth(task) -> int:
    depth = 0
    while task.parent is not None:
        task, depth = task.parent, depth + 1
    return depth


def task_json(task) -> dict:
    """One task of the report: its place, goal, status, times, and its result or error."""
    from rpl.recorder import value_term
    from rpl.sexp import to_text

    return {"id": task.id, "parent": task.parent.id if task.parent else None, "depth": _depth(task),
            "goal": to_text(task.goal),
            "status": task.status, "started_at": task.time_of("running"),
            "ended_at": task.time_of(task.status), "path": to_text(task.path),
            "result": None if task.error is not None else to_text(value_term(task.result)),
            "error": None if task.error is None else to_text(task.error)}


def human(report: dict, why_failed: str = "") -> str:
    """The report as a task table for people; `why_failed` heads a failed run's table."""
    if report["success"]:
        head = "done"
    elif report["error"]:
        head = f"ERROR ({report['error']})"
    else:
        head = f"FAILED ({why_failed})"
    lines = [f"{head}: {report['duration_s']:.1f} s simulated, {report['wall_time_s']:.1f} s wall, "
             f"seed {report['seed']}, world {report['world']}"]
    culprits = failed_leaves(report["tasks"])
    width = max([6] + [len(t["status"]) for t in report["tasks"]])
    tasks = report["tasks"]
    shown = tasks if len(tasks) <= MAX_TABLE_LINES else \
        [t for i, t in enumerate(tasks) if i < MAX_TABLE_LINES - len(culprits) or t["id"] in culprits]
    left_out = len(tasks) - len(shown) + report.get("tasks_left_out", 0)
    for k, t in enumerate(shown):
        if left_out and k == len(shown) - len([s for s in shown if s["id"] in culprits]) \
                and len(tasks) > MAX_TABLE_LINES:
            lines.append(f"... {left_out} more tasks (--json lists up to {MAX_REPORTED_TASKS:,}, the trace all)")
        depth = t["depth"]
        indent = "  " * depth if depth <= MAX_INDENT else "  " * MAX_INDENT + f"[{depth}] "
        line = (f"{t['status']:>{width}} {t['started_at']:7.1f} {t['ended_at']:7.1f}  "
                f"{indent}{shorten(t['goal'])}")
        if t["id"] in culprits:
            line += f"  <- {shorten(t['error'], 80)}"
        lines.append(line)
    if left_out and len(tasks) <= MAX_TABLE_LINES:
        lines.append(f"... {left_out} more tasks (the trace lists them all)")
    if report.get("video"):
        v = report["video"]
        lines.append(f"video: {v['frames']} frames, {v['bytes'] / 1e6:.1f} MB")
    return "\n".join(lines)


def failed_leaves(tasks: list[dict]) -> set[int]:
    """The failed tasks none of whose children failed: where each failure started."""
    if all("failed_here" in t for t in tasks):
        return {t["id"] for t in tasks if t["failed_here"]}
    failed = {t["id"] for t in tasks if t["status"] == "failed"}
    parents = {t["parent"] for t in tasks if t["id"] in failed}
    return failed - parents


def shorten(text: str, width: int = 110) -> str:
    """One goal, shortened to `width` characters."""
    return text if len(text) <= width else text[: width - 3] + "..."
