"""The canonical printer: one text per term, and `read(to_text(t)) == t`."""

from __future__ import annotations

import math
import re

from rpl.sexp.terms import NIL, Keyword, List, Symbol, Term, Var

TOKEN = r'(?:[^\s()";\'|`,#]|#(?!\|))+'
_TOKEN = re.compile(TOKEN)
_INT = re.compile(r"[+-]?[0-9]+\Z")
_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))(?:[eE][+-]?[0-9]+)?\Z")
_STRING_ESCAPES = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\t": "\\t", "\r": "\\r"}
_STRING_SPECIAL = re.compile(r'[\\"\n\t\r]')


def is_number_text(text: str) -> bool:
    """True if the reader reads `text` as an integer or a float."""
    return bool(_INT.match(text) or _FLOAT.match(text))


def is_plain_name(name: str) -> bool:
    """True if `name` can follow `?` or `:` unquoted and read back unchanged."""
    return bool(name) and _TOKEN.fullmatch(name) is not None and name.lower() == name


def _symbol_text(name: str) -> str:
    if (
        is_plain_name(name)
        and name[0] not in "?:"
        and name not in (".", "nil")
        and not is_number_text(name)
    ):
        return name
    return "|" + name.replace("\\", "\\\\").replace("|", "\\|") + "|"


def _float_text(x: float) -> str:
    if math.isinf(x):
        return "1e999" if x > 0 else "-1e999"
    if math.isnan(x):
        raise ValueError("NaN is not a term (it has no s-expression that reads back)")
    return float.__repr__(x)


def _string_text(s: str) -> str:
    return '"' + _STRING_SPECIAL.sub(lambda m: _STRING_ESCAPES[m.group()], s) + '"'


def atom_text(x: Term) -> str:
    """The text of an atom (anything but a non-empty List)."""
    if x is NIL:
        return "()"
    if isinstance(x, Symbol):
        return _symbol_text(x.name)
    if isinstance(x, Var):
        return "?" + x.name
    if isinstance(x, Keyword):
        return ":" + x.name
    if isinstance(x, str):
        return _string_text(x)
    if isinstance(x, bool):
        raise TypeError(f"{x!r} is not an s-expression term (use the symbols t and nil)")
    if isinstance(x, int):
        return int.__repr__(x)
    if isinstance(x, float):
        return _float_text(x)
    raise TypeError(f"{type(x).__name__} {x!r} is not an s-expression term")


def to_text(term: Term) -> str:
    """The canonical text of `term` (iterative, so deep nesting does not overflow)."""
    out: list[str] = []
    stack: list[object] = [term]
    while stack:
        x = stack.pop()
        if isinstance(x, _Text):
            out.append(x)
        elif isinstance(x, List) and x is not NIL:
            stack.append(_Text(")"))
            if x.tail is not NIL:
                stack.append(x.tail)
                stack.append(_Text(" . "))
            for i in range(len(x) - 1, -1, -1):
                stack.append(tuple.__getitem__(x, i))
                if i:
                    stack.append(_Text(" "))
            out.append("(")
        else:
            out.append(atom_text(x))  # type: ignore[arg-type]
    return "".join(out)


class _Text(str):
    """Literal output text on the printer's stack, as opposed to a term to print."""
