"""Check .rpl files (plans, worlds, robots, facts, rules) without running them.

Prints one line `file:line:col: message` per error and exits 2, or one summary line per file
and exits 0; a `file:line:col: warning: ...` line on stderr marks a plan that calls itself
before anything can stop it (it would run until the interpreter's depth limit).
"""

from __future__ import annotations

import argparse
import json

from rpl.cli import EXIT_BAD_INPUT, EXIT_OK


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl check`."""
    parser.add_argument("files", nargs="+", metavar="FILE", help=".rpl files, checked together")


def check_files(paths: list[str], warnings: list | None = None) -> tuple[list, list]:
    """(errors, [(path, form counts)]) of checking `paths` together; the warnings (plans that
    recurse without end) are added to `warnings` if given."""
    from rpl import toplevel
    from rpl.sexp import InputError, read_file

    errors, files, summaries = [], [], []
    for path in paths:
        try:
            forms = read_file(path)
        except InputError as e:
            errors.append(e)
            continue
        files.append(forms)
        summaries.append((path, toplevel.count_forms(forms)))
    errors += toplevel.check_files(files)
    if warnings is not None and not errors:
        from rpl.checker import unconditional_recursion

        warnings += unconditional_recursion(files)
    return errors, summaries


def summary(counts: dict[str, int]) -> str:
    """`1 plan, 2 goals` from the counts of top-level forms by head."""
    from rpl.toplevel import noun

    parts = [f"{n} {noun(head)}{'s' if n != 1 else ''}" for head, n in counts.items()]
    return ", ".join(parts) or "no forms"


def run(args: argparse.Namespace) -> int:
    """Check the files; report errors or summaries."""
    warnings: list = []
    errors, summaries = check_files(args.files, warnings)
    if args.json:
        print(json.dumps({
            "ok": not errors,
            "errors": [error_json(e) for e in errors],
            "warnings": [error_json(w) for w in warnings],
            "files": [{"file": path, "forms": counts} for path, counts in summaries],
        }))
    elif errors:
        import sys

        for e in errors:
            print(e, file=sys.stderr)
    else:
        import sys

        for w in warnings:
            print(w, file=sys.stderr)
        for path, counts in summaries:
            print(f"{path}: ok ({summary(counts)})")
    return EXIT_BAD_INPUT if errors else EXIT_OK


def error_json(e) -> dict:
    """An error as a JSON object with file, line, column and message."""
    span = e.span
    return {"file": span.file if span else None, "line": span.line if span else None,
            "column": span.column if span else None, "message": e.message}
