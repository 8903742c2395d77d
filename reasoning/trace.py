"""The execution-trace model: the task tree, fluent timelines and events of one plan run.

The plan interpreter and the projection record into a `Trace`; the trace predicates
(`reasoning.tracepreds`) query it; `save` and `load` keep it in a JSON Lines file.

Read API:
- `trace.tasks`: dict id -> `TaskRecord` (id, parent, path, goal, code, statuses [(status, time)],
  result, error, children), in the order the tasks were added.
- `trace.events`: list of `Event` (term, time), in the order recorded.
- `trace.intervals()`: list of `Interval` (fluent, start, end): a valued fluent `key` with value
  v is the fluent `(key... v)`, e.g. key `(loc robot)` and value `(pose 1 2 0)` give
  `(loc robot (pose 1 2 0))`; `end` is None while it still holds.
- `trace.end_time`: the time given to `end`, else None; `trace.last_time`: the latest time seen.
- `trace.value_at(key, time)`, `trace.meta`.

Time semantics (CRAM's): a fluent holds on [start, end); one still holding when the trace ends
holds up to and including the end time (a trace not yet ended: forever).

File format: line 1 is `{"format": "rpl-trace", "version": 1, "meta": {...}}`, then one JSON
object per recorded call (`"op"`: task, status, result, error, value, assert, retract, event,
end), terms as canonical s-expression text; loading replays the calls.
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass, field

from rpl.sexp import InputError, List, ReadError, Span, Term, read, to_text

FORMAT, VERSION = "rpl-trace", 1
STATUSES = ("created", "running", "done", "failed")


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

    # -- recording

    def _record(self, op: str, time: float | None = _UNTIMED, **fields) -> None:
        if time is not _UNTIMED:
            _check_time(time)
            self.last_time = max(self.last_time, time)
            fields["time"] = time
        self.version += 1
        self._log.append({"op": op, **fields})

    def _fluent_change(self, kind: str, key: Term, time: float) -> None:
        """Check that fluent `key` changes no earlier than its last change; remember `time`."""
        _check_time(time)
        last = self._fluent_times.get((kind, key))
        if last is not None and time < last:
            raise ValueError(f"time {time!r} of fluent {to_text(key)} is before its last change "
                             f"at {last!r}")
        self._fluent_times[(kind, key)] = time

    def add_task(self, id: int, parent: int | None, path: Term, goal: Term, code: Term) -> None:
        """Add task `id` under `parent` (None for the root) with its path, goal and code."""
        if not _is_id(id) or id in self.tasks:
            raise ValueError(f"task id {id!r} is not a new integer")
        if parent is not None and (not _is_id(parent) or parent not in self.tasks):
            raise ValueError(f"parent task {parent!r} of task {id} is unknown")
        self.tasks[id] = TaskRecord(id, parent, path, goal, code)
        if parent is not None:
            self.tasks[parent].children.append(id)
        self._record("task", id=id, parent=parent, path=to_text(path), goal=to_text(goal),
                     code=to_text(code))

    def _task(self, id: int) -> TaskRecord:
        task = self.tasks.get(id) if _is_id(id) else None
        if task is None:
            raise ValueError(f"unknown task {id!r}")
        return task

    def set_status(self, id: int, status: str, time: float) -> None:
        """Append `status` (created, running, done, failed) at `time` to task `id`'s history."""
        if status not in STATUSES:
            raise ValueError(f"task status {status!r} is not one of {', '.join(STATUSES)}")
        task = self._task(id)
        self._record("status", time, id=id, status=status)
        task.statuses.append((status, time))

    def set_result(self, id: int, result: Term) -> None:
        """Record the result of task `id`."""
        self._task(id).result = result
        self._record("result", id=id, result=to_text(result))

    def set_error(self, id: int, error: Term) -> None:
        """Record the error that made task `id` fail."""
        self._task(id).error = error
        self._record("error", id=id, error=to_text(error))

    def set_value(self, key: Term, value: Term, time: float) -> None:
        """From `time` on, the fluent `(key... value)` holds (until the next value of `key`)."""
        _as_list(key)
        self._fluent_change("value", key, time)
        self._record("value", time, key=to_text(key), value=to_text(value))
        self.values.setdefault(key, []).append((time, value))

    def assert_fluent(self, term: Term, time: float) -> None:
        """`term` starts to hold at `time` (no change if it holds already)."""
        _as_list(term)
        self._fluent_change("asserted", term, time)
        self._record("assert", time, term=to_text(term))
        spans = self.asserted.setdefault(term, [])
        if not spans or spans[-1][1] is not None:
            spans.append([time, None])

    def retract_fluent(self, term: Term, time: float) -> None:
        """`term` stops holding at `time` (no change if it does not hold)."""
        self._fluent_change("asserted", term, time)
        self._record("retract", time, term=to_text(term))
        spans = self.asserted.get(term)
        if spans and spans[-1][1] is None:
            spans[-1][1] = time

    def add_event(self, term: Term, time: float) -> None:
        """Event `term` occurs at `time`."""
        self._record("event", time, term=to_text(term))
        self.events.append(Event(term, time))

    def end(self, time: float) -> None:
        """The trace ends at `time`: fluents still holding hold until then."""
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

    def save(self, path: str | os.PathLike) -> None:
        """Write the trace to `path` as JSON Lines (header line, then one line per call).

        Atomic: the lines go to a new file in the same directory, which then replaces `path`,
        so a reader never sees half a trace. A new file gets the mode the umask allows, an
        existing one keeps its mode. A path that cannot be written is an InputError.
        """
        name = os.fspath(path)
        span = Span(name, 1, 1)
        if os.path.isdir(name):
            raise InputError("cannot write trace: it is a directory", span)
        folder = os.path.dirname(os.path.abspath(name))
        try:
            mode = stat.S_IMODE(os.stat(name).st_mode)
        except OSError:
            mode = None
        tmp = None
        try:
            fd, tmp = _create_beside(folder, os.path.basename(name))
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(json.dumps({"format": FORMAT, "version": VERSION, "meta": self.meta},
                                   allow_nan=False) + "\n")
                for record in self._log:
                    f.write(json.dumps(record, allow_nan=False) + "\n")
                f.flush()
                os.fsync(f.fileno())
            if mode is not None:
                os.chmod(tmp, mode)
            os.replace(tmp, name)
            tmp = None
        except OSError as e:
            raise InputError(f"cannot write trace: {e.strerror or e}", span) from None
        finally:
            if tmp is not None:
                try:
                    os.unlink(tmp)
                except OSError:
                    pass

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Trace":
        """Read a trace saved by `save`; a bad, truncated or other-version file is an InputError."""
        name = os.fspath(path)
        try:
            with open(name, encoding="utf-8") as f:
                text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            raise InputError(f"cannot read trace: {getattr(e, 'strerror', None) or e}",
                             Span(name, 1, 1)) from None
        lines = text.split("\n")
        if not text:
            raise InputError("empty file, not an rpl trace", Span(name, 1, 1))
        if lines[-1] != "":
            raise InputError("truncated trace: the last line is incomplete", Span(name, len(lines), 1))
        header = _json_line(name, 1, lines[0])
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise InputError("not an rpl trace (no rpl-trace header)", Span(name, 1, 1))
        if header.get("version") != VERSION or type(header.get("version")) is not int:
            raise InputError(f"trace format version {header.get('version')!r} is not supported "
                             f"(this is version {VERSION})", Span(name, 1, 1))
        meta = header.get("meta", {})
        if not isinstance(meta, dict):
            raise InputError(f"the header's meta is a JSON {_json_kind(meta)}, not an object",
                             Span(name, 1, 1))
        trace = cls(meta)
        for number, line in enumerate(lines[1:-1], start=2):
            _replay(trace, _json_line(name, number, line), Span(name, number, 1))
        return trace


