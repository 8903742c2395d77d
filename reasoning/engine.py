"""The engine: a clause database, registries of Python callables, and queries over them.

    e = Engine()         # Engine(step_limit=None, occurs_check=False, memory_limit="default")
    e.consult("(<- (parent tom bob)) (<- (parent bob ann))")
    for s in e.query("(parent ?x ?y)"):
        print(s["?x"], s["?y"])

Python predicates (`register_predicate`) follow this protocol: `fn(engine, args)` gets a tuple
with one reader term per argument (an argument that is an unbound variable is None; a variable
nested inside an argument shows as a `Var` named `_gN`) and returns an iterable of solutions,
each a tuple of `arity` terms unified with the arguments in order (None leaves an argument
alone), or True (one solution, no bindings) or False/None (no solution). Python lists and
tuples in a solution become lists; True is the symbol `t`.
"""

from __future__ import annotations

import os
from typing import Callable, Iterator, Mapping, NamedTuple

from rpl.sexp import NIL, List, Span, Symbol, Term, Var, read, read_all, read_file, to_text

from reasoning import builtins, limits, tracepreds
from reasoning.check import (CLAUSE, DYNAMIC, FACT_GROUP, LOAD_EXTENSION, check_clause,
                             check_fact_group, check_goal, dynamic_indicators, extension_path)
from reasoning.compiler import Control, compile_clause
from reasoning.database import Clause, Database, Pred, first_arg_key
from reasoning.errors import CyclicTermError, QueryError
from reasoning.extensions import load_extension
from reasoning.solver import Controls, Machine
from reasoning.unify import LVar, deref, from_sexp, to_sexp, unify, unify_oc


PRELUDE_GROUP = "group:%prelude"  # the fact group of member/append (builtins.PRELUDE)

CONTROL = (("->", 2), ("->", 3), ("and", None), ("or", None), ("cut", 0))
"""The control constructs that clauses compile (name, arity; None: any number of arguments)."""


class Predicate(NamedTuple):
    """A predicate a query can call (`Engine.predicates`): its name, its arity (None: any
    number of arguments) and its kind: `control`, `built-in`, `trace`, `python`, `clause`
    or `dynamic`."""

    name: str
    arity: int | None
    kind: str


