"""Plan failures: what goes wrong while a plan runs, classified so handlers can catch it."""

from __future__ import annotations

from typing import Sequence

from rpl.sexp import InputError, List, Span, Symbol, Term

PARENTS: dict[str, str] = {
    "object-not-found": "plan-failure",
    "navigation-failed": "plan-failure",
    "location-not-reached": "plan-failure",
    "location-not-resolved": "plan-failure",
    "manipulation-failed": "plan-failure",
    "grasp-failed": "manipulation-failed",
    "put-down-failed": "manipulation-failed",
}


def is_a(kind: str, ancestor: str) -> bool:
    """True if failure class `kind` is `ancestor` or below it (unknown classes sit below plan-failure)."""
    while True:
        if kind == ancestor:
            return True
        if kind == "plan-failure":
            return False
        kind = PARENTS.get(kind, "plan-failure")


class PlanFailure(Exception):
    """A failure while the plan runs: its class (e.g. grasp-failed), a message, and details."""

    def __init__(self, kind: str, message: str = "", details: Term | None = None):
        super().__init__(message or kind)
        self.kind, self.message, self.details = kind, message, details

    def term(self) -> List:
        """The failure as the term `(KIND "message" DETAILS...)`, as recorded in the trace."""
        items: list[Term] = [Symbol(self.kind), self.message]
        if self.details is not None:
            items.append(self.details)
        return List(items)


class PlanError(InputError):
    """A mistake in the plan itself (unbound variable, no goal matches...): a bug, not a failure."""

    def __init__(self, message: str, span: Span | None = None):
        super().__init__(message, span)


class MissingArm(PlanError):
    """A plan names an arm its robot does not have (`arms`: the ones it has); `what` is the
    designator that names it."""

    def __init__(self, what: str, robot: str, arm: str, arms: Sequence[str], span: Span | None):
        super().__init__(f"{what}: {robot} has no arm {arm} (arms: {', '.join(sorted(arms))})", span)
        self.arm, self.arms = arm, tuple(arms)
