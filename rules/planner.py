"""The transformational planner: run, criticize, repair, and keep what runs better.

One iteration runs the current plan in the simulation on k seeds, finds the flaws in the
traces, and for each flaw instance not tried before applies the rules that repair its flaw: the
code replacements a rule makes give a candidate plan, run on the same seeds. A candidate is kept
if it succeeds more often, or as often and faster on average (simulated time); the first kept
candidate becomes the current plan and the next iteration starts from its traces. The loop
ends when no flaw instance is left untried or after `max_iterations`. Flaws no rule repairs are
diagnoses, reported with their bindings. Every step is explained.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Protocol, Sequence

from rpl.place_predicates import PlaceReasoner
from rpl.sexp import InputError, Term, to_text

from rules.matching import (GOAL_TOLERANCE, STEP_LIMIT, FlawInstance, Match, apply_rule, find_flaws,
                            reasoner)
from rules.ruleset import RuleSet

if TYPE_CHECKING:
    from projection.specs import WorldSpec
    from reasoning.trace import Trace
    from rpl.program import Program

MAX_ITERATIONS = 5


class PlanRunError(InputError):
    """The plan to transform does not run: a mistake that `rpl project` reports (exit 2);
    `cause` is the mistake."""

    def __init__(self, message: str, cause: Exception | None = None):
        super().__init__(message)
        self.cause = cause


@dataclass(frozen=True)
class RunSummary:
    """A plan run on some seeds: per seed its duration, success, trace and why it failed."""

    seeds: tuple[int, ...]
    durations: tuple[float, ...]
    successes: tuple[bool, ...]
    traces: tuple["Trace", ...]
    failures: tuple[str, ...]
    errors: tuple[Exception | None, ...] = ()
    """Per seed, a mistake in the plan found while it ran (None if none)."""

    @property
    def duration(self) -> float:
        """Mean simulated duration over the seeds (s)."""
        return statistics.fmean(self.durations)

    @property
    def success(self) -> float:
        """Fraction of the seeds on which the plan succeeded."""
        return sum(self.successes) / len(self.successes)

    def better_than(self, other: "RunSummary") -> bool:
        """True if it succeeds more often, or as often (and at all) and is faster on average: a
        plan that fails faster is not better."""
        if self.success != other.success:
            return self.success > other.success
        return self.success > 0 and self.duration < other.duration

    def summary(self) -> str:
        """`26.3 s simulated on average, 3/3 succeeded`."""
        return (f"{self.duration:.1f} s simulated on average, {sum(self.successes)}/{len(self.successes)} "
                "succeeded")

    def as_dict(self) -> dict:
        """The means, for JSON."""
        return {"duration_s": round(self.duration, 3), "success": round(self.success, 4)}


@dataclass
class Step:
    """One candidate the planner considered: the match, its runs, the verdict."""

    match: Match
    outcome: RunSummary | None = None
    accepted: bool = False
    why: str = ""
    notes: list[str] = field(default_factory=list)


@dataclass
class Result:
    """What the planner did: the runs before and after, the plan's replacements, steps,
    diagnoses, and notes on what was considered and not found flawed."""

    before: RunSummary
    after: RunSummary
    replacements: dict[Term, Term]
    steps: list[Step]
    diagnoses: list[FlawInstance]
    notes: list[str]
    wall_time: float = 0.0
    evaluations: list = field(default_factory=list)
    """What the ARPlace predicates concluded on the first plan's traces (MergeEvaluation)."""

    @property
    def applied(self) -> list[Step]:
        """The steps whose candidates were kept."""
        return [s for s in self.steps if s.accepted]


@dataclass(frozen=True)
class SeedRun:
    """One run of a plan on one seed: its trace, whether it succeeded, how long it took, and
    why it failed."""

    trace: "Trace"
    success: bool
    duration: float
    failure: str = ""
    error: Exception | None = None
    """A mistake in the plan found while it ran (None if none)."""


