"""Writing a transformed plan back as a plan file, and the diff that shows what changed.

The file keeps the original text as written (comments included), with its `(use-world "...")`
path adjusted to the new file's folder, and ends with one `(replace-task-code PATH CODE)` form
per replacement the transformation made, so that it loads, checks and projects again.
Replacements written by an earlier `rpl transform` (after the marker comment) are rewritten.
"""

from __future__ import annotations

import difflib
import os

from rpl.sexp import NIL, List, Symbol, Term, read_all, to_text

MARKER = ";;; Code replacements made by rpl transform"
WIDTH = 96
USE_WORLD, REPLACE = Symbol("use-world"), Symbol("replace-task-code")


def pretty(term: Term, indent: int = 0, width: int = WIDTH, depth: int = 0) -> str:
    """`term` printed over several lines where it is too long for one: the head and the atoms
    that follow it on the first line, each further item on a line of its own, indented."""
    flat = to_text(term)
    if len(flat) + indent <= width or not isinstance(term, List) or term is NIL or depth > 40 \
            or not term.is_proper:
        return flat
    items = list(term)
    first = "(" + pretty(items[0], indent + 1, width, depth + 1)
    k = 1
    while k < len(items) and not isinstance(items[k], List) and \
            indent + len(first) + 1 + len(to_text(items[k])) <= width:
        first += " " + to_text(items[k])
        k += 1
    inner = indent + 2
    lines = [first] + [" " * inner + pretty(item, inner, width, depth + 1) for item in items[k:]]
    return "\n".join(lines) + ")"


def replacement_forms(replacements: dict[Term, Term]) -> str:
    """The replace-task-code forms of `replacements`, one after another."""
    out = []
    for path, code in replacements.items():
        parts = "\n   ".join(pretty(part, 3) for part in path)
        out.append(f"(replace-task-code\n  ({parts})\n  {pretty(code, 2)})")
    return "\n\n".join(out)


def transformed_text(text: str, source: str, out: str, replacements: dict[Term, Term],
                     explanation: list[str] = ()) -> str:
    """The text of the plan file `out`: the plan at `source` (its `text`) with `replacements`."""
    kept = text.split(MARKER)[0].rstrip() + "\n"
    kept = _moved_world(kept, source, out)
    already = {form[1]: form[2] for form in read_all(kept, source)
               if isinstance(form, List) and form is not NIL and form[0] is REPLACE and len(form) == 3}
    new = {p: c for p, c in replacements.items() if already.get(p) != c}
    if not new:
        return kept
    lines = [MARKER] + [f";;; {line}" for line in explanation]
    return kept + "\n" + "\n".join(lines) + "\n\n" + replacement_forms(new) + "\n"


def _moved_world(text: str, source: str, out: str) -> str:
    """`text` with the path of its use-world form made relative to `out`'s folder."""
    forms = read_all(text, source)
    for i, form in enumerate(forms):
        if isinstance(form, List) and form is not NIL and form[0] is USE_WORLD and len(form) == 2 \
                and isinstance(form[1], str) and not os.path.isabs(form[1]):
            world = os.path.normpath(os.path.join(os.path.dirname(source), form[1]))
            moved = os.path.relpath(world, os.path.dirname(os.path.abspath(out)) or ".")
            if moved.startswith(".."):
                moved = os.path.abspath(world)
            if moved != form[1]:
                old, new = to_text(form[1]), to_text(moved)
                start = _offset(text, forms.span_at(i))
                at = text.index(old, start)
                return text[:at] + new + text[at + len(old):]
    return text


def _offset(text: str, span) -> int:
    lines = text.split("\n")
    return sum(len(line) + 1 for line in lines[: span.line - 1]) + span.column - 1


def diff(before: str, after: str, before_name: str, after_name: str) -> str:
    """A unified diff of two plan texts."""
    return "".join(difflib.unified_diff(before.splitlines(keepends=True), after.splitlines(keepends=True),
                                        before_name, after_name))
