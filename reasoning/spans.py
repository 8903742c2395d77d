"""Where each node of a recorded term was written, as compact text for a trace file.

A trace records plan code as terms; `encode_spans` writes down the source position of every
list and list item in them, and `decode_spans` puts those positions back on a term read from
the file, so that loaded task code keeps positions like `examples/two-cups.rpl:16:3`.
"""

from __future__ import annotations

from rpl.sexp import NIL, List, Span, Term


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

