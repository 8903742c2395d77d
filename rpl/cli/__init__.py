"""The `rpl` command: one subcommand per job, `--json` on each, one-line errors.

Each subcommand lives in its own module here with `add_arguments(parser)` and `run(args) -> int`;
modules import heavy libraries inside `run`, so that `rpl --help` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

from rpl.sexp.errors import InputError

COMMANDS = {
    "check": "check plan, world, fact and rule files without running them",
    "project": "run a plan in the pybullet simulation and record its execution trace",
    "query": "ask a Prolog-style query of clause files and an execution trace",
    "repl": "the interactive reasoning REPL: load, project and query plans",
}

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class RunFailed(Exception):
    """A run that could not complete for a reason other than bad input (exit code 1)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and a pointer to --help), exit code 2."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of `rpl` with every subcommand."""
    parser = Parser(
        prog="rpl",
        description="Plan, project, query and transform robot plans written in RPL.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, help_text in COMMANDS.items():
        module = importlib.import_module(f"rpl.cli.{name}")
        p = sub.add_parser(name, help=help_text, description=module.__doc__)
        p.add_argument("--json", action="store_true", help="print machine-readable JSON")
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run `rpl` with `argv` (default: the process arguments) and return its exit code."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except InputError as e:
        return report_error(args, str(e), EXIT_BAD_INPUT)
    except RunFailed as e:
        return report_error(args, str(e), EXIT_FAILED)
    except KeyboardInterrupt:
        return report_error(args, "interrupted", 130)
    except BrokenPipeError:
        return EXIT_FAILED


def report_error(args: argparse.Namespace, message: str, code: int) -> int:
    """Print `message` as one line on stderr (and as JSON on stdout with --json).

    A message that starts with its place (`file:line:col: ...`) is printed as it is.
    """
    message = " ".join(message.split())
    print(f"rpl {args.command}: error: {message}" if ":" not in message.split(" ")[0] else message,
          file=sys.stderr)
    if getattr(args, "json", False):
        print(json.dumps({"ok": False, "error": message}))
    return code


def entry() -> None:
    """The console script."""
    sys.exit(main())
