"""The symbols the engine gives a meaning of its own in goals, defined once for every module."""

from __future__ import annotations

from rpl.sexp import Symbol

AND, OR, ARROW, CUT, TRUE, NOT = (Symbol(n) for n in ("and", "or", "->", "cut", "true", "not"))
CARET = Symbol("^")  # (^ V G) in bagof/setof: V is not a free variable of G
