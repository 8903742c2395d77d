"""Static checks of clause files: the shapes of `(<- ...)`, `def-fact-group`, `load-extension`
and `dynamic` forms and of the goals in clause bodies, each error with its span.

`check_form` is what `Engine.consult` runs on each form; `check_files` is its batch form for
`rpl check`, which collects every error instead of stopping at the first.
"""

from __future__ import annotations

import os
from typing import Sequence

from rpl.sexp import NIL, InputError, List, Span, Symbol, Term, Var, to_text

from reasoning.errors import QueryError
from reasoning.symbols import CARET
from reasoning.unify import deref, list_items

CLAUSE, FACT_GROUP, LOAD_EXTENSION, DYNAMIC = (
    Symbol(n) for n in ("<-", "def-fact-group", "load-extension", "dynamic"))
CLAUSE_FORMS = frozenset({CLAUSE, FACT_GROUP, LOAD_EXTENSION, DYNAMIC})
TOP_LEVEL_FORMS = {"<-": "clause", "def-fact-group": "fact group", "load-extension": "extension",
                   "dynamic": "dynamic declaration"}
"""The top-level forms of clause files, with the noun each is counted by."""

# Arities of the built-ins whose misuse `check` can see: name -> allowed argument counts.
ARITIES: dict[str, tuple[int, ...]] = {
    "cut": (0,), "true": (0,), "fail": (0,), "false": (0,), "not": (1,), "thnot": (1,),
    "->": (2, 3), "==": (2,), "bound": (1,), "ground": (1,), "<": (2,), ">": (2,), "<=": (2,),
    ">=": (2,), "member": (2,), "append": (3,), "length": (2,), "findall": (3,), "bagof": (3,),
    "setof": (3,), "forall": (2,), "once": (1,), "ignore": (1,), "between": (3,), "^": (2,),
}
CONTROL_ARGS = {"and": "all", "or": "all", "not": "all", "thnot": "all", "->": "all",
                "once": "all", "ignore": "all", "forall": "all", "call": "first",
                "findall": "second", "bagof": "second", "setof": "second"}
MIN_ARGS = {"lisp-fun": 2, "lisp-pred": 1, "call": 1}


def _span(term: Term, default: Span | None) -> Span | None:
    return term.span if isinstance(term, List) and term.span else default


def check_goal(goal: Term, span: Span | None) -> None:
    """Raise QueryError unless `goal` (a reader term) is a callable goal, checked recursively
    (with an explicit stack: control constructs may nest as deep as memory allows)."""
    stack = [(goal, span)]
    while stack:
        goal, span = stack.pop()
        subgoals = _check_one_goal(goal, _span(goal, span))
        stack.extend(reversed(subgoals))


def _check_one_goal(goal: Term, span: Span | None) -> list:
    """Check `goal` itself; return its subgoals to check, each with its span."""
    if type(goal) is Var or type(goal) is Symbol:
        return []
    if not isinstance(goal, List) or goal is NIL:
        raise QueryError(f"{to_text(goal)} is not a goal: a goal is a list (PREDICATE ARG...)", span)
    head = goal[0]
    if type(head) is not Symbol:
        raise QueryError(f"goal {to_text(goal)} does not start with a predicate name", span)
    if goal.tail is not NIL:
        raise QueryError(f"goal {to_text(goal)} has a dotted tail", span)
    if head in CLAUSE_FORMS:
        raise QueryError(f"({head.name} ...) is a top-level form of clause files, not a goal: "
                         "put it in a file and consult that (rpl query -f FILE, "
                         "engine.consult)", span)
    n = len(goal) - 1
    name = head.name
    allowed = ARITIES.get(name)
    if allowed is not None and n not in allowed:
        want = " or ".join(str(a) for a in allowed)
        raise QueryError(f"{name} takes {want} argument{'s' if allowed != (1,) else ''}, "
                         f"not {n}: {to_text(goal)}", span)
    if n < MIN_ARGS.get(name, 0):
        raise QueryError(f"{name} needs at least {MIN_ARGS[name]} argument(s): {to_text(goal)}",
                         span)
    which = CONTROL_ARGS.get(name)
    if name == "call" and n > 1:
        which = None  # (call (member ?x) ?l): the first argument is a partial goal
    subgoals = (goal[1:] if which == "all" else goal[1:2] if which == "first"
                else goal[2:3] if which == "second" else ())
    out = []
    for i, sub in enumerate(subgoals):
        index = 1 + i if which != "second" else 2
        if name in ("bagof", "setof"):
            sub, _ = strip_carets(sub)
        out.append((sub, goal.span_at(index)))
    return out


def strip_carets(goal) -> tuple[object, list]:
    """The goal inside `(^ V (^ W G))` and the terms V, W... quantified there.

    Works on a reader term (for `check_goal`) and on an internal term (for bagof and setof
    at run time, bindings followed).
    """
    quantified: list = []
    while True:
        if isinstance(goal, List):
            if len(goal) != 3 or goal.tail is not NIL or goal[0] is not CARET:
                break
            v, goal = goal[1], goal[2]
        else:
            goal = deref(goal)
            if type(goal) is not tuple or deref(goal[0]) is not CARET:
                break
            args, tail = list_items(goal[1])
            if len(args) != 2 or tail is not NIL:
                break
            v, goal = args
        quantified.append(v)
    return deref(goal), quantified


