"""The text of internal terms and goals for error messages: bounded, iterative, query
variables by their names.

A message shows at most `LIMIT` characters of a term (a goal over a million-element list is
one short line, not megabytes), so printing never converts more of a term than it shows and
a cyclic term simply ends in `...`. Goals of the solver's internal predicates show as the
user's goal they stand for (`(%member ?ys ?x ?y)` as `(member ?x (?y . ?ys))`), through the
`show` function of their `Pred`.
"""

from __future__ import annotations

from rpl.sexp import NIL, Symbol, Var
from rpl.sexp.terms import atom_text

from reasoning.unify import LVar, cons_list, deref as _deref

LIMIT = 200
"""Characters of a term that a message shows; longer terms end in `...`."""



class _Mark(str):
    """Literal output on the printer's stack, as opposed to a term (which may be a string)."""


_CLOSE, _SPACE, _DOT, _MORE = _Mark(")"), _Mark(" "), _Mark(" . "), _Mark(" ...")


def term_text(t, names: dict | None = None, limit: int = LIMIT) -> str:
    """Canonical text of internal term `t`, cut to about `limit` characters with `...`.

    `names` (LVar -> Var) names unbound variables; any other shows as `?_gN`, recorded there.
    """
    if names is None:
        names = {}
    out: list[str] = []
    size = 0
    stack: list = [t]
    while stack and size <= limit:
        x = stack.pop()
        if type(x) is not _Mark:
            x = _deref(x)
            if type(x) is tuple:
                out.append("(")
                size += 1
                stack.append(_CLOSE)
                _push_items(stack, x)
                continue
            x = _atom(x, names)
        out.append(x)
        size += len(x)
    text = "".join(out)
    return text if not stack and len(text) <= limit else text[:limit] + "..."


def _push_items(stack: list, pair: tuple) -> None:
    """Push the items of the list starting at `pair` (the last first) with their separators;
    at most LIMIT of them, which is more than a message shows."""
    items = []
    rest = pair
    while type(rest) is tuple and len(items) < LIMIT:
        items.append(rest[0])
        rest = _deref(rest[1])
    if type(rest) is tuple:
        stack.append(_MORE)
    elif rest is not NIL:
        stack.append(rest)
        stack.append(_DOT)
    for i in range(len(items) - 1, -1, -1):
        stack.append(items[i])
        if i:
            stack.append(_SPACE)


def _atom(x, names: dict) -> str:
    if type(x) is LVar:
        var = names.get(x)
        if var is None:
            var = names[x] = Var(f"_g{len(names) + 1}")
        return "?" + var.name
    try:
        return atom_text(x)
    except (TypeError, ValueError):  # not a term: an internal value, an unprintable number
        return f"<{type(x).__name__}>"


def goal_term(goal: tuple):
    """The internal term of goal tuple `goal` (pred, arg...); an internal predicate's goal is
    the user's goal it stands for."""
    pred = goal[0]
    if pred.show is not None:
        return pred.show(goal)
    args = goal[1:]
    if pred.arity is not None:
        args = args[:pred.arity]
    elif args == (None,):  # a variadic built-in called with no arguments
        args = ()
    return cons_list((pred.name,) + tuple(args))


def goal_text(goal: tuple, names: dict | None = None, limit: int = LIMIT) -> str:
    """The text of goal tuple `goal` for a message (see `goal_term`), about `limit` long at most."""
    return term_text(goal_term(goal), dict(names or ()), limit)


class _Shown:
    """A stand-in predicate: `shown(term)` is a goal tuple that shows as `term`."""

    name, arity, fn = Symbol("%term"), 1, None

    @staticmethod
    def show(goal: tuple):
        return goal[1]


def shown(term) -> tuple:
    """A goal tuple for messages that shows as internal term `term` (a goal being resumed)."""
    return (_Shown, term)
