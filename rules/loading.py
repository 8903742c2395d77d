"""Loading rule sets: the shipped library and the user's rule files, checked together."""

from __future__ import annotations

import os
from typing import Sequence

from rpl.sexp import List, read_file

from rules.check import check_files
from rules.library import library_forms
from rules.ruleset import RuleSet


def load_rules(paths: Sequence[str | os.PathLike] = (), library: bool = True,
               extra: Sequence[List] = ()) -> RuleSet:
    """The checked rule set of rule files `paths` (and of forms already read, `extra`), after
    the shipped library unless `library` is False; the first error is raised."""
    files = (library_forms() if library else []) + [read_file(p) for p in paths] + list(extra)
    errors = check_files(files)
    if errors:
        raise errors[0]
    rules = RuleSet()
    for forms in files:
        rules.add_forms(forms)
    return rules
