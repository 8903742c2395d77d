"""The projection world's log as trace fluents and events: one handler per record kind.

Fluents: `(loc robot (pose X Y YAW))` (true), `(believed-loc robot (pose X Y YAW))`,
`(loc OBJ (pose X Y Z YAW))` (true; Z of the object's bottom), `(believed-loc OBJ (pose X Y YAW))`,
`(object-in-hand OBJ ARM)`. Events: `(collision robot B)`, `(object-perceived OBJ POSE COV)`,
`(object-lifted OBJ ARM)`, `(object-dropped OBJ ARM)`. `operation` records stay in the world's
log (the task tree already says what ran).
"""

from __future__ import annotations

from typing import Callable, Sequence

from projection.log import LogRecord
from reasoning.trace import Trace
from rpl.process import numbers, pose_term
from rpl.sexp import List, Symbol

S = Symbol


def _matrix(rows: Sequence[Sequence[float]]) -> List:
    return List(List(numbers(row)) for row in rows)


def _robot_pose(trace: Trace, d: dict, t: float) -> None:
    trace.set_value(List((S("loc"), S("robot"))), pose_term(d["pose"]), t)
    trace.set_value(List((S("believed-loc"), S("robot"))), pose_term(d["belief"]), t)


def _object_pose(trace: Trace, d: dict, t: float) -> None:
    trace.set_value(List((S("loc"), S(d["object"]))), pose_term(d["pose"]), t)


def _in_hand(trace: Trace, d: dict, t: float) -> None:
    trace.assert_fluent(List((S("object-in-hand"), S(d["object"]), S(d["arm"]))), t)


def _released(trace: Trace, d: dict, t: float) -> None:
    trace.retract_fluent(List((S("object-in-hand"), S(d["object"]), S(d["arm"]))), t)


def _collision(trace: Trace, d: dict, t: float) -> None:
    trace.add_event(List((S("collision"), S(d["a"]), S(d["b"]))), t)


def _perceived(trace: Trace, d: dict, t: float) -> None:
    trace.set_value(List((S("believed-loc"), S(d["object"]))), pose_term(d["mean"]), t)
    trace.add_event(List((S("object-perceived"), S(d["object"]), pose_term(d["mean"]),
                          _matrix(d["cov"]))), t)


def _hand_event(kind: str) -> Callable[[Trace, dict, float], None]:
    def record(trace: Trace, d: dict, t: float) -> None:
        trace.add_event(List((S(kind), S(d["object"]), S(d["arm"]))), t)
    return record


def _operation(trace: Trace, d: dict, t: float) -> None:
    pass


RECORDERS: dict[str, Callable[[Trace, dict, float], None]] = {
    "robot-pose": _robot_pose,
    "object-pose": _object_pose,
    "object-in-hand": _in_hand,
    "object-released": _released,
    "collision": _collision,
    "object-perceived": _perceived,
    "object-lifted": _hand_event("object-lifted"),
    "object-dropped": _hand_event("object-dropped"),
    "operation": _operation,
}
"""What each kind of projection log record writes into the trace."""


def record_log(trace: Trace, record: LogRecord) -> None:
    """Write one projection log record into the trace; an unknown kind is an error."""
    try:
        handler = RECORDERS[record.kind]
    except KeyError:
        raise ValueError(f"no trace translation for log records of kind {record.kind!r}") from None
    handler(trace, record.data, record.time)
