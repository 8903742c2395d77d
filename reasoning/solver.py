"""The solver: one loop over an explicit continuation, a choice-point stack and a trail.

A continuation is a linked chain `(goal, rest)` ending in None (success); a goal is a tuple
`(pred, arg...)`. The loop takes the first goal, picks the clauses its first argument can match
(`Pred` indexing), calls the one candidate directly, or pushes a choice point for the others.
Built-ins are `pred.fn(machine, goal, rest)` returning the next continuation or False (fail).
No Python recursion happens per inference, so recursion depth is bounded by memory only.

Choice points are tuples `(kind, trail mark, ...)`; backtracking pops one, undoes the trail to
its mark and resumes it. Cut is `del choices[cb:]`, with `cb` the stack height when the clause's
predicate was called; `not`, `call`, `findall` and the condition of `->` start a new barrier.
Compiled clauses trail a binding only while some choice point exists (nothing else undoes).

Guards: every goal run and every choice point resumed (another clause, the next solution of a
generator such as `between`) is a step; `check` runs every CHECK_EVERY steps and stops the
query at its step limit or when the process has grown by more than its memory limit since
the query started (`reasoning.limits`). The cyclic collector is paused while the loop runs;
when a query ends early (an error, Ctrl-C, an abandoned iterator) its choice points, trail
and continuation are released *before* the collector resumes, so that the collector never
walks a huge dead structure (which made Ctrl-C take seconds to stop a runaway query).
"""

from __future__ import annotations

import gc
from typing import Callable, Iterator

from rpl.sexp import NIL, Symbol

from reasoning import limits
from reasoning.check import CLAUSE_FORMS
from reasoning.database import Pred
from reasoning.errors import (ArgumentError, CyclicTermError, InstantiationError,
                              MemoryLimitExceeded, ReasoningError, StepLimitExceeded,
                              UndefinedPredicate)
from reasoning.limits import LARGEST_INTEGER
from reasoning.show import goal_term, goal_text, shown, term_text
from reasoning.symbols import AND, ARROW, CUT, OR, TRUE
from reasoning.unify import LVar, cons_list, copy_term, deref, list_items

CLAUSES, RESUME, ORELSE, LAZY, GEN, COLLECT, COUNT = range(7)
CHECK_EVERY = 1 << 16  # steps between checks of the limits and trail trimming