class Runner(Protocol):
    """What the planner runs plans with: `runner(replacements, seed)` runs the plan with some
    code replacements on one seed; `places(trace)` gives the ARPlace predicates for a trace of
    it, or None if the runner has none."""

    def __call__(self, replacements: dict[Term, Term], seed: int) -> SeedRun:
        """The plan with `replacements` run with `seed`."""

    def places(self, trace: "Trace") -> PlaceReasoner | None:
        """The ARPlace predicates for a trace of this runner's world, if it has them."""


class WorldRunner:
    """Runs a program's plan in a pybullet world of `spec` (with ARPlace or FIXED locations),
    and offers the ARPlace predicates for its traces (a `Runner`)."""

    def __init__(self, program: "Program", spec: "WorldSpec", plan: str | None = None,
                 strategy: str = "arplace", model_path: str | None = None, threshold: float = 0.85):
        self.program, self.spec, self.plan = program, spec, plan
        self.strategy, self.model_path, self.threshold = strategy, model_path, threshold
        self._world = None

    def __call__(self, replacements: dict[Term, Term], seed: int) -> SeedRun:
        """The plan with `replacements` run with `seed` (in one world, reset each time)."""
        from projection.world import World
        from rpl.runs import location_strategy, run_plan

        if self._world is None:
            self._world = World(self.spec, seed)
        resolvers = location_strategy(self.strategy, self.model_path, self.spec.robot.model)
        with run_plan(self.program, self.spec, seed, self.plan, world=self._world, resolvers=resolvers,
                      replacements=replacements) as run:
            return SeedRun(run.trace, run.result.success, run.duration, run.result.why_failed(),
                           run.result.error)

    def close(self) -> None:
        """Close the world the runs ran in."""
        if self._world is not None:
            self._world.close()
            self._world = None

    def __enter__(self) -> "WorldRunner":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def places(self, trace: "Trace") -> PlaceReasoner:
        """The ARPlace predicates for a trace of this world."""
        from arplace.online.modelfile import shared_model

        def model():
            return shared_model(self.model_path, self.spec.robot.model)
        seed = trace.meta.get("seed", 0)
        return PlaceReasoner(model, lambda: self.spec, self.threshold, seed if isinstance(seed, int) else 0)


