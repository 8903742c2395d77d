"""The plan interpreter: walks plan code as s-expressions, one task per achieve, perceive,
at-location, perform and plan call, reaching the world only through process modules.

Evaluation is a set of generators driven by one loop (`drive`): a form that needs the value of
a sub-form yields the generator computing it and is resumed with its value (or has its
exception thrown in). Plan depth is therefore bounded by memory and by MAX_TASK_DEPTH, never by
Python's recursion limit. The meaning of each special form is in `rpl.forms`.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import GeneratorType
from typing import Any, Callable, Mapping, Sequence

from reasoning.unify import match
from rpl.designators import Designator, is_designator_form, to_term
from rpl.failures import PlanError, PlanFailure
from rpl.forms import FORMS, Computation, Env, Retry, Return
from rpl.locations import ExplicitPose, LocationResolver, Note, Resolution, ResolverChain, Unresolved
from rpl.process import ProcessModules, numbers, pose_term
from rpl.program import PlanDef, Program
from rpl.sexp import NIL, List, Symbol, Term, Var, to_text
from rpl.tasks import Task, TaskListener, TaskTree

LOCATION = Symbol("location")

MAX_TASK_DEPTH = 10_000
"""Deepest nesting of tasks a plan run may reach (a plan or goal calling itself without end
stops here with a plan error)."""


@dataclass
class RunResult:
    """What became of a plan run: the task tree, and the plan's value, its failure, or the
    plan error that stopped it (a mistake in the plan found while it ran)."""

    tree: TaskTree
    value: Any = None
    failure: PlanFailure | None = None
    error: PlanError | None = None

    @property
    def success(self) -> bool:
        """True if the run ended without failure or error and every top-level task is done."""
        return (self.failure is None and self.error is None
                and all(task.status == "done" for task in self.tree.roots))

    def why_failed(self) -> str:
        """Why the run failed, in one line (`plan error: ...`, `CLASS: message`); "" if it
        succeeded."""
        if self.error is not None:
            return f"plan error: {self.error.message}"
        if self.failure is not None:
            return self.failure.kind + (f": {self.failure.message}" if self.failure.message else "")
        return "" if self.success else "a top-level task did not finish"


def drive(root: Computation) -> Any:
    """Run generator `root` and the generators it yields, on an explicit stack; its value."""
    stack: list[Computation] = [root]
    value: Any = None
    error: BaseException | None = None
    while True:
        top = stack[-1]
        try:
            if error is None:
                child = top.send(value)
            else:
                thrown, error = error, None
                child = top.throw(thrown)
        except StopIteration as stop:
            stack.pop()
            value = stop.value
            if not stack:
                return value
            continue
        except BaseException as e:  # noqa: BLE001 (passed on to the parent generator)
            stack.pop()
            if not stack:
                raise
            error = e
            continue
        stack.append(child)
        value = None


class Interpreter:
    """Runs the plans of a program against process modules, building a task tree per run.

    Location designators are resolved by `resolver` when an at-location reaches them (least
    commitment); the robot counts as being at a pose within `tolerance` (metres, radians).
    `replacements` (task path -> code; default: the program's `replace-task-code` forms) is
    CRAM's code replacement: a task whose path has a replacement runs that code instead, a form
    of the same kind, in the same lexical environment, and keeps its path.
    """

    def __init__(
        self,
        program: Program,
        process_modules: ProcessModules,
        resolver: LocationResolver | None = None,
        listeners: Sequence[TaskListener] = (),
        tolerance: tuple[float, float] = (0.05, 0.1),
        replacements: Mapping[Term, Term] | None = None,
    ):
        self.program = program
        self.pm = process_modules
        self.resolver = resolver or ResolverChain([ExplicitPose()])
        self.listeners = tuple(listeners)
        self.tree = TaskTree(process_modules.clock, self.listeners)
        self.tolerance = tolerance
        self.replacements = dict(program.replacements if replacements is None else replacements)
        self.used_replacements: set[Term] = set()
        self.locations: dict[Term, Designator] = {}

    def run(self, plan: str | None = None, args: Sequence[Any] = ()) -> RunResult:
        """Run plan `plan` (default: the program's first) with `args` in a new task tree.

        Failures and plan errors met while the plan runs end the run and are in the result, with
        the task tree as far as it got; a plan that cannot start (unknown, wrong arguments)
        raises its PlanError.

        Arguments are evaluated as plan code would be: `(an object (type cup))` is a designator.
        """
        definition = self.program.plan(plan) if plan else self.program.main_plan()
        if len(args) != len(definition.params):
            raise PlanError(f"plan '{definition.name.name}' takes {len(definition.params)} "
                            f"argument(s), given {len(args)}", definition.form.span)
        self.tree = TaskTree(self.pm.clock, self.listeners)
        self.used_replacements = set()
        self.locations: dict[Term, Designator] = {}
        result = RunResult(self.tree)
        try:
            result.value = drive(self._main(definition, args))
        except PlanFailure as failure:
            result.failure = failure
        except PlanError as error:
            result.error = error
        return result

    def _main(self, definition: PlanDef, args: Sequence[Any]) -> Computation:
        values = []
        for arg in args:
            values.append((yield self.evaluate(arg, {}, None)))
        return (yield self.call_plan(definition, values, definition.form, None))

    # -- tasks ---------------------------------------------------------------------------

    def replaced(self, form: List, kind: str, label: Term, parent: Task | None) -> tuple[List, List | None]:
        """(the form to run, the original form or None): the replacement for the task `form`
        would create, if its path has one."""
        path = self.tree.next_path(kind, label, parent)
        replacement = self.replacements.get(path)
        if replacement is None:
            return form, None
        self.used_replacements.add(path)
        return replacement, form

    def run_task(self, kind: str, goal: Term, code: Term, label: Term, parent: Task | None,
                 body: Callable[[Task], Any], original: Term | None = None) -> Computation:
        """Run `body` as a new task under `parent`, recording its statuses and outcome.

        `body(task)` returns the task's value, or a generator that computes it; `original` is
        the plan's own code when `code` is its replacement.
        """
        if parent is not None and parent.depth + 1 >= MAX_TASK_DEPTH:
            raise PlanError(f"tasks nest deeper than {MAX_TASK_DEPTH} levels (the limit of a plan "
                            "run): does a plan or goal call itself without end?", _span(code))
        task = self.tree.create(kind, goal, code, label, parent, original)
        self.tree.set_status(task, "running")
        try:
            value = body(task)
            if isinstance(value, GeneratorType):
                value = yield value
        except PlanFailure as failure:
            self.tree.finish(task, error=failure.term())
            raise
        except PlanError as error:
            self.tree.finish(task, error=List((Symbol("plan-error"), error.message)))
            raise
        except (Retry, Return) as leave:
            self.tree.finish(task, error=List((Symbol("left-by"), Symbol(leave.form))), evaporated=True)
            raise
        except BaseException as interruption:
            self.tree.finish(task, error=List((Symbol("interrupted"), type(interruption).__name__)))
            raise
        self.tree.finish(task, result=value)
        return value

    def call_plan(self, definition: PlanDef, args: list[Any], code: Term, parent: Task | None) -> Computation:
        """Run a def-plan with its parameters bound to `args`."""
        env = dict(zip(definition.params, args))
        goal = List((definition.name, *map(to_term, args)))
        return self.run_task("plan", goal, code, definition.name, parent,
                             lambda task: self.body(definition.body, env, task))

    def goal_for(self, pattern: Term) -> tuple[Term, Env] | None:
        """The body of the program's first def-goal whose pattern matches `pattern`, and the
        bindings of the match; None if no def-goal matches."""
        for definition in self.program.goals:
            bindings = match(definition.pattern, pattern)
            if bindings is not None:
                return definition.body, bindings
        return None

    # -- evaluation ----------------------------------------------------------------------

    def body(self, forms: Term, env: Env, task: Task | None) -> Computation:
        """Run `forms` in order; the value of the last."""
        value: Any = NIL
        for form in forms:
            value = yield self.execute(form, env, task)
        return value

    def execute(self, form: Term, env: Env, task: Task | None) -> Computation:
        """Run a statement."""
        if isinstance(form, List) and form is not NIL and not is_designator_form(form):
            head = form[0]
            special = FORMS.get(head)
            if special is not None:
                value = special.run(self, form, env, task)
                return (yield value) if isinstance(value, GeneratorType) else value
            if head in self.program.plans:
                args = []
                for i in range(1, len(form)):
                    args.append((yield self.evaluate(form[i], env, task)))
                return (yield self.call_plan(self.program.plans[head], args, form, task))
            raise PlanError(f"unknown form '{to_text(head)}'", form.span)
        return (yield self.evaluate(form, env, task))

    def evaluate(self, form: Term, env: Env, task: Task | None) -> Computation:
        """The value of an expression: a variable, a designator, a form, or data."""
        if isinstance(form, Var):
            return self.lookup(form, env, None)
        if isinstance(form, List) and form is not NIL:
            if is_designator_form(form):
                return (yield self.designator(form, env, task))
            if form[0] in FORMS or form[0] in self.program.plans:
                return (yield self.execute(form, env, task))
            return (yield self.data(form, env, task))
        return form

    def data(self, form: Term, env: Env, task: Task | None) -> Computation:
        """`form` as data: variables replaced by their values, designators built."""
        if isinstance(form, Var):
            return self.lookup(form, env, None)
        if not isinstance(form, List) or form is NIL:
            return form
        if is_designator_form(form):
            return (yield self.designator(form, env, task))
        items = []
        for item in form:
            items.append(item if _is_constant(item) else (yield self.data(item, env, task)))
        tail = form.tail if _is_constant(form.tail) else (yield self.data(form.tail, env, task))
        return List(items, tail, form.span, form.spans)

    @staticmethod
    def lookup(var: Var, env: Env, span) -> Any:
        """The value of `var` in `env`; an unbound variable is a plan error."""
        try:
            return env[var]
        except KeyError:
            raise PlanError(f"unbound variable {to_text(var)}", span) from None

    def designator(self, form: List, env: Env, task: Task | None, kind: str | None = None) -> Computation:
        """The designator `(a|an|the KIND PROPERTY...)` describes, in `env`."""
        if kind is not None and form[1] is not Symbol(kind):
            raise PlanError(f"expected a {kind} designator, found {to_text(form)}", form.span)
        if len(form) == 3 and isinstance(form[2], Var):
            value = self.lookup(form[2], env, form.span_at(2))
            if not (isinstance(value, Designator) and value.kind is form[1]):
                raise PlanError(f"{to_text(form[2])} does not hold {form[1].name} designator", form.span_at(2))
            return value
        properties = []
        for prop in form[2:]:
            if is_designator_form(prop):
                nested = yield self.designator(prop, env, task)
                properties.append((nested.kind, (nested,)))
            else:
                values = []
                for v in prop[1:]:
                    values.append((yield self.evaluate(v, env, task)))
                properties.append((prop[0], tuple(values)))
        designator = Designator(form[1], tuple(properties), form[0], form.span)
        if designator.kind is LOCATION:  # one location per description in a run
            return self.locations.setdefault(designator.description(), designator)
        return designator

    def designator_arg(self, form: Term, env: Env, task: Task | None, kind: str) -> Computation:
        """A `kind` designator written in place or held by a variable."""
        value = yield self.evaluate(form, env, task)
        if not (isinstance(value, Designator) and value.kind is Symbol(kind)):
            raise PlanError(f"expected a {kind} designator, found {to_text(to_term(value))}",
                            _span(form))
        return value

    def resolve(self, location: Designator, task: Task) -> Resolution:
        """The resolution of `location` now, for `task` (its pose remembered on the designator,
        recorded as the event `(location-resolved TASK POSE P STRATEGY)`, after the events of
        the strategies' notes, `(KIND TASK OBJECT REASON)`)."""
        try:
            resolution: Resolution = self.resolver.resolve(location, self.pm)
        except Unresolved as e:
            self.record_notes(task, e.notes)
            raise
        self.record_notes(task, resolution.notes)
        location.pose = resolution.pose
        p = Symbol("unknown") if resolution.probability is None else numbers([resolution.probability])[0]
        self.tree.event(task, List((Symbol("location-resolved"), task.id, pose_term(resolution.pose), p,
                                    Symbol(resolution.strategy or "unknown"))))
        return resolution


    def record_notes(self, task: Task, notes: Sequence[Note]) -> None:
        """Record what the location strategies said, e.g. `(arplace-unavailable TASK OBJECT REASON)`."""
        for n in notes:
            self.tree.event(task, List((Symbol(n.kind), task.id, Symbol(n.obj), Symbol(n.reason))))


def _is_constant(term: Term) -> bool:
    """True for an atom that evaluates to itself as data (not a variable, not a list)."""
    return not isinstance(term, (Var, List)) or term is NIL


def _span(term: Term):
    return term.span if isinstance(term, List) else None
