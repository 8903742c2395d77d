"""The execution-trace model: the task tree, fluent timelines and events of one plan run.

The plan interpreter and the projection record into a `Trace`; the trace predicates
(`reasoning.tracepreds`) query it; `save` and `load` keep it in a JSON Lines file.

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

File format (version 1): line 1 is `{"format": "rpl-trace", "version": 1, "meta": {...}}`, then
one JSON object per recorded call (`"op"`: task, status, result, error, value, assert, retract,
event, end), terms as s-expression text; loading replays the calls. A `task` record may carry
`"spans"`: for its `goal` and `code` fields, where in the source files each node of the term
was written (see `encode_spans`), so that loaded task code keeps positions like
`examples/two-cups.rpl:16:3`; terms without recorded spans point at their record's line.
Readers ignore fields they do not know, so an optional field whose loss costs only extra
information (like `spans`) stays within a version; anything an older reader would misread
needs a new version.
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass, field

from rpl.sexp import NIL, InputError, List, ReadError, Span, Term, read, to_text

FORMAT, VERSION = "rpl-trace", 1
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



class _Deferred:
    """A term in a record, printed when the record is written (most traces never are)."""

    __slots__ = ("term",)

    def __init__(self, term: Term) -> None:
        self.term = term


def _deferred_text(value: object) -> str:
    """json's fallback for record fields: the text of a deferred term."""
    if isinstance(value, _Deferred):
        return to_text(value.term)
    raise TypeError(f"{type(value).__name__} is not a trace field")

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

    def _text(self, key: str, term: Term) -> "str | _Deferred":
        """The text of `term` for field `key` of the record being made (as read, on load);
        printed only when the trace is written."""
        replaying = self._replaying
        return replaying[key] if replaying is not None else _Deferred(term)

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

    def json_lines(self):
        """The trace as JSON Lines, as `save` writes them: the header, then one line per call."""
        yield json.dumps({"format": FORMAT, "version": VERSION, "meta": self.meta}, allow_nan=False)
        for record in self._log:
            yield json.dumps(record, allow_nan=False, default=_deferred_text)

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
                for line in self.json_lines():
                    f.write(line + "\n")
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
        _check_version(header, Span(name, 1, 1))
        meta = header.get("meta", {})
        if not isinstance(meta, dict):
            raise InputError(f"the header's meta is a JSON {_json_kind(meta)}, not an object",
                             Span(name, 1, 1))
        trace = cls(meta)
        for number, line in enumerate(lines[1:-1], start=2):
            _replay(trace, _json_line(name, number, line), Span(name, number, 1))
        return trace


def _check_version(header: dict, span: Span) -> None:
    """Raise InputError unless the header's version is the integer VERSION."""
    if "version" not in header:
        raise InputError(f'the trace header has no version (expected "version": {VERSION})', span)
    version = header["version"]
    if type(version) is int:
        if version != VERSION:
            raise InputError(f"trace format version {version} is not supported (this reader "
                             f"reads version {VERSION})", span)
        return
    raise InputError(f"trace format version is {_json_value(version)}, expected the number "
                     f"{VERSION}", span)


def _json_value(value) -> str:
    """A decoded JSON value for a message: its kind and (shortened) text."""
    text = json.dumps(value)
    text = text if len(text) <= 40 else text[:37] + "..."
    if value is None:
        return "null"
    if type(value) is float and value == int(value):
        return f"the number {text} (not an integer)"
    return f"the {_json_kind(value)} {text}"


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


OPTIONAL: dict[str, dict[str, str]] = {"task": {"original": "term"}}
"""Fields a record may leave out (replayed as None, after the RECORDS fields)."""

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
            return read(value, span.file, span.line)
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
    for key, kind in OPTIONAL.get(op, {}).items():
        f[key] = _field(record, key, kind, span) if key in record else None
    if op == "task" and "spans" in record:
        spans = _spans_field(record["spans"], span)
        for key in SPANNED:
            if key not in spans:
                continue
            try:
                f[key] = decode_spans(f[key], spans[key], spans["files"])
            except ValueError as e:
                raise InputError(f"malformed trace record: the spans of field {key!r}: {e}",
                                 span) from None
    trace._replaying = record
    try:
        getattr(trace, REPLAY[op])(*f.values())
    except ValueError as e:
        raise InputError(f"inconsistent trace record: {e}", span) from None
    finally:
        trace._replaying = None


def _spans_field(value, span: Span) -> dict:
    """The `spans` field of a task record, checked: {"files": [NAME...], FIELD: TEXT...}."""
    def bad(why: str):
        raise InputError(f"malformed trace record: field 'spans' {why}", span)
    if not isinstance(value, dict):
        bad(f"is a JSON {_json_kind(value)}, not an object")
    files = value.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        bad("has no 'files' list of file names")
    if not all(f.isprintable() for f in files):  # messages print them: no control bytes
        bad("names a file with a character that is not printable")
    for key, text in value.items():
        if key != "files" and key not in SPANNED:
            bad(f"names field {json.dumps(key)[:40]}, not one of {', '.join(SPANNED)}")
        if key != "files" and not isinstance(text, str):
            bad(f"of {key!r} is a JSON {_json_kind(text)}, not a string")
    return value


