"""A program: the plans and goals of some plan files, checked, ready to run."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from typing import Iterable

from rpl.sexp import InputError, List, Symbol, Term, Var, read_all, read_file

DEF_PLAN, DEF_GOAL, ACHIEVE = Symbol("def-plan"), Symbol("def-goal"), Symbol("achieve")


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

    def add_forms(self, forms: Iterable[Term]) -> None:
        """Take the def-plan and def-goal forms of `forms` (already checked), skip the rest."""
        for form in forms:
            if not isinstance(form, List) or not form:
                continue
            if form[0] is DEF_PLAN:
                self.plans[form[1]] = PlanDef(form[1], tuple(form[2]), form.rest(3), form)
            elif form[0] is DEF_GOAL:
                self.goals.append(GoalDef(form[1][1], form.rest(2), form))

    def main_plan(self) -> PlanDef:
        """The plan a file runs by default: its first def-plan."""
        if not self.plans:
            raise InputError("no def-plan to run")
        return next(iter(self.plans.values()))

    def plan(self, name: str) -> PlanDef:
        """The plan called `name`."""
        try:
            return self.plans[Symbol(name.lower())]
        except KeyError:
            known = ", ".join(p.name for p in self.plans) or "none"
            raise InputError(f"no plan named {name!r} (plans: {known})") from None


def library_forms() -> List:
    """The goals every program has (being at a location, ...)."""
    text = resources.files("rpl.library").joinpath("goals.rpl").read_text("utf-8")
    return read_all(text, "<rpl library>/goals.rpl")


def other_forms() -> frozenset[Symbol]:
    """Heads of the top-level forms a plan file may hold for other readers (worlds, facts)."""
    from projection.worldfile import DEF_WORLD, USE_WORLD
    from reasoning.check import CLAUSE_FORMS

    return frozenset(CLAUSE_FORMS | {DEF_WORLD, USE_WORLD})


def load_program(paths: Iterable[str | os.PathLike], ignore: frozenset[Symbol] | None = None) -> Program:
    """The checked program of plan files `paths`; the first error found is raised.

    Top-level forms whose head is in `ignore` (default: `other_forms()`) are left to their readers.
    """
    return program_from_forms(*(read_file(p) for p in paths), ignore=ignore)


def program_from_forms(*files: List, ignore: frozenset[Symbol] | None = None) -> Program:
    """The checked program of the already-read forms of some files; the first error is raised."""
    from rpl.checker import check_forms

    errors = check_forms(files, other_forms() if ignore is None else ignore)
    if errors:
        raise errors[0]
    return program_of(files)


def program_of(files: Iterable[List]) -> Program:
    """The program of already-checked forms of some files, plus the library."""
    program = Program()
    for forms in [*files, library_forms()]:
        program.add_forms(forms)
    return program