class Machine:
    """The state of one running query: trail, choice points, step count and the engine's tables."""

    def __init__(self, engine, step_limit: int | None, memory_limit: int | None = None):
        self.engine = engine
        self.db = engine.db
        self.ctl = engine.ctl
        self.unify = engine.unify
        self.trail: list = []
        self.choices: list = []
        self.steps = 0
        self.step_limit = step_limit
        self.memory_limit = memory_limit  # bytes the process may grow by while the query runs
        self.memory_start = 0  # the process's size when the query started (`run`)
        self.names: dict = {}  # LVar -> Var of the query's variables, for messages (Engine sets it)
        self.next_check = min(CHECK_EVERY, step_limit + 1) if step_limit is not None else CHECK_EVERY

    # -- the loop

    def run(self, cont) -> Iterator[None]:
        """Run continuation `cont`, yielding at each solution (bindings live until the next)."""
        if self.memory_limit is not None:
            self.memory_start = limits.memory_in_use()
        gc_enabled = gc.isenabled()
        gc.disable()  # the loop allocates many short-lived tuples; see Machine.check
        try:
            yield from self._loop(cont, gc_enabled)
        except BaseException as e:
            # Drop everything the query built while the collector is still paused: the
            # choice points and trail here, the continuation with the loop's frame, which the
            # traceback would keep alive (and the collector walk) until the caller is done.
            self.choices.clear()
            self.trail.clear()
            if isinstance(e, (ReasoningError, KeyboardInterrupt, MemoryError, GeneratorExit)):
                raise e.with_traceback(None)
            raise
        finally:
            if gc_enabled:
                gc.enable()

    def _loop(self, cont, gc_enabled: bool) -> Iterator[None]:
        # One function, kept long on purpose: every helper call here costs LIPS. Its sections:
        #   1. solution:   `cont` is None: yield (the gc runs while the caller has control),
        #                  then fail into backtracking for the next solution.
        #   2. step:       take the first goal, count it, every CHECK_EVERY steps `check`.
        #   3. built-in:   `pred.fn` computes the next continuation (False: fail).
        #   4. clauses:    dereference the first argument, pick the candidates by it (see
        #                  database.Pred), call a single one directly or `try_clauses`;
        #                  no candidates and no clauses at all: UndefinedPredicate.
        #   5. backtrack:  pop choice points, undo the trail to each one's mark, resume it
        #                  (CLAUSES, RESUME inline, the others in `resume`); none left: done.
        trail, choices = self.trail, self.choices
        steps = self.steps
        next_check = self.next_check
        self.collect_garbage = gc_enabled
        while True:
            if cont is None:  # 1. solution
                self.steps = steps
                if gc_enabled:
                    gc.enable()
                yield
                gc.disable()
                cont = False
            else:  # 2. step
                goal, rest = cont
                pred = goal[0]
                steps += 1
                if steps >= next_check:
                    next_check = self.check(steps, goal)
                fn = pred.fn
                if fn is not None:  # 3. built-in
                    cont = fn(self, goal, rest)
                    if cont is not False:
                        continue
                else:  # 4. clauses
                    a0 = goal[1]  # goals of 0-argument predicates are padded with None
                    while type(a0) is LVar:
                        r = a0.ref
                        if r is None:
                            break
                        a0 = r
                    t = type(a0)
                    if t is tuple:
                        cands = pred.on_cons
                    elif t is LVar:
                        cands = pred.on_var
                    else:
                        cands = pred.index.get(a0, pred.on_other)
                    if type(cands) is not list:
                        cont = cands(goal, trail, rest, choices)
                        if cont is not False:
                            continue
                    elif cands:
                        cont = self.try_clauses(goal, rest, cands, 0, len(trail))
                        if cont is not False:
                            continue
                    elif not pred.clauses and not pred.dynamic:
                        raise UndefinedPredicate(self.undefined(pred, goal))
            # 5. backtrack
            while True:
                if not choices:
                    self.steps = steps
                    return
                cp = choices.pop()
                mark = cp[1]
                if len(trail) > mark:
                    for v in trail[mark:]:
                        v.ref = None
                    del trail[mark:]
                kind = cp[0]
                if kind == RESUME:
                    cont = cp[2]
                else:  # another clause, another solution: a step
                    steps += 1
                    if steps >= next_check:
                        next_check = self.check(steps, self.choice_goal(cp))
                    if kind == CLAUSES:
                        cont = self.try_clauses(cp[2], cp[3], cp[4], cp[5], mark)
                    else:
                        cont = self.resume(cp)
                if cont is not False:
                    break

    def try_clauses(self, goal, rest, cands: list, i: int, mark: int):
        """Try candidates `cands[i:]` in order; push a choice point if some remain after a match."""
        trail, choices = self.trail, self.choices
        n = len(cands)
        while i < n:
            if not choices and i + 1 < n:
                # Clauses trail bindings only when a choice point exists; this one's
                # alternatives are pushed after the call, so give it one that just fails.
                choices.append((RESUME, mark, False))
            res = cands[i](goal, trail, rest, choices)
            i += 1
            if res is not False:
                if i < n:
                    choices.append((CLAUSES, mark, goal, rest, cands, i))
                return res
            if len(trail) > mark:
                for v in trail[mark:]:
                    v.ref = None
                del trail[mark:]
        return False

    def check(self, steps: int, goal) -> int:
        """Every CHECK_EVERY steps: enforce the step and memory limits, drop a trail nothing
        can undo. `goal` is the goal being run, for the message."""
        limit = self.step_limit
        if limit is not None and steps > limit:
            raise StepLimitExceeded(f"step limit of {limit} exceeded at {self.goal_text(goal)} "
                                    "(raise it with --step-limit N or Engine(step_limit=N))")
        if self.memory_limit is not None:
            grown = limits.memory_in_use() - self.memory_start
            if grown > self.memory_limit:
                raise MemoryLimitExceeded(
                    f"memory limit of {limits.megabytes(self.memory_limit)} exceeded at "
                    f"{self.goal_text(goal)}: the query grew the process by "
                    f"{limits.megabytes(grown)} (a runaway recursion? raise the limit with "
                    "--memory-limit MB or Engine(memory_limit=BYTES), None for no limit)")
        if not self.choices:
            self.trail.clear()
        if self.collect_garbage:
            gc.collect(0)
        self.next_check = steps + CHECK_EVERY
        if limit is not None:
            self.next_check = min(self.next_check, limit + 1)
        return self.next_check

    def reserve(self, items: int, goal) -> None:
        """Raise MemoryLimitExceeded if a built-in that is about to make `items` list cells in
        one step (as `(length ?l N)` does) would need more than the memory limit."""
        limit = self.memory_limit
        if limit is not None and items * limits.CELL_BYTES > limit:
            raise MemoryLimitExceeded(
                f"memory limit of {limits.megabytes(limit)} exceeded at {self.goal_text(goal)}: "
                f"a list of {items} elements needs about "
                f"{limits.megabytes(items * limits.CELL_BYTES)} (raise the limit with "
                "--memory-limit MB or Engine(memory_limit=BYTES), None for no limit)")

    def choice_goal(self, cp: tuple):
        """The goal whose alternatives choice point `cp` holds, for messages."""
        kind = cp[0]
        if kind == CLAUSES:
            return cp[2]
        if kind == GEN:
            return cp[5]
        if kind == COUNT:
            return cp[6]
        if kind == ORELSE:
            return (self.ctl.or_, cp[2], cp[3])
        if kind == LAZY:
            return shown(cp[2])
        if kind == COLLECT:
            return cp[5]
        return shown(TRUE)

    def undefined(self, pred: Pred, goal) -> str:
        """The message for a call of `pred`, which is undefined, as `goal`."""
        message = f"undefined predicate {pred.indicator} called as {self.goal_text(goal)}"
        if pred.name in CLAUSE_FORMS:
            message += (f": ({pred.name.name} ...) is a top-level form of clause files, not a "
                        "goal (consult it: rpl query -f FILE, engine.consult)")
        return message

    def resume(self, cp: tuple):
        """Resume a choice point of a kind other than CLAUSES and RESUME."""
        kind = cp[0]
        if kind == GEN:
            return self.next_solution(cp[2], cp[3], cp[4], cp[1], cp[5])
        if kind == COUNT:
            _, mark, var, i, high, rest, goal = cp
            return self.count_from(var, i, high, rest, goal)
        if kind == ORELSE:
            _, mark, branches, cb, rest = cp
            first, more = deref(branches[0]), deref(branches[1])
            if type(more) is tuple:
                self.choices.append((ORELSE, mark, more, cb, rest))
            return self.to_cont(first, cb, rest)
        if kind == LAZY:
            _, mark, term, cb, rest = cp
            return self.to_cont(term, cb, rest)
        if kind == COLLECT:
            _, mark, results, finish, rest, goal = cp
            return finish(self, results, rest)
        raise AssertionError(f"unknown choice point {cp!r}")

    # -- services for built-ins

    def next_solution(self, it: Iterator, args: tuple, rest, mark: int, goal):
        """Unify `args` with the next tuple from `it` that fits; keep `it` as a choice point."""
        unify, trail = self.unify, self.trail
        for values in it:
            ok = True
            for a, v in zip(args, values):
                if v is not None and not unify(a, v, trail):
                    ok = False
                    break
            if ok:
                self.choices.append((GEN, mark, it, args, rest, goal))
                return rest
            if len(trail) > mark:
                for v in trail[mark:]:
                    v.ref = None
                del trail[mark:]
        return False

    def count_from(self, var: LVar, i: int, high: float, rest, goal):
        """Bind unbound `var` to integer `i`, leaving i+1...high as a choice point (of `goal`)."""
        if i > LARGEST_INTEGER:
            raise ArgumentError(f"{self.goal_text(goal)}: counted past the largest integer that "
                                f"is a term ({limits.MAX_INTEGER_DIGITS} digits)")
        if i < high:
            self.choices.append((COUNT, len(self.trail), var, i + 1, high, rest, goal))
        var.ref = i
        self.trail.append(var)
        return rest

    def alternatives(self, goal, it: Iterator, args: tuple, rest):
        """Solutions from iterator `it` of value tuples, each unified with `args` in turn."""
        return self.next_solution(it, args, rest, len(self.trail), goal)

    def collect(self, term, template, finish: Callable, rest, goal):
        """Run goal `term` to exhaustion, collecting copies of `template`; then `finish(...)`.
        `goal` is the findall, bagof or setof goal that collects (for messages)."""
        results: list = []
        self.choices.append((COLLECT, len(self.trail), results, finish, rest, goal))
        tail = ((self.ctl.collect, template, results, goal), None)
        return self.to_cont(term, len(self.choices), tail)

    def to_cont(self, term, cb: int, rest):
        """The continuation that runs goal `term` (with cut barrier `cb`) and then `rest`.

        Nested `and`s are flattened with an explicit stack (the last goal is linked first).
        """
        pending = [term]
        while pending:
            term = deref(pending.pop())
            if type(term) is tuple:
                head = deref(term[0])
                args, tail = list_items(term[1])
                if tail is not NIL:
                    if type(tail) is LVar:
                        raise InstantiationError(f"goal {self.show(term)} has an unbound tail")
                    raise ArgumentError(f"goal {self.show(term)} is not a proper list")
                if type(head) is not Symbol:
                    if type(head) is LVar:
                        raise InstantiationError(f"goal {self.show(term)} has an unbound predicate")
                    raise ArgumentError(f"goal {self.show(term)} does not start with a predicate "
                                        "name")
                if head is AND:
                    pending.extend(args)
                elif head is CUT and not args:
                    rest = ((self.ctl.cut, cb), rest)
                elif head is OR:
                    rest = ((self.ctl.or_, term[1], cb), rest)
                elif head is ARROW and len(args) in (2, 3):
                    rest = ((self.ctl.ite, args[0], args[1], args[2] if len(args) == 3 else None,
                             cb), rest)
                else:
                    rest = ((self.db.lookup(head, len(args)),) + (tuple(args) if args else (None,)),
                            rest)
            elif type(term) is Symbol:
                if term is CUT:
                    rest = ((self.ctl.cut, cb), rest)
                elif term is not TRUE:
                    rest = ((self.db.lookup(term, 0), None), rest)
            elif type(term) is LVar:
                raise InstantiationError("a goal is an unbound variable")
            else:
                raise ArgumentError(f"{self.show(term)} is not a goal")
        return rest

    def goal_text(self, goal: tuple) -> str:
        """The text of goal tuple `goal` for a message (the user's goal an internal one stands
        for, bounded in length), query variables by their names."""
        return goal_text(goal, self.names)

    def show(self, term) -> str:
        """Text of internal `term` for messages, bounded in length, query variables by name."""
        if term is None:  # the padding of a goal with no arguments: the argument is missing
            return "nothing"
        return term_text(term, dict(self.names))


