"""Flaws and transformation rules as written in rule files (the paper's section 5).

    (def-flaw NAME QUERY)
    (def-tr-rule NAME :flaw FLAW
                      :input-schema (CONJUNCTION...)
                      [:transformation HY-EXPRESSION]
                      :output-plan (FORM...))

A flaw is a query over an execution trace; each solution is one instance of the flaw. A rule
repairs instances of its flaw: under a solution's bindings each input-schema conjunction is
proved on the trace, and the output-plan form at the same position replaces the code of the
task that conjunction names (the first argument of its first `task-goal` goal). A flaw that no
rule repairs is a diagnosis: it is reported, not repaired.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

from rpl.sexp import NIL, List, Symbol, Term, Var, to_text

DEF_FLAW, DEF_TR_RULE, TASK_GOAL = Symbol("def-flaw"), Symbol("def-tr-rule"), Symbol("task-goal")
CLAUSE_HEADS = frozenset({Symbol("<-"), Symbol("def-fact-group")})
RULE_KEYS = ("flaw", "input-schema", "transformation", "output-plan")
REQUIRED_KEYS = ("flaw", "input-schema", "output-plan")
USAGE = ("(def-tr-rule NAME :flaw FLAW :input-schema (CONJUNCTION...) "
         "[:transformation HY-EXPRESSION] :output-plan (FORM...))")


@dataclass(frozen=True)
class Flaw:
    """`(def-flaw NAME QUERY)`: a query whose solutions are the flaw's instances."""

    name: Symbol
    query: Term
    form: List


@dataclass(frozen=True)
class Rule:
    """`(def-tr-rule NAME ...)`: how to repair instances of a flaw."""

    name: Symbol
    flaw: Symbol
    input_schema: tuple[Term, ...]
    output_plan: tuple[Term, ...]
    transformation: Term | None
    form: List

    def replaced_task(self, i: int) -> Var:
        """The variable naming the task conjunction `i` of the input schema replaces."""
        task = replaced_task_var(self.input_schema[i])
        assert task is not None, "checked when the rule was read"
        return task


@dataclass
class RuleSet:
    """Flaws by name and rules in file order."""

    flaws: dict[Symbol, Flaw] = field(default_factory=dict)
    rules: list[Rule] = field(default_factory=list)
    clause_forms: list[List] = field(default_factory=list)
    """Clauses of the rule files (helper predicates of flaws), consulted with the trace."""

    def add_forms(self, forms: Iterable[Term]) -> None:
        """Take the (checked) def-flaw and def-tr-rule forms of `forms`, skip the rest."""
        for form in forms:
            if not isinstance(form, List) or form is NIL:
                continue
            if form[0] is DEF_FLAW:
                self.flaws[form[1]] = Flaw(form[1], form[2], form)
            elif isinstance(form[0], Symbol) and form[0] in CLAUSE_HEADS:
                self.clause_forms.append(form)
            elif form[0] is DEF_TR_RULE:
                keys = rule_keys(form)
                self.rules.append(Rule(form[1], keys["flaw"], tuple(keys["input-schema"]),
                                       tuple(keys["output-plan"]), keys.get("transformation"), form))

    def rules_for(self, flaw: Symbol) -> list[Rule]:
        """The rules that repair `flaw`, in file order."""
        return [r for r in self.rules if r.flaw is flaw]


def rule_keys(form: List) -> dict[str, Term]:
    """The keyword arguments of a well-formed def-tr-rule form."""
    return {form[i].name: form[i + 1] for i in range(2, len(form) - 1, 2)}


def replaced_task_var(conjunction: Term) -> Var | None:
    """The first argument of the first `(task-goal ?task ...)` goal of a conjunction."""
    goals = list(conjunction[1:]) if isinstance(conjunction, List) and conjunction \
        and conjunction[0] is Symbol("and") else [conjunction]
    for goal in goals:
        if isinstance(goal, List) and len(goal) == 3 and goal[0] is TASK_GOAL and isinstance(goal[1], Var):
            return goal[1]
    return None


def describe(term: Term) -> str:
    """A term's text for explanations, shortened to one line."""
    text = to_text(term)
    return text if len(text) <= 160 else text[:157] + "..."

