"""Finding flaws in the trace of a plan run and turning a rule's match into code replacements.

A flaw instance is one solution of the flaw's query. Under its bindings the rule's input-schema
conjunctions are proved on the trace in order (the first solution of each, bindings carried on
to the next), its transformation (Hy) may bind more, and each output-plan form, with the
bindings put in, replaces the code of the task its conjunction names, keyed by that task's
path. Values of bindings are data: a `?x` inside recorded plan code stays the plan's variable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from reasoning import Engine, ReasoningError
from reasoning.unify import substitute
from rpl.process import within
from rpl.sexp import List, Symbol, Term, Var, to_text

from rules.ruleset import Flaw, Rule, RuleSet
from rules.transformation import RuleError

if TYPE_CHECKING:
    from reasoning.trace import Trace
    from rpl.place_predicates import PlaceReasoner

GOAL_TOLERANCE = (0.02, 0.05)
"""How far (m, rad) a navigation may end from its goal before Listing 2 reports it."""

STEP_LIMIT = 5_000_000
"""Inference steps one flaw query or input-schema conjunction may take (`rpl transform
--step-limit`): a query that recurses without end stops here with an error naming it."""


@dataclass(frozen=True)
class FlawInstance:
    """One solution of a flaw's query: the flaw and its bindings ("?var" -> term)."""

    flaw: Flaw
    bindings: dict[str, Term]

    @property
    def key(self) -> tuple:
        """What makes two instances the same: the flaw and the text of its bindings."""
        return (self.flaw.name, tuple(sorted((k, to_text(v)) for k, v in self.bindings.items())))

    def describe(self) -> str:
        """`flaw (?x = ..., ?y = ...)` for explanations."""
        parts = ", ".join(f"{k} = {shorten(to_text(v))}" for k, v in self.bindings.items())
        return f"{self.flaw.name.name} ({parts})"


@dataclass(frozen=True)
class Match:
    """A rule applied to a flaw instance: every binding, and the code replacements it makes
    (task path -> code), or why it does not apply."""

    rule: Rule
    instance: FlawInstance
    bindings: dict[str, Term] = field(default_factory=dict)
    changes: dict[Term, Term] = field(default_factory=dict)
    why_not: str = ""


def reasoner(trace: "Trace", places: "PlaceReasoner | None", rules: RuleSet,
             goal_tolerance: tuple[float, float] = GOAL_TOLERANCE,
             step_limit: int | None = STEP_LIMIT) -> Engine:
    """An engine that answers flaw queries on `trace`: the trace predicates, the ARPlace
    predicates, the rule files' clauses, and `pose-within` / `goal-location-tolerance`."""
    engine = Engine(step_limit=step_limit)
    engine.use_trace(trace)
    if places is not None:
        places.install(engine)
    engine.register_predicate("pose-within", 4, _pose_within)
    engine.register_predicate("goal-location-tolerance", 2, lambda e, args: [goal_tolerance])
    for form in rules.clause_forms:
        engine.consult_forms(List((form,)), file="<rules>")
    return engine


def _pose_within(engine: Engine, args: tuple) -> bool:
    """`(pose-within (pose X Y [Z] YAW) (pose ...) DISTANCE ANGLE)`: the poses are that close."""
    a, b, distance, angle = args
    pa, pb = _pose(a), _pose(b)
    if pa is None or pb is None or not isinstance(distance, (int, float)) or not isinstance(angle, (int, float)):
        raise ValueError("pose-within takes two (pose X Y YAW) terms and two numbers")
    return within(pa, pb, distance, angle)


def _pose(term: Term) -> tuple[float, float, float] | None:
    if isinstance(term, List) and term and term[0] is Symbol("pose") and len(term) in (4, 5) \
            and all(isinstance(v, (int, float)) for v in term[1:]):
        return (term[1], term[2], term[-1])
    return None


def find_flaws(engine: Engine, rules: RuleSet) -> list[FlawInstance]:
    """Every instance of every flaw on the engine's trace, in flaw order, each once."""
    found, seen = [], set()
    for flaw in rules.flaws.values():
        for solution in _solutions(engine, flaw.query, f"flaw {flaw.name.name}", flaw.form):
            instance = FlawInstance(flaw, dict(solution))
            if instance.key not in seen:
                seen.add(instance.key)
                found.append(instance)
    return found


def _solutions(engine: Engine, query: Term, what: str, form: Term, bindings=None):
    """The solutions of a rule file's query; an error while it runs (an undefined predicate,
    the step limit) is a RuleError naming `what` and placed at `form`."""
    try:
        yield from engine.query(query, bindings=bindings) if bindings is not None else engine.query(query)
    except ReasoningError as e:
        raise RuleError(f"{what}: {' '.join(str(e).split())}", getattr(form, "span", None)) from None


def apply_rule(engine: Engine, rule: Rule, instance: FlawInstance) -> Match:
    """The code replacements of `rule` for a flaw instance, or a Match saying why not."""
    from rules.transformation import run_transformation

    bindings = dict(instance.bindings)
    for i, conjunction in enumerate(rule.input_schema):
        solution = next(_solutions(engine, conjunction, f"rule {rule.name.name}, input-schema "
                                   f"conjunction {i + 1}", rule.form, _vars(bindings)), None)
        if solution is None:
            return Match(rule, instance, bindings, why_not=f"input-schema conjunction {i + 1} has no "
                                                           "solution on the trace")
        bindings.update(solution)
    if rule.transformation is not None:
        more = run_transformation(rule.transformation, bindings, engine)
        if more is None:
            return Match(rule, instance, bindings, why_not="the transformation rejected the match")
        bindings.update(more)
    changes: dict[Term, Term] = {}
    for i, form in enumerate(rule.output_plan):
        task = bindings.get("?" + rule.replaced_task(i).name)
        path = _task_path(engine, task)
        if path is None:
            return Match(rule, instance, bindings, why_not=f"conjunction {i + 1} names no task of the trace")
        changes[path] = substitute(form, _vars(bindings))
    return Match(rule, instance, bindings, changes)


def _vars(bindings: dict[str, Term]) -> dict[Var, Term]:
    return {Var(k[1:]): v for k, v in bindings.items() if k.startswith("?") and len(k) > 1}


def _task_path(engine: Engine, task: Term) -> Term | None:
    if not isinstance(task, int):
        return None
    found = next(iter(engine.query("(task-path ?t ?path)", bindings={Var("t"): task})), None)
    return found["?path"] if found else None


def shorten(text: str, width: int = 100) -> str:
    """One line of at most `width` characters."""
    return text if len(text) <= width else text[: width - 3] + "..."

