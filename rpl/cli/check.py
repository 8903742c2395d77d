"""Check .rpl files (plans, worlds, facts, rules) without running them.

Prints one line `file:line:col: message` per error and exits 2, or one summary line per file
and exits 0.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from typing import Callable

from rpl.cli import EXIT_BAD_INPUT, EXIT_OK


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl check`."""
    parser.add_argument("files", nargs="+", metavar="FILE", help=".rpl files, checked together")


def other_checkers() -> dict[str, Callable]:
    """Checkers of the non-plan top-level forms (facts, worlds), by head symbol name."""
    from projection import worldfile
    from reasoning import check_forms as check_facts
    from reasoning.check import CLAUSE_FORMS

    checkers: dict[str, Callable] = {head.name: check_facts for head in CLAUSE_FORMS}
    for head in (worldfile.DEF_WORLD, worldfile.USE_WORLD):
        checkers[head.name] = worldfile.check_forms
    return checkers


def check_files(paths: list[str]) -> tuple[list, list]:
    """(errors, [(path, form counts)]) of checking `paths` together."""
    from rpl.checker import check_forms, error_order
    from rpl.sexp import InputError, List, Symbol, read_file

    errors, files, summaries = [], [], []
    for path in paths:
        try:
            forms = read_file(path)
        except InputError as e:
            errors.append(e)
            continue
        files.append(forms)
        heads = Counter(f[0].name for f in forms if isinstance(f, List) and f and isinstance(f[0], Symbol))
        summaries.append((path, heads))
    checkers = other_checkers()
    errors += check_forms(files, frozenset(map(Symbol, checkers)))
    for checker in set(checkers.values()):
        heads = {h for h, c in checkers.items() if c is checker}
        for forms in files:
            mine = [i for i, f in enumerate(forms) if isinstance(f, List) and f and getattr(f[0], "name", None) in heads]
            if mine:
                subset = List([forms[i] for i in mine], None, forms.span, tuple(forms.span_at(i) for i in mine))
                errors += checker(subset)
    return sorted(errors, key=error_order(files)), summaries


def summary(heads: Counter) -> str:
    """`1 plan, 2 goals` from the counts of top-level forms."""
    names = {"def-plan": "plan", "def-goal": "goal", "def-world": "world", "<-": "clause",
             "def-fact-group": "fact group", "def-flaw": "flaw", "def-tr-rule": "rule",
             "use-world": "world reference"}
    parts = [f"{n} {names.get(h, h)}{'s' if n != 1 else ''}" for h, n in heads.items()]
    return ", ".join(parts) or "no forms"


def run(args: argparse.Namespace) -> int:
    """Check the files; report errors or summaries."""
    errors, summaries = check_files(args.files)
    if args.json:
        print(json.dumps({
            "ok": not errors,
            "errors": [error_json(e) for e in errors],
            "files": [{"file": path, "forms": dict(heads)} for path, heads in summaries],
        }))
    elif errors:
        import sys

        for e in errors:
            print(e, file=sys.stderr)
    else:
        for path, heads in summaries:
            print(f"{path}: ok ({summary(heads)})")
    return EXIT_BAD_INPUT if errors else EXIT_OK


def error_json(e) -> dict:
    """An error as a JSON object with file, line, column and message."""
    span = e.span
    return {"file": span.file if span else None, "line": span.line if span else None,
            "column": span.column if span else None, "message": e.message}
