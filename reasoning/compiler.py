"""The clause compiler: each clause becomes a Python function specialised to its head and body.

A compiled clause is called as `fn(goal, trail, rest, choices)` with the goal tuple
`(pred, arg...)`, the trail, the continuation after the goal and the choice-point stack, whose
height on entry is the clause's cut barrier (the solver pushes a clause alternative only after
the clause function returns). It unifies the head with the arguments
(read mode on bound arguments, write mode building structure into unbound ones) and returns
the new continuation, the body's goal tuples linked in front of `rest`, or False.

The generated source for `(<- (app (?h . ?t) ?l (?h . ?r)) (app ?t ?l ?r))` reads (with
constants such as the predicate `app/3` passed in as K0...):

    x1 = g[1]
    while type(x1) is LVar: ...                  # dereference
    if type(x1) is tuple:                        # read mode
        V0, V1 = x1
    elif type(x1) is LVar:                       # write mode
        V0 = LVar()
        V1 = LVar()
        x1.ref = (V0, V1)
        if choices: trail.append(x1)             # nothing could undo it without a choice point
    else: return False
    V2 = g[2]
    ...                                          # the same for (?h . ?r), unifying ?h
    return ((K0, V1, V2, V3), rest)

Clauses with deeply nested terms fall back to `generic_clause`, which renames the stored clause
and unifies at run time (same meaning, slower).
"""

from __future__ import annotations

from typing import Callable

from rpl.sexp import NIL, Keyword, Symbol, Var

from reasoning.symbols import AND, ARROW, CUT, OR, TRUE
from reasoning.unify import (LVar, cons_list, copy_term, deref, is_ground, list_items, occurs,
                             unify, unify_oc)

MAX_DEPTH = 24  # nesting beyond this compiles to `generic_clause`

_INTERNED = (Symbol, Keyword, Var)


class Control:
    """The control goals a clause body compiles specially: their Pred objects and symbols."""

    def __init__(self, lookup: Callable, body, cut, or_, ite, call):
        self.lookup = lookup            # (name, arity) -> Pred
        self.body = body                # (pred, goals, cut barrier): run a body at run time
        self.cut, self.or_, self.ite, self.call = cut, or_, ite, call


def body_goals(body) -> list:
    """The goals of a body conjunction (a list of internal goal terms), `and`s flattened."""
    out = []
    stack = list(reversed(body))
    while stack:
        g = deref(stack.pop())
        if type(g) is tuple and g[0] is AND:
            args, _ = list_items(g[1])
            stack.extend(reversed(args))
        elif g is TRUE or (type(g) is tuple and g[0] is TRUE and g[1] is NIL):
            continue
        else:
            out.append(g)
    return out


def _depth(t, limit: int) -> int:
    """Nesting depth of `t` (cdr steps count), capped just past `limit`."""
    best, stack = 0, [(t, 0)]
    while stack:
        t, d = stack.pop()
        if d > best:
            best = d
            if best > limit:
                return best
        if type(t) is tuple:
            stack.append((t[0], d + 1))
            stack.append((t[1], d + 1))
    return best


def _count_vars(t, counts: dict) -> None:
    stack = [t]
    while stack:
        t = stack.pop()
        if type(t) is tuple:
            stack.append(t[0])
            stack.append(t[1])
        elif type(t) is LVar:
            counts[t] = counts.get(t, 0) + 1


