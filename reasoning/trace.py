"""The execution-trace model: the task tree, fluent timelines and events of one plan run.

The plan interpreter and the projection record into a `Trace`; the trace predicates
(`reasoning.tracepreds`) query it; `save` and `load` keep it in a file (the format:
`reasoning.tracefile`; the source positions of recorded code: `reasoning.spans`).

Read API:
- `trace.tasks`: dict id -> `TaskRecord` (id, parent, path, goal, code, statuses [(status, time)],
  result, error, children), in the order the tasks were added.
- `trace.events`: list of `Event` (term, time), in the order recorded (which is time order).
- `trace.intervals()`: list of `Interval` (fluent, start, end): a valued fluent `key` with value
  v is the fluent `(key... v)`, e.g. key `(loc robot)` and value `(pose 1 2 0)` give
  `(loc robot (pose 1 2 0))`; `end` is None while it still holds.
- `trace.end_time`: the time given to `end`, else None; `trace.last_time`: the latest time seen.
- `trace.value_at(key, time)`, `trace.meta`.

Time semantics (CRAM's): a fluent holds on [start, end); one still holding when the trace ends
holds up to and including the end time (a trace not yet ended: forever).

Consistency (checked when recording, so also when loading, where a violation is an error at its
line): a task's statuses go `created`, then optionally `running`, then `done`, `failed` or
`evaporated` (left by a handler's retry or return: it did not fail), at
non-decreasing times, and nothing follows the end; a result belongs to a done task, an error to
a failed one, each set once; a task is not added under, and does not change below, a parent
that has ended; events come in time order, and so do the changes of each fluent; `end` comes
last, no earlier than any time recorded before it.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field

from rpl.sexp import InputError, List, Term, to_text

from reasoning import tracefile
from reasoning.spans import encode_spans

STATUSES = ("created", "running", "done", "failed", "evaporated")


@dataclass
class TaskRecord:
    """One recorded task of a trace's task tree, with its status history."""

    id: int
    parent: int | None
    path: Term
    goal: Term
    code: Term
    statuses: list[tuple[str, float]] = field(default_factory=list)
    result: Term | None = None
    error: Term | None = None
    children: list[int] = field(default_factory=list)
    original: Term | None = None
    """The plan's own code at this task's place when `code` is a replacement that ran instead."""


@dataclass(frozen=True)
class Event:
    """Something that happened at one time, e.g. `(collision robot table-1)`."""

    term: Term
    time: float


@dataclass(frozen=True)
class Interval:
    """A fluent holding from `start` until `end` (None: until the end of the trace)."""

    fluent: Term
    start: float
    end: float | None


def _as_list(term: Term) -> List:
    if not isinstance(term, List) or not term or not term.is_proper:
        raise ValueError(f"a fluent key is a non-empty proper list, not {to_text(term)}")
    return term


_UNTIMED = object()  # `_record`'s time for calls that take none


def _is_id(x) -> bool:
    """True if `x` can be a task id: an integer, not a boolean."""
    return isinstance(x, int) and not isinstance(x, bool)


def _check_time(time) -> None:
    """Raise ValueError unless `time` is a finite int or float (not a boolean)."""
    if not isinstance(time, (int, float)) or isinstance(time, bool):
        raise ValueError(f"a trace time is a number, not {time!r}")
    if not math.isfinite(time):
        raise ValueError(f"a trace time is a finite number, not {time!r}")


ENDED = ("done", "failed", "evaporated")
NEXT_STATUS = {None: ("created",), "created": ("running", *ENDED), "running": ENDED,
               "done": (), "failed": (), "evaporated": ()}
"""The statuses a task may enter after its latest one (None: a task with no status yet)."""


