"""Recording a plan run into an execution trace, as the tasks happen."""

from __future__ import annotations

from typing import Any

from reasoning.trace import Trace
from reasoning.values import NotATerm, to_term
from rpl.sexp import List, Symbol, Term
from rpl.tasks import Task

ACHIEVE, ACHIEVED = Symbol("achieve"), Symbol("achieved")


def value_term(value: Any) -> Term:
    """A task's result as a term: designators by their description, None as (), a value that
    has no term by its Python text."""
    try:
        return to_term(value)
    except NotATerm:
        return str(value)


class TraceRecorder:
    """A task listener that writes every task, status, result and error into `trace`.

    When an achieve task is done, its goal is asserted: the fluent `(achieved GOAL)` holds from
    then on, so `(holds (achieved (entity-picked-up ?o ?arm)) (at ?t))` is true after the goal
    was achieved. (Asserting GOAL itself would clash with the world's own fluents: the goal
    `(loc robot P)` is not where the robot really stands.)
    """

    def __init__(self, trace: Trace):
        self.trace = trace

    def task_created(self, task: Task) -> None:
        """Add the task to the trace."""
        parent = task.parent.id if task.parent else None
        self.trace.add_task(task.id, parent, task.path, task.goal, task.code, task.original)

    def task_status(self, task: Task, status: str, time: float) -> None:
        """Record the status change."""
        self.trace.set_status(task.id, status, time)

    def task_finished(self, task: Task) -> None:
        """Record the result or error; assert an achieved goal."""
        if task.status == "evaporated":
            return
        if task.error is not None:
            self.trace.set_error(task.id, task.error)
            return
        self.trace.set_result(task.id, value_term(task.result))
        if task.kind is ACHIEVE:
            self.trace.assert_fluent(List((ACHIEVED, task.goal[1])), task.time_of("done"))

    def task_event(self, task: Task, term: Term, time: float) -> None:
        """Record an event of the task (e.g. where a location was resolved)."""
        self.trace.add_event(term, time)
