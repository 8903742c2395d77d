"""Python values as terms: what a callable returns, what a plan computes, what a trace records.

`to_term` is the one conversion: True is the symbol `t`, None and False are `()`, lists and
tuples become lists, numpy scalars their numbers, and an object that knows its own term (a
plan's designator) gives it through an `as_term()` method. Anything else, and NaN, is
`NotATerm`, and so is an integer of more than 4300 digits (no text reads back as it).
Iterative, so data nests as deep as memory allows.
"""

from __future__ import annotations

import math

from rpl.sexp import NIL, Keyword, List, Symbol, Term, Var

from reasoning.limits import LARGEST_INTEGER, MAX_INTEGER_DIGITS

T = Symbol("t")


class NotATerm(TypeError):
    """A value that has no term (an arbitrary object, NaN, ...)."""


def _atom(value) -> Term:
    """The term of a value that is not a list, tuple or List."""
    if value is True:
        return T
    if value is None or value is False:
        return NIL
    if isinstance(value, (Symbol, Keyword, Var, str)):
        return value
    if isinstance(value, int):
        if not -LARGEST_INTEGER <= value <= LARGEST_INTEGER:
            raise NotATerm(f"an integer of more than {MAX_INTEGER_DIGITS} digits, which is not a "
                           "term (it could not be printed or read back)")
        return int(value)
    if isinstance(value, float):
        if math.isnan(value):
            raise NotATerm("NaN, which is not a term")
        return float(value)
    as_term = getattr(value, "as_term", None)
    if callable(as_term):
        return as_term()
    item = getattr(value, "item", None)  # numpy scalars
    if callable(item):
        return _atom(item())
    raise NotATerm(f"{type(value).__name__} {value!r}, which is not a term")


def _is_sequence(value) -> bool:
    return isinstance(value, (list, tuple)) and value is not NIL


def to_term(value) -> Term:
    """The term of a Python value (see the module docstring); spans of Lists are kept."""
    if type(value) is int and -LARGEST_INTEGER <= value <= LARGEST_INTEGER:
        return value  # the common case of arithmetic, first
    if not _is_sequence(value):
        return _atom(value)
    # Post-order over an explicit stack: each frame is (value, converted items so far).
    root: list = []
    stack = [(value, [])]
    while stack:
        seq, done = stack[-1]
        if len(done) < len(seq):
            item = tuple.__getitem__(seq, len(done)) if isinstance(seq, List) else seq[len(done)]
            if _is_sequence(item):
                stack.append((item, []))
            else:
                done.append(_atom(item))
            continue
        stack.pop()
        if isinstance(seq, List):
            tail = to_term(seq.tail) if seq.tail is not NIL else NIL
            term = List(done, tail, seq.span, seq.spans)
        else:
            term = List(done)
        (stack[-1][1] if stack else root).append(term)
    return root[0]