# -- control built-ins: each is fn(machine, goal, rest) -> continuation or False

def cut(m: Machine, g, rest):
    """`(cut)`: drop the choice points above the clause's barrier."""
    del m.choices[g[1]:]
    return rest


def or_(m: Machine, g, rest):
    """`(or G...)`: try the branches in order; cut inside a branch cuts the clause."""
    branches, cb = deref(g[1]), g[2]
    if type(branches) is not tuple:
        return False
    more = deref(branches[1])
    if type(more) is tuple:
        m.choices.append((ORELSE, len(m.trail), more, cb, rest))
    return m.to_cont(branches[0], cb, rest)


def ite(m: Machine, g, rest):
    """`(-> C THEN [ELSE])`: the first solution of C, then THEN; ELSE if C has none."""
    _, cond, then, else_, cb = g
    h = len(m.choices)
    if else_ is not None:
        m.choices.append((LAZY, len(m.trail), else_, cb, rest))
    return m.to_cont(cond, len(m.choices), ((m.ctl.commit, h, then, cb), rest))


def commit(m: Machine, g, rest):
    """After an if-then-else condition succeeds: drop its choice points and the else branch."""
    _, h, then, cb = g
    del m.choices[h:]
    return m.to_cont(then, cb, rest)


def not_(m: Machine, g, rest):
    """`(not G)`: succeed, binding nothing, if G has no solution."""
    h = len(m.choices)
    m.choices.append((RESUME, len(m.trail), rest))
    return m.to_cont(g[1], h + 1, ((m.ctl.not_fail, h, g), None))


