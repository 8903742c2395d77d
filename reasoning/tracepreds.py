"""The trace predicates: the task tree, fluents and events of a `Trace`, as Prolog predicates.

    (task ?t) (task-goal ?t ?goal) (task-code ?t ?code) (task-path ?t ?path)
    (parent-task ?t ?parent) (sub-task ?t ?ancestor)        ; transitive
    (task-status ?t ?status ?time) (task-created-at ?t ?time) (task-started-at ?t ?time)
    (task-ended-at ?t ?time) (task-outcome ?t ?o) (task-result ?t ?r) (task-error ?t ?e)
    (task-kind ?t ?kind) (task-original-code ?t ?code)     ; kind: achieve, perceive, ...
    (holds FLUENT (at ?t)) (holds FLUENT (throughout ?a ?b)) (holds FLUENT (during ?a ?b))
    (occurs EVENT ?t)

Each works on a `TraceView`: the trace's terms in the engine's internal form, indexed, rebuilt
when the trace changes. Solutions come in task order (the order tasks were added), fluent
intervals by start time, events in recorded order.
"""

from __future__ import annotations

import math

from rpl.sexp import List, Symbol

from reasoning.errors import ArgumentError, ReasoningError
from reasoning.solver import Machine
from reasoning.trace import STATUSES
from reasoning.unify import LVar, deref, from_sexp, list_items

AT, THROUGHOUT, DURING = Symbol("at"), Symbol("throughout"), Symbol("during")
STATUS = {s: Symbol(s) for s in STATUSES}


class TaskView:
    """A task's fields in internal form."""

    __slots__ = ("id", "parent", "goal", "code", "path", "statuses", "result", "error", "children",
                 "kind", "original")

    def __init__(self, task):
        self.id, self.parent, self.children = task.id, task.parent, task.children
        self.goal, self.code, self.path = from_sexp(task.goal), from_sexp(task.code), from_sexp(task.path)
        self.statuses = [(STATUS[s], t) for s, t in task.statuses]
        self.result = None if task.result is None else from_sexp(task.result)
        self.error = None if task.error is None else from_sexp(task.error)
        self.original = None if task.original is None else from_sexp(task.original)
        self.kind = _kind(task.path)


def _kind(path):
    """The kind of a task from its path's innermost part `(KIND LABEL N)`, else None."""
    if isinstance(path, List) and path and isinstance(path[0], List) and path[0] \
            and isinstance(path[0][0], Symbol):
        return path[0][0]
    return None


def _atom(t):
    """`t` as an index key: itself if it is an atom, else None (a list or a variable).

    Only atoms can be keys: a list with variables inside unifies with lists it is not equal to.
    """
    return None if type(t) is tuple or type(t) is LVar else t


def _head_key(t):
    """Index keys of a term: its first item and the first item of its second item (for
    `(achieve (loc ...))`), each None unless it is an atom."""
    t = deref(t)
    if type(t) is not tuple:
        return None, None
    first = _atom(deref(t[0]))
    rest = deref(t[1])
    second = deref(rest[0]) if type(rest) is tuple else None
    second = _atom(deref(second[0])) if type(second) is tuple else None
    return first, second


class TraceView:
    """The query-side view of a Trace at one version."""

    def __init__(self, trace):
        self.version = trace.version
        self.tasks = {i: TaskView(t) for i, t in trace.tasks.items()}
        self.by_goal: dict = {}
        for tv in self.tasks.values():  # (h1, None): every task with head h1
            h1, h2 = _head_key(tv.goal)
            self.by_goal.setdefault((h1, None), []).append(tv)
            if h1 is not None and h2 is not None:
                self.by_goal.setdefault((h1, h2), []).append(tv)
        end = trace.end_time if trace.end_time is not None else math.inf
        self.end = end
        intervals = sorted(trace.intervals(), key=lambda iv: iv.start)
        self.intervals = [(from_sexp(iv.fluent), iv.start, end if iv.end is None else iv.end,
                           iv.end is None) for iv in intervals]
        self.by_fluent: dict = {}  # atom head -> its intervals; other heads only in `intervals`
        for item in self.intervals:
            head = _head_key(item[0])[0]
            if head is not None:
                self.by_fluent.setdefault(head, []).append(item)
        self.events = [(from_sexp(e.term), e.time) for e in trace.events]

    def candidates(self, goal):
        """The tasks whose goal can unify with `goal`, in task order."""
        h1, h2 = _head_key(goal)
        if h1 is None:
            return list(self.tasks.values())
        return self.by_goal.get((h1, h2), [])


