"""The tasks and events of a trace as a page shows them: one row per task (tree order), one
marker per event, each event on the row of the task it happened in."""

from __future__ import annotations

from dataclasses import dataclass

from reasoning.trace import ENDED, Trace
from rpl.sexp import List, Symbol, Term, to_text

EVENT_KINDS = ("object-perceived", "location-resolved", "location-redirected", "collision",
               "object-lifted", "object-dropped", "failure")
"""The kinds of event markers, in legend order; `failure` is a failed task's end."""

STATUSES_SHOWN = ("done", "failed", "evaporated", "running", "created")
"""Task statuses in the order a page counts them."""

MADE_BY_THE_INTERPRETER = "<rpl>"
"""The file name of the code the interpreter writes itself (an at-location's drive: rpl.forms)."""

LABEL_WIDTH = 90
"""Characters of a task's goal shown in its row (the whole goal is in its tooltip)."""


@dataclass(frozen=True)
class TaskRow:
    """One task as the page shows it."""

    id: int
    parent: int | None
    depth: int
    row: int
    kind: str
    goal: str
    code: str
    status: str
    start: float
    end: float
    error: str | None
    source: str | None

    @property
    def duration(self) -> float:
        """Simulated seconds from its start to its end."""
        return self.end - self.start

    @property
    def label(self) -> str:
        """The goal, shortened to LABEL_WIDTH characters."""
        return self.goal if len(self.goal) <= LABEL_WIDTH else self.goal[: LABEL_WIDTH - 3] + "..."

    def as_json(self) -> dict:
        """The fields the page's glue needs."""
        return {"id": self.id, "row": self.row, "start": self.start, "end": self.end}


@dataclass(frozen=True)
class EventMark:
    """One event on the timeline: when, what, on whose row, and where on the map (if known)."""

    index: int
    time: float
    kind: str
    text: str
    task: int | None
    where: tuple[float, float] | None = None

    def as_json(self) -> dict:
        """The fields the page's glue needs."""
        return {"index": self.index, "time": self.time, "kind": self.kind, "text": self.text,
                "task": self.task, "where": self.where}


def task_rows(trace: Trace, trace_file: str | None = None) -> list[TaskRow]:
    """The trace's tasks in tree order (depth first, children in the order they were added).
    A task whose code the run made (it has no place in a source file) is placed at its line of
    `trace_file`, the file the trace was loaded from, and says so."""
    end_of_trace = trace.end_time if trace.end_time is not None else max(trace.last_time, 0.0)
    rows: list[TaskRow] = []
    roots = [t.id for t in trace.tasks.values() if t.parent is None]
    stack = [(root, 0) for root in reversed(roots)]
    while stack:
        id, depth = stack.pop()
        task = trace.tasks[id]
        times = dict(task.statuses)
        status = task.statuses[-1][0] if task.statuses else "created"
        start = times.get("running", times.get("created", 0.0))
        end = task.statuses[-1][1] if status in ENDED else end_of_trace
        span = getattr(task.code, "span", None)
        source = None if span is None else str(span)
        if span is not None and span.file == MADE_BY_THE_INTERPRETER:
            source = "made by the run"
        elif span is not None and trace_file is not None and span.file == trace_file:
            source = f"made by the run (trace line {span.line})"
        rows.append(TaskRow(id, task.parent, depth, len(rows), task_kind(task.goal), to_text(task.goal),
                            to_text(task.code), status, start, max(end, start),
                            None if task.error is None else to_text(task.error),
                            source))
        stack.extend((child, depth + 1) for child in reversed(task.children))
    return rows


def task_kind(goal: Term) -> str:
    """achieve, perceive, at-location, perform, or plan (a plan call)."""
    if isinstance(goal, List) and goal and isinstance(goal[0], Symbol) \
            and goal[0].name in ("achieve", "perceive", "at-location", "perform"):
        return goal[0].name
    return "plan"


def event_marks(trace: Trace, rows: list[TaskRow]) -> list[EventMark]:
    """The trace's events and where its tasks' failures began, in time order, each on its task's
    row: the task an event names (a location's), else the deepest task running then."""
    owners = running_tasks(rows, [e.time for e in trace.events])
    marks = []
    for event, owner in zip(trace.events, owners):
        term = event.term
        kind = term[0].name if isinstance(term, List) and term and isinstance(term[0], Symbol) else "event"
        named = term[1] if kind in ("location-resolved", "location-redirected") else None
        task = named if isinstance(named, int) and named in trace.tasks else owner
        marks.append(EventMark(0, event.time, kind, to_text(term), task, _where(kind, term)))
    failed_parents = {r.parent for r in rows if r.status == "failed"}
    marks += [EventMark(0, r.end, "failure", r.error or "failed", r.id) for r in rows
              if r.status == "failed" and r.id not in failed_parents]
    marks.sort(key=lambda m: m.time)
    return [EventMark(i, m.time, m.kind, m.text, m.task, m.where) for i, m in enumerate(marks)]


def running_tasks(rows: list[TaskRow], times: list[float]) -> list[int | None]:
    """For each time, the task running then: the deepest one whose span holds it, among those
    that started before it if any did (a task recorded as starting at an event's time starts
    after it: the event at the end of a perceive belongs to the perceive)."""
    by_start = sorted(rows, key=lambda r: r.start)
    out: dict[int, int | None] = {}
    active: list[TaskRow] = []
    next_task = 0
    for k in sorted(range(len(times)), key=times.__getitem__):
        time = times[k]
        while next_task < len(by_start) and by_start[next_task].start <= time:
            active.append(by_start[next_task])
            next_task += 1
        active = [r for r in active if r.end >= time]
        out[k] = max(active, key=lambda r: (r.start < time, r.depth)).id if active else None
    return [out[k] for k in range(len(times))]


def _where(kind: str, term: Term) -> tuple[float, float] | None:
    """The map position an event speaks of: a perceived pose, a resolved or redirected place."""
    pose = {"object-perceived": 2, "location-resolved": 2, "location-redirected": 3}.get(kind)
    if pose is None or len(term) <= pose:
        return None
    value = term[pose]
    if isinstance(value, List) and len(value) >= 3 and all(isinstance(v, (int, float)) for v in value[1:3]):
        return (float(value[1]), float(value[2]))
    return None