def _create_beside(folder: str, base: str) -> tuple[int, str]:
    """A new file `.BASE.tmpN` in `folder`, opened for writing with mode 0666 less the umask."""
    for n in range(1000):
        tmp = os.path.join(folder, f".{base}.tmp{os.getpid()}-{n}")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary file name for {base} in {folder}")


def _reject_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _json_line(file: str, number: int, line: str):
    try:
        return json.loads(line, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        raise InputError(f"corrupt trace line: {e.msg}", Span(file, number, e.colno)) from None
    except (ValueError, RecursionError) as e:
        message = str(e) if isinstance(e, ValueError) else "nested too deeply"
        raise InputError(f"corrupt trace line: {message}", Span(file, number, 1)) from None


def _json_kind(value) -> str:
    """The JSON name of the kind of a decoded value, for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    return {str: "string", list: "array", dict: "object"}.get(type(value), type(value).__name__)


# The fields of each record kind, with the JSON kinds each allows.
RECORDS: dict[str, dict[str, str]] = {
    "task": {"id": "id", "parent": "parent", "path": "term", "goal": "term", "code": "term"},
    "status": {"id": "id", "status": "status", "time": "time"},
    "result": {"id": "id", "result": "term"},
    "error": {"id": "id", "error": "term"},
    "value": {"key": "term", "value": "term", "time": "time"},
    "assert": {"term": "term", "time": "time"},
    "retract": {"term": "term", "time": "time"},
    "event": {"term": "term", "time": "time"},
    "end": {"time": "time"},
}


REPLAY = {"task": "add_task", "status": "set_status", "result": "set_result", "error": "set_error",
          "value": "set_value", "assert": "assert_fluent", "retract": "retract_fluent",
          "event": "add_event", "end": "end"}
"""The Trace method each record replays; its arguments are the record's fields in RECORDS order."""


def _field(record: dict, key: str, kind: str, span: Span):
    """Field `key` of `record`, checked to be of `kind` (term text is read)."""
    if key not in record:
        raise InputError(f"malformed trace record: the {record['op']} record has no {key!r} field",
                         span)
    value = record[key]
    if kind == "term":
        if not isinstance(value, str):
            raise InputError(f"malformed trace record: field {key!r} is a JSON "
                             f"{_json_kind(value)}, not a string of s-expression text", span)
        try:
            return read(value, span.file)
        except ReadError as e:
            raise InputError(f"bad term in field {key!r}: {e.message}", span) from None
    if kind == "id" or (kind == "parent" and value is not None):
        if not _is_id(value):
            raise InputError(f"malformed trace record: field {key!r} is a JSON "
                             f"{_json_kind(value)} {json.dumps(value)[:40]}, not an integer "
                             "task id", span)
    elif kind == "time":
        if type(value) is not int and type(value) is not float:
            raise InputError(f"malformed trace record: field {key!r} is a JSON "
                             f"{_json_kind(value)}, not a number", span)
        if not math.isfinite(value):
            raise InputError(f"malformed trace record: field {key!r} is not a finite number",
                             span)
    elif kind == "status" and not isinstance(value, str):
        raise InputError(f"malformed trace record: field {key!r} is a JSON {_json_kind(value)}, "
                         "not a string", span)
    return value


def _replay(trace: Trace, record, span: Span) -> None:
    """Apply one saved call to `trace`."""
    if not isinstance(record, dict):
        raise InputError(f"malformed trace record: a JSON {_json_kind(record)}, not an object",
                         span)
    op = record.get("op")
    fields = RECORDS.get(op) if isinstance(op, str) else None
    if fields is None:
        what = "no 'op' field" if "op" not in record else f"unknown op {json.dumps(op)[:40]}"
        raise InputError(f"malformed trace record: {what} (one of {', '.join(RECORDS)})", span)
    f = {key: _field(record, key, kind, span) for key, kind in fields.items()}
    try:
        getattr(trace, REPLAY[op])(*f.values())
    except ValueError as e:
        raise InputError(f"inconsistent trace record: {e}", span) from None
