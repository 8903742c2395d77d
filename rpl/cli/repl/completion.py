"""What Tab completes at the REPL: the word before the cursor, against the session's names.

In a query: predicate names, plan and goal names, object names, designator keys, fluents and
events (see `Session.completion_names`), and `?variables` already in the query. At the start of
a line: command names. Symbols are case-insensitive, so the prefix is matched folded.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable

WORD = re.compile(r"""[^\s()'"|;]*\Z""")
VARIABLE = re.compile(r"""\?[^\s()'"|;]+""")
COMMAND = re.compile(r"\s*:(\S*)\Z")


@dataclass(frozen=True)
class Candidate:
    """One completion: the text to put in place of the last `replace` characters, and its kind."""

    text: str
    replace: int
    kind: str


def complete(before_cursor: str, whole_text: str, names: dict[str, str],
             commands: Iterable[str]) -> list[Candidate]:
    """The completions of the word before the cursor, sorted by name."""
    command = COMMAND.match(before_cursor)
    if command is not None:
        prefix = command.group(1)
        return [Candidate(":" + c, len(prefix) + 1, "command")
                for c in sorted(commands) if c.startswith(prefix)]
    if before_cursor.lstrip().startswith(":"):
        return []  # command arguments: left to the command's own completion
    prefix = WORD.search(before_cursor).group(0)
    if not prefix and not before_cursor.endswith("("):
        return []
    folded = prefix.lower()
    if prefix.startswith("?"):
        found = {v.lower(): "variable" for v in VARIABLE.findall(whole_text)}
        found.pop(folded, None)  # the word being typed is not a completion of itself
    else:
        found = names
    return [Candidate(name, len(prefix), kind)
            for name, kind in sorted(found.items()) if name.startswith(folded)]