class Trace:
    """Tasks, fluents and events of one execution, with times in simulated seconds."""

    def __init__(self, meta: dict | None = None):
        if meta is not None and not isinstance(meta, dict):
            raise TypeError(f"trace meta must be a dict, not {type(meta).__name__}")
        self.meta = dict(meta or {})
        try:
            json.dumps(self.meta, allow_nan=False)  # saved as JSON: no NaN or Infinity either
        except (TypeError, ValueError) as e:
            raise type(e)(f"trace meta is not JSON-serialisable: {e}") from None
        self.tasks: dict[int, TaskRecord] = {}
        self.events: list[Event] = []
        self.values: dict[Term, list[tuple[float, Term]]] = {}
        self.asserted: dict[Term, list[list]] = {}
        self.end_time: float | None = None
        self.last_time: float = -math.inf
        self._fluent_times: dict[tuple[str, Term], float] = {}  # last change of each fluent
        self.version = 0  # bumped by every change, so query-side caches know when to rebuild
        self._log: list[dict] = []
        self._replaying: dict | None = None  # the record `load` replays: its texts are kept

    # -- recording

    def _check_open(self) -> None:
        if self.end_time is not None:
            raise ValueError(f"the trace ended at {self.end_time!r}: nothing can be recorded "
                             "after its end")

    def _text(self, key: str, term: Term) -> "str | tracefile.Deferred":
        """The text of `term` for field `key` of the record being made (as read, on load);
        printed only when the trace is written."""
        replaying = self._replaying
        return replaying[key] if replaying is not None else tracefile.Deferred(term)

    def _record(self, op: str, time: float | None = _UNTIMED, **fields) -> None:
        if time is not _UNTIMED:
            self.last_time = max(self.last_time, time)
            fields["time"] = time
        self.version += 1
        self._log.append({"op": op, **fields})

    def _fluent_change(self, kind: str, key: Term, time: float) -> None:
        """Check that fluent `key` changes no earlier than its last change; remember `time`."""
        _check_time(time)
        self._check_open()
        last = self._fluent_times.get((kind, key))
        if last is not None and time < last:
            raise ValueError(f"time {time!r} of fluent {to_text(key)} is before its last change "
                             f"at {last!r}")
        self._fluent_times[(kind, key)] = time

    def _check_parent_open(self, task: TaskRecord, what: str) -> None:
        """Raise ValueError if `task`'s parent has ended (a task does not outlive its parent)."""
        if task.parent is None:
            return
        parent = self.tasks[task.parent]
        if parent.statuses and parent.statuses[-1][0] in ENDED:
            raise ValueError(f"{what}: its parent task {parent.id} is {parent.statuses[-1][0]} "
                             f"since {parent.statuses[-1][1]!r}")

    def add_task(self, id: int, parent: int | None, path: Term, goal: Term, code: Term,
                 original: Term | None = None) -> None:
        """Add task `id` under `parent` (None for the root) with its path, goal and code (and
        the `original` code of its place when `code` replaced it)."""
        self._check_open()
        if not _is_id(id) or id in self.tasks:
            raise ValueError(f"task id {id!r} is not a new integer")
        if parent is not None and (not _is_id(parent) or parent not in self.tasks):
            raise ValueError(f"parent task {parent!r} of task {id} is unknown")
        task = TaskRecord(id, parent, path, goal, code, original=original)
        self._check_parent_open(task, f"task {id} cannot be added")
        fields = {"id": id, "parent": parent, "path": self._text("path", path),
                  "goal": self._text("goal", goal), "code": self._text("code", code)}
        terms = {"goal": goal, "code": code}
        if original is not None:
            fields["original"] = self._text("original", original)
            terms["original"] = original
        spans = self._spans(terms)
        if spans:
            fields["spans"] = spans
        self.tasks[id] = task
        if parent is not None:
            self.tasks[parent].children.append(id)
        self._record("task", **fields)

    def _spans(self, terms: dict[str, Term]) -> dict | None:
        """The `spans` field of a task record: where the terms' nodes were written."""
        if self._replaying is not None:
            return self._replaying.get("spans")
        return encode_spans(terms)

    def _task(self, id: int) -> TaskRecord:
        task = self.tasks.get(id) if _is_id(id) else None
        if task is None:
            raise ValueError(f"unknown task {id!r}")
        return task

    def set_status(self, id: int, status: str, time: float) -> None:
        """Append `status` (created, running, done, failed) at `time` to task `id`'s history."""
        if status not in STATUSES:
            raise ValueError(f"task status {status!r} is not one of {', '.join(STATUSES)}")
        _check_time(time)
        self._check_open()
        task = self._task(id)
        last, last_time = task.statuses[-1] if task.statuses else (None, None)
        if status not in NEXT_STATUS[last]:
            raise ValueError(f"task {id} cannot become {status} "
                             + (f"after {last} (at {last_time!r})" if last else "before created")
                             + (": a task ends once" if last in ENDED else ""))
        if last_time is not None and time < last_time:
            raise ValueError(f"task {id} cannot become {status} at {time!r}: it became {last} "
                             f"later, at {last_time!r}")
        self._check_parent_open(task, f"task {id} cannot become {status}")
        self._record("status", time, id=id, status=status)
        task.statuses.append((status, time))

    def _check_outcome(self, task: TaskRecord, what: str, status: str) -> None:
        self._check_open()
        last = task.statuses[-1][0] if task.statuses else None
        if last != status:
            raise ValueError(f"task {task.id} cannot have a {what}: it is {last or 'not created'}, "
                             f"not {status}")
        if task.result is not None or task.error is not None:
            raise ValueError(f"task {task.id} has its {what} already")

    def set_result(self, id: int, result: Term) -> None:
        """Record the result of task `id`, which is done."""
        task = self._task(id)
        self._check_outcome(task, "result", "done")
        self._record("result", id=id, result=self._text("result", result))
        task.result = result

    def set_error(self, id: int, error: Term) -> None:
        """Record the error that made task `id` fail."""
        task = self._task(id)
        self._check_outcome(task, "error", "failed")
        self._record("error", id=id, error=self._text("error", error))
        task.error = error

    def set_value(self, key: Term, value: Term, time: float) -> None:
        """From `time` on, the fluent `(key... value)` holds (until the next value of `key`)."""
        _as_list(key)
        key_text, value_text = self._text("key", key), self._text("value", value)
        self._fluent_change("value", key, time)
        self._record("value", time, key=key_text, value=value_text)
        self.values.setdefault(key, []).append((time, value))

    def assert_fluent(self, term: Term, time: float) -> None:
        """`term` starts to hold at `time` (no change if it holds already)."""
        _as_list(term)
        text = self._text("term", term)
        self._fluent_change("asserted", term, time)
        self._record("assert", time, term=text)
        spans = self.asserted.setdefault(term, [])
        if not spans or spans[-1][1] is not None:
            spans.append([time, None])

    def retract_fluent(self, term: Term, time: float) -> None:
        """`term` stops holding at `time` (no change if it does not hold)."""
        text = self._text("term", term)
        self._fluent_change("asserted", term, time)
        self._record("retract", time, term=text)
        spans = self.asserted.get(term)
        if spans and spans[-1][1] is None:
            spans[-1][1] = time

    def add_event(self, term: Term, time: float) -> None:
        """Event `term` occurs at `time`, no earlier than the events before it."""
        _check_time(time)
        self._check_open()
        if self.events and time < self.events[-1].time:
            raise ValueError(f"event at {time!r} comes after an event at "
                             f"{self.events[-1].time!r}: events are recorded in time order")
        self._record("event", time, term=self._text("term", term))
        self.events.append(Event(term, time))

    def end(self, time: float) -> None:
        """The trace ends at `time`, no earlier than anything recorded: fluents still holding
        hold until then, and nothing can be recorded after."""
        _check_time(time)
        self._check_open()
        if time < self.last_time:
            raise ValueError(f"the end at {time!r} is before the last recorded time "
                             f"{self.last_time!r}")
        self._record("end", time)
        self.end_time = time

    # -- reading

    def intervals(self) -> list[Interval]:
        """Every fluent interval: valued fluents first (key order), then asserted ones."""
        out: list[Interval] = []
        for key, changes in self.values.items():
            merged: list[list] = []
            for time, value in changes:
                if merged and merged[-1][0] == time:
                    merged.pop()               # two values at one time: the later one counts
                if merged and merged[-1][1] == value:
                    continue                   # the same value again: the interval goes on
                merged.append([time, value])
            for i, (start, value) in enumerate(merged):
                end = merged[i + 1][0] if i + 1 < len(merged) else None
                out.append(Interval(List(tuple(key) + (value,)), start, end))
        for term, spans in self.asserted.items():
            out.extend(Interval(term, s, e) for s, e in spans if e is None or e > s)
        return out

    def value_at(self, key: Term, time: float) -> Term | None:
        """The value of fluent `key` at `time`, or None if it has none then."""
        found = None
        for t, value in self.values.get(key, ()):
            if t > time:
                break
            found = value
        if found is not None and self.end_time is not None and time > self.end_time:
            return None
        return found

    # -- files

    def json_lines(self) -> Iterator[str]:
        """The trace as JSON Lines, as `save` writes them: the header, then one line per call."""
        yield tracefile.header_line(self.meta)
        for record in self._log:
            yield tracefile.record_line(record)

    def save(self, path: str | os.PathLike) -> None:
        """Write the trace to `path` in the trace file format (`reasoning.tracefile`).

        Atomic (`reasoning.files`): a reader never sees half a trace. A new file gets the mode
        the umask allows, an existing one keeps its mode. A path that cannot be written is an
        InputError.
        """
        tracefile.write(path, self.json_lines())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Trace":
        """Read a trace saved by `save`; a bad, truncated or other-version file is an InputError."""
        meta, calls = tracefile.read_file(path)
        trace = cls(meta)
        for call in calls:
            trace._replay(call)
        return trace

    def _replay(self, call: tracefile.Call) -> None:
        """Make a call read from a file again, keeping the texts of its record."""
        self._replaying = call.record
        try:
            getattr(self, REPLAY[call.op])(*call.args)
        except ValueError as e:
            raise InputError(f"inconsistent trace record: {e}", call.span) from None
        finally:
            self._replaying = None


REPLAY = {"task": "add_task", "status": "set_status", "result": "set_result", "error": "set_error",
          "value": "set_value", "assert": "assert_fluent", "retract": "retract_fluent",
          "event": "add_event", "end": "end"}
"""The Trace method each record kind replays; its arguments are the record's fields in
`tracefile.RECORDS` order."""
