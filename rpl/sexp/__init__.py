"""S-expressions: the one syntax of plans, worlds, facts, rules, queries and the REPL.

`read`, `read_all` and `read_file` turn text into terms whose nodes know their source span;
`to_text` prints a term canonically, so that `read(to_text(t)) == t`.
"""

from rpl.sexp.errors import InputError
from rpl.sexp.reader import ReadError, read, read_all, read_file
from rpl.sexp.terms import NIL, Atom, Keyword, List, Span, Symbol, Term, Var, is_term, lst, sym, to_text

__all__ = [
    "NIL", "Atom", "InputError", "Keyword", "List", "ReadError", "Span", "Symbol", "Term", "Var",
    "is_term", "lst", "read", "read_all", "read_file", "sym", "to_text",
]