def check_clause(form: List, span: Span | None, builtin_ok: bool = False) -> tuple[Symbol, int]:
    """Raise QueryError unless `form` is `(<- HEAD GOAL...)`; return the head's name and arity."""
    span = _span(form, span)
    if len(form) < 2 or form.tail is not NIL:
        raise QueryError("a clause is (<- HEAD GOAL...)", span)
    head = form[1]
    head_span = form.span_at(1)
    if type(head) is Symbol:
        name, arity = head, 0
    elif isinstance(head, List) and head is not NIL and type(head[0]) is Symbol:
        if head.tail is not NIL:
            raise QueryError(f"clause head {to_text(head)} has a dotted tail", head_span)
        name, arity = head[0], len(head) - 1
    else:
        raise QueryError(f"clause head {to_text(head)} is not (NAME ARG...)", head_span)
    if builtin_ok:
        pass
    elif name in CLAUSE_FORMS or name.name in ("and", "or", "cut", "->", "call", "lisp-fun",
                                             "lisp-pred") or name.name in ARITIES:
        raise QueryError(f"cannot define clauses for the built-in {name.name}", head_span)
    for i in range(2, len(form)):
        check_goal(form[i], form.span_at(i))
    return name, arity


def check_fact_group(form: List, span: Span | None) -> tuple[Symbol, frozenset]:
    """Raise QueryError unless `form` is `(def-fact-group NAME (PRED...) CLAUSE...)`."""
    span = _span(form, span)
    if len(form) < 3 or form.tail is not NIL:
        raise QueryError("a fact group is (def-fact-group NAME (EXTENDABLE-PREDICATE...) "
                         "CLAUSE...)", span)
    name, extendable = form[1], form[2]
    if type(name) is not Symbol:
        raise QueryError(f"fact group name {to_text(name)} is not a symbol", form.span_at(1))
    if not isinstance(extendable, List) or extendable.tail is not NIL or not all(
            type(p) is Symbol for p in extendable):
        raise QueryError("the second element of def-fact-group is the list of extendable "
                         "predicate names", form.span_at(2))
    for i in range(3, len(form)):
        clause = form[i]
        if not (isinstance(clause, List) and clause and clause[0] is CLAUSE):
            raise QueryError(f"def-fact-group {to_text(name)} holds only (<- ...) clauses, not "
                             f"{to_text(clause)[:60]}", form.span_at(i))
        check_clause(clause, form.span_at(i), builtin_ok=name.name == "%prelude")
    return name, frozenset(extendable)


def extension_path(form: List, span: Span | None, must_exist: bool = True) -> str:
    """The file named by `(load-extension "FILE")`, relative to the form's file; checked."""
    span = _span(form, span)
    if len(form) != 2 or not isinstance(form[1], str) or form.tail is not NIL:
        raise QueryError('load-extension takes one file name: (load-extension "file.hy")', span)
    path = form[1]
    if span is not None and not os.path.isabs(path) and not span.file.startswith("<"):
        path = os.path.join(os.path.dirname(span.file), path)
    check_extension_file(path, span, must_exist)
    return path


def check_extension_file(path: str, span: Span | None, must_exist: bool = True) -> None:
    """Raise QueryError unless `path` names a .hy or .py file (that exists, if `must_exist`)."""
    if not path.endswith((".hy", ".py")):
        raise QueryError(f"extension {path!r} is neither a .hy nor a .py file", span)
    if must_exist and not os.path.isfile(path):
        raise QueryError(f"extension file {path} does not exist", span)


def dynamic_indicators(form: List, span: Span | None) -> list[tuple[Symbol, int]]:
    """The `name/arity` pairs of `(dynamic NAME/ARITY...)`, checked."""
    span = _span(form, span)
    out = []
    for i in range(1, len(form)):
        item = form[i]
        name, _, arity = item.name.rpartition("/") if type(item) is Symbol else ("", "", "")
        if not name or not arity.isdigit():
            raise QueryError(f"dynamic declares NAME/ARITY, e.g. (dynamic seen/2), not "
                             f"{to_text(item)}", form.span_at(i))
        out.append((Symbol(name), int(arity)))
    if not out:
        raise QueryError("dynamic declares NAME/ARITY..., e.g. (dynamic seen/2)", span)
    return out


def check_form(form: Term, span: Span | None) -> None:
    """Raise QueryError if `form`, a clause-file form, is malformed (other forms pass)."""
    if not isinstance(form, List) or form is NIL:
        return
    head = form[0]
    if head is CLAUSE:
        check_clause(form, span)
    elif head is FACT_GROUP:
        check_fact_group(form, span)
    elif head is LOAD_EXTENSION:
        extension_path(form, span)
    elif head is DYNAMIC:
        dynamic_indicators(form, span)


def check_files(files: Sequence[List]) -> list[InputError]:
    """Every error in the clause forms of `files` (each the forms of one file); other forms
    are left to their owners."""
    errors: list[InputError] = []
    for forms in files:
        for i, form in enumerate(forms):
            try:
                check_form(form, forms.span_at(i))
            except InputError as e:
                errors.append(e)
    return errors
