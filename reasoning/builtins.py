"""The built-in predicates other than control: unification, type tests, arithmetic comparison,
calls into Python (`lisp-fun`, `lisp-pred`), lists, and all-solutions predicates.

Each is `fn(machine, goal, rest) -> continuation | False`, where `goal` is the tuple
`(pred, arg...)`; nondeterministic ones hand an iterator of argument tuples to
`machine.alternatives`. `member` and `append` are clauses (PRELUDE), compiled like user code.
"""

from __future__ import annotations

import math
import operator
from typing import Callable, Iterable

from rpl.sexp import NIL, Symbol, Term, to_text

from reasoning.check import strip_carets
from reasoning.errors import (ArgumentError, CallError, CyclicTermError, InstantiationError,
                              ReasoningError, UndefinedFunction)
from reasoning.order import compare, sort_key_by_age
from reasoning.solver import Machine
from reasoning.symbols import AND, ARROW, NOT, TRUE
from reasoning.values import NotATerm, to_term
from reasoning.unify import (LVar, cons_list, deref, from_sexp, is_ground, list_items, term_vars,
                             to_sexp)

PRELUDE = """(def-fact-group %prelude ()
(<- (member ?x (?y . ?ys)) (%member ?ys ?x ?y))
(<- (%member ?_ ?x ?x))
(<- (%member (?y . ?ys) ?x ?_) (%member ?ys ?x ?y))
(<- (append () ?l ?l))
(<- (append (?h . ?t) ?l (?h . ?r)) (append ?t ?l ?r)))
"""


MEMBER = Symbol("member")


def show_prelude(db) -> None:
    """Make the prelude's helper predicates show in messages as the goals they stand for."""
    # (%member ?ys ?x ?y) looks for ?x in (?y . ?ys): the user asked (member ?x (?y . ?ys)).
    db.lookup(Symbol("%member"), 3).show = lambda g: (MEMBER, (g[2], ((g[3], g[1]), NIL)))


# -- unification and type tests

def unify_(m: Machine, g, rest):
    """`(== A B)`: unify A and B (CRAM's and the paper's meaning, ISO `=`)."""
    return rest if m.unify(g[1], g[2], m.trail) else False


def bound(m: Machine, g, rest):
    """`(bound X)`: X is not an unbound variable."""
    return rest if type(deref(g[1])) is not LVar else False


def ground(m: Machine, g, rest):
    """`(ground X)`: X contains no unbound variable."""
    return rest if is_ground(g[1]) else False


# -- arithmetic comparison

def _number(m: Machine, g, i: int):
    x = deref(g[i])
    if type(x) is int or type(x) is float:
        return x
    if type(x) is LVar:
        raise InstantiationError(f"{m.goal_text(g)}: argument {i} is unbound")
    raise ArgumentError(f"{m.goal_text(g)}: argument {i} is not a number")


def comparison(name: str, op: Callable[[float, float], bool], meaning: str):
    """The built-in `(NAME A B)`: A and B are numbers and `op(A, B)` holds."""
    def compare_numbers(m: Machine, g, rest):
        return rest if op(_number(m, g, 1), _number(m, g, 2)) else False
    compare_numbers.__name__ = compare_numbers.__qualname__ = f"compare_{op.__name__}"
    compare_numbers.__doc__ = (f"`({name} A B)`: A is {meaning} B; both must be numbers "
                               "(no expression evaluation).")
    return compare_numbers


# -- Python values and calls

def python_error(m: Machine, g, e: BaseException) -> CallError:
    """The CallError naming goal `g` for exception `e` raised by (or for) a Python callable."""
    if isinstance(e, NotATerm):
        why = f"returned {e}"
    elif isinstance(e, RecursionError):
        why = "an argument or the result is nested too deeply"
    elif isinstance(e, CyclicTermError):
        why = "an argument is a cyclic term"
    elif isinstance(e, SystemExit):
        why = f"it called sys.exit({e.code!r})"
    else:
        why = f"{type(e).__name__}: {e}"
    return CallError(f"{m.goal_text(g)}: {why}")


