"""The clause database: predicates by name and arity, fact groups, first-argument indexing.

A `Pred` is what a goal tuple `(pred, arg...)` starts with. A user predicate keeps its clauses
and, rebuilt after each change, the candidates the solver picks by the first argument:
`on_var` (all clauses), `on_cons` (first argument a non-empty list), `index[atom]` and
`on_other` (an atom no clause head names); each is the one clause function itself when there
is exactly one, else a list (empty: no candidate). A built-in has `fn` set instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from rpl.sexp import Symbol, Term, to_text

from reasoning.errors import QueryError
from reasoning.unify import LVar, deref

ANY = object()   # index key of a clause whose first argument is a variable
CONS = object()  # index key of a clause whose first argument is a non-empty list


def _pick(fns: list):
    """A candidate list as the solver wants it: one function itself, else the list."""
    return fns[0] if len(fns) == 1 else fns


class Pred:
    """A predicate: a name, an arity (None: any) and either clauses or a built-in `fn`."""

    __slots__ = ("name", "arity", "fn", "clauses", "dynamic", "index", "on_cons", "on_var",
                 "on_other", "owner", "extendable", "show")

    def __init__(self, name: Symbol, arity: int | None, fn: Callable | None = None,
                 show: Callable | None = None):
        self.name, self.arity, self.fn = name, arity, fn
        self.show = show  # goal tuple -> the user's goal it stands for (internal predicates)
        self.clauses: list[Clause] = []
        self.dynamic = False
        self.owner: str | None = None      # the fact group that defines it
        self.extendable = False            # other groups may add clauses
        self.reindex()

    @property
    def indicator(self) -> str:
        """`name/arity`, as error messages name a predicate."""
        return f"{to_text(self.name)}/{'N' if self.arity is None else self.arity}"

    @property
    def defined(self) -> bool:
        """True if calling it is not an error: a built-in, dynamic, or with clauses."""
        return self.fn is not None or self.dynamic or bool(self.clauses)

    def reindex(self) -> None:
        """Rebuild the first-argument candidate lists from `clauses`."""
        self.on_var = [c.fn for c in self.clauses]
        self.on_cons = [c.fn for c in self.clauses if c.key is ANY or c.key is CONS]
        self.on_other = []
        index: dict = {}
        for c in self.clauses:
            if c.key is ANY:
                self.on_other.append(c.fn)
                for bucket in index.values():
                    bucket.append(c.fn)
            elif c.key is not CONS:
                bucket = index.get(c.key)
                if bucket is None:
                    bucket = index[c.key] = list(self.on_other)
                bucket.append(c.fn)
        self.index = {k: _pick(v) for k, v in index.items()}
        self.on_var, self.on_cons, self.on_other = (
            _pick(self.on_var), _pick(self.on_cons), _pick(self.on_other))

    def __repr__(self) -> str:
        return f"<Pred {self.indicator}>"


@dataclass(eq=False)
class Clause:
    """One compiled clause: its Python function, first-argument key, source group and form."""

    fn: Callable
    key: object
    group: str | None
    form: Term = field(repr=False)


def first_arg_key(head) -> object:
    """The index key of an internal clause head `(name arg...)`."""
    args = deref(head[1])
    if type(args) is not tuple:
        return ANY
    a0 = deref(args[0])
    if type(a0) is LVar:
        return ANY
    return CONS if type(a0) is tuple else a0


def group_text(group: str) -> str:
    """A clause group's name for messages: `fact group NAME` or `file PATH`, escaped."""
    kind, _, name = group.partition(":")
    if kind == "group":
        return f"fact group {to_text(Symbol(name))}"
    return f"the top level of {to_text(name)}" if kind == "file" else to_text(group)


class Database:
    """The predicates of one engine, keyed by (name, arity); variadic built-ins by name."""

    def __init__(self) -> None:
        self.preds: dict[tuple[Symbol, int], Pred] = {}
        self.variadic: dict[Symbol, Pred] = {}
        self.groups: dict[str, set[Pred]] = {}

    def lookup(self, name: Symbol, arity: int) -> Pred:
        """The predicate `name/arity`, created undefined if nothing names it yet."""
        pred = self.preds.get((name, arity))
        if pred is None:
            pred = self.variadic.get(name)
            if pred is None:
                pred = self.preds[(name, arity)] = Pred(name, arity)
        return pred

    def find(self, name: Symbol, arity: int) -> Pred | None:
        """The predicate `name/arity` if it is defined, else None."""
        pred = self.preds.get((name, arity)) or self.variadic.get(name)
        return pred if pred is not None and pred.defined else None

    def add_builtin(self, name: str, arity: int | None, fn: Callable) -> Pred:
        """Install built-in `fn` as `name/arity` (arity None: any number of arguments)."""
        sym = Symbol(name)
        if arity is None:
            pred = self.variadic[sym] = Pred(sym, None, fn)
        else:
            pred = self.preds.get((sym, arity))
            if pred is None:
                pred = self.preds[(sym, arity)] = Pred(sym, arity, fn)
            elif pred.clauses:
                raise QueryError(f"{pred.indicator} has clauses and cannot become a built-in")
            else:
                pred.fn = fn
        return pred

    def declare_dynamic(self, name: Symbol, arity: int) -> None:
        """Let `name/arity` be called with no clauses (it fails instead of raising)."""
        pred = self.lookup(name, arity)
        if pred.fn is not None:
            raise QueryError(f"{pred.indicator} is a built-in and cannot be declared dynamic")
        pred.dynamic = True

    def remove_group(self, group: str) -> None:
        """Remove the clauses of `group` (a fact group, or a consulted file's top level)."""
        for pred in self.groups.pop(group, ()):
            pred.clauses = [c for c in pred.clauses if c.group != group]
            if pred.owner == group:
                pred.owner, pred.extendable = None, False
            pred.reindex()

    def check_owner(self, pred: Pred, group: str | None, extendable: frozenset, span) -> None:
        """Raise unless `group` may add clauses to `pred` (see the fact-group rules)."""
        if pred.fn is not None:
            raise QueryError(f"cannot add clauses to the built-in {pred.indicator}", span)
        if pred.owner is None or pred.owner == group or pred.extendable:
            return
        if pred.name in extendable:
            return
        raise QueryError(f"{pred.indicator} is defined by {group_text(pred.owner)} and not "
                         "declared extendable there", span)

    def add_clause(self, pred: Pred, clause: Clause, group: str | None, fact_group: bool,
                   extendable: frozenset) -> None:
        """Append `clause` to `pred`, recording which group it belongs to (reindex afterwards)."""
        if fact_group and pred.owner is None and not any(c.group != group for c in pred.clauses):
            pred.owner = group
            pred.extendable = pred.name in extendable
        pred.clauses.append(clause)
        if group is not None:
            self.groups.setdefault(group, set()).add(pred)
