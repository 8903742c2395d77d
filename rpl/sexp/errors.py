"""The error every layer raises for bad input: one line, pointing at the input where it can."""

from __future__ import annotations

from rpl.sexp.terms import Span


class InputError(Exception):
    """Bad input from a user (a file, a query, an option): a one-line message and its span."""

    def __init__(self, message: str, span: Span | None = None):
        super().__init__(message)
        self.message = " ".join(str(message).split())
        self.span = span

    def __str__(self) -> str:
        return f"{self.span}: {self.message}" if self.span else self.message