class _Gen:
    """Python source for one clause: lines, constants and the names of its variables."""

    def __init__(self, counts: dict, occurs_check: bool):
        self.occurs_check = occurs_check
        self.lines: list[str] = []
        self.consts: list = []
        self.names: dict[LVar, str] = {}
        self.counts = counts
        self.seen: set = set()
        self.tmp = 0
        self.uses_cut = False

    def emit(self, ind: int, line: str) -> None:
        """Append one line of source at indentation level `ind`."""
        self.lines.append("    " * ind + line)

    def const(self, value) -> str:
        """The name under which the clause function sees constant `value`."""
        self.consts.append(value)
        return f"K{len(self.consts) - 1}"

    def var(self, v: LVar) -> str:
        """The local name of clause variable `v`."""
        name = self.names.get(v)
        if name is None:
            name = self.names[v] = f"V{len(self.names)}"
        return name

    def cut_barrier(self) -> str:
        """The name of the cut barrier: the choice-point stack height at entry."""
        if not self.uses_cut:
            self.uses_cut = True
            self.lines.insert(0, "    cb = len(choices)")
        return "cb"

    def fresh_tmp(self) -> str:
        """A new local name for an argument being unified."""
        self.tmp += 1
        return f"x{self.tmp}"

    def head(self, pat, src: str, ind: int) -> None:
        """Code that unifies head pattern `pat` with the value of local `src`."""
        if type(pat) is LVar:
            if pat in self.seen:
                self.emit(ind, f"if not unify({self.var(pat)}, {src}, trail): return False")
            elif self.counts[pat] > 1:
                self.seen.add(pat)
                if self.var(pat) != src:
                    self.emit(ind, f"{self.var(pat)} = {src}")
            return
        x = self.fresh_tmp()
        self.emit(ind, f"{x} = {src}")
        self.emit(ind, f"while type({x}) is LVar:")
        self.emit(ind + 1, f"r = {x}.ref")
        self.emit(ind + 1, "if r is None: break")
        self.emit(ind + 1, f"{x} = r")
        if type(pat) is tuple and not is_ground(pat):
            self.head_compound(pat, x, ind)
        elif type(pat) is tuple:
            k = self.const(pat)
            self.emit(ind, f"if not unify({x}, {k}, trail): return False")
        else:
            k = self.const(pat)
            self.emit(ind, f"if type({x}) is LVar:")
            self.emit(ind + 1, f"{x}.ref = {k}")
            self.emit(ind + 1, f"if choices: trail.append({x})")
            if isinstance(pat, _INTERNED) or pat is NIL:
                self.emit(ind, f"elif {x} is not {k}: return False")
            else:
                self.emit(ind, f"elif type({x}) is not type({k}) or {x} != {k}: return False")

    def head_compound(self, pat, x: str, ind: int) -> None:
        """Code for a non-ground list pattern: read mode on a pair, write mode on a variable."""
        before = set(self.seen)
        self.emit(ind, f"if type({x}) is tuple:")
        car = self.unpack_name(pat[0], x, "h")
        # The cdr may unpack into its variable only if the car does not bind it first: in
        # `(?x . ?x)` or `((?x) . ?x)` the cdr is unified with ?x (by `head` below) instead.
        if type(pat[1]) is LVar and occurs(pat[1], pat[0]):
            cdr = f"{x}t"
        else:
            cdr = self.unpack_name(pat[1], x, "t")
        self.emit(ind + 1, f"{car}, {cdr} = {x}")
        self.head(pat[0], car, ind + 1)
        self.head(pat[1], cdr, ind + 1)
        after = self.seen
        self.seen = before
        self.emit(ind, f"elif type({x}) is LVar:")
        if self.occurs_check:
            self.emit(ind + 1, f"if not unify({x}, {self.build(pat, ind + 1)}, trail): return False")
        else:
            self.emit(ind + 1, f"{x}.ref = {self.build(pat, ind + 1)}")
            self.emit(ind + 1, f"if choices: trail.append({x})")
        self.emit(ind, "else: return False")
        self.seen |= after

    def unpack_name(self, pat, x: str, part: str) -> str:
        """Where to unpack a pair's item: the variable itself if this is its first occurrence."""
        if type(pat) is LVar and pat not in self.seen:
            return self.var(pat) if self.counts[pat] > 1 else "_"
        return f"{x}{part}"

    def build(self, t, ind: int) -> str:
        """An expression that builds term `t`, declaring its new variables first."""
        if type(t) is LVar:
            if t in self.seen:
                return self.var(t)
            if self.counts[t] == 1:
                return "LVar()"
            self.seen.add(t)
            self.emit(ind, f"{self.var(t)} = LVar()")
            return self.var(t)
        if type(t) is tuple and not is_ground(t):
            return f"({self.build(t[0], ind)}, {self.build(t[1], ind)})"
        if t is NIL:
            return "NIL"
        return self.const(t)


