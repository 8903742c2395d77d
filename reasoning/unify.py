"""Logic variables and unification over s-expression terms.

The engine works on an internal form of terms: a non-empty list is a chain of cons pairs, plain
2-tuples `(car, cdr)` ending in `NIL` or a dotted tail; a logic variable is an `LVar` bound in
place and undone through a trail. Atoms are the reader's own (symbols, keywords, numbers,
strings, and the reader's `Var`, which inside data such as recorded plan code is a constant).
`from_sexp` and `to_sexp` convert at the boundary; `match` serves callers outside the engine.
"""

from __future__ import annotations

from typing import Callable, Mapping

from rpl.sexp import NIL, List, Term, Var

from reasoning.errors import CyclicTermError


class LVar:
    """A logic variable: unbound while `ref` is None, else bound to `ref`."""

    __slots__ = ("ref",)

    def __init__(self) -> None:
        self.ref = None

    def __repr__(self) -> str:
        return f"<LVar {id(self):x}>" if self.ref is None else f"<LVar -> {self.ref!r}>"


def deref(t):
    """Follow bindings from `t` to an unbound variable or a non-variable."""
    while type(t) is LVar:
        r = t.ref
        if r is None:
            return t
        t = r
    return t


def unify(a, b, trail: list) -> bool:
    """Unify internal terms `a` and `b`, binding in place and recording bindings on `trail`.

    On failure some bindings may remain: the caller undoes to its trail mark (`undo`).
    """
    pending = []
    while True:
        a = deref(a)
        b = deref(b)
        if a is not b:
            if type(a) is LVar:
                a.ref = b
                trail.append(a)
            elif type(b) is LVar:
                b.ref = a
                trail.append(b)
            elif type(a) is tuple:
                if type(b) is not tuple:
                    return False
                pending.append((a[1], b[1]))
                a, b = a[0], b[0]
                continue
            elif type(a) is not type(b) or a != b:
                return False
        if not pending:
            return True
        a, b = pending.pop()


def occurs(v: LVar, t) -> bool:
    """True if the unbound variable `v` occurs in term `t`."""
    stack = [t]
    while stack:
        t = deref(stack.pop())
        if t is v:
            return True
        if type(t) is tuple:
            stack.append(t[0])
            stack.append(t[1])
    return False


def unify_oc(a, b, trail: list) -> bool:
    """`unify` with the occurs check: a variable never binds to a term that contains it."""
    pending = []
    while True:
        a = deref(a)
        b = deref(b)
        if a is not b:
            if type(a) is LVar:
                if type(b) is tuple and occurs(a, b):
                    return False
                a.ref = b
                trail.append(a)
            elif type(b) is LVar:
                if type(a) is tuple and occurs(b, a):
                    return False
                b.ref = a
                trail.append(b)
            elif type(a) is tuple:
                if type(b) is not tuple:
                    return False
                pending.append((a[1], b[1]))
                a, b = a[0], b[0]
                continue
            elif type(a) is not type(b) or a != b:
                return False
        if not pending:
            return True
        a, b = pending.pop()


def undo(trail: list, mark: int) -> None:
    """Unbind the variables bound since the trail had length `mark`."""
    while len(trail) > mark:
        trail.pop().ref = None


def fold_sexp(term: Term, leaf: Callable, make: Callable):
    """Reader term `term` rebuilt bottom-up, iteratively (nesting is bounded by memory only):
    each atom and tail through `leaf(x)`, each non-empty list `t` through `make(t, items, tail)`
    from its rebuilt items and tail."""
    if not isinstance(term, List) or term is NIL:
        return leaf(term)
    # Each frame: a list being rebuilt, an iterator over its items, the items rebuilt so far.
    stack = [(term, iter(term), [])]
    while True:
        t, items, done = stack[-1]
        for x in items:
            if isinstance(x, List) and x is not NIL:
                stack.append((x, iter(x), []))
                break
            done.append(leaf(x))
        else:
            stack.pop()
            value = make(t, done, leaf(t.tail))
            if not stack:
                return value
            stack[-1][2].append(value)


def from_sexp(term: Term, env: dict | None = None):
    """The internal form of a reader term.

    With `env` (a dict from `Var` to `LVar`, filled as needed) source variables become logic
    variables, `?_` a fresh one at each occurrence; without it they stay constants (data).
    """
    return fold_sexp(term, lambda x: _leaf(x, env), lambda t, items, tail: cons_list(items, tail))


def _leaf(term, env: dict | None):
    """The internal form of an atom or a source variable (see `from_sexp`)."""
    if env is not None and type(term) is Var:
        if term.is_anonymous:
            return LVar()
        v = env.get(term)
        if v is None:
            v = env[term] = LVar()
        return v
    return term


