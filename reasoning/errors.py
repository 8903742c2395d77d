"""The errors of the reasoning engine: bad clauses and queries, and errors while a query runs."""

from __future__ import annotations

from rpl.sexp import InputError


class QueryError(InputError):
    """A malformed clause, fact group, declaration or query: a one-line message and its span."""


class ReasoningError(Exception):
    """An error raised while a query runs; the message names the goal that raised it."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class CyclicTermError(ReasoningError):
    """A term had to be converted or copied that contains itself (possible without the occurs
    check: `(== ?x (f ?x))`)."""


class UndefinedPredicate(ReasoningError):
    """A goal called a predicate that has no clauses and is not declared dynamic."""


class StepLimitExceeded(ReasoningError):
    """A query ran more inference steps than the engine's `step_limit`."""


class MemoryLimitExceeded(ReasoningError):
    """A query grew the process by more than the engine's `memory_limit` (a runaway)."""


class InstantiationError(ReasoningError):
    """A built-in needed a bound argument and got an unbound variable."""


class ArgumentError(ReasoningError):
    """A built-in got an argument of the wrong kind (a symbol where a number belongs, ...)."""


class UndefinedFunction(ArgumentError):
    """`lisp-fun` or `lisp-pred` named a function that is not registered."""


class CallError(ReasoningError):
    """A Python or Hy callable (lisp-fun, lisp-pred, a registered predicate) raised an exception."""
