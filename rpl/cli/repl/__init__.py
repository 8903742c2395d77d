"""The interactive reasoning REPL: load plans, project them, ask queries of the trace.

Type a query at `?- ` (it may span lines until its parentheses balance); answers come one at a
time (`;` or space for the next, Enter to stop); `:help` lists the commands. With a PLAN, it is
projected once at start so that its trace can be queried. When standard input is not a
terminal, queries are read line by line and every answer is printed (exit 1 if any input gave
an error); with --json each query's answers are one JSON array.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from typing import Callable, Iterable, TextIO

from rpl.cli.arguments import seed

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `rpl repl`."""
    parser.add_argument("plan", nargs="?", metavar="PLAN",
                        help="a plan file to load and project once at start")
    parser.add_argument("--world", metavar="W", help="world file (default: the plan's use-world)")
    parser.add_argument("--trace", metavar="T.jsonl",
                        help="query this trace (the PLAN is then loaded but not projected)")
    parser.add_argument("--rules", action="append", default=[], metavar="R",
                        help="consult the clauses of this file and take its flaws and "
                             "transformation rules (:flaws and :transform use them; repeatable)")
    parser.add_argument("--seed", type=seed, default=0, metavar="S",
                        help="seed of the projections, 0 to 2^63 - 1 (default 0)")


def run(args: argparse.Namespace) -> int:
    """Start the session, then read from the terminal or line by line from standard input."""
    from rpl.cli.repl.session import Session

    session = Session(seed=args.seed)
    start(session, args, sys.stderr)

    def evaluate(text: str, answers: Callable[[Iterable[dict]], None]) -> bool:
        return evaluate_input(session, text, answers, sys.stdout, sys.stderr)

    if sys.stdin.isatty() and sys.stdout.isatty() and not args.json:
        try:
            from rpl.cli.repl.terminal import interact
        except ImportError as e:
            from rpl.cli import RunFailed

            raise RunFailed(f"the REPL on a terminal needs prompt_toolkit and pygments ({e})") from None
        return interact(session, evaluate)
    return run_script(sys.stdin, evaluate, sys.stdout, args.json)


def start(session, args: argparse.Namespace, err: TextIO) -> None:
    """Load what the command line names; project the PLAN unless a trace is given."""
    for path in args.rules:
        err.write(session.consult(path) + "\n")
    if args.world:
        session.use_world(args.world)
    if args.plan:
        err.write(session.load(args.plan, keep_world=bool(args.world)) + "\n")
    if args.trace:
        session.use_trace_file(args.trace)
    elif args.plan:
        err.write(session.project().headline() + "\n")


def evaluate_input(session, text: str, answers: Callable[[Iterable[dict]], None],
                   out: TextIO, err: TextIO) -> bool:
    """Run one whole input, a command or a query; an error is one line on `err` (False). Each
    file the input wrote is listed after it, one `wrote: PATH` line on `out`.

    Only `:quit` (QuitRepl) gets out of here.
    """
    from reasoning import ReasoningError
    from reasoning.files import recording
    from rpl.sexp import InputError
    from rpl.sexp.syntax import printable

    from rpl.cli.repl.commands import QuitRepl, run_command
    from rpl.cli.repl.reading import Incomplete, is_command, read_query

    try:
        with recording() as written:
            try:
                if is_command(text):
                    run_command(session, text, out)
                else:
                    query = read_query(text)
                    if query is not None:
                        answers(session.engine.query(query))
            finally:
                for path in written.paths:
                    out.write(f"wrote: {printable(path)}\n")
        return True
    except QuitRepl:
        raise
    except KeyboardInterrupt:
        message = "% interrupted"
    except Incomplete as e:
        message = f"error: {e.error} (end of input)"
    except (InputError, ReasoningError) as e:
        message = f"error: {e}"
    except Exception as e:  # a REPL survives anything its user types
        log.debug("error in %r", text, exc_info=True)
        message = f"error: {type(e).__name__}: {' '.join(str(e).split())}"
    out.flush()
    err.write(message + "\n")
    err.flush()
    return False


def run_script(lines: Iterable[str], evaluate: Callable[[str, Callable], bool], out: TextIO,
               as_json: bool = False) -> int:
    """Run the queries and commands of `lines`, a query spanning lines until it is whole;
    print every answer. Exit code 1 if any input gave an error."""
    from rpl.cli.query import answers_json, print_toplevel
    from rpl.cli.repl.commands import QuitRepl, command_needs_more
    from rpl.cli.repl.reading import is_command, needs_more

    def answers(solutions: Iterable[dict]) -> None:
        if as_json:
            out.write(json.dumps(answers_json(solutions)) + "\n")
        else:
            print_toplevel(out, solutions)

    ok, pending = True, ""
    try:
        for line in lines:
            pending += line
            if (command_needs_more if is_command(pending) else needs_more)(pending):
                continue
            text, pending = pending, ""
            ok = evaluate(text, answers) and ok
        if pending.strip():
            ok = evaluate(pending, answers) and ok  # reports what is missing
    except QuitRepl:
        pass
    out.flush()
    return 0 if ok else 1