class Engine:
    """A Prolog engine over s-expressions: clauses, built-ins, Python callables, a trace."""

    def __init__(self, step_limit: int | None = None, occurs_check: bool = False,
                 memory_limit: int | None | str = "default"):
        self.step_limit = step_limit
        self.memory_limit = (limits.default_memory_limit() if memory_limit == "default"
                             else memory_limit)  # bytes a query may grow the process by
        self.occurs_check = occurs_check
        self.unify = unify_oc if occurs_check else unify
        self.db = Database()
        self.ctl = Controls(self.db)
        self.compiler = Control(self.db.lookup, self.ctl.body, self.ctl.cut, self.ctl.or_,
                                self.ctl.ite, self.ctl.call)
        self.functions: dict[str, Callable] = dict(builtins.ARITHMETIC)
        self.trace = None
        self.trace_view = None  # the trace's indexed query view, built on first use
        builtins.install(self.db)
        untraced = set(self._preds())
        tracepreds.install(self)
        self.consult_forms(read_all(builtins.PRELUDE, "<prelude>"), file="<prelude>")
        builtins.show_prelude(self.db)
        self._standard = {  # what every engine starts with: (kind, fn) of each predicate
            pred: ("built-in" if pred in untraced or pred.fn is None else "trace", pred.fn)
            for pred in self._preds() if pred.defined}

    # -- loading

    def consult(self, path_or_text: str | os.PathLike, *, ignore: frozenset = frozenset()) -> None:
        """Load clauses from a file path, or from text (a str containing '(' , ';' or a newline)."""
        if isinstance(path_or_text, str) and any(c in path_or_text for c in "(;\n"):
            self.consult_forms(read_all(path_or_text), file="<string>", ignore=ignore)
        else:
            path = os.fspath(path_or_text)
            self.consult_forms(read_file(path), file=path, ignore=ignore)

    def consult_forms(self, forms: List, file: str = "<string>", *,
                      ignore: frozenset = frozenset()) -> None:
        """Load already-read forms; a file's top-level clauses replace those of its last consult."""
        group = None if file.startswith("<") else f"file:{file}"
        if group is not None:
            self.db.remove_group(group)
        touched: set = set()
        try:
            for i, form in enumerate(forms):
                self._consult_form(form, forms.span_at(i), group, ignore, touched)
        finally:
            for pred in touched:  # also after an error: clauses added so far stay usable
                pred.reindex()

    def _consult_form(self, form: Term, span: Span | None, group: str | None, ignore: frozenset,
                      touched: set) -> None:
        """Load one top-level form (see `consult_forms`)."""
        head = form[0] if isinstance(form, List) and form is not NIL else None
        if head is CLAUSE:
            self._add_clause(form, span, group, False, frozenset(), touched)
        elif head is FACT_GROUP:
            self._add_fact_group(form, span, touched)
        elif head is LOAD_EXTENSION:
            load_extension(self, extension_path(form, span), form.span or span)
        elif head is DYNAMIC:
            for name, arity in dynamic_indicators(form, span):
                self.declare_dynamic(name, arity)
        elif not (type(head) is Symbol and (head in ignore or head.name in ignore)):
            what = to_text(head) if type(head) is Symbol else "this form"
            raise QueryError(f"{what} is not a clause, def-fact-group, load-extension or "
                             "dynamic form", span)

    def _add_fact_group(self, form: List, span: Span | None, touched: set) -> None:
        name, extendable = check_fact_group(form, span)
        group = f"group:{name.name}"
        self.db.remove_group(group)
        for i in range(3, len(form)):
            self._add_clause(form[i], form.span_at(i), group, True, extendable, touched)

    def _add_clause(self, form: List, span, group, fact_group: bool, extendable, touched) -> None:
        name, arity = check_clause(form, span, builtin_ok=group == PRELUDE_GROUP)
        pred = self.db.lookup(name, arity)
        self.db.check_owner(pred, group, extendable, form.span or span)
        try:  # conversion and compilation are iterative or depth-bounded; this is a safety net
            env: dict = {}
            head = from_sexp(form[1] if isinstance(form[1], List) else List([form[1]]), env)
            body = [from_sexp(g, env) for g in form[2:]]
            fn = compile_clause(head, body, self.compiler, self.occurs_check)
        except RecursionError:
            raise QueryError("this clause is nested too deeply", form.span or span) from None
        self.db.add_clause(pred, Clause(fn, first_arg_key(head), group, form), group, fact_group,
                           extendable)
        touched.add(pred)

    # -- registries

    def register(self, name: str, fn: Callable) -> None:
        """Make `fn` callable from `(lisp-fun NAME ...)` and `(lisp-pred NAME ...)`."""
        self.functions[name.name if isinstance(name, Symbol) else name] = fn

    def register_predicate(self, name: str, arity: int, fn: Callable) -> None:
        """Define `name/arity` by Python function `fn(engine, args)` (protocol: module docstring)."""
        self.db.add_builtin(name, arity, builtins.foreign_predicate(self, name, arity, fn))

    def declare_dynamic(self, name: str | Symbol, arity: int) -> None:
        """Let `name/arity` have no clauses: calling it then fails instead of raising."""
        self.db.declare_dynamic(Symbol(name) if isinstance(name, str) else name, arity)

    def use_trace(self, trace) -> None:
        """Answer the trace predicates (task-goal, holds, occurs, ...) from `trace`."""
        self.trace = trace
        self.trace_view = None

    # -- queries

    def query(self, goal: str | Term, *, step_limit: int | None = None,
              bindings: Mapping[Var, Term] | None = None) -> Iterator[dict[str, Term]]:
        """Solutions of `goal`, lazily: one dict per solution mapping "?var" to its value.

        `bindings` give some of the goal's variables values before it runs; a value is data
        (a `?x` inside it is a constant, as in recorded plan code).
        """
        term = read(goal, "<query>") if isinstance(goal, str) else goal
        span = term.span if isinstance(term, List) else None
        try:  # checking and conversion are iterative; this is a safety net
            check_goal(term, span)
            env: dict = {}
            for var, value in (bindings or {}).items():
                env[var] = LVar()
                env[var].ref = from_sexp(value)
            internal = from_sexp(term, env)
        except RecursionError:
            raise QueryError("the query is nested too deeply", span) from None
        names = [v for v in source_vars(term) if v in env]
        return self._solve(internal, names, env,
                           step_limit if step_limit is not None else self.step_limit)

    def _solve(self, internal, names: list[Var], env: dict,
               step_limit: int | None) -> Iterator[dict[str, Term]]:
        m = Machine(self, step_limit, self.memory_limit)
        m.names = query_naming(names, env)
        for _ in m.run(m.to_cont(internal, 0, None)):
            yield answer(names, env)

    # -- what it knows

    def predicates(self) -> list[Predicate]:
        """Every predicate a query can call, sorted by name and arity: the control constructs,
        the built-ins (with the prelude's `member` and `append`), the trace predicates, and
        what came since: Python predicates (`register_predicate`, extensions), predicates with
        clauses, dynamic declarations. The solver's internal helpers (`%...`) are left out."""
        out = [Predicate(name, arity, "control") for name, arity in CONTROL]
        for pred in self._preds():
            if pred.defined and not pred.name.name.startswith("%"):
                out.append(Predicate(pred.name.name, pred.arity, self._kind(pred)))
        return sorted(out, key=lambda p: (p.name, -1 if p.arity is None else p.arity))

    def _preds(self) -> list[Pred]:
        """Every predicate of the database, of one arity or of any."""
        return [*self.db.preds.values(), *self.db.variadic.values()]

    def _kind(self, pred: Pred) -> str:
        """The `Predicate.kind` of a defined predicate of this engine."""
        kind, fn = self._standard.get(pred, (None, None))
        if kind is not None and fn is pred.fn:
            return kind
        if pred.fn is not None:
            return "python"
        return "clause" if pred.clauses else "dynamic"


def source_vars(term: Term) -> list[Var]:
    """The named variables of reader term `term`, in order of first appearance."""
    out: dict = {}
    stack = [term]
    while stack:
        t = stack.pop()
        if isinstance(t, List):
            if t.tail is not NIL:
                stack.append(t.tail)
            stack.extend(reversed(t))
        elif type(t) is Var and not t.is_anonymous:
            out[t] = None
    return list(out)


def answer(names: list[Var], env: dict) -> dict[str, Term]:
    """One solution: each query variable's value; unbound ones named after a query variable."""
    naming = query_naming(names, env)
    out = {}
    for v in names:
        try:
            out["?" + v.name] = to_sexp(env[v], naming)
        except CyclicTermError:
            raise CyclicTermError(f"the value of ?{v.name} is a cyclic term "
                                  "(Engine(occurs_check=True) prevents cyclic terms)") from None
    return out


def query_naming(names: list[Var], env: dict) -> dict:
    """For `to_sexp`: each unbound variable that is the value of a query variable, named after
    the first such query variable."""
    naming: dict = {}
    for v in names:
        value = deref(env[v])
        if type(value) is LVar and value not in naming:
            naming[value] = v
    return naming
