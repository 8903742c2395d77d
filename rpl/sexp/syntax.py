"""The lexical rules of s-expressions, shared by the reader and the printer.

What a token is, which tokens are numbers, which names need `|bars|`, and how strings and
quoted symbols escape their characters. Every character that is not printable (control bytes,
bidirectional overrides, line separators) is escaped as `\\xHH;` (R7RS Scheme's form), so that
printed text never carries a raw control byte to a terminal and always reads back unchanged.
"""

from __future__ import annotations

import math
import re
import sys

TOKEN = r'(?:[^\s()";\'|`,#\x00-\x1f\x7f-\x9f]|#(?!\|))+'
"""A run of characters that reads as one atom (a number, a symbol, ?var or :keyword)."""

INTEGER = re.compile(r"[+-]?[0-9]+\Z")
FLOAT = re.compile(r"[+-]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))(?:[eE][+-]?[0-9]+)?\Z")
MAX_INTEGER_DIGITS = sys.int_info.default_max_str_digits
"""Longest integer (in digits) that is read or printed: Python's own limit for int <-> str."""

ESCAPES = {"n": "\n", "t": "\t", "r": "\r", '"': '"', "\\": "\\", "|": "|"}
"""Backslash escapes of strings and |symbols| (besides `\\xHH;`), by the letter after `\\`."""

_TOKEN = re.compile(TOKEN)
_NAMED = {"\\": "\\\\", '"': '\\"', "|": "\\|", "\n": "\\n", "\t": "\\t", "\r": "\\r"}


def is_number_text(text: str) -> bool:
    """True if the reader reads `text` as an integer or a float."""
    return bool(INTEGER.match(text) or FLOAT.match(text))


def is_integer_text(text: str) -> bool:
    """True if the reader reads `text` as an integer."""
    return bool(INTEGER.match(text))


def is_plain_name(name: str) -> bool:
    """True if `name` can follow `?` or `:` unquoted and read back unchanged."""
    return (bool(name) and _TOKEN.fullmatch(name) is not None and name.lower() == name
            and name.isprintable())


def _escape(c: str, quote: str) -> str:
    if c in _NAMED and (c == quote or c not in '"|'):
        return _NAMED[c]
    if c == " " or c.isprintable():
        return c
    return f"\\x{ord(c):x};"


def escaped(text: str, quote: str) -> str:
    """`text` between `quote` characters (`"` or `|`), every special character escaped."""
    body = "".join(_escape(c, quote) for c in text) if _needs_escape(text, quote) else text
    return quote + body + quote


def _needs_escape(text: str, quote: str) -> bool:
    return "\\" in text or quote in text or not text.isprintable()


def printable(text: str) -> str:
    """`text` with every character that is not printable (but newlines) escaped as `\\xHH;`,
    for output to a terminal: no raw control byte gets through."""
    if text.isprintable():
        return text
    return "".join(c if c == "\n" or c.isprintable() else f"\\x{ord(c):x};" for c in text)


def symbol_text(name: str) -> str:
    """How a symbol named `name` is written: plain if it reads back as itself, else `|name|`."""
    if (is_plain_name(name) and name[0] not in "?:" and name not in (".", "nil")
            and not is_number_text(name)):
        return name
    return escaped(name, "|")


def float_text(x: float) -> str:
    """How a float is written (infinities as 1e999; NaN has no text that reads back)."""
    if math.isinf(x):
        return "1e999" if x > 0 else "-1e999"
    if math.isnan(x):
        raise ValueError("NaN is not a term (it has no s-expression that reads back)")
    return float.__repr__(x)


def integer_text(x: int) -> str:
    """How an integer is written; one too long for the reader is a ValueError."""
    try:
        return int.__repr__(x)
    except ValueError:
        raise ValueError(f"an integer of more than {MAX_INTEGER_DIGITS} digits is not a term "
                         "(the reader would not read it back)") from None
