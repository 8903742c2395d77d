"""The reader: text to terms, every node with its source span, errors that point at the input."""

from __future__ import annotations

import os
import re
from functools import lru_cache
from typing import Iterator

from rpl.sexp.errors import InputError
from rpl.sexp.syntax import (ESCAPES, MAX_INTEGER_DIGITS, TOKEN, is_integer_text, is_number_text,
                             is_plain_name)
from rpl.sexp.terms import NIL, Keyword, List, Span, Symbol, Term, Var

GRAMMAR = r"""
start: _item*
_item: list | quoted | atom
list: LPAR _item* RPAR
quoted: QUOTE _item
atom: STRING | BARSYM | TOKEN

LPAR: "("
RPAR: ")"
QUOTE: "'"
STRING: /"(?:[^"\\]|\\.)*"/s
BARSYM: /\|(?:[^|\\]|\\.)*\|/s
TOKEN: /%s/
WS: /\s+/
LINE_COMMENT: /;[^\n]*/
BLOCK_COMMENT: /#\|(?:.|\n)*?\|#/s
%%ignore WS
%%ignore LINE_COMMENT
%%ignore BLOCK_COMMENT
""" % TOKEN

_HEX_ESCAPE = re.compile(r"x([0-9a-fA-F]{1,6});")
_QUOTE = Symbol("quote")
_DOT = object()


class ReadError(InputError):
    """Text that is not an s-expression: where (file, line, column) and a one-line cause."""

    def __init__(self, cause: str, file: str = "<string>", line: int = 1, column: int = 1):
        super().__init__(cause, Span(file, line, column))
        self.cause, self.file, self.line, self.column = cause, file, line, column


class _Builder:
    """Turns lark's parse callbacks into terms, each paired with its span."""

    def __init__(self, file: str):
        self.file = file

    def span(self, token) -> Span:
        """Where `token` starts."""
        return Span(self.file, token.line, token.column)

    def fail(self, cause: str, span: Span):
        """Raise a ReadError at `span`."""
        raise ReadError(cause, span.file, span.line, span.column)

    def start(self, children):
        """The whole text: its forms as one list."""
        return self.make_list(children, Span(self.file, 1, 1), top=True)

    def list(self, children):
        """`( ... )`, with its span."""
        return self.make_list(children[1:-1], self.span(children[0])), self.span(children[0])

    def quoted(self, children):
        """`'x` as `(quote x)`."""
        (item, span) = children[1]
        if item is _DOT:
            self.fail("stray '.'", span)
        quote_span = self.span(children[0])
        return List((_QUOTE, item), None, quote_span, (quote_span, span)), quote_span

    def atom(self, children):
        """A string, a |symbol| or a token, with its span."""
        token = children[0]
        return self.atom_value(token), self.span(token)

    def make_list(self, children, span: Span, top: bool = False) -> List:
        """A List of (term, span) pairs; a `.` before the last item makes a dotted tail."""
        items = [item for item, _ in children]
        spans = [s for _, s in children]
        tail = NIL
        dots = [i for i, item in enumerate(items) if item is _DOT]
        if dots:
            tail_dot = len(items) - 2 if not top and len(items) >= 3 else None
            stray = [i for i in dots if i != tail_dot]
            if stray:
                self.fail("stray '.'", spans[stray[0]])
            tail = items[-1]
            items, spans = items[:-2], spans[:-2]
        return List(items, tail, span, tuple(spans))

    def atom_value(self, token) -> Term:
        """The atom a token reads as: number, symbol (folded), variable, keyword, string."""
        text = str(token)
        if token.type == "STRING":
            return self.unescape(text[1:-1], token, "string")
        if token.type == "BARSYM":
            return Symbol(self.unescape(text[1:-1], token, "symbol"))
        if text == ".":
            return _DOT
        if is_number_text(text):
            if not is_integer_text(text):
                return float(text)
            if len(text.lstrip("+-")) > MAX_INTEGER_DIGITS:
                self.fail(f"integer of {len(text.lstrip('+-'))} digits: at most "
                          f"{MAX_INTEGER_DIGITS} digits are allowed", self.span(token))
            return int(text)
        folded = text.lower()
        if folded[0] in "?:":
            if len(folded) == 1:
                kind = "variable" if folded == "?" else "keyword"
                self.fail(f"'{text}' needs a name: a {kind} is written {text}name", self.span(token))
            kind = "variable" if folded[0] == "?" else "keyword"
            if not is_plain_name(folded[1:]):
                self.fail(f"{kind} name {text[1:]!r} has a character that cannot be written "
                          f"unquoted (a {kind} name is printable symbol text)", self.span(token))
            return (Var if folded[0] == "?" else Keyword)(folded[1:])
        return NIL if folded == "nil" else Symbol(folded)

    def unescape(self, body: str, token, what: str) -> str:
        """`body` with its backslash escapes replaced; an unknown escape is a ReadError."""
        if "\\" not in body:
            return body
        out, i = [], 0
        while i < len(body):
            c = body[i]
            if c != "\\":
                out.append(c)
                i += 1
                continue
            nxt = body[i + 1]
            if nxt in ESCAPES:
                out.append(ESCAPES[nxt])
                i += 2
                continue
            hexa = _HEX_ESCAPE.match(body, i + 1)
            code = int(hexa.group(1), 16) if hexa else None
            if code is None or code > 0x10FFFF or 0xD800 <= code <= 0xDFFF:
                line = token.line + body.count("\n", 0, i)
                col = (i - body.rfind("\n", 0, i)) if "\n" in body[:i] else token.column + 1 + i
                cause = (f"unknown escape '\\{nxt}' in {what}" if nxt != "x" else
                         f"bad escape in {what}: \\x is followed by hex digits and ';', e.g. \\x1b;")
                self.fail(cause, Span(self.file, line, col))
            out.append(chr(code))
            i = hexa.end()
        return "".join(out)


