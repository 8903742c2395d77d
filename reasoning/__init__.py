"""Prolog-style reasoning over s-expression terms and over execution traces.

Built so far: `reasoning.unify` (logic variables, unification, conversion from and to reader
terms). The engine, the clause database, the built-ins and the trace model come next.
"""

from reasoning.unify import LVar, deref, from_sexp, match, substitute, to_sexp, unify, undo

__all__ = ["LVar", "deref", "from_sexp", "match", "substitute", "to_sexp", "unify", "undo"]