def not_fail(m: Machine, g, rest):
    """The end of a `not` goal that succeeded: drop everything back to `not`'s entry, fail."""
    del m.choices[g[1]:]
    return False


def call(m: Machine, g, rest):
    """`(call G ARG...)`: G with ARG... appended to its arguments; cut inside is local."""
    goal = deref(g[1])
    if len(g) > 2:
        extra = cons_list(g[2:])
        if type(goal) is Symbol:
            goal = (goal, extra)
        elif type(goal) is tuple:
            items, tail = list_items(goal)
            goal = cons_list(items, extra) if tail is NIL else goal
        # anything else: let to_cont report it
    return m.to_cont(goal, len(m.choices), rest)


def collect(m: Machine, g, rest):
    """The end of a collected goal: record a copy of the template and fail for the next one."""
    try:
        g[2].append(copy_term(g[1]))
    except CyclicTermError:
        raise CyclicTermError("a solution collected by findall, bagof or setof is a cyclic term "
                              "(Engine(occurs_check=True) prevents cyclic terms)") from None
    return False


def body(m: Machine, g, rest):
    """Run a clause body given as a list of goal terms (clauses too big to compile)."""
    return m.to_cont((AND, g[1]), g[2], rest)


def true(m: Machine, g, rest):
    """`true`: succeed."""
    return rest


