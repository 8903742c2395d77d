"""A program: the plans and goals of some plan files, checked, ready to run."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Iterable

from rpl import toplevel
from rpl.checker import check_plan_files
from rpl.library import library_forms
from rpl.sexp import InputError, List, Symbol, Term, Var, read_file, to_text

DEF_PLAN, DEF_GOAL, REPLACE = Symbol("def-plan"), Symbol("def-goal"), Symbol("replace-task-code")


@dataclass(frozen=True)
class PlanDef:
    """`(def-plan NAME (?PARAM...) BODY...)`: a named plan that can be run or called."""

    name: Symbol
    params: tuple[Var, ...]
    body: List
    form: List


@dataclass(frozen=True)
class GoalDef:
    """`(def-goal (achieve PATTERN) BODY...)`: how to achieve goals matching PATTERN."""

    pattern: Term
    body: List
    form: List


@dataclass
class Program:
    """Plans by name and goals in file order (library goals last), from checked forms."""

    plans: dict[Symbol, PlanDef] = field(default_factory=dict)
    goals: list[GoalDef] = field(default_factory=list)
    replacements: dict[Term, Term] = field(default_factory=dict)
    """Code replacements by task path, from `(replace-task-code PATH CODE)` forms."""

    def add_forms(self, forms: Iterable[Term]) -> None:
        """Take the def-plan and def-goal forms of `forms` (already checked), skip the rest."""
        for form in forms:
            if not isinstance(form, List) or not form:
                continue
            if form[0] is DEF_PLAN:
                _, name, params, *_ = form
                self.plans[name] = PlanDef(name, tuple(params), form.rest(3), form)
            elif form[0] is DEF_GOAL:
                _, (_, pattern), *_ = form
                self.goals.append(GoalDef(pattern, form.rest(2), form))
            elif form[0] is REPLACE:
                _, path, code = form
                self.replacements[path] = code

    def main_plan(self) -> PlanDef:
        """The plan a file runs by default: its first def-plan."""
        if not self.plans:
            raise InputError("no def-plan to run (a plan file defines one with "
                             "(def-plan NAME (?PARAM...) BODY...))")
        return next(iter(self.plans.values()))

    def plan(self, name: str) -> PlanDef:
        """The plan called `name`."""
        try:
            return self.plans[Symbol(name.lower())]
        except KeyError:
            known = ", ".join(to_text(p) for p in self.plans) or "none"
            raise InputError(f"no plan named '{to_text(Symbol(name.lower()))}' (plans: {known})") from None


def load_program(paths: Iterable[str | os.PathLike]) -> Program:
    """The checked program of plan files `paths`; the first error found is raised."""
    return program_from_forms(*(read_file(p) for p in paths))


def program_from_forms(*files: List) -> Program:
    """The checked program of the already-read forms of some files; the first error is raised.

    Forms that other readers own (worlds, clauses, rules: see `rpl.toplevel`) are left to them.
    """
    errors = toplevel.check_heads(files) + check_plan_files(files)
    if errors:
        raise sorted(errors, key=toplevel.error_order(files))[0]
    return program_of(files)


def program_of(files: Iterable[List]) -> Program:
    """The program of already-checked forms of some files, plus the library."""
    program = Program()
    for forms in [*files, library_forms()]:
        program.add_forms(forms)
    return program