def rebuild(t, leaf: Callable, make: Callable):
    """Internal term `t` (bindings followed) rebuilt bottom-up, iteratively: each atom or
    unbound variable through `leaf(x)`, each list through `make(items, tail)` from its
    rebuilt items and tail. A cyclic term raises CyclicTermError instead of looping.
    """
    t = deref(t)
    if type(t) is not tuple:
        return leaf(t)
    # Each frame: [head, rest, items done, slow, steps, power]; slow/steps/power are Brent's
    # cycle detection along the list's tails, `heads` catches a list inside itself.
    stack = [[t, t, [], t, 0, 1]]
    heads = {id(t)}
    while True:
        frame = stack[-1]
        head, rest, done, slow, steps, power = frame
        while type(rest) is tuple:
            x = rest[0]
            if type(x) is LVar:
                x = deref(x)
            rest = rest[1]
            if type(rest) is LVar:
                rest = deref(rest)
            steps += 1
            if rest is slow:
                raise CyclicTermError("a cyclic term (a list that is its own tail)")
            if steps == power:
                slow, steps, power = rest, 0, power * 2
            if type(x) is tuple:
                if id(x) in heads:
                    raise CyclicTermError("a cyclic term (a list that contains itself)")
                frame[1:] = rest, done, slow, steps, power
                heads.add(id(x))
                stack.append([x, x, [], x, 0, 1])
                break
            done.append(leaf(x))
        else:
            stack.pop()
            heads.discard(id(head))
            value = make(done, leaf(rest))
            if not stack:
                return value
            stack[-1][2].append(value)


def to_sexp(t, names: dict | None = None) -> Term:
    """The reader term of internal term `t`, bindings followed.

    An unbound variable becomes the `Var` that `names` gives it, or a new `?_gN` recorded there.
    Iterative; a cyclic term is a CyclicTermError.
    """
    t = deref(t)
    if type(t) is not tuple:  # the common case, without a closure
        if type(t) is not LVar:
            return t
        if names is None:
            names = {}
        var = names.get(t)
        if var is None:
            var = names[t] = Var(f"_g{len(names) + 1}")
        return var
    if names is None:
        names = {}

    def leaf(x):
        if type(x) is LVar:
            var = names.get(x)
            if var is None:
                var = names[x] = Var(f"_g{len(names) + 1}")
            return var
        return x
    return rebuild(t, leaf, List)


def match(pattern: Term, value: Term) -> dict[Var, Term] | None:
    """Bindings of `pattern`'s variables that make it equal to the data `value`, or None."""
    env: dict = {}
    trail: list = []
    if not unify(from_sexp(pattern, env), from_sexp(value), trail):
        return None
    return {var: to_sexp(lvar) for var, lvar in env.items()}


def substitute(term: Term, bindings: Mapping[Var, Term]) -> Term:
    """`term` with each variable that `bindings` binds replaced by its value."""
    return fold_sexp(term, lambda x: bindings.get(x, x) if type(x) is Var else x,
                     lambda t, items, tail: List(items, tail, t.span, t.spans))


def cons_list(items, tail=NIL):
    """The internal list of `items` (a sequence of internal terms) ending in `tail`."""
    for item in reversed(items):
        tail = (item, tail)
    return tail


def list_items(t) -> tuple[list, object]:
    """The dereferenced items of internal list `t` and what ends it (NIL, a variable, an atom)."""
    items = []
    t = deref(t)
    while type(t) is tuple:
        items.append(t[0])
        t = deref(t[1])
    return items, t


def copy_term(t, fresh: dict | None = None):
    """A copy of `t` with bindings followed and each unbound variable renamed consistently."""
    if fresh is None:
        fresh = {}
    t = deref(t)
    if type(t) is not tuple:
        if type(t) is not LVar:
            return t
        v = fresh.get(t)
        if v is None:
            v = fresh[t] = LVar()
        return v

    def leaf(x):
        if type(x) is LVar:
            v = fresh.get(x)
            if v is None:
                v = fresh[x] = LVar()
            return v
        return x
    return rebuild(t, leaf, cons_list)


def term_vars(t, found: dict | None = None) -> list[LVar]:
    """The unbound variables of `t`, in depth-first left-to-right order, each once."""
    if found is None:
        found = {}
    stack = [t]
    while stack:
        t = deref(stack.pop())
        if type(t) is tuple:
            stack.append(t[1])
            stack.append(t[0])
        elif type(t) is LVar and t not in found:
            found[t] = None
    return list(found)


def is_ground(t) -> bool:
    """True if `t` contains no unbound variable."""
    stack = [t]
    while stack:
        t = deref(stack.pop())
        if type(t) is tuple:
            stack.append(t[1])
            stack.append(t[0])
        elif type(t) is LVar:
            return False
    return True