def _callable(m: Machine, g):
    f = deref(g[1])
    if f is None:  # a goal with no arguments is padded with None
        raise ArgumentError(f"{m.goal_text(g)}: needs a function name")
    if type(f) is LVar:
        raise InstantiationError(f"{m.goal_text(g)}: the function name is unbound")
    name = f.name if type(f) is Symbol else f if type(f) is str else None
    fn = m.engine.functions.get(name) if name is not None else None
    if fn is None:
        shown = to_text(Symbol(name)) if name is not None else m.show(f)
        raise UndefinedFunction(f"{m.goal_text(g)}: no function named {shown} is "
                                "registered")
    return fn


def call_python(m: Machine, g, fn: Callable, args) -> Term:
    """Call `fn` on the reader terms of `args`; any exception becomes a CallError naming `g`."""
    try:
        names: dict = {}  # one variable is one Var in every argument
        xs = [to_sexp(a, names) for a in args]
    except CyclicTermError as e:
        raise python_error(m, g, e) from None
    try:
        return to_term(fn(*xs))
    except ReasoningError:
        raise
    except (Exception, SystemExit) as e:
        raise python_error(m, g, e) from (None if isinstance(e, (NotATerm, RecursionError)) else e)


def lisp_fun(m: Machine, g, rest):
    """`(lisp-fun F ARG... RESULT)`: call F on the ARGs, unify its value with RESULT."""
    if len(g) < 3:
        raise ArgumentError(f"{m.goal_text(g)}: lisp-fun needs a function name and a result")
    value = call_python(m, g, _callable(m, g), g[2:-1])
    return rest if m.unify(from_sexp(value), g[-1], m.trail) else False


def lisp_pred(m: Machine, g, rest):
    """`(lisp-pred F ARG...)`: succeed if F returns anything but nil/False/None."""
    if len(g) < 2:
        raise ArgumentError(f"{m.goal_text(g)}: lisp-pred needs a function name")
    return rest if call_python(m, g, _callable(m, g), g[2:]) is not NIL else False


def _divide(a, *bs):
    for b in bs:
        if isinstance(a, int) and isinstance(b, int) and b != 0 and a % b == 0:
            a = a // b
        else:
            a = a / b
    return a if bs else 1 / a


def _minus(a, *bs):
    return a - sum(bs) if bs else -a


ARITHMETIC: dict[str, Callable] = {
    "+": lambda *xs: sum(xs),
    "-": _minus,
    "*": lambda *xs: math.prod(xs),
    "/": _divide,
    "abs": abs,
    "sqrt": math.sqrt,
    "min": min,
    "max": max,
}


# -- lists

def length(m: Machine, g, rest):
    """`(length L N)`: N is the length of list L; a partial L is extended, N enumerated."""
    items, tail = list_items(g[1])
    n = deref(g[2])
    if type(n) is not LVar and type(n) is not int:
        raise ArgumentError(f"{m.goal_text(g)}: the length is not an integer")
    if type(tail) is not LVar:
        if tail is not NIL:
            raise ArgumentError(f"{m.goal_text(g)}: not a list")
        return rest if m.unify(n, len(items), m.trail) else False
    if n is tail:
        return False  # (length ?l ?l): no list is its own length (SWI-Prolog fails too)
    if type(n) is int:
        if n < 0:
            raise ArgumentError(f"{m.goal_text(g)}: the length is negative")
        if n < len(items):
            return False
        m.reserve(n - len(items), g)
        extra = cons_list([LVar() for _ in range(n - len(items))])
        return rest if m.unify(tail, extra, m.trail) else False

    def lengths():
        k = len(items)
        while True:
            yield cons_list([LVar() for _ in range(k - len(items))]), k
            k += 1
    return m.alternatives(g, lengths(), (tail, n), rest)


