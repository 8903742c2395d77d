"""The standard order of terms, as SWI-Prolog orders them (for `setof`, `bagof` and sorting).

Variables < numbers < strings < the empty list < symbols, keywords and source variables (by
name) < lists. Numbers compare by value, a float before an equal integer; lists compare item
by item, a shorter list first when it is a prefix.
"""

from __future__ import annotations

from functools import cmp_to_key

from rpl.sexp import NIL, Keyword, Symbol, Var

from reasoning.unify import LVar, deref

_ATOM_KIND = {Symbol: 0, Keyword: 1, Var: 2}


def _rank(t) -> int:
    tt = type(t)
    if tt is LVar:
        return 0
    if tt is int or tt is float:
        return 1
    if tt is str:
        return 2
    if t is NIL:
        return 3
    if tt is tuple:
        return 5
    return 4


def _cmp(x, y) -> int:
    return (x > y) - (x < y)


def _compare_atoms(a, b, rank: int, ages: dict | None = None) -> int:
    if rank == 0:
        if ages is not None:
            x, y = ages.get(a), ages.get(b)
            if x is not None and y is not None:
                return _cmp(x, y)
        return _cmp(id(a), id(b))
    if rank == 1:
        c = _cmp(a, b)
        return c if c else _cmp(type(a) is int, type(b) is int)
    if rank == 4:
        return _cmp((a.name, _ATOM_KIND.get(type(a), 3)), (b.name, _ATOM_KIND.get(type(b), 3)))
    return _cmp(a, b) if rank == 2 else 0


def compare(a, b, ages: dict | None = None) -> int:
    """-1, 0 or 1 as internal term `a` is before, equal to or after `b` in the standard order.

    Variables compare by `ages` (variable -> number, older first) where it gives both, else by
    identity, which is stable within one run but arbitrary.
    """
    pending = [(a, b)]
    while pending:
        a, b = pending.pop()
        a, b = deref(a), deref(b)
        if a is b:
            continue
        ra, rb = _rank(a), _rank(b)
        if ra != rb:
            return -1 if ra < rb else 1
        if ra == 5:
            pending.append((a[1], b[1]))
            pending.append((a[0], b[0]))
            continue
        c = _compare_atoms(a, b, ra, ages)
        if c:
            return c
    return 0


def sort_key_by_age(ages: dict):
    """A `key=` for `sorted` that orders internal terms in the standard order, variables by
    `ages` (see `compare`)."""
    return cmp_to_key(lambda a, b: compare(a, b, ages))