# -- spans of recorded terms

SPANNED = ("goal", "code", "original")
"""The fields of a task record whose spans are saved."""


def encode_spans(terms: dict[str, Term]) -> dict | None:
    """Where each node of each term in `terms` (field name -> term) was written, compactly:
    `{"files": [NAME...], FIELD: TEXT...}`, fields without any span left out, or None.

    A field's TEXT lists spans in pre-order: a list's own span (where its parenthesis is),
    then for each item its span in the list, followed, for an item that is a list, by that
    list's own span and its items' (the two differ where a value replaced a variable). Items
    are separated by spaces: `@K` makes `files[K]` the current file (line 0), `D:C` is column
    C on the line D lines below the previous span's (D may be negative), `C` is column C on
    the previous span's line, and `-` is no span. Spans in text that is no file (`<string>`,
    `<query>`) count as none. `(a (b c))` read from line 1 of plan.rpl is `@0 1:1 2 4 4 5 7`.
    """
    files: dict[str, int] = {}
    out: dict = {}
    for key, term in terms.items():
        text = _encode_term(term, files)
        if text is not None:
            out[key] = text
    return {"files": list(files), **out} if out else None


def _encode_term(term: Term, files: dict[str, int]) -> str | None:
    parts: list[str] = []
    state = [-1, 0]  # current file index, current line
    known = False

    def node(span: Span | None) -> None:
        nonlocal known
        if span is None or span.file.startswith("<"):
            parts.append("-")
            return
        known = True
        index = files.setdefault(span.file, len(files))
        if index != state[0]:
            parts.append(f"@{index}")
            state[0], state[1] = index, 0
        if span.line == state[1]:
            parts.append(str(span.column))
        else:
            parts.append(f"{span.line - state[1]}:{span.column}")
            state[1] = span.line

    node(term.span if isinstance(term, List) else None)
    stack = [(term, 0)] if isinstance(term, List) and term is not NIL else []
    while stack:  # pre-order: each frame is a list and the index of its next item
        lst, i = stack[-1]
        if i == len(lst):
            stack.pop()
            continue
        stack[-1] = (lst, i + 1)
        item = tuple.__getitem__(lst, i)
        node(lst.spans[i] if lst.spans is not None else None)
        if isinstance(item, List) and item is not NIL:
            node(item.span)
            stack.append((item, 0))
    return " ".join(parts) if known else None


def _decode_positions(text: str, files: list[str]) -> list[Span | None]:
    """The spans that `_encode_term` wrote as `text`, in its order."""
    out: list[Span | None] = []
    file, line = None, 0
    for part in text.split():
        try:
            if part == "-":
                out.append(None)
                continue
            if part.startswith("@"):
                index = int(part[1:])
                if not 0 <= index < len(files):
                    raise ValueError(f"file @{index} is not one of the {len(files)} files")
                file, line = files[index], 0
                continue
            down, _, column = part.rpartition(":")
            line += int(down) if down else 0
            col = int(column)
        except ValueError as e:
            raise ValueError(f"{part[:20]!r} is not a span ({e})"
                             if "not one of" not in str(e) else str(e)) from None
        if file is None or line < 1 or col < 1:
            raise ValueError(f"{part[:20]!r} is before any file (@K), or before line or "
                             "column 1")
        out.append(Span(file, line, col))
    return out


def decode_spans(term: Term, text: str, files: list[str]) -> Term:
    """`term` with the spans that `encode_spans` gave it (field text `text`, the record's
    `files`) restored: each list its own span and its items' spans. A number of spans that
    does not fit `term` is a ValueError."""
    spans = _decode_positions(text, files)
    it = iter(spans)
    missing = object()

    def take() -> Span | None:
        span = next(it, missing)
        if span is missing:
            raise ValueError(f"{len(spans)} spans for a term with more nodes")
        return span
    own = take()
    if not isinstance(term, List) or term is NIL:
        result = term
    else:
        # Each frame: the list, its own span, its items and their spans rebuilt so far.
        stack = [(term, own, [], [])]
        result = None
        while stack:
            lst, span, items, item_spans = stack[-1]
            i = len(items)
            if i == len(lst):
                stack.pop()
                built = List(items, lst.tail, span, tuple(item_spans))
                if not stack:
                    result = built
                else:
                    stack[-1][2].append(built)
                continue
            item = tuple.__getitem__(lst, i)
            item_span = take()
            if isinstance(item, List) and item is not NIL:
                item_spans.append(item_span)
                stack.append((item, take(), [], []))
            else:
                items.append(item)
                item_spans.append(item_span)
    if next(it, missing) is not missing:
        raise ValueError(f"{len(spans)} spans for a term with fewer nodes")
    return result

