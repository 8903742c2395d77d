"""The trace file format: a `Trace`'s recorded calls as JSON Lines, written and read back.

Version 1: line 1 is `{"format": "rpl-trace", "version": 1, "meta": {...}}`, then one JSON
object per recorded call (`"op"`: task, status, result, error, value, assert, retract, event,
end; the fields of each are in `RECORDS` and `OPTIONAL`), terms as s-expression text; loading
replays the calls. A `task` record may carry `"spans"`: for its `goal`, `code` and `original`
fields, where in the source files each node of the term was written (`reasoning.spans`), so
that loaded task code keeps positions like `examples/two-cups.rpl:16:3`; terms without
recorded spans point at their record's line. Readers ignore fields they do not know, so an
optional field whose loss costs only extra information (like `spans`) stays within a version;
anything an older reader would misread needs a new version.

This module knows the lines, not the model: `header_line` and `record_line` print them,
`write` puts them in a file atomically, and `read_file` checks a file and gives its calls (the
op, its arguments in `RECORDS` order, the record, its line), which `Trace.load` replays.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Iterator
from typing import NamedTuple

from rpl.sexp import InputError, ReadError, Span, Term, read, to_text

from reasoning.files import atomic_write
from reasoning.spans import decode_spans

FORMAT, VERSION = "rpl-trace", 1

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
"""The fields of each record kind, in the order of the arguments of the call they replay, with
the JSON kinds each allows."""

OPTIONAL: dict[str, dict[str, str]] = {"task": {"original": "term"}}
"""Fields a record may leave out (replayed as None, after the RECORDS fields)."""

SPANNED = ("goal", "code", "original")
"""The fields of a task record whose spans are saved."""


# -- writing

class Deferred:
    """A term in a record, printed when the record is written (most traces never are)."""

    __slots__ = ("term",)

    def __init__(self, term: Term) -> None:
        self.term = term


def _deferred_text(value: object) -> str:
    """json's fallback for record fields: the text of a deferred term."""
    if isinstance(value, Deferred):
        return to_text(value.term)
    raise TypeError(f"{type(value).__name__} is not a trace field")


def header_line(meta: dict) -> str:
    """Line 1 of a trace file (without its newline)."""
    return json.dumps({"format": FORMAT, "version": VERSION, "meta": meta}, allow_nan=False)


def record_line(record: dict) -> str:
    """The line of one recorded call (without its newline); `Deferred` terms are printed."""
    return json.dumps(record, allow_nan=False, default=_deferred_text)


def write(path: str | os.PathLike, lines: Iterable[str]) -> None:
    """Write `lines` to `path`, each ended by a newline, atomically (`reasoning.files`): a
    reader never sees half a trace. A path that cannot be written is an InputError."""
    name = os.fspath(path)
    span = Span(name, 1, 1)
    if os.path.isdir(name):
        raise InputError("cannot write trace: it is a directory", span)
    try:
        with atomic_write(name) as f:
            for line in lines:
                f.write(line + "\n")
    except (OSError, ValueError) as e:
        raise InputError(f"cannot write trace: {getattr(e, 'strerror', None) or e}",
                         span) from None


# -- reading

class Call(NamedTuple):
    """One recorded call read from a file: its op, its arguments, the record and its line."""

    op: str
    args: tuple
    record: dict
    span: Span


def read_file(path: str | os.PathLike) -> tuple[dict, Iterator[Call]]:
    """The meta of the trace file at `path` and its calls, each checked as it is taken; a bad,
    truncated or other-version file is an InputError at its line."""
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
    calls = (_call(_json_line(name, number, line), Span(name, number, 1))
             for number, line in enumerate(lines[1:-1], start=2))
    return meta, calls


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


def _call(record, span: Span) -> Call:
    """The call that one record makes, its fields checked (term texts read, spans restored)."""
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
    return Call(op, tuple(f.values()), record, span)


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
        if type(value) is not int:  # a decoded JSON integer, not a boolean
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
