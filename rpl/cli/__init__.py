"""The `rpl` command: one subcommand per job, `--json` on each, one-line errors.

Each subcommand lives in its own module here with `add_arguments(parser)` and `run(args) -> int`
(and `HELP`, its line in `rpl --help`, where it is made from what the module holds);
modules import heavy libraries inside `run`, so that `rpl --help` stays fast. Everything the
command prints goes through `say`, which escapes control characters, so that no input can
write raw escape codes to the user's terminal. Every file a subcommand writes goes through the
one writer (`reasoning.files`), which notes it; after the subcommand (also when it fails) each
is listed on its own `wrote: PATH` line, on stdout (on stderr with --json, whose stdout is the
JSON alone).
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import sys

from rpl.sexp.errors import InputError
from rpl.sexp.syntax import printable

COMMANDS = {
    "check": "check plan, world, robot, fact and rule files without running them",
    "project": "run a plan in the pybullet simulation and record its execution trace",
    "query": "ask a Prolog-style query of clause files and an execution trace",
    "transform": "find flaws in a plan's projection and repair them with transformation rules",
    "learn": "learn the ARPlace model from grasp trials in the projection",
    "place": "compute the ARPlace of an object pose belief: where to stand to grasp it",
    "evaluate": "run the experiments, one or all into a report",
    "repl": "the interactive reasoning REPL: load, project and query plans",
    "view": "make a self-contained web page of a trace: task tree, timeline, map, ARPlaces",
    "robots": "list the shipped robot descriptions and their arms",
}

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class RunFailed(Exception):
    """A run that could not complete for a reason other than bad input (exit code 1)."""


class UsageError(InputError):
    """A command line that does not parse: the message names the command and points at --help."""


NEGATIVE_VALUE = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?([,:x][-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)*$")
"""An argument that starts with '-' but is a number or a list of them (-0.2,1.5; -1:1; -1e-3)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and a pointer to --help), exit code 2."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # a value such as -0.2,1.5 or -1:1 is a value, not an option (argparse knows only -1 and -.5)
        self._negative_number_matcher = NEGATIVE_VALUE

    def error(self, message: str):
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def version() -> str:
    """The installed version of rpl-planner."""
    from importlib.metadata import PackageNotFoundError, version as installed

    try:
        return installed("rpl-planner")
    except PackageNotFoundError:
        return "unknown (not installed)"


class _VersionAction(argparse.Action):
    """`--version`: print the installed version and exit (looked up only when asked for: the
    package metadata costs every other command 25 ms)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show program's version number and exit"):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"rpl {version()}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of `rpl` with every subcommand."""
    parser = Parser(
        prog="rpl",
        description="Plan, project, query and transform robot plans written in RPL.",
    )
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=Parser)
    for name, help_text in COMMANDS.items():
        module = importlib.import_module(f"rpl.cli.{name}")
        p = sub.add_parser(name, help=getattr(module, "HELP", help_text), description=module.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("--json", action="store_true", help="print machine-readable JSON")
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run `rpl` with `argv` (default: the process arguments) and return its exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = argparse.Namespace(command=None, json="--json" in argv)
    try:
        args = build_parser().parse_args(argv)
        import rules  # noqa: F401 (registers the rule files' top-level forms with rpl.toplevel)

        return run_listing_files(args)
    except SystemExit as e:  # --help and --version
        return e.code if isinstance(e.code, int) else EXIT_OK
    except InputError as e:
        return report_error(args, str(e), EXIT_BAD_INPUT)
    except RunFailed as e:
        return report_error(args, str(e), EXIT_FAILED)
    except KeyboardInterrupt:
        return report_error(args, "interrupted", EXIT_INTERRUPTED)
    except BrokenPipeError:
        return EXIT_FAILED
    except RecursionError:  # a term nested deeper than the checks allow, met on another path
        return report_error(args, "the input nests lists too deeply to be processed", EXIT_BAD_INPUT)


def run_listing_files(args: argparse.Namespace) -> int:
    """Run the parsed subcommand; then (also when it raised) list every file it wrote."""
    from reasoning.files import recording

    with recording() as written:
        try:
            return args.run(args)
        finally:
            for path in written.paths:
                say(f"wrote: {path}", file=sys.stderr if getattr(args, "json", False) else None)


def say(text: str = "", file=None) -> None:
    """Print `text` (a line or several) with control characters escaped."""
    print(printable(text), file=file or sys.stdout)


def report_error(args: argparse.Namespace, message: str, code: int) -> int:
    """Print `message` as one line on stderr (and as JSON on stdout with --json).

    A message that starts with its place (`file:line:col: ...`) is printed as it is.
    """
    message = printable(" ".join(message.split()))
    prefix = f"rpl {args.command}: error: " if args.command else "rpl: error: "
    placed = ":" in message.split(" ")[0] or message.startswith("rpl ")
    say(message if placed else prefix + message, file=sys.stderr)
    if getattr(args, "json", False):
        print(json.dumps({"ok": False, "error": message}))
    return code


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Thread counts of numpy's linear algebra, set to 1 for the command unless the user set them:
its matrices are 7 x 7 or smaller, where a second thread only adds start-up and spinning (0.1 s
of CPU of an `rpl project` that takes 0.6 s)."""


def entry() -> None:
    """The console script (Ctrl-C while the program starts up is an interruption too)."""
    import os

    for name in BLAS_THREADS:
        os.environ.setdefault(name, "1")
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("rpl: interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