@lru_cache(maxsize=1)
def _parser():
    import lark

    return lark.Lark(GRAMMAR, parser="lalr", lexer="contextual", maybe_placeholders=False)


def read_all(text: str, file: str = "<string>") -> List:
    """All forms in `text`, as one list whose `span_at(i)` says where form i starts."""
    import lark

    parser = _parser()
    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        tree = parser.parse(text)
    except lark.exceptions.UnexpectedCharacters as e:
        raise ReadError(_char_cause(text, e.pos_in_stream), file, e.line, e.column) from None
    except lark.exceptions.UnexpectedToken as e:
        raise _token_error(text, file, e.token) from None
    except lark.exceptions.UnexpectedEOF:
        raise _token_error(text, file, None) from None
    return _build(tree, _Builder(file))


def _build(tree, builder: _Builder):
    """Walk lark's tree bottom-up without Python recursion (deeply nested input is legal)."""
    import lark

    stack = [(tree, False)]
    results: list = []
    while stack:
        node, done = stack.pop()
        if not isinstance(node, lark.Tree):
            results.append(node)
        elif done:
            n = len(node.children)
            children = results[len(results) - n:] if n else []
            del results[len(results) - n:]
            results.append(getattr(builder, node.data)(children))
        else:
            stack.append((node, True))
            stack.extend((child, False) for child in reversed(node.children))
    return results[0]


def read(text: str, file: str = "<string>") -> Term:
    """The one form in `text`."""
    forms = read_all(text, file)
    if len(forms) != 1:
        span = forms.span_at(1) if len(forms) > 1 else Span(file, 1, 1)
        cause = "expected one form, found more" if len(forms) > 1 else "expected a form, found none"
        raise ReadError(cause, span.file, span.line, span.column)
    return forms[0]


def read_file(path: str | os.PathLike) -> List:
    """All forms in the file at `path` (UTF-8); a ReadError, or an InputError if unreadable."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            data = f.read()
    except OSError as e:
        raise InputError(f"{name}: cannot read file: {e.strerror or e}") from None
    return read_all(decode(data, name), name)


def decode(data: bytes, file: str) -> str:
    """`data` as UTF-8 text; a bad byte is a ReadError at its line and column."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        line_start = data.rfind(b"\n", 0, e.start) + 1
        column = len(data[line_start:e.start].decode("utf-8", "replace")) + 1
        raise ReadError(f"invalid UTF-8 byte 0x{data[e.start]:02x}", file, line, column) from None


def _char_cause(text: str, pos: int) -> str:
    c = text[pos]
    if c == '"':
        return "unterminated string"
    if c == "|":
        return "unterminated |symbol|"
    if text.startswith("#|", pos):
        return "unterminated #| comment"
    if c in "`,":
        return f"'{c}' is not part of the syntax"
    return f"unexpected character {c!r}"


def _token_error(text: str, file: str, token) -> ReadError:
    stack, previous = [], None
    for tok in _tokens(text):
        if token is not None and token.type != "$END" and (tok.line, tok.column) == (token.line, token.column):
            break
        if tok.type == "LPAR":
            stack.append(tok)
        elif tok.type == "RPAR" and stack:
            stack.pop()
        previous = tok
    if previous is not None and previous.type == "QUOTE":
        return ReadError("nothing to quote after \"'\"", file, previous.line, previous.column)
    if token is not None and token.type == "RPAR":
        return ReadError("unbalanced ')': no '(' to close", file, token.line, token.column)
    if token is not None and token.type != "$END":
        return ReadError(f"unexpected {str(token)!r}", file, token.line, token.column)
    if stack:
        tok = stack[-1]
        return ReadError("unbalanced '(': no ')' closes it", file, tok.line, tok.column)
    return ReadError("unexpected end of input", file, 1, 1)


def _tokens(text: str) -> Iterator:
    return _parser().lex(text)