def fail(m: Machine, g, rest):
    """`fail`: fail."""
    return False


class Controls:
    """The control predicates that compiled clauses and the solver refer to directly.

    The internal ones (`%cut`, `%or`, ...) take arguments no user goal can supply (a cut
    barrier, a result list), so they are not in the database: a goal naming them is an
    undefined predicate, never a call of the built-in.
    """

    def __init__(self, db) -> None:
        add = db.add_builtin

        def internal(name: str, arity: int, fn, show) -> Pred:
            return Pred(Symbol(name), arity, fn, show)
        # Each shows in messages as the user's goal it stands for (see reasoning.show).
        self.cut = internal("%cut", 1, cut, lambda g: CUT)  # (pred, cut barrier): (cut)
        self.or_ = internal("%or", 2, or_,                  # (pred, branches, barrier)
                            lambda g: (OR, g[1]))
        self.ite = internal("%ite", 4, ite, lambda g: (     # (pred, C, THEN, ELSE, barrier)
            ARROW, cons_list([g[1], g[2]] + ([g[3]] if g[3] is not None else []))))
        self.commit = internal("%commit", 3, commit,        # (pred, height, THEN, barrier)
                               lambda g: g[2])
        self.not_fail = internal("%not-fail", 1, not_fail,  # (pred, height, the not goal)
                                 lambda g: goal_term(g[2]))
        self.collect = internal("%collect", 2, collect,     # (pred, template, results, goal)
                                lambda g: goal_term(g[3]))
        self.body = internal("%body", 2, body,              # (pred, goals, barrier)
                             lambda g: (AND, g[1]))
        self.call = add("call", None, call)
        self.true = add("true", 0, true)
        add("not", 1, not_)
        add("thnot", 1, not_)
        add("fail", 0, fail)
        add("false", 0, fail)
