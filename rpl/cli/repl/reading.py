"""Reading what is typed at the REPL: a whole query, one that needs more lines, or a command.

The reader itself decides: an unbalanced '(' (or an unterminated string, `|symbol|` or `#|`
comment) can only be reported at the end of the input, so more lines may complete it; any
other reader error is a malformed query.
"""

from __future__ import annotations

from rpl.sexp import ReadError, Term, read_all

QUERY_FILE = "<query>"
INCOMPLETE_CAUSES = ("unbalanced '('", "unterminated string", "unterminated |symbol|",
                     "unterminated #| comment")


class Incomplete(Exception):
    """The text read so far is the beginning of a query: more lines are needed.

    `error` is the reader's error, to report if no more lines come.
    """

    def __init__(self, error: ReadError):
        super().__init__(str(error))
        self.error = error


def is_command(text: str) -> bool:
    """True for a REPL command such as `:load plan.rpl`."""
    return text.lstrip().startswith(":")


def read_query(text: str) -> Term | None:
    """The one query in `text`, None if it holds no form (blank, comments only).

    Raises `Incomplete` if more lines could complete it, a `ReadError` if it is malformed.
    """
    try:
        forms = read_all(text, QUERY_FILE)
    except ReadError as e:
        if e.cause.startswith(INCOMPLETE_CAUSES):
            raise Incomplete(e) from None
        raise
    if len(forms) > 1:
        span = forms.span_at(1)
        raise ReadError("expected one query, found more (a conjunction is (and GOAL...))",
                        span.file, span.line, span.column)
    return forms[0] if forms else None


def needs_more(text: str) -> bool:
    """True if `text` is the beginning of a query that more lines could complete."""
    if is_command(text):
        return False
    try:
        read_query(text)
    except Incomplete:
        return True
    except ReadError:
        return False
    return False
