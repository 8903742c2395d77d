"""Make a web page of a run: one self-contained HTML file of a saved execution trace, to look at
rather than read. It opens with no network (every script and style is inline) and shows the
task tree (fold it; each task's status, duration, failure, `file:line:col` and code), a
timeline of the tasks and events, the top-down map of the world (tables, walls, objects as
they stood and as the robot believed them, with uncertainty ellipses, the robot's path and
stands), and for every location resolved with ARPlace the heat map that decided it. Choosing a
task or an event in one shows it in the others.

The world is the one the trace was projected in (the trace keeps the world file's text, so it
is found from any folder) unless `--world W` gives another; the ARPlace model is the shipped
one, else `--model M`. The page goes to `-o` (default: the trace's name with .html, in the
current folder).
"""

from __future__ import annotations

import argparse
import json
import os
import time

from rpl.cli import EXIT_OK, say
from rpl.cli.arguments import check_outputs
from rpl.sexp import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl view`."""
    parser.add_argument("trace_file", metavar="TRACE", help="execution trace (.jsonl, from rpl project --trace-out)")
    parser.add_argument("-o", "--out", metavar="OUT.html", help="where to write the page")
    parser.add_argument("--world", metavar="W", help="world file (default: the one the trace names)")
    parser.add_argument("--model", metavar="M.npz", help="ARPlace model file (default: the shipped model)")


def run(args: argparse.Namespace) -> int:
    """Write the page of a trace."""
    from reasoning.trace import Trace
    from rpl.view.page import run_page, world_of, write_page

    out = args.out or os.path.splitext(os.path.basename(args.trace_file))[0] + ".html"
    check_outputs([args.trace_file, args.world, args.model], {"-o": out}, {"-o": ".html"})
    started = time.perf_counter()
    trace = Trace.load(args.trace_file)
    if args.world:
        from projection.worldfile import load_world

        spec = load_world(args.world, [str(o) for o in trace.meta.get("overrides") or []])
    else:
        spec = world_of(trace, args.trace_file)
    html = run_page(trace, spec, page_model(args.model, spec.robot.model if spec is not None else None),
                    os.path.basename(args.trace_file), args.trace_file)
    write_page(out, html)
    report = {"ok": True, "page": out, "bytes": len(html.encode()), "tasks": len(trace.tasks),
              "wall_time_s": round(time.perf_counter() - started, 3)}
    say(json.dumps(report) if args.json else
        f"page: {report['bytes'] / 1e6:.1f} MB, {report['tasks']} tasks, {report['wall_time_s']:.1f} s")
    return EXIT_OK


def page_model(path: str | None, robot: str | None = None):
    """The ARPlace model for a page's heat maps (`path`, else the one shipped for `robot`)."""
    from arplace.online.modelfile import shared_model

    try:
        return shared_model(path, robot)
    except ValueError as e:
        raise InputError(str(e)) from None
