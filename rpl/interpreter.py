"""The plan interpreter: walks plan code as s-expressions, one task per achieve, perceive,
at-location, perform and plan call, reaching the world only through process modules."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

from reasoning.unify import match
from rpl.designators import Designator, is_designator_form, to_term
from rpl.failures import PlanError, PlanFailure, is_a
from rpl.locations import ExplicitPose, LocationResolver, ResolverChain
from rpl.process import ProcessModules, pose_term, within
from rpl.program import PlanDef, Program
from rpl.sexp import NIL, List, Symbol, Term, Var, read, to_text
from rpl.tasks import Task, TaskListener, TaskTree

Env = dict[Var, Any]
Handler = Callable[["Interpreter", List, Env, "Task | None"], Any]
FORMS: dict[Symbol, Handler] = {}
NAVIGATE = read("(achieve (loc robot ?location))", "<rpl>")


def special_form(name: str) -> Callable[[Handler], Handler]:
    """Register the decorated method as the meaning of `(name ...)`."""
    def register(handler: Handler) -> Handler:
        FORMS[Symbol(name)] = handler
        return handler
    return register


@dataclass
class RunResult:
    """What became of a plan run: the task tree, the plan's value or its failure."""

    tree: TaskTree
    value: Any = None
    failure: PlanFailure | None = None

    @property
    def success(self) -> bool:
        """True if every top-level task is done."""
        return all(task.status == "done" for task in self.tree.roots)


class _Retry(Exception):
    """`(retry N)`: run the handled body again, at most N times."""

    form = "retry"

    def __init__(self, limit: int):
        self.limit = limit


class _Return(Exception):
    """`(return VALUE)`: the handled body's value is VALUE."""

    form = "return"

    def __init__(self, value: Any):
        self.value = value