def view(m: Machine, g) -> TraceView:
    """The engine's current trace view, rebuilt if the trace changed."""
    engine = m.engine
    trace = engine.trace
    if trace is None:
        raise ReasoningError(f"{m.goal_text(g)}: no execution trace is loaded (engine.use_trace, "
                             "rpl query --trace)")
    tv = engine.trace_view
    if tv is None or tv.version != trace.version:
        tv = engine.trace_view = TraceView(trace)
    return tv


def _tasks(tv: TraceView, t):
    """The tasks a task argument can be: the one it names, or all of them."""
    t = deref(t)
    if type(t) is LVar:
        return tv.tasks.values()
    found = tv.tasks.get(t) if type(t) is int else None
    return (found,) if found is not None else ()


def task_field(field: str):
    """A predicate `(NAME ?t ?value)` over one field of each task."""
    def pred(m: Machine, g, rest):
        tv = view(m, g)
        if field == "goal" and type(deref(g[1])) is LVar:
            tasks = tv.candidates(g[2])
        else:
            tasks = _tasks(tv, g[1])
        values = ((tv_.id, getattr(tv_, field)) for tv_ in tasks if getattr(tv_, field) is not None)
        return m.alternatives(g, values, g[1:3], rest)
    pred.__doc__ = f"`(task-{field} ?t ?{field})`."
    return pred


def task(m: Machine, g, rest):
    """`(task ?t)`: ?t is a task id."""
    return m.alternatives(g, ((t.id,) for t in _tasks(view(m, g), g[1])), g[1:2], rest)


def parent_task(m: Machine, g, rest):
    """`(parent-task ?t ?parent)`."""
    tv = view(m, g)
    parent = deref(g[2])
    if type(deref(g[1])) is LVar and type(parent) is int and parent in tv.tasks:
        pairs = ((c, parent) for c in tv.tasks[parent].children)
    else:
        pairs = ((t.id, t.parent) for t in _tasks(tv, g[1]) if t.parent is not None)
    return m.alternatives(g, pairs, g[1:3], rest)


def sub_task(m: Machine, g, rest):
    """`(sub-task ?t ?ancestor)`: ?t is below ?ancestor in the task tree (transitively)."""
    tv = view(m, g)
    anc = deref(g[2])
    if type(deref(g[1])) is LVar and type(anc) is int:
        pairs = ((d, anc) for d in _descendants(tv, anc))
    else:
        pairs = ((t.id, a) for t in _tasks(tv, g[1]) for a in _ancestors(tv, t.id))
    return m.alternatives(g, pairs, g[1:3], rest)


def _ancestors(tv: TraceView, i: int):
    p = tv.tasks[i].parent
    while p is not None:
        yield p
        p = tv.tasks[p].parent


def _descendants(tv: TraceView, i: int):
    if i not in tv.tasks:
        return
    stack = list(reversed(tv.tasks[i].children))
    while stack:
        d = stack.pop()
        yield d
        stack.extend(reversed(tv.tasks[d].children))


def task_status(m: Machine, g, rest):
    """`(task-status ?t ?status ?time)`: each entry of each task's status history."""
    tv = view(m, g)
    rows = ((t.id, s, time) for t in _tasks(tv, g[1]) for s, time in t.statuses)
    return m.alternatives(g, rows, g[1:4], rest)


