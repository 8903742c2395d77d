"""The top-level forms of .rpl files: one registry of which package reads which head.

A plan file may hold plans and goals (read by `rpl.program`), worlds (`projection.worldfile`),
robots (`projection.robotfile`), clauses (`reasoning`) and rules (`rules`), and each reader
skips the heads the others own. Each head is registered once with its owner, the noun
`rpl check` counts it by, and the checker of its owner: `check(files) -> [InputError]`, given
every file's forms, checking only its own heads. The packages below `rpl` declare their heads
(`reasoning.check.TOP_LEVEL_FORMS`, `projection.worldfile.TOP_LEVEL_FORMS`,
`projection.robotfile.TOP_LEVEL_FORMS`); packages above it call `register`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

from projection import robotfile, worldfile
from reasoning import check as clause_check
from rpl import checker
from rpl.sexp import NIL, InputError, List, Symbol, to_text

Check = Callable[[Sequence[List]], list[InputError]]


@dataclass(frozen=True)
class TopLevelForm:
    """A head that starts a top-level form, the package that reads it, and its checker."""

    head: Symbol
    owner: str
    noun: str
    check: Check


FORMS: dict[Symbol, TopLevelForm] = {}


def register(owner: str, nouns: Mapping[str, str], check: Check) -> None:
    """Register the heads of `nouns` (head name -> noun) as read by `owner`, checked by `check`."""
    for name, noun in nouns.items():
        head = Symbol(name)
        known = FORMS.get(head)
        if known is not None and known.owner != owner:
            raise ValueError(f"top-level form {name} is already owned by {known.owner}")
        FORMS[head] = TopLevelForm(head, owner, noun, check)


register("rpl", {"def-plan": "plan", "def-goal": "goal", "replace-task-code": "replacement"},
         checker.check_plan_files)
register("projection", worldfile.TOP_LEVEL_FORMS, worldfile.check_files)
register("projection", robotfile.TOP_LEVEL_FORMS, robotfile.check_files)
register("reasoning", clause_check.TOP_LEVEL_FORMS, clause_check.check_files)


def heads_not_of(owner: str) -> frozenset[Symbol]:
    """The heads other readers than `owner` take (for `owner` to skip)."""
    return frozenset(f.head for f in FORMS.values() if f.owner != owner)


def check_heads(files: Sequence[List]) -> list[InputError]:
    """An error for every top-level form that is not a list starting with a registered head."""
    errors = []
    for forms in files:
        for i, form in enumerate(forms):
            span = forms.span_at(i)
            if not isinstance(form, List) or form is NIL:
                errors.append(InputError("expected a top-level form such as (def-plan ...), "
                                         f"found {_short(form)}", span))
            elif not isinstance(form[0], Symbol):
                errors.append(InputError(f"a top-level form starts with a symbol, not "
                                         f"{_short(form[0])}", span))
            elif form[0] not in FORMS:
                known = ", ".join(sorted(h.name for h in FORMS))
                errors.append(InputError(f"unknown top-level form '{to_text(form[0])}' "
                                         f"(known: {known})", span))
    return errors


def _short(term: object, width: int = 60) -> str:
    """A term's text cut to `width` characters: an error message stays one readable line."""
    text = to_text(term)
    return text if len(text) <= width else text[: width - 3] + "..."


def check_files(files: Sequence[List]) -> list[InputError]:
    """Every error in `files` (each the forms of one file, checked together), in file order."""
    errors = check_heads(files)
    for check in dict.fromkeys(f.check for f in FORMS.values()):
        errors += check(files)
    return sorted(errors, key=error_order(files))


def error_order(files: Sequence[List]) -> Callable[[InputError], tuple]:
    """Sort key: errors by file (in the given order), then line and column."""
    order = {forms.span.file if forms.span else None: i for i, forms in enumerate(files)}

    def key(e: InputError) -> tuple:
        s = e.span
        return (order.get(s.file, len(order)), s.line, s.column) if s else (len(order), 0, 0)
    return key


def count_forms(forms: List) -> dict[str, int]:
    """How many forms of each registered head a file holds, in order of first appearance."""
    counts: dict[str, int] = {}
    for form in forms:
        if isinstance(form, List) and form is not NIL and isinstance(form[0], Symbol) \
                and form[0] in FORMS:
            counts[form[0].name] = counts.get(form[0].name, 0) + 1
    return counts


def noun(head: str) -> str:
    """The noun a head's forms are counted by (`def-plan` -> `plan`)."""
    form = FORMS.get(Symbol(head))
    return form.noun if form else head
