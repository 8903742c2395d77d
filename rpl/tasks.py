"""The task tree: every achieve, perceive, at-location and perform the interpreter runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Iterator, Protocol

from reasoning.trace import STATUSES
from rpl.clock import Clock
from rpl.sexp import List, Symbol, Term


@dataclass(eq=False)
class Task:
    """One node of the task tree: what it runs, where it sits, and what became of it."""

    id: int
    kind: Symbol
    goal: Term
    code: Term
    part: List
    parent: "Task | None" = None
    children: list["Task"] = field(default_factory=list)
    statuses: list[tuple[str, float]] = field(default_factory=list)
    result: Any = None
    error: Term | None = None
    depth: int = 0
    """How many tasks enclose this one (0 for a root)."""
    original: Term | None = None
    """The code the plan has at this task's place, if a replacement ran instead (`code`)."""

    @cached_property
    def path(self) -> List:
        """Where the task sits: its path part `(KIND LABEL N)` and its ancestors', innermost first."""
        parts, task = [], self
        while task is not None:
            parts.append(task.part)
            task = task.parent
        return List(parts)

    @property
    def status(self) -> str:
        """The latest status."""
        return self.statuses[-1][0]

    def time_of(self, status: str) -> float | None:
        """When the task last entered `status`, if it did."""
        return next((t for s, t in reversed(self.statuses) if s == status), None)

    def walk(self) -> Iterator["Task"]:
        """This task and all its descendants, depth first in creation order."""
        stack = [self]
        while stack:
            task = stack.pop()
            yield task
            stack.extend(reversed(task.children))


class TaskListener(Protocol):
    """Something that wants to hear about tasks as they happen (e.g. a trace recorder)."""

    def task_created(self, task: Task) -> None:
        """`task` was added to the tree."""

    def task_status(self, task: Task, status: str, time: float) -> None:
        """`task` entered `status` at `time`."""

    def task_finished(self, task: Task) -> None:
        """`task` is done or failed; its result or error is set."""

    def task_event(self, task: Task, term: Term, time: float) -> None:
        """Something happened in `task` at `time`, e.g. `(location-resolved ...)`."""


class TaskTree:
    """The tasks of one plan run, with stable paths and times from a clock."""

    def __init__(self, clock: Clock, listeners: tuple[TaskListener, ...] = ()):
        self.clock = clock
        self.listeners = list(listeners)
        self.roots: list[Task] = []
        self._next_id = 1
        self._counts: dict[tuple[int, Symbol, Term], int] = {}

    def next_path(self, kind: str, label: Term, parent: Task | None) -> List:
        """The path the next task of `kind` and `label` under `parent` will have."""
        kind_symbol = Symbol(kind)
        count = self._counts.get((parent.id if parent else 0, kind_symbol, label), 0) + 1
        part = List((kind_symbol, label, count))
        return List((part, *parent.path)) if parent else List((part,))

    def create(self, kind: str, goal: Term, code: Term, label: Term, parent: Task | None,
               original: Term | None = None) -> Task:
        """A new task under `parent`; `label` (how the code names it) makes its path part;
        `original` is the plan's code at its place when `code` is a replacement."""
        kind_symbol = Symbol(kind)
        key = (parent.id if parent else 0, kind_symbol, label)
        count = self._counts[key] = self._counts.get(key, 0) + 1
        task = Task(self._next_id, kind_symbol, goal, code, List((kind_symbol, label, count)), parent,
                    depth=parent.depth + 1 if parent else 0, original=original)
        self._next_id += 1
        (parent.children if parent else self.roots).append(task)
        for listener in self.listeners:
            listener.task_created(task)
        self.set_status(task, "created")
        return task

    def set_status(self, task: Task, status: str) -> None:
        """Move `task` to `status` now."""
        if status not in STATUSES:
            raise ValueError(f"unknown task status {status!r}")
        time = self.clock.now()
        task.statuses.append((status, time))
        for listener in self.listeners:
            listener.task_status(task, status, time)

    def finish(self, task: Task, result: Any = None, error: Term | None = None,
               evaporated: bool = False) -> None:
        """Mark `task` done with `result`, failed with `error`, or evaporated (left by a
        handler's retry or return: it did not fail; `error` then says how it was left)."""
        task.result, task.error = result, error
        self.set_status(task, "evaporated" if evaporated else "failed" if error is not None else "done")
        for listener in self.listeners:
            listener.task_finished(task)

    def event(self, task: Task, term: Term) -> None:
        """Tell the listeners that `term` happened in `task` now."""
        time = self.clock.now()
        for listener in self.listeners:
            listener.task_event(task, term, time)

    def tasks(self) -> Iterator[Task]:
        """Every task, depth first."""
        for root in self.roots:
            yield from root.walk()