class Planner:
    """Transforms a program's plan with a rule set (see the module docstring).

    `runner` runs the plan with some code replacements on one seed (a `WorldRunner` in the
    pybullet simulation); its `places(trace)` gives the ARPlace predicates for the flaw queries.
    `step_limit` bounds each flaw query; `progress(text)`, if given, hears of every run as it
    starts ("plan A, seed 2 (2/3)").
    """

    def __init__(self, program: "Program", rules: RuleSet, runner: Runner,
                 seeds: Sequence[int] = (0, 1, 2), goal_tolerance: tuple[float, float] = GOAL_TOLERANCE,
                 max_iterations: int = MAX_ITERATIONS, step_limit: int | None = STEP_LIMIT,
                 progress: Callable[[str], None] | None = None):
        if not seeds:
            raise ValueError("the planner needs at least one seed")
        self.program, self.rules, self.runner = program, rules, runner
        self.seeds = tuple(seeds)
        self.goal_tolerance, self.max_iterations = goal_tolerance, max_iterations
        self.step_limit, self.progress = step_limit, progress
        self._runs = 0

    # -- running

    def run_seeds(self, replacements: dict[Term, Term]) -> RunSummary:
        """The plan with `replacements` run on every seed."""
        what = "the plan" if self._runs == 0 else f"candidate {self._runs}"
        self._runs += 1
        runs = []
        for k, seed in enumerate(self.seeds, start=1):
            if self.progress is not None:
                self.progress(f"projecting {what}, seed {seed} ({k}/{len(self.seeds)})")
            runs.append(self.runner(replacements, seed))
        return RunSummary(self.seeds, tuple(r.duration for r in runs), tuple(r.success for r in runs),
                       tuple(r.trace for r in runs), tuple(r.failure for r in runs),
                       tuple(getattr(r, "error", None) for r in runs))

    # -- the loop

    def run(self) -> Result:
        """Transform the plan; every step is in the result."""
        started = time.perf_counter()
        current = dict(self.program.replacements)
        outcome = before = self.run_seeds(current)
        error = next(((s, e) for s, e in zip(self.seeds, before.errors) if e is not None), None)
        if error is not None:
            raise PlanRunError(f"the plan does not run: {error[1]} (seed {error[0]})", error[1])
        steps: list[Step] = []
        tried_instances: set = set()
        tried_plans = {_plan_key(current)}
        notes: list[str] = []
        first_evaluations = None
        for _ in range(self.max_iterations):
            candidates, diagnoses, notes, evaluations = self.criticize(outcome)
            if first_evaluations is None:
                first_evaluations = evaluations
            kept = None
            for instance, match, engine_note in candidates:
                if instance.key in tried_instances and match.rule.name in _rules_tried(steps, instance):
                    continue
                step = Step(match, notes=engine_note)
                steps.append(step)
                tried_instances.add(instance.key)
                if match.why_not:
                    step.why = f"not applicable: {match.why_not}"
                    continue
                plan = {**current, **match.changes}
                if _plan_key(plan) in tried_plans:
                    step.why = "not tried: it gives a plan already projected"
                    continue
                tried_plans.add(_plan_key(plan))
                step.outcome = self.run_seeds(plan)
                step.accepted, step.why = verdict(step.outcome, outcome)
                if step.accepted:
                    kept = (plan, step.outcome)
                    break
            if kept is None:
                break
            current, outcome = kept
        _, diagnoses, final_notes, _ = self.criticize(outcome)
        return Result(before, outcome, current, steps, diagnoses, final_notes,
                      time.perf_counter() - started, first_evaluations or [])

    def criticize(self, outcome: RunSummary) -> tuple[list[tuple[FlawInstance, Match, list[str]]],
                                                   list[FlawInstance], list[str], list]:
        """The rule matches of the flaws of every trace of `outcome` (each flaw instance once),
        the diagnoses (flaws no rule repairs), notes on locations merged or not, and those
        conclusions themselves (MergeEvaluation)."""
        candidates, diagnoses, notes, seen, evaluations = [], [], [], set(), []
        for trace in outcome.traces:
            places = self.runner.places(trace)
            engine = reasoner(trace, places, self.rules, self.goal_tolerance, self.step_limit)
            for instance in find_flaws(engine, self.rules):
                if instance.key in seen:
                    _retry_unmatched(candidates, engine, instance)
                    continue
                seen.add(instance.key)
                rules = self.rules.rules_for(instance.flaw.name)
                if not rules:
                    diagnoses.append(instance)
                for rule in rules:
                    candidates.append((instance, apply_rule(engine, rule, instance), []))
            for evaluation in places.evaluations if places is not None else []:
                if evaluation.describe() not in notes:
                    notes.append(evaluation.describe())
                    evaluations.append(evaluation)
        return candidates, diagnoses, notes, evaluations


def _retry_unmatched(candidates: list, engine, instance: FlawInstance) -> None:
    """A flaw seen in an earlier trace whose input schema did not match there (a task of it
    failed before its location was asked for) is matched again on this trace."""
    for i, (seen_instance, match, note) in enumerate(candidates):
        if seen_instance.key == instance.key and match.why_not:
            again = apply_rule(engine, match.rule, instance)
            if not again.why_not:
                candidates[i] = (instance, again, note)


def verdict(candidate: RunSummary, current: RunSummary) -> tuple[bool, str]:
    """Whether a candidate is kept, and why, in numbers."""
    change = (candidate.duration - current.duration) / current.duration * 100 if current.duration else 0.0
    numbers = f"{candidate.summary()} ({change:+.1f} % time)"
    if candidate.better_than(current):
        return True, f"kept: {numbers}"
    if candidate.success < current.success:
        return False, f"rejected, less successful: {numbers} against {current.summary()}"
    if not any(candidate.successes):
        return False, f"rejected, failed to run: {'; '.join(sorted(set(candidate.failures)))}"
    return False, f"rejected, not faster: {numbers} against {current.summary()}"


def _plan_key(replacements: dict[Term, Term]) -> tuple:
    return tuple(sorted((to_text(k), to_text(v)) for k, v in replacements.items()))


def _rules_tried(steps: list[Step], instance: FlawInstance) -> set:
    return {s.match.rule.name for s in steps if s.match.instance.key == instance.key}

