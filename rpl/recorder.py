"""Recording a plan run into an execution trace, as the tasks happen."""

from __future__ import annotations

from typing import Any

from reasoning.trace import Trace
from rpl.designators import to_term
from rpl.sexp import NIL, List, Symbol, Term, is_term
from rpl.tasks import Task

ACHIEVE, ACHIEVED = Symbol("achieve"), Symbol("achieved")


def value_term(value: Any) -> Term:
    """A task's result as a term: designators by their description, None as ()."""
    if value is None:
        return NIL
    term = to_term(value)
    return term if is_term(term) else str(value)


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
        self.trace.add_task(task.id, parent, task.path, task.goal, task.code)

    def task_status(self, task: Task, status: str, time: float) -> None:
        """Record the status change."""
        self.trace.set_status(task.id, status, time)

    def task_finished(self, task: Task) -> None:
        """Record the result or error; assert an achieved goal."""
        if task.error is not None:
            self.trace.set_error(task.id, task.error)
            return
        self.trace.set_result(task.id, value_term(task.result))
        if task.kind is ACHIEVE:
            self.trace.assert_fluent(List((ACHIEVED, task.goal[1])), task.time_of("done"))