def compile_clause(head, body: list, ctl: Control, occurs_check: bool = False) -> Callable:
    """The Python function of the clause with internal `head` `(name arg...)` and `body` goals."""
    goals = body_goals(body)
    args, _ = list_items(head[1])
    parts = args + [a for g in goals if type(g) is tuple for a in list_items(g)[0]]
    if any(_depth(p, MAX_DEPTH) > MAX_DEPTH for p in parts):
        return generic_clause(head, goals, ctl, occurs_check)
    counts: dict = {}
    for p in args + goals:
        _count_vars(p, counts)
    gen = _Gen(counts, occurs_check)
    for i, pat in enumerate(args):
        gen.head(pat, f"g[{i + 1}]", 1)
    conts = [goal_expr(gen, g, ctl) for g in goals]
    cont = "rest"
    for expr in reversed(conts):
        cont = f"({expr}, {cont})"
    gen.emit(1, f"return {cont}")
    return _make(gen)


def goal_expr(gen: _Gen, g, ctl: Control) -> str:
    """The expression of the goal tuple for body goal `g` (an internal term)."""
    if type(g) is LVar:
        return f"({gen.const(ctl.call)}, {gen.build(g, 1)})"
    if g is CUT:
        return f"({gen.const(ctl.cut)}, {gen.cut_barrier()})"
    if type(g) is Symbol:
        return f"({gen.const(ctl.lookup(g, 0))}, None)"
    head, (args, _) = g[0], list_items(g[1])
    if head is CUT and not args:
        return f"({gen.const(ctl.cut)}, {gen.cut_barrier()})"
    if head is OR:
        return f"({gen.const(ctl.or_)}, {gen.build(g[1], 1)}, {gen.cut_barrier()})"
    if head is ARROW and len(args) in (2, 3):
        c, t = (gen.build(a, 1) for a in args[:2])
        e = gen.build(args[2], 1) if len(args) == 3 else "None"
        return f"({gen.const(ctl.ite)}, {c}, {t}, {e}, {gen.cut_barrier()})"
    pred = gen.const(ctl.lookup(head, len(args)))
    items = "".join(f", {gen.build(a, 1)}" for a in args)
    return f"({pred}, None)" if not args else f"({pred}{items})"


def _make(gen: _Gen) -> Callable:
    params = ", ".join(f"K{i}" for i in range(len(gen.consts)))
    src = (f"def make({params}):\n"
           "    def clause(g, trail, rest, choices):\n"
           + "\n".join("    " + line for line in gen.lines) + "\n"
           "    return clause\n")
    namespace = {"LVar": LVar, "NIL": NIL, "unify": unify_oc if gen.occurs_check else unify}
    exec(compile(src, "<clause>", "exec"), namespace)
    fn = namespace["make"](*gen.consts)
    fn.source = src
    return fn


def generic_clause(head, goals: list, ctl: Control, occurs_check: bool = False) -> Callable:
    """A clause function that renames the stored clause at each call (for huge clauses)."""
    template = (head[1], cons_list(goals))
    unify_ = unify_oc if occurs_check else unify
    body = ctl.body

    def clause(g, trail, rest, choices):
        cb = len(choices)
        fresh: dict = {}
        args = copy_term(template[0], fresh)
        if not unify_(cons_list(g[1:] if g[1:] != (None,) else ()), args, trail):
            return False
        if template[1] is NIL:
            return rest
        return ((body, copy_term(template[1], fresh), cb), rest)

    return clause
