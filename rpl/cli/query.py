"""Ask a Prolog-style query of clause files and an execution trace.

Prints solutions like a Prolog toplevel (`?x = (1 2)` per binding, `;` between solutions,
`true.` for a solution without variables, `no.` when there is none); with --json, one JSON
array of objects mapping each variable of the goal to its value as s-expression text.
An error while looking for the next solution is printed after the solutions found before it.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Iterable, TextIO

from rpl.cli.arguments import integer


MAX_SOLUTIONS = 10 ** 6
"""The largest --limit."""

MAX_STEPS = 10 ** 12
"""The largest --step-limit (the memory limit, not the step count, bounds a query's memory)."""

MAX_MEMORY_MB = 3072
"""The largest --memory-limit in megabytes: the process stays under 4 GB."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `rpl query`."""
    parser.add_argument("goal", metavar="GOAL", help="the query, e.g. '(member ?x (1 2 3))'")
    parser.add_argument("-f", "--file", action="append", default=[], metavar="FILE",
                        help="consult a clause file first (repeatable)")
    parser.add_argument("--trace", metavar="T.jsonl", help="query this execution trace")
    parser.add_argument("--extension", action="append", default=[], metavar="E",
                        help="load a Hy or Python extension module (repeatable)")
    parser.add_argument("--limit", type=integer(1, MAX_SOLUTIONS), metavar="N",
                        help=f"print at most N solutions, 1 to {MAX_SOLUTIONS:,} (default: all)")
    parser.add_argument("--step-limit", type=integer(0, MAX_STEPS), metavar="N",
                        help="stop the query after N inference steps, 0 to 10^12 (default: no limit; "
                             "the memory limit bounds the query besides)")
    parser.add_argument("--world", metavar="W",
                        help="the world of the ARPlace predicates (default: the world the trace "
                             "was projected in, which it keeps)")
    parser.add_argument("--model", metavar="M.npz",
                        help="the ARPlace model of the ARPlace predicates (default: the shipped model)")
    parser.add_argument("--threshold", type=probability, default=0.85, metavar="P",
                        help="merged probability optimized-action-location needs (default 0.85)")
    parser.add_argument("--ignore", action="append", metavar="FORM", default=[],
                        help="also skip top-level forms with this head in the files (repeatable; "
                             "plans, goals, worlds and rules are always left to their readers)")
    parser.add_argument("--memory-limit", type=megabytes, default="default", metavar="MB",
                        help="stop the query when it has grown the process by MB megabytes, 1 to "
                             f"{MAX_MEMORY_MB} (default: a quarter of the memory, at most 2048; "
                             "there is no unlimited setting)")


def megabytes(text: str) -> int | str:
    """A memory limit: MB megabytes (as bytes) from 1 to MAX_MEMORY_MB, or `default`. No
    value turns the limit off: every accepted value keeps a query's process under 4 GB."""
    if text == "default":
        return text
    if text.strip().lower() in ("none", "off", "inf", "unlimited", "0"):
        raise argparse.ArgumentTypeError(f"a query always has a memory limit: give 1 to {MAX_MEMORY_MB} "
                                         f"(MB), not {text!r}")
    n = integer(1, MAX_MEMORY_MB)(text)
    return n << 20


def run(args: argparse.Namespace) -> int:
    """Consult, load the trace and extensions, run the goal, print the solutions."""
    from rpl.cli import RunFailed
    from rpl.sexp import InputError

    from reasoning import Engine, ReasoningError, Trace, UndefinedFunction, UndefinedPredicate
    from reasoning.extensions import load_extension

    from rpl import toplevel

    others = frozenset(h.name for h in toplevel.heads_not_of("reasoning"))
    engine = Engine(step_limit=args.step_limit, memory_limit=args.memory_limit)
    for path in args.extension:
        load_extension(engine, path)
    for path in args.file:
        engine.consult_forms(_read(path), file=path, ignore=others | frozenset(args.ignore))
    trace = Trace.load(args.trace) if args.trace else None
    if trace is not None:
        engine.use_trace(trace)
    install_place_predicates(engine, args.world, args.model, args.threshold, trace, args.trace)
    solutions = engine.query(args.goal)
    out = sys.stdout
    try:
        if args.json:
            out.write(json.dumps(answers_json(solutions, args.limit)) + "\n")
        else:
            print_toplevel(out, solutions, args.limit)
    except (UndefinedPredicate, UndefinedFunction) as e:  # a mistake in the query or the rules
        raise InputError(str(e)) from None
    except ReasoningError as e:
        raise RunFailed(str(e)) from None
    return 0


def probability(text: str) -> float:
    """An option type: a number from 0 to 1."""
    try:
        p = float(text)
    except ValueError:
        p = float("nan")
    if not 0.0 <= p <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability is a number from 0 to 1, not {text!r}")
    return p


def install_place_predicates(engine, world: str | None, model: str | None, threshold: float,
                             trace=None, trace_path: str | None = None) -> None:
    """Offer the ARPlace predicates (arplace, arplace-best, optimized-action-location), with
    the world file `world` or the world the trace was projected in (`rpl.runs.recorded_world`:
    the trace keeps it), and the model `model`."""
    from rpl.place_predicates import PlaceReasoner

    def load_spec():
        from projection.worldfile import load_world
        from rpl.runs import recorded_world

        if world:
            return load_world(world)
        spec = recorded_world(trace.meta, trace_path) if trace is not None else None
        if spec is None:
            raise ValueError("the ARPlace predicates need the world: give --world FILE")
        return spec

    def load_model():
        from arplace.online.modelfile import shared_model

        return shared_model(model, None if model else load_spec().robot.model)
    seed = trace.meta.get("seed", 0) if trace is not None and isinstance(trace.meta.get("seed"), int) else 0
    PlaceReasoner(load_model, load_spec, threshold, seed).install(engine)


def _read(path: str):
    from rpl.sexp import read_file
    return read_file(path)


def _take(solutions, limit: int | None):
    for i, s in enumerate(solutions):
        if limit is not None and i >= limit:
            return
        yield s


def answer_text(solution: dict) -> str:
    """One solution as a Prolog toplevel shows it: `?x = 1,\n?y = (a b)`, or `true`.

    A variable left unbound as itself is not shown (`?y = ?x` shows the aliasing).
    """
    from rpl.sexp import to_text

    lines = [f"{k} = {text}" for k, text in ((k, to_text(v)) for k, v in solution.items())
             if text != k]
    return ",\n".join(lines) if lines else "true"


def answers_json(solutions: Iterable[dict], limit: int | None = None) -> list[dict[str, str]]:
    """Every solution (at most `limit`) as a dict of variable to s-expression text."""
    from rpl.sexp import to_text

    return [{k: to_text(v) for k, v in s.items()} for s in _take(solutions, limit)]


def print_toplevel(out: TextIO, solutions: Iterable[dict], limit: int | None = None) -> None:
    """Print like a Prolog toplevel; look one solution ahead to choose `;` or `.`.

    If looking ahead raises (an error, Ctrl-C), the solution found is printed first, ending
    in ` ;`, and the exception goes on to the caller.
    """
    it = iter(_take(solutions, limit))
    current = next(it, None)
    if current is None:
        out.write("no.\n")
        return
    while current is not None:
        text = answer_text(current)
        try:
            following = next(it, None)
        except BaseException:
            out.write(text + " ;\n")  # the solution found; the caller reports what ended the search
            out.flush()
            raise
        out.write(text + (" ;\n" if following is not None else ".\n"))
        out.flush()
        current = following
