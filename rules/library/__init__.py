"""The shipped rule files: where to stand (Listings 1 and 3), failure repairs, diagnoses."""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

from rpl.sexp import List, read_all


def library_files() -> list[str]:
    """The names of the shipped rule files, in order."""
    return sorted(f.name for f in resources.files(__name__).iterdir() if f.name.endswith(".rpl"))


@lru_cache(maxsize=1)
def _library_forms() -> tuple[List, ...]:
    folder = resources.files(__name__)
    return tuple(read_all(folder.joinpath(name).read_text("utf-8"), f"<rules library>/{name}")
                 for name in library_files())


def library_forms() -> list[List]:
    """The forms of each shipped rule file (read once)."""
    return list(_library_forms())



