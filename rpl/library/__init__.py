"""The plan library: goals every program has (being at a location, ...), in `goals.rpl`."""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

from rpl.sexp import List, read_all


@lru_cache(maxsize=1)
def library_forms() -> List:
    """The forms of the library's goals, read once."""
    text = resources.files(__name__).joinpath("goals.rpl").read_text("utf-8")
    return read_all(text, "<rpl library>/goals.rpl")
