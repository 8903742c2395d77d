"""Prolog-style reasoning over s-expression terms and over execution traces.

    from reasoning import Engine, Trace
    e = Engine(step_limit=None, occurs_check=False, memory_limit="default")
    e.consult("rules.rpl")                     # (<- ...), (def-fact-group ...), (dynamic p/2), ...
    e.use_trace(Trace.load("run.jsonl"))
    for solution in e.query("(task-goal ?t (achieve ?g))"):
        print(solution["?t"], solution["?g"])
    e.predicates()                             # [Predicate(name, arity, kind)...], sorted

Errors: `QueryError` (an `InputError` with a span) for malformed clauses and queries;
`ReasoningError` and its subclasses for errors while a query runs (undefined predicate, step
or memory limit, an exception in a Python callable, a bad argument to a built-in, an unregistered
`lisp-fun` name, a cyclic term). The query language is documented in docs/reasoning.md.
"""

from reasoning.check import check_files
from reasoning.engine import Engine
from reasoning.errors import (ArgumentError, CallError, CyclicTermError, InstantiationError,
                              MemoryLimitExceeded, QueryError, ReasoningError, StepLimitExceeded,
                              UndefinedFunction, UndefinedPredicate)
from reasoning.trace import Event, Interval, TaskRecord, Trace
from reasoning.unify import LVar, deref, from_sexp, match, substitute, to_sexp, unify, undo

__all__ = [
    "ArgumentError", "CallError", "CyclicTermError", "Engine", "Event", "InstantiationError",
    "Interval", "LVar", "MemoryLimitExceeded", "QueryError", "ReasoningError", "StepLimitExceeded", "TaskRecord", "Trace",
    "UndefinedFunction", "UndefinedPredicate", "check_files", "deref", "from_sexp", "match",
    "substitute", "to_sexp", "undo", "unify",
]
