"""Value readers of the clauses of world and robot files: each takes a clause's value and gives
the parsed value, or None if the value is not of its kind (its docstring names the kind, for
the error message)."""

from __future__ import annotations

import math
from typing import Callable

from rpl.sexp import List, Symbol, Term


def number(v: Term) -> float | None:
    """a finite number"""
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
        return float(v)
    return None


def numbers(n: int) -> Callable[[Term], tuple | None]:
    """A reader of a list of `n` finite numbers."""
    def parse(v: Term):
        if isinstance(v, List) and len(v) == n and v.is_proper and all(number(x) is not None for x in v):
            return tuple(float(x) for x in v)
        return None
    parse.__doc__ = f"a list of {n} finite numbers"
    return parse


def name(v: Term) -> str | None:
    """a symbol"""
    return v.name if isinstance(v, Symbol) else None