def between(m: Machine, g, rest):
    """`(between LOW HIGH X)`: integers LOW <= X <= HIGH (HIGH may be the symbol inf)."""
    low, high, x = deref(g[1]), deref(g[2]), deref(g[3])
    if type(low) is not int or not (type(high) is int or high is Symbol("inf")):
        if type(low) is LVar or type(high) is LVar:
            raise InstantiationError(f"{m.goal_text(g)}: the bounds must be bound")
        raise ArgumentError(f"{m.goal_text(g)}: the bounds must be integers")
    top = math.inf if type(high) is not int else high
    if type(x) is int:
        return rest if low <= x <= top else False
    if type(x) is not LVar:
        raise ArgumentError(f"{m.goal_text(g)}: X must be an integer")
    return m.count_from(x, low, top, rest, g) if low <= top else False


# -- all solutions

def findall(m: Machine, g, rest):
    """`(findall T G L)`: L is the list of T for every solution of G (possibly empty)."""
    result = g[3]

    def finish(m: Machine, results: list, rest):
        return rest if m.unify(cons_list(results), result, m.trail) else False
    return m.collect(g[2], g[1], finish, rest, g)


def forall(m: Machine, g, rest):
    """`(forall C A)`: for every solution of C, A succeeds (binds nothing)."""
    test = (AND, (g[1], ((NOT, (g[2], NIL)), NIL)))
    return m.to_cont((NOT, (test, NIL)), len(m.choices), rest)


def once(m: Machine, g, rest):
    """`(once G)`: the first solution of G only."""
    return m.to_cont((ARROW, (g[1], (TRUE, NIL))), len(m.choices), rest)


def ignore(m: Machine, g, rest):
    """`(ignore G)`: the first solution of G, or success if it has none."""
    return m.to_cont((ARROW, (g[1], (TRUE, (TRUE, NIL)))), len(m.choices), rest)


def caret(m: Machine, g, rest):
    """`(^ V G)` outside bagof/setof: just G."""
    return m.to_cont(g[2], len(m.choices), rest)


def _variant(a, b) -> bool:
    """True if internal terms `a` and `b` are equal up to renaming of their variables."""
    fwd: dict = {}
    back: dict = {}
    pending = [(a, b)]
    while pending:
        x, y = pending.pop()
        x, y = deref(x), deref(y)
        if type(x) is LVar and type(y) is LVar:
            if fwd.setdefault(x, y) is not y or back.setdefault(y, x) is not x:
                return False
        elif type(x) is tuple and type(y) is tuple:
            pending.append((x[0], y[0]))
            pending.append((x[1], y[1]))
        elif type(x) is LVar or type(y) is LVar or compare(x, y) != 0:
            return False
    return True


def _bind_witness_vars(results: list, trail: list) -> list[LVar]:
    """Bind the variables of each solution's witness, in order, to one shared list of variables.

    SWI-Prolog's `bind_bagof_keys`: witnesses that are variants become identical (so their
    solutions fall into one group and share variables with the group's witness), and sorting
    by witness no longer depends on each solution's fresh variables. Returns the shared list.
    """
    found = [term_vars(w) for w, _ in results]
    shared = [LVar() for _ in range(max(map(len, found), default=0))]
    for vs in found:
        for v, s in zip(vs, shared):
            v.ref = s
            trail.append(v)
    return shared


def _ages(terms, first=()) -> dict:
    """Ages for `compare` of the variables of collected solutions: `first`, then the variables
    of `terms` in order of appearance (SWI-Prolog's order: older variables first)."""
    found = dict.fromkeys(first)
    for t in terms:
        term_vars(t, found)
    return {v: i for i, v in enumerate(found)}


def _dedup_sorted(items: list, ages: dict) -> list:
    items = sorted(items, key=sort_key_by_age(ages))
    out: list = []
    for x in items:
        if not out or compare(out[-1], x, ages) != 0:
            out.append(x)
    return out


