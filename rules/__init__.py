"""Flaws, transformation rules and the transformational planner (the paper's section 5).

    from rules import Planner, load_rules
    from rules.planner import WorldRunner
    with WorldRunner(program, spec) as runner:
        result = Planner(program, load_rules(["my-rules.rpl"]), runner).run()
    # result.applied, result.after, result.replacements

Rule files hold `(def-flaw NAME QUERY)` and `(def-tr-rule NAME :flaw FLAW :input-schema (...)
[:transformation HY] :output-plan (...))` forms (and helper clauses); the shipped library
(`rules/library/`) has the paper's unoptimized-locations flaw (over any two consecutive
at-locations: pick-ups and put-downs) and its repair, failed-grasp and failed-put-down repairs,
and Listing 2 as a diagnosis. Importing the package registers the two heads with the
top-level-form registry (`rpl.toplevel`), so that `rpl check` knows them.
"""

from __future__ import annotations

from rpl import toplevel
from rules import check as _check

toplevel.register("rules", {"def-flaw": "flaw", "def-tr-rule": "rule"}, _check.check_files)


def __getattr__(name: str):
    """Load the planner's public names on first use (they import the simulator)."""
    import importlib

    homes = {"Planner": "rules.planner", "Result": "rules.planner", "RunSummary": "rules.planner",
             "load_rules": "rules.loading", "RuleSet": "rules.ruleset", "Flaw": "rules.ruleset",
             "Rule": "rules.ruleset", "transformed_text": "rules.writer", "diff": "rules.writer"}
    if name not in homes:
        raise AttributeError(f"module 'rules' has no attribute {name!r}")
    value = getattr(importlib.import_module(homes[name]), name)
    globals()[name] = value
    return value


__all__ = ["Flaw", "Planner", "Result", "Rule", "RuleSet", "RunSummary", "diff", "load_rules", "transformed_text"]