class Interpreter:
    """Runs the plans of a program against process modules, building the task tree.

    Location designators are resolved by `resolver` when an at-location reaches them (least
    commitment); the robot counts as being at a pose within `tolerance` (metres, radians).
    """

    def __init__(
        self,
        program: Program,
        process_modules: ProcessModules,
        resolver: LocationResolver | None = None,
        listeners: Sequence[TaskListener] = (),
        tolerance: tuple[float, float] = (0.05, 0.1),
    ):
        self.program = program
        self.pm = process_modules
        self.resolver = resolver or ResolverChain([ExplicitPose()])
        self.tree = TaskTree(process_modules.clock, tuple(listeners))
        self.tolerance = tolerance

    def run(self, plan: str | None = None, args: Sequence[Any] = ()) -> RunResult:
        """Run plan `plan` (default: the program's first) with `args`; failures end up in the result.

        Arguments are evaluated as plan code would be: `(an object (type cup))` is a designator.
        """
        definition = self.program.plan(plan) if plan else self.program.main_plan()
        if len(args) != len(definition.params):
            raise PlanError(f"plan '{definition.name.name}' takes {len(definition.params)} "
                            f"argument(s), given {len(args)}", definition.form.span)
        result = RunResult(self.tree)
        try:
            values = [self.evaluate(arg, {}, None) for arg in args]
            result.value = self.call_plan(definition, values, definition.form, None)
        except PlanFailure as failure:
            result.failure = failure
        except RecursionError:
            depth = max(len(t.path) for t in self.tree.tasks())
            raise PlanError(f"plan '{definition.name.name}' nests tasks too deeply ({depth} levels): "
                            "does a plan or goal call itself without end?", definition.form.span) from None
        return result

    # -- tasks ---------------------------------------------------------------------------

    def run_task(self, kind: str, goal: Term, code: Term, label: Term, parent: Task | None,
                 body: Callable[[Task], Any]) -> Any:
        """Run `body` as a new task under `parent`, recording its statuses and outcome."""
        task = self.tree.create(kind, goal, code, label, parent)
        self.tree.set_status(task, "running")
        try:
            value = body(task)
        except PlanFailure as failure:
            self.tree.finish(task, error=failure.term())
            raise
        except PlanError as error:
            self.tree.finish(task, error=List((Symbol("plan-error"), str(error))))
            raise
        except (_Retry, _Return) as leave:
            self.tree.finish(task, error=List((Symbol("left-by"), Symbol(leave.form))))
            raise
        except BaseException as interruption:
            self.tree.finish(task, error=List((Symbol("interrupted"), type(interruption).__name__)))
            raise
        self.tree.finish(task, result=value)
        return value

    def call_plan(self, definition: PlanDef, args: list[Any], code: Term, parent: Task | None) -> Any:
        """Run a def-plan with its parameters bound to `args`."""
        env = dict(zip(definition.params, args))
        goal = List((definition.name, *map(to_term, args)))
        return self.run_task("plan", goal, code, definition.name, parent,
                             lambda task: self.body(definition.body, env, task))

    # -- evaluation ----------------------------------------------------------------------

    def body(self, forms: Term, env: Env, task: Task | None) -> Any:
        """Run `forms` in order; the value of the last."""
        value: Any = NIL
        for form in forms:
            value = self.execute(form, env, task)
        return value

    def execute(self, form: Term, env: Env, task: Task | None) -> Any:
        """Run a statement."""
        if isinstance(form, List) and form is not NIL and not is_designator_form(form):
            head = form[0]
            handler = FORMS.get(head)
            if handler is not None:
                return handler(self, form, env, task)
            if head in self.program.plans:
                args = [self.evaluate(form[i], env, task) for i in range(1, len(form))]
                return self.call_plan(self.program.plans[head], args, form, task)
            raise PlanError(f"unknown form '{to_text(head)}'", form.span)
        return self.evaluate(form, env, task)

    def evaluate(self, form: Term, env: Env, task: Task | None) -> Any:
        """The value of an expression: a variable, a designator, a form, or data."""
        if isinstance(form, Var):
            return self.lookup(form, env, None)
        if isinstance(form, List) and form is not NIL:
            if is_designator_form(form):
                return self.designator(form, env, task)
            if form[0] in FORMS or form[0] in self.program.plans:
                return self.execute(form, env, task)
            return self.data(form, env, task)
        return form

    def data(self, form: Term, env: Env, task: Task | None) -> Any:
        """`form` as data: variables replaced by their values, designators built."""
        if isinstance(form, Var):
            return self.lookup(form, env, None)
        if not isinstance(form, List) or form is NIL:
            return form
        if is_designator_form(form):
            return self.designator(form, env, task)
        items = [self.data(item, env, task) for item in form]
        return List(items, self.data(form.tail, env, task), form.span, form.spans)

    @staticmethod
    def lookup(var: Var, env: Env, span) -> Any:
        """The value of `var` in `env`; an unbound variable is a plan error."""
        try:
            return env[var]
        except KeyError:
            raise PlanError(f"unbound variable {to_text(var)}", span) from None

    def designator(self, form: List, env: Env, task: Task | None, kind: str | None = None) -> Designator:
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
                nested = self.designator(prop, env, task)
                properties.append((nested.kind, (nested,)))
            else:
                values = tuple(self.evaluate(v, env, task) for v in prop[1:])
                properties.append((prop[0], values))
        return Designator(form[1], tuple(properties), form[0], form.span)

    def designator_arg(self, form: Term, env: Env, task: Task | None, kind: str) -> Designator:
        """A `kind` designator written in place or held by a variable."""
        value = self.evaluate(form, env, task)
        if not (isinstance(value, Designator) and value.kind is Symbol(kind)):
            raise PlanError(f"expected a {kind} designator, found {to_text(to_term(value))}",
                            getattr(form, "span", None))
        return value

    def resolve(self, location: Designator) -> tuple[float, float, float]:
        """The pose of `location`, resolved now (and remembered on the designator)."""
        location.pose = self.resolver.resolve(location)
        return location.pose

    # -- special forms -------------------------------------------------------------------

    @special_form("achieve")
    def _achieve(self, form: List, env: Env, task: Task | None) -> Any:
        pattern = self.data(form[1], env, task)
        goal = List((form[0], to_term(pattern)))

        def achieve(t: Task) -> Any:
            for definition in self.program.goals:
                bindings = match(definition.pattern, pattern)
                if bindings is not None:
                    return self.body(definition.body, bindings, t)
            raise PlanError(f"no def-goal matches {to_text(goal)}", form.span_at(1))
        return self.run_task("achieve", goal, form, form[1], task, achieve)

    @special_form("perceive")
    def _perceive(self, form: List, env: Env, task: Task | None) -> Designator:
        obj = self.designator_arg(form[1], env, task, "object")

        def perceive(t: Task) -> Designator:
            obj.belief = self.pm.perceive(obj)
            return obj
        return self.run_task("perceive", List((form[0], obj.description())), form, form[1], task, perceive)

    @special_form("perform")
    def _perform(self, form: List, env: Env, task: Task | None) -> Any:
        action = self.designator_arg(form[1], env, task, "action")

        def perform(t: Task) -> Any:
            for _, values in action.properties:
                for v in values:
                    if isinstance(v, Designator) and v.kind is Symbol("location") and v.pose is None:
                        self.resolve(v)
            return self.pm.perform(action)
        return self.run_task("perform", List((form[0], action.description())), form, form[1], task, perform)

    @special_form("at-location")
    def _at_location(self, form: List, env: Env, task: Task | None) -> Any:
        location = self.designator_arg(form[1][0], env, task, "location")
        code = form.rest(2)
        goal = List((form[0], List((location.description(),))), code)

        def at_location(t: Task) -> Any:
            pose = self.resolve(location)
            if not within(self.pm.robot_pose(), pose, *self.tolerance):
                self._achieve(NAVIGATE, {Var("location"): pose_term(pose)}, t)
                if not within(self.pm.robot_pose(), pose, *self.tolerance):
                    raise PlanFailure("location-not-reached", f"the robot is not at {to_text(pose_term(pose))}")
            return self.body(code, env, t)
        return self.run_task("at-location", goal, form, form[1][0], task, at_location)

    @special_form("with-designators")
    def _with_designators(self, form: List, env: Env, task: Task | None) -> Any:
        inner = dict(env)
        for var, spec in form[1]:
            inner[var] = self.designator(spec, inner, task)
        return self.body(form.rest(2), inner, task)

    @special_form("let")
    def _let(self, form: List, env: Env, task: Task | None) -> Any:
        inner = dict(env)
        for var, expr in form[1]:
            inner[var] = self.evaluate(expr, inner, task)
        return self.body(form.rest(2), inner, task)

    @special_form("seq")
    def _seq(self, form: List, env: Env, task: Task | None) -> Any:
        return self.body(form.rest(1), env, task)

    @special_form("par")
    def _par(self, form: List, env: Env, task: Task | None) -> Any:
        # One simulated timeline: the branches run in written order; the first failure fails the par.
        return self.body(form.rest(1), env, task)

    @special_form("if")
    def _if(self, form: List, env: Env, task: Task | None) -> Any:
        condition = self.evaluate(form[1], env, task)
        if condition is not NIL and condition is not None and condition is not False:
            return self.execute(form[2], env, task)
        return self.execute(form[3], env, task) if len(form) > 3 else NIL

    @special_form("with-failure-handling")
    def _with_failure_handling(self, form: List, env: Env, task: Task | None) -> Any:
        retries = 0
        while True:
            try:
                return self.body(form.rest(2), env, task)
            except PlanFailure as failure:
                clause = next((c for c in form[1] if is_a(failure.kind, c[0].name)), None)
                if clause is None:
                    raise
                try:
                    self.body(clause.rest(2), {**env, clause[1]: failure.term()}, task)
                except _Retry as retry:
                    if retries >= retry.limit:
                        raise failure from None
                    retries += 1
                    continue
                except _Return as returned:
                    return returned.value
                raise failure

    @special_form("retry")
    def _retry(self, form: List, env: Env, task: Task | None) -> Any:
        raise _Retry(form[1] if len(form) > 1 else 1)

    @special_form("return")
    def _return(self, form: List, env: Env, task: Task | None) -> Any:
        raise _Return(self.evaluate(form[1], env, task) if len(form) > 1 else NIL)

    @special_form("fail")
    def _fail(self, form: List, env: Env, task: Task | None) -> Any:
        kind = self.evaluate(form[1], env, task)
        if isinstance(kind, List) and len(kind) >= 2 and isinstance(kind[0], Symbol) \
                and isinstance(kind[1], str) and len(form) == 2:
            raise PlanFailure(kind[0].name, kind[1], kind[2] if len(kind) > 2 else None)  # (fail ?e)
        if not isinstance(kind, Symbol) or kind is NIL:
            raise PlanError(f"fail needs a failure class symbol or a failure, not {to_text(to_term(kind))}",
                            form.span_at(1))
        message = self.evaluate(form[2], env, task) if len(form) > 2 else ""
        raise PlanFailure(kind.name, message if isinstance(message, str) else to_text(to_term(message)))