def all_solutions(sort: bool):
    """`bagof` (sort False) or `setof` (sort True): solutions grouped by the free variables.

    As in SWI-Prolog: the solutions are collected with the witness (the free variables);
    solutions whose witnesses are variants form one group, their witnesses unified with the
    group's before the group's list is built (and, for setof, sorted and deduplicated); the
    groups come in the standard order of their witnesses.
    """
    def bag(m: Machine, g, rest):
        template, result = g[1], g[3]
        goal, quantified = strip_carets(g[2])
        skip = dict.fromkeys(term_vars(template))
        for v in quantified:
            skip.update(dict.fromkeys(term_vars(v)))
        witness = cons_list([v for v in term_vars(goal) if v not in skip])

        def finish(m: Machine, results: list, rest):
            if not results:
                return False
            if witness is NIL:
                items = [r[1] for r in results]
                items = _dedup_sorted(items, _ages(items)) if sort else items
                return rest if m.unify(cons_list(items), result, m.trail) else False
            shared = _bind_witness_vars(results, m.trail)
            ages = _ages((t for _, t in results), shared)
            results = sorted(results, key=lambda r, key=sort_key_by_age(ages): key(r[0]))
            groups: list = []
            for w, t in results:
                if groups and (compare(groups[-1][0], w, ages) == 0 or (
                        _variant(groups[-1][0], w) and m.unify(groups[-1][0], w, m.trail))):
                    groups[-1][1].append(t)
                else:
                    groups.append((w, [t]))
            solutions = ((w, cons_list(_dedup_sorted(ts, ages) if sort else ts)) for w, ts in groups)
            return m.alternatives(g, solutions, (witness, result), rest)
        return m.collect(goal, (witness, template), finish, rest, g)
    bag.__doc__ = ("`(setof T G L)`: bagof, each group sorted, duplicates removed." if sort else
                   "`(bagof T G L)`: the solutions of G grouped by its free variables.")
    return bag


# -- predicates written in Python by users of the engine

def foreign_predicate(engine, name: str, arity: int, fn: Callable) -> Callable:
    """The built-in for `engine.register_predicate(name, arity, fn)` (protocol in engine.py)."""
    def run(m: Machine, g, rest):
        args = g[1:1 + arity]
        try:
            names: dict = {}
            shown = tuple(None if type(deref(a)) is LVar else to_sexp(a, names) for a in args)
        except CyclicTermError as e:
            raise python_error(m, g, e) from None
        return m.alternatives(g, _solutions(m, engine, g, fn, shown, arity), args, rest)
    run.__doc__ = f"The Python predicate {name}/{arity}."
    return run


def _solutions(m: Machine, engine, g, fn: Callable, shown: tuple, arity: int) -> Iterable[tuple]:
    try:
        result = fn(engine, shown)
        if result is True:
            result = [(None,) * arity]
        elif result is False or result is None:
            result = []
        for solution in result:
            if len(solution) != arity:
                raise TypeError(f"a solution has {len(solution)} values, not {arity}")
            yield tuple(None if v is None else from_sexp(to_term(v)) for v in solution)
    except ReasoningError:
        raise
    except (Exception, SystemExit) as e:
        raise python_error(m, g, e) from (None if isinstance(e, (NotATerm, RecursionError)) else e)


def install(db) -> None:
    """Install the built-ins of this module into database `db`."""
    add = db.add_builtin
    add("==", 2, unify_)
    add("bound", 1, bound)
    add("ground", 1, ground)
    add("<", 2, comparison("<", operator.lt, "less than"))
    add(">", 2, comparison(">", operator.gt, "greater than"))
    add("<=", 2, comparison("<=", operator.le, "less than or equal to"))
    add(">=", 2, comparison(">=", operator.ge, "greater than or equal to"))
    add("lisp-fun", None, lisp_fun)
    add("lisp-pred", None, lisp_pred)
    add("length", 2, length)
    add("between", 3, between)
    add("findall", 3, findall)
    add("bagof", 3, all_solutions(sort=False))
    add("setof", 3, all_solutions(sort=True))
    add("forall", 2, forall)
    add("once", 1, once)
    add("ignore", 1, ignore)
    add("^", 2, caret)
