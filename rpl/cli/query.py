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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `rpl query`."""
    parser.add_argument("goal", metavar="GOAL", help="the query, e.g. '(member ?x (1 2 3))'")
    parser.add_argument("-f", "--file", action="append", default=[], metavar="FILE",
                        help="consult a clause file first (repeatable)")
    parser.add_argument("--trace", metavar="T.jsonl", help="query this execution trace")
    parser.add_argument("--extension", action="append", default=[], metavar="E",
                        help="load a Hy or Python extension module (repeatable)")
    parser.add_argument("--limit", type=_positive, metavar="N",
                        help="print at most N solutions (N >= 1)")
    parser.add_argument("--step-limit", type=_count, metavar="N",
                        help="stop the query after N inference steps")
    parser.add_argument("--memory-limit", type=_megabytes, default="default", metavar="MB",
                        help="stop the query when it has grown the process by MB megabytes "
                             "(default: a quarter of the memory, at most 2048; none: no limit)")
    parser.add_argument("--ignore", action="append", metavar="FORM",
                        default=["def-plan", "def-goal", "def-world", "use-world", "def-flaw",
                                 "def-tr-rule"],
                        help="skip top-level forms with this head in the files (repeatable)")


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text} is negative")
    return n


def _megabytes(text: str) -> int | str | None:
    if text in ("default", "none"):
        return None if text == "none" else text
    n = _count(text)
    if n == 0:
        raise argparse.ArgumentTypeError("0 MB is no memory at all (none: no limit)")
    return n << 20


def _positive(text: str) -> int:
    n = _count(text)
    if n == 0:
        raise argparse.ArgumentTypeError("0 is not a positive number of solutions")
    return n


def run(args: argparse.Namespace) -> int:
    """Consult, load the trace and extensions, run the goal, print the solutions."""
    from rpl.cli import RunFailed
    from rpl.sexp import InputError, to_text

    from reasoning import Engine, ReasoningError, Trace, UndefinedFunction, UndefinedPredicate
    from reasoning.extensions import load_extension

    engine = Engine(step_limit=args.step_limit, memory_limit=args.memory_limit)
    for path in args.extension:
        load_extension(engine, path)
    for path in args.file:
        engine.consult_forms(_read(path), file=path, ignore=frozenset(args.ignore))
    if args.trace:
        engine.use_trace(Trace.load(args.trace))
    solutions = engine.query(args.goal)
    out = sys.stdout
    try:
        if args.json:
            found = [{k: to_text(v) for k, v in s.items()} for s in _take(solutions, args.limit)]
            out.write(json.dumps(found) + "\n")
        else:
            _print_toplevel(out, solutions, args.limit, to_text)
    except (UndefinedPredicate, UndefinedFunction) as e:  # a mistake in the query or the rules
        raise InputError(str(e)) from None
    except ReasoningError as e:
        raise RunFailed(str(e)) from None
    return 0


def _read(path: str):
    from rpl.sexp import read_file
    return read_file(path)


def _take(solutions, limit: int | None):
    for i, s in enumerate(solutions):
        if limit is not None and i >= limit:
            return
        yield s


def _print_toplevel(out, solutions, limit: int | None, to_text) -> None:
    """Print like a Prolog toplevel; look one solution ahead to choose `;` or `.`."""
    it = iter(_take(solutions, limit))
    current = next(it, None)
    if current is None:
        out.write("no.\n")
        return
    while current is not None:
        lines = [f"{k} = {to_text(v)}" for k, v in current.items() if to_text(v) != k]
        text = ",\n".join(lines) if lines else "true"
        try:
            following = next(it, None)
        except BaseException:
            out.write(text + " ;\n")  # the solution found; the caller reports what ended the search
            out.flush()
            raise
        out.write(text + (" ;\n" if following is not None else ".\n"))
        out.flush()
        current = following