def task_time(which: str):
    """`(task-created-at ?t ?time)`, `(task-started-at ...)` or `(task-ended-at ...)`."""
    wanted = {"created": (STATUS["created"],), "started": (STATUS["running"],),
              "ended": (STATUS["done"], STATUS["failed"], STATUS["evaporated"])}[which]

    def pred(m: Machine, g, rest):
        tv = view(m, g)
        rows = []
        for t in _tasks(tv, g[1]):
            times = [time for s, time in t.statuses if s in wanted]
            if times:
                rows.append((t.id, times[0] if which != "ended" else times[-1]))
        return m.alternatives(g, iter(rows), g[1:3], rest)
    pred.__doc__ = f"`(task-{which}-at ?t ?time)`."
    return pred


def task_outcome(m: Machine, g, rest):
    """`(task-outcome ?t ?o)`: done or failed, for a task that ended."""
    tv = view(m, g)
    ends = (STATUS["done"], STATUS["failed"], STATUS["evaporated"])
    rows = ((t.id, t.statuses[-1][0]) for t in _tasks(tv, g[1])
            if t.statuses and t.statuses[-1][0] in ends)
    return m.alternatives(g, rows, g[1:3], rest)


def _time(m: Machine, g, x):
    x = deref(x)
    if type(x) is LVar or type(x) is int or type(x) is float:
        return x
    raise ArgumentError(f"{m.goal_text(g)}: a time is a number, not {m.show(x)}")


def holds(m: Machine, g, rest):
    """`(holds FLUENT (at ?t))`, `(holds FLUENT (throughout ?a ?b))`, `(holds FLUENT (during ?a ?b))`."""
    tv = view(m, g)
    spec = deref(g[2])
    items, _ = list_items(spec) if type(spec) is tuple else ([], None)
    kind = deref(items[0]) if items else None
    if kind not in (AT, THROUGHOUT, DURING) or len(items) != (2 if kind is AT else 3):
        raise ArgumentError(f"{m.goal_text(g)}: the time is (at T), (throughout A B) or (during A B)")
    head = _head_key(g[1])[0]
    pool = tv.intervals if head is None else tv.by_fluent.get(head, [])
    if kind is AT:
        t = _time(m, g, items[1])
        if type(t) is LVar:
            rows = ((f, s) for f, s, e, _ in pool)
        else:
            rows = ((f, t) for f, s, e, open_ in pool if s <= t and (t <= e if open_ else t < e))
        return m.alternatives(g, rows, (g[1], items[1]), rest)
    a, b = _time(m, g, items[1]), _time(m, g, items[2])
    rows = []
    for f, s, e, open_ in pool:
        lo = s if type(a) is LVar else a
        hi = e if type(b) is LVar else b
        if kind is THROUGHOUT:
            ok = s <= lo <= hi <= e
        elif type(a) is LVar and type(b) is LVar:
            ok = True
        else:
            start = max(lo, s)
            ok = start < hi and (start <= e if open_ else start < e)
        if ok:
            rows.append((f, lo, hi))
    return m.alternatives(g, iter(rows), (g[1], items[1], items[2]), rest)


def occurs(m: Machine, g, rest):
    """`(occurs EVENT ?t)`: EVENT happened at ?t."""
    tv = view(m, g)
    t = _time(m, g, g[2])
    rows = (e for e in tv.events if type(t) is LVar or e[1] == t)
    return m.alternatives(g, rows, g[1:3], rest)


def install(engine) -> None:
    """Install the trace predicates into `engine`'s database."""
    add = engine.db.add_builtin
    add("task", 1, task)
    for field in ("goal", "code", "path", "result", "error"):
        add(f"task-{field}", 2, task_field(field))
    add("parent-task", 2, parent_task)
    add("sub-task", 2, sub_task)
    add("task-status", 3, task_status)
    for which in ("created", "started", "ended"):
        add(f"task-{which}-at", 2, task_time(which))
    add("task-outcome", 2, task_outcome)
    add("task-kind", 2, task_field("kind"))
    add("task-original-code", 2, task_field("original"))
    add("holds", 2, holds)
    add("occurs", 2, occurs)
