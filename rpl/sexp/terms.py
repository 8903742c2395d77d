"""The atoms and lists that every file, query and plan is made of, and their canonical text."""

from __future__ import annotations

import weakref
from array import array
from typing import Iterable, NamedTuple, Union

from rpl.sexp.syntax import float_text, integer_text, is_plain_name, escaped, symbol_text


class Span(NamedTuple):
    """Where a node starts in its source: file, 1-based line and column.

    A named tuple, because the reader makes one per node: cheaper to build and to keep than
    an object with attributes.
    """

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


class _Interned:
    """A name-only atom: one object per name, so identity is equality."""

    __slots__ = ("name", "__weakref__")
    _table: "dict[str, _Interned] | weakref.WeakValueDictionary[str, _Interned]"

    def __init_subclass__(cls) -> None:
        cls._table = {}

    def __new__(cls, name: str):
        try:
            return cls._table[name]
        except KeyError:
            if not isinstance(name, str):
                raise TypeError(f"{cls.__name__} name must be a str, not {type(name).__name__}")
            cls._check(name)
            atom = super().__new__(cls)
            object.__setattr__(atom, "name", name)
            return cls._table.setdefault(name, atom)

    @classmethod
    def _check(cls, name: str) -> None:
        pass

    def __setattr__(self, key, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __reduce__(self):
        return (type(self), (self.name,))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

    def __str__(self) -> str:
        return to_text(self)


class Symbol(_Interned):
    """A symbol such as `achieve` or `cup-1`; the reader folds it to lower case."""

    __slots__ = ()


def _check_plain(kind: str, name: str) -> None:
    if not is_plain_name(name):
        raise ValueError(f"{kind} name {name!r} must be non-empty lower-case symbol text")


class Keyword(_Interned):
    """A keyword such as `:type`: a self-evaluating name."""

    __slots__ = ()

    @classmethod
    def _check(cls, name: str) -> None:
        _check_plain("keyword", name)


class Var(_Interned):
    """A variable such as `?cup` as written in source; `?_` is the anonymous one.

    Variables are held weakly: the engine names every unbound variable of an answer
    (`?_g1`, `?_g2`, ...), and a long session should not keep them all.
    """

    __slots__ = ()

    def __init_subclass__(cls) -> None:
        raise TypeError("Var cannot be subclassed")

    @classmethod
    def _check(cls, name: str) -> None:
        _check_plain("variable", name)

    @property
    def is_anonymous(self) -> bool:
        """True for `?_`, which stands for a fresh variable at each occurrence."""
        return self.name == "_"


class SpanTable:
    """The spans of a list's items, all in one file, packed two integers (line, column) to an
    item, (0, 0) for an unknown span: what the reader gives each list it reads.

    A sequence of `Span | None` like the tuple that `List(..., spans=...)` also takes, at a
    tenth of its memory.
    """

    __slots__ = ("file", "positions")

    def __init__(self, file: str, positions: "array[int]"):
        self.file = file
        self.positions = positions

    def __len__(self) -> int:
        return len(self.positions) >> 1

    def __getitem__(self, index):
        positions = self.positions
        if type(index) is int:
            k = 2 * index if index >= 0 else 2 * index + len(positions)
            if k < 0:
                raise IndexError("span index out of range")
            line = positions[k]  # an IndexError past the end
            return Span(self.file, line, positions[k + 1]) if line else None
        start, stop, step = index.indices(len(positions) >> 1)
        if step != 1:
            return tuple(self)[index]
        return SpanTable(self.file, positions[2 * start:2 * max(start, stop)])

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __add__(self, other):
        if isinstance(other, SpanTable) and other.file == self.file:
            return SpanTable(self.file, self.positions + other.positions)
        return tuple(self) + tuple(other)

    def __radd__(self, other):
        return tuple(other) + tuple(self)

    def __repr__(self) -> str:
        return f"SpanTable({self.file!r}, {list(self.positions)!r})"


Atom = Union[Symbol, Keyword, Var, int, float, str]
Term = Union[Atom, "List"]


class List(tuple):
    """A list `(a b c)` or a dotted list `(a b . ?rest)`; the empty list is `NIL`.

    A List is a tuple of its items with a `tail` (NIL unless dotted), the span of its opening
    parenthesis and the spans of its items (a sequence of `Span | None`: a tuple, or the
    reader's `SpanTable`). Spans never take part in equality.
    """

    def __new__(
        cls,
        items: Iterable[Term] = (),
        tail: Term | None = None,
        span: Span | None = None,
        spans: "tuple[Span | None, ...] | SpanTable | None" = None,
    ) -> "List":
        items = tuple(items)
        if tail is None:
            tail = NIL
        elif isinstance(tail, List) and tail is not NIL:
            if spans is not None or tail.spans is not None:
                spans = (spans or (None,) * len(items)) + (tail.spans or (None,) * len(tail))
            items, tail = items + tuple(tail), tail.tail
        if not items:
            if tail is not NIL:
                raise ValueError("a dotted list needs at least one item before the dot")
            return NIL
        if spans is not None and len(spans) != len(items):
            raise ValueError("spans must give one span per item")
        lst = super().__new__(cls, items)
        lst.tail = tail
        lst.span = span
        lst.spans = spans
        return lst

    @property
    def is_proper(self) -> bool:
        """True unless the list has a dotted tail."""
        return self.tail is NIL

    def span_at(self, index: int) -> Span | None:
        """Where item `index` starts (the list's own span if unknown)."""
        spans = self.spans
        if spans is not None and 0 <= index < len(spans):
            span = spans[index]
            if span is not None:
                return span
        return self.span

    def rest(self, start: int = 1) -> Term:
        """What follows the first `start` items, as Lisp's `nthcdr`: a List, or a dotted tail."""
        if start >= len(self):
            return self.tail
        spans = self.spans[start:] if self.spans is not None else None
        return List(tuple.__getitem__(self, slice(start, None)), self.tail, self.span_at(start), spans)

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        return (
            isinstance(other, List)
            and tuple.__eq__(self, other)
            and (self.tail is other.tail or self.tail == other.tail)
        )

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __hash__(self) -> int:
        return hash((tuple.__hash__(self), hash(self.tail) if self.tail is not NIL else 0))

    def __getitem__(self, index):
        if isinstance(index, slice):
            spans = self.spans[index] if self.spans is not None else None
            return List(tuple.__getitem__(self, index), None, None, spans)
        return tuple.__getitem__(self, index)

    def __reduce__(self):
        if self is NIL:
            return "NIL"
        return (List, (tuple(self), self.tail))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self

    def __repr__(self) -> str:
        return f"<List {to_text(self)}>"

    def __str__(self) -> str:
        return to_text(self)


Var._table = weakref.WeakValueDictionary()

NIL: List = tuple.__new__(List, ())
NIL.tail, NIL.span, NIL.spans = NIL, None, None


def is_term(x: object) -> bool:
    """True if `x` is a value the reader could produce (or the printer can print)."""
    if isinstance(x, (Symbol, Keyword, Var, str, List)):
        return True
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def sym(name: str) -> Symbol:
    """The symbol named `name` (case as given)."""
    return Symbol(name)


def lst(*items: Term, tail: Term | None = None) -> List:
    """A list of `items`, dotted with `tail` if given."""
    return List(items, tail)


def atom_text(x: Term) -> str:
    """The canonical text of an atom (anything but a non-empty List)."""
    if x is NIL:
        return "()"
    if isinstance(x, Symbol):
        return symbol_text(x.name)
    if isinstance(x, Var):
        return "?" + x.name
    if isinstance(x, Keyword):
        return ":" + x.name
    if isinstance(x, str):
        return escaped(x, '"')
    if isinstance(x, bool):
        raise TypeError(f"{x!r} is not an s-expression term (use the symbols t and nil)")
    if isinstance(x, int):
        return integer_text(x)
    if isinstance(x, float):
        return float_text(x)
    raise TypeError(f"{type(x).__name__} {x!r} is not an s-expression term")


def to_text(term: Term) -> str:
    """The canonical text of `term`: `read(to_text(t)) == t` (iterative: any depth)."""
    out: list[str] = []
    stack: list[object] = [term]
    while stack:
        x = stack.pop()
        if isinstance(x, _Text):
            out.append(x)
        elif isinstance(x, List) and x is not NIL:
            stack.append(_CLOSE)
            if x.tail is not NIL:
                stack.append(x.tail)
                stack.append(_DOT)
            for i in range(len(x) - 1, -1, -1):
                stack.append(tuple.__getitem__(x, i))
                if i:
                    stack.append(_SPACE)
            out.append("(")
        else:
            out.append(atom_text(x))  # type: ignore[arg-type]
    return "".join(out)


class _Text(str):
    """Literal output text on the printer's stack, as opposed to a term to print."""


_CLOSE, _DOT, _SPACE = _Text(")"), _Text(" . "), _Text(" ")
