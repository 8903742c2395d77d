"""The reader: text to terms, every node with its source span, errors that point at the input."""

from __future__ import annotations

import gc
import os
import re
import threading
from array import array
from typing import Iterator

from rpl.sexp.errors import InputError
from rpl.sexp.syntax import (ESCAPES, MAX_INTEGER_DIGITS, TOKEN, is_integer_text, is_number_text,
                             is_plain_name)
from rpl.sexp.terms import NIL, Keyword, List, Span, SpanTable, Symbol, Term, Var

GRAMMAR = r"""
start: _item*
_item: list | quoted | STRING | BARSYM | TOKEN
list: LPAR _item* RPAR
quoted: QUOTE _item

LPAR: "("
RPAR: ")"
QUOTE: "'"
STRING: /"[^"\\]*(?:\\.[^"\\]*)*"/s
BARSYM: /\|[^|\\]*(?:\\.[^|\\]*)*\|/s
TOKEN: /%s/
WS: /\s+/
LINE_COMMENT: /;[^\n]*/
BLOCK_COMMENT: /#\|[^|]*\|+(?:[^#|][^|]*\|+)*#/
%%ignore WS
%%ignore LINE_COMMENT
%%ignore BLOCK_COMMENT
""" % TOKEN
# STRING, BARSYM and BLOCK_COMMENT are written as unrolled loops (`a*(?:b a*)*`), not as an
# alternation repeated per character: the same language, matched in time linear in the
# token with a small constant (a 14 MB string reads in milliseconds, not seconds).

_HEX_ESCAPE = re.compile(r"x([0-9a-fA-F]{1,6});")
_QUOTE = Symbol("quote")
_DOT = object()
_NUMBER_START = frozenset("0123456789+-.")


class ReadError(InputError):
    """Text that is not an s-expression: where (file, line, column) and a one-line cause."""

    def __init__(self, cause: str, file: str = "<string>", line: int = 1, column: int = 1):
        super().__init__(cause, Span(file, line, column))
        self.cause, self.file, self.line, self.column = cause, file, line, column


class _Builder:
    """lark's inline transformer: each rule's callback builds its term, paired with its span.

    LALR calls the callbacks as it reduces, so no parse tree is built: reading takes time and
    memory linear in the text. `file` names the source of the text being read.
    """

    def __init__(self) -> None:
        self.file = "<string>"
        self.line0 = 0  # added to lark's line numbers: the text starts on line line0 + 1
        self.dots = 0  # '.' atoms read and not yet placed in their list (see `make_list`)

    def span(self, token) -> Span:
        """Where `token` starts."""
        return Span(self.file, token.line + self.line0, token.column)

    def fail(self, cause: str, span: Span):
        """Raise a ReadError at `span`."""
        raise ReadError(cause, span.file, span.line, span.column)

    def start(self, children):
        """The whole text: its forms as one list."""
        return self.make_list(children, Span(self.file, 1 + self.line0, 1), top=True)

    def list(self, children):
        """`( ... )`, with its span."""
        span = self.span(children[0])
        return self.make_list(children[1:-1], span), span

    def quoted(self, children):
        """`'x` as `(quote x)`."""
        item = children[1]
        if type(item) is not tuple:  # an atom's token
            item = self.atom_value(item), self.span(item)
        if item[0] is _DOT:
            self.fail("stray '.'", item[1])
        quote_span = self.span(children[0])
        return List((_QUOTE, item[0]), None, quote_span, (quote_span, item[1])), quote_span

    def make_list(self, children, span: Span, top: bool = False) -> List:
        """A List of `children`: atoms' tokens and (term, span) pairs of lists and quotes;
        a `.` before the last item makes a dotted tail."""
        items = []
        positions = []
        line0 = self.line0
        for c in children:
            if type(c) is tuple:
                items.append(c[0])
                positions.append(c[1][1])  # the Span's line and column
                positions.append(c[1][2])
            else:
                items.append(self.atom_value(c))
                positions.append(c.line + line0)
                positions.append(c.column)
        spans = SpanTable(self.file, array("I", positions))
        tail = NIL
        if self.dots:
            dots = [i for i, item in enumerate(items) if item is _DOT]
            self.dots -= len(dots)
            if dots:
                tail_dot = len(items) - 2 if not top and len(items) >= 3 else None
                stray = [i for i in dots if i != tail_dot]
                if stray:
                    self.fail("stray '.'", spans[stray[0]])
                tail = items[-1]
                items, spans = items[:-2], spans[:-2]
        return List(items, tail, span, spans)

    def atom_value(self, token) -> Term:
        """The atom a token reads as: number, symbol (folded), variable, keyword, string."""
        kind = token.type
        text = token.value
        if kind == "STRING":
            return self.unescape(text[1:-1], token, "string")
        if kind == "BARSYM":
            return Symbol(self.unescape(text[1:-1], token, "symbol"))
        if text[0] in _NUMBER_START:
            if text == ".":
                self.dots += 1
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
                line = token.line + self.line0 + body.count("\n", 0, i)
                col = (i - body.rfind("\n", 0, i)) if "\n" in body[:i] else token.column + 1 + i
                if nxt == "x":
                    cause = (f"bad escape in {what}: \\x is followed by hex digits and ';', "
                             "e.g. \\x1b;")
                elif nxt.isprintable():
                    cause = f"unknown escape '\\{nxt}' in {what}"
                else:  # never print the raw character (a terminal would obey it)
                    cause = (f"unknown escape in {what}: a backslash before the character "
                             f"\\x{ord(nxt):x};")
                self.fail(cause, Span(self.file, line, col))
            out.append(chr(code))
            i = hexa.end()
        return "".join(out)


class _Reader:
    """One thread's LALR parser and the inline transformer it calls (see `_reader`)."""

    def __init__(self) -> None:
        import lark

        self.builder = _Builder()
        self.parser = lark.Lark(GRAMMAR, parser="lalr", lexer="basic", maybe_placeholders=False, cache=True,
                                transformer=self.builder)


_THREAD = threading.local()


def _reader() -> _Reader:
    """This thread's reader: lark binds its transformer when the parser is built, and the
    transformer knows the file being read, so threads must not share one."""
    reader = getattr(_THREAD, "reader", None)
    if reader is None:
        reader = _THREAD.reader = _Reader()
    return reader


def read_all(text: str, file: str = "<string>", line: int = 1) -> List:
    """All forms in `text`, as one list whose `span_at(i)` says where form i starts.

    Spans name `file`; `line` is the line the text starts on there (for text taken from the
    middle of a file, such as a field of a trace record).
    """
    import lark

    line0 = line - 1
    reader = _reader()
    if text.startswith("\ufeff"):
        text = text[1:]
    reader.builder.file, reader.builder.line0, reader.builder.dots = file, line0, 0
    # Reading builds many containers and no cycles: the cyclic collector would only
    # re-scan the growing result (half the time of a large file), so it pauses.
    gc_enabled = gc.isenabled()
    gc.disable()
    try:
        return reader.parser.parse(text)
    except lark.exceptions.UnexpectedCharacters as e:
        raise ReadError(_char_cause(text, e.pos_in_stream), file, e.line + line0,
                        e.column) from None
    except lark.exceptions.UnexpectedToken as e:
        raise _token_error(text, file, e.token, line0) from None
    except lark.exceptions.UnexpectedEOF:
        raise _token_error(text, file, None, line0) from None
    finally:
        if gc_enabled:
            gc.enable()


def read(text: str, file: str = "<string>", line: int = 1) -> Term:
    """The one form in `text` (`file` and `line` as for `read_all`)."""
    forms = read_all(text, file, line)
    if len(forms) != 1:
        span = forms.span_at(1) if len(forms) > 1 else Span(file, line, 1)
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


def _token_error(text: str, file: str, token, line0: int = 0) -> ReadError:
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
        return ReadError("nothing to quote after \"'\"", file, previous.line + line0, previous.column)
    if token is not None and token.type == "RPAR":
        return ReadError("unbalanced ')': no '(' to close", file, token.line + line0, token.column)
    if token is not None and token.type != "$END":
        return ReadError(f"unexpected {str(token)!r}", file, token.line + line0, token.column)
    if stack:
        tok = stack[-1]
        return ReadError("unbalanced '(': no ')' closes it", file, tok.line + line0, tok.column)
    return ReadError("unexpected end of input", file, 1 + line0, 1)


def _tokens(text: str) -> Iterator:
    return _reader().parser.lex(text)
