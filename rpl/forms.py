"""The special forms of the plan language: one table of name, usage, shape and meaning.

Each entry says how the form is written (`usage`), what its parts are (`shape`: checks the
form's structure and tells the static checker which part is a statement, a value, a
designator...), and what it does (`run`: a generator the interpreter drives; it yields the
sub-computations it needs, as `value = yield interp.evaluate(x, env, task)`, so that plan depth
never becomes Python recursion). `rpl check` and the interpreter both read this one table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Generator, Protocol

from rpl.designators import Designator, to_term
from rpl.failures import PlanError, PlanFailure, is_a
from rpl.locations import Resolution
from rpl.process import ProcessModules, numbers, pose_term, within
from rpl.sexp import NIL, List, Span, Symbol, Term, Var, read, to_text
from rpl.tasks import Task, TaskTree

Env = dict[Var, Any]
"""Variable bindings: the lexical environment plan code runs in."""
Computation = Generator[Any, Any, Any]
"""A computation the interpreter drives: it yields the sub-computations whose values it needs."""


class Evaluator(Protocol):
    """What the meaning of a form asks of the interpreter running it (`rpl.interpreter`)."""

    pm: ProcessModules
    tree: TaskTree
    tolerance: tuple[float, float]

    def replaced(self, form: List, kind: str, label: Term, parent: Task | None) -> tuple[List, List | None]:
        """The form to run and the original form (None unless the task's code is replaced)."""

    def run_task(self, kind: str, goal: Term, code: Term, label: Term, parent: Task | None,
                 body: Callable[[Task], Any], original: Term | None = None) -> Computation:
        """Run `body` as a new task under `parent`."""

    def goal_for(self, pattern: Term) -> tuple[Term, Env] | None:
        """The body of the first def-goal matching `pattern`, and the bindings of the match."""

    def body(self, forms: Term, env: Env, task: Task | None) -> Computation:
        """Run `forms` in order; the value of the last."""

    def execute(self, form: Term, env: Env, task: Task | None) -> Computation:
        """Run a statement."""

    def evaluate(self, form: Term, env: Env, task: Task | None) -> Computation:
        """The value of an expression."""

    def data(self, form: Term, env: Env, task: Task | None) -> Computation:
        """`form` as data: variables replaced by their values, designators built."""

    def designator(self, form: List, env: Env, task: Task | None, kind: str | None = None) -> Computation:
        """The designator a designator form describes."""

    def designator_arg(self, form: Term, env: Env, task: Task | None, kind: str) -> Computation:
        """A `kind` designator written in place or held by a variable."""

    def resolve(self, location: Designator, task: Task) -> Resolution:
        """The resolution of `location` now, for `task`."""


Run = Callable[[Evaluator, List, Env, Task | None], Any]
"""A form's meaning: a generator the interpreter drives, or a plain function for forms that
need no sub-computation."""
NAVIGATE = read("(achieve (loc robot ?location))", "<rpl>")
APPROACH = read("(perform (an action (type navigate) (goal ?location) (stop-before ?distance)))", "<rpl>")
LOOK_FROM = 3.0
"""An at-location whose place is farther than this (m) stops on the way to look again."""
LOOK_AHEAD = 1.0
"""How far (m of path) before the place the robot stops to look at the location's objects."""
REDIRECT_TOLERANCE = 0.10
"""A place that moved by more than this (m) when resolved again redirects the navigation."""


class ShapeError(PlanError):
    """A special form written in the wrong shape: what is wrong, and the usage line."""


@dataclass(frozen=True)
class Part:
    """One part of a special form and how the checker treats it.

    `role`: `statement` (run for its effect), `value` (its value is used), `pattern` (a goal
    pattern for achieve), `designator` (a designator of `kind`, or a variable holding one),
    `designator-form` (a designator written out), `failure-class` (a class a handler catches).
    `binds`: variables bound around this part; `in_handler`: the part is in a failure handler.
    """

    role: str
    term: Term
    span: Span | None
    kind: str | None = None
    binds: tuple[Var, ...] = ()
    in_handler: bool = False


@dataclass(frozen=True)
class SpecialForm:
    """A special form: name, usage line, argument counts, shape check and meaning."""

    name: str
    usage: str
    arity: tuple[int, int | None]
    shape: Callable[[List], list[Part]]
    run: Run
    needs_handler: bool = False

    def parts(self, form: List) -> list[Part]:
        """The parts of `form`, or a ShapeError naming what is wrong."""
        n = len(form) - 1
        low, high = self.arity
        if n < low:
            raise ShapeError(f"{self.name} is missing {'an argument' if low - n == 1 else 'arguments'}: "
                             f"{self.usage}", form.span)
        if high is not None and n > high:
            raise ShapeError(f"{self.name} has too many arguments: {self.usage}", form.span)
        return self.shape(form)


FORMS: dict[Symbol, SpecialForm] = {}


def special_form(usage: str, arity: tuple[int, int | None], shape: Callable[[List], list[Part]],
                 needs_handler: bool = False) -> Callable[[Run], Run]:
    """Register the decorated generator as the meaning of the form `usage` shows."""
    name = usage[1:].split()[0].rstrip(")")

    def register(run: Run) -> Run:
        FORMS[Symbol(name)] = SpecialForm(name, usage, arity, shape, run, needs_handler)
        return run
    return register


def _parts(form: List, start: int, role: str = "statement", binds: tuple[Var, ...] = (),
           in_handler: bool = False) -> list[Part]:
    return [Part(role, form[i], form.span_at(i), binds=binds, in_handler=in_handler)
            for i in range(start, len(form))]


# -- shapes ----------------------------------------------------------------------------------

def _achieve_shape(form: List) -> list[Part]:
    pattern = form[1]
    if isinstance(pattern, Var):
        return [Part("value", pattern, form.span_at(1))]
    if not (isinstance(pattern, List) and pattern is not NIL and isinstance(pattern[0], Symbol)):
        raise ShapeError("achieve needs a goal pattern such as (entity-picked-up ?obj), "
                         f"not {to_text(pattern)}", form.span_at(1))
    return [Part("pattern", pattern, form.span_at(1))]


def _designator_shape(kind: str) -> Callable[[List], list[Part]]:
    def shape(form: List) -> list[Part]:
        return [Part("designator", form[1], form.span_at(1), kind)]
    return shape


def _at_location_shape(form: List) -> list[Part]:
    loc = form[1]
    if not (isinstance(loc, List) and len(loc) == 1 and loc.is_proper):
        raise ShapeError("at-location needs its location in parentheses: "
                         "(at-location (LOCATION-DESIGNATOR) BODY...)", form.span_at(1))
    return [Part("designator", loc[0], loc.span_at(0), "location"), *_parts(form, 2)]


def _bindings_shape(role: str) -> Callable[[List], list[Part]]:
    def shape(form: List) -> list[Part]:
        bindings = form[1]
        usage = FORMS[form[0]].usage
        if not isinstance(bindings, List) or not bindings.is_proper:
            raise ShapeError(f"{form[0].name} needs a list of bindings: {usage}", form.span_at(1))
        parts, bound = [], ()
        for i, b in enumerate(bindings):
            if not (isinstance(b, List) and len(b) == 2 and b.is_proper and isinstance(b[0], Var)
                    and not b[0].is_anonymous):
                raise ShapeError(f"a binding is (?VAR VALUE), not {to_text(b)}", bindings.span_at(i))
            parts.append(Part(role, b[1], b.span_at(1), binds=bound))
            bound += (b[0],)
        return parts + _parts(form, 2, binds=bound)
    return shape


def _body_shape(form: List) -> list[Part]:
    return _parts(form, 1)


def _if_shape(form: List) -> list[Part]:
    return [Part("value", form[1], form.span_at(1)), *_parts(form, 2)]


def _handling_shape(form: List) -> list[Part]:
    clauses = form[1]
    if not isinstance(clauses, List) or not clauses.is_proper:
        raise ShapeError("with-failure-handling needs a list of handlers: "
                         "((FAILURE ?e HANDLER...)...)", form.span_at(1))
    parts = []
    for i, clause in enumerate(clauses):
        if not (isinstance(clause, List) and len(clause) >= 2 and clause.is_proper
                and isinstance(clause[0], Symbol) and clause[0] is not NIL
                and isinstance(clause[1], Var)):
            raise ShapeError(f"a handler is (FAILURE-CLASS ?e HANDLER...), not {to_text(clause)}",
                             clauses.span_at(i))
        parts.append(Part("failure-class", clause[0], clause.span_at(0)))
        parts += _parts(clause, 2, binds=(clause[1],), in_handler=True)
    return parts + _parts(form, 2)


def _retry_shape(form: List) -> list[Part]:
    if len(form) == 2 and not (type(form[1]) is int and form[1] > 0):
        raise ShapeError(f"retry takes a positive number of retries, not {to_text(form[1])}",
                         form.span_at(1))
    return []


def _return_shape(form: List) -> list[Part]:
    return [Part("value", form[1], form.span_at(1))] if len(form) == 2 else []


def _fail_shape(form: List) -> list[Part]:
    if not isinstance(form[1], (Symbol, Var)) or form[1] is NIL:
        raise ShapeError(f"fail needs a failure class symbol, not {to_text(form[1])}", form.span_at(1))
    return [Part("value", form[i], form.span_at(i)) for i in range(1, len(form))
            if not isinstance(form[i], Symbol)]


# -- meanings ----------------------------------------------------------------------------------

class Retry(Exception):
    """`(retry N)`: run the handled body again, at most N times."""

    form = "retry"

    def __init__(self, limit: int):
        self.limit = limit


class Return(Exception):
    """`(return VALUE)`: the handled body's value is VALUE."""

    form = "return"

    def __init__(self, value: Any):
        self.value = value


@special_form("(achieve GOAL-PATTERN)", (1, 1), _achieve_shape)
def achieve(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(achieve PATTERN)`: run the first def-goal whose pattern unifies with PATTERN."""
    label = form[1]
    form, original = interp.replaced(form, "achieve", label, task)
    _, pattern_code = form
    pattern = yield interp.data(pattern_code, env, task)
    goal = List((form[0], to_term(pattern)))

    def body(t: Task):
        found = interp.goal_for(pattern)
        if found is None:
            raise PlanError(f"no def-goal matches {to_text(goal)}", form.span_at(1))
        return (yield interp.body(*found, t))
    return (yield interp.run_task("achieve", goal, form, label, task, body, original))


@special_form("(perceive OBJECT-DESIGNATOR)", (1, 1), _designator_shape("object"))
def perceive(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(perceive OBJECT)`: find the object; its designator now carries the belief."""
    label = form[1]
    form, original = interp.replaced(form, "perceive", label, task)
    _, obj_code = form
    obj = yield interp.designator_arg(obj_code, env, task, "object")

    def body(t: Task):
        obj.belief = interp.pm.perceive(obj)
        return obj
    goal = List((form[0], obj.description()))
    return (yield interp.run_task("perceive", goal, form, label, task, body, original))


@special_form("(perform ACTION-DESIGNATOR)", (1, 1), _designator_shape("action"))
def perform(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(perform ACTION)`: run a primitive action through the process modules."""
    label = form[1]
    form, original = interp.replaced(form, "perform", label, task)
    _, action_code = form
    action = yield interp.designator_arg(action_code, env, task, "action")

    def body(t: Task):
        for _, values in action.properties:
            for v in values:
                if isinstance(v, Designator) and v.kind is Symbol("location") and v.pose is None:
                    interp.resolve(v, t)
        return interp.pm.perform(action)
    goal = List((form[0], action.description()))
    return (yield interp.run_task("perform", goal, form, label, task, body, original))


@special_form("(at-location (LOCATION-DESIGNATOR) BODY...)", (1, None), _at_location_shape)
def at_location(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(at-location (LOCATION) BODY...)`: resolve LOCATION now, go there unless the robot is
    there already, run BODY there. A robot standing where the same location was resolved to
    before stays (one location designator for two tasks: Plan B's merged place)."""
    (label,) = form[1]
    form, original = interp.replaced(form, "at-location", label, task)
    (location_code,) = form[1]
    location = yield interp.designator_arg(location_code, env, task, "location")
    code = form.rest(2)
    goal = List((form[0], List((location.description(),))), code)

    def body(t: Task):
        if location.pose is not None and within(interp.pm.robot_pose(), location.pose, *interp.tolerance):
            return (yield interp.body(code, env, t))  # where this location was resolved before
        for obj in unseen_objects(interp, location):
            yield look_at(interp, obj, t)
        pose = interp.resolve(location, t).pose
        if location_objects(location) and _distance(interp.pm.robot_pose(), pose) > LOOK_FROM:
            pose = yield approach_and_look(interp, location, pose, t)
        if not within(interp.pm.robot_pose(), pose, *interp.tolerance):
            yield achieve(interp, NAVIGATE, {Var("location"): pose_term(pose)}, t)
            if not within(interp.pm.robot_pose(), pose, *interp.tolerance):
                raise PlanFailure("location-not-reached", f"the robot is not at {to_text(pose_term(pose))}")
        return (yield interp.body(code, env, t))
    return (yield interp.run_task("at-location", goal, form, label, task, body, original))


def location_objects(location: Designator) -> list[Designator]:
    """The object designators a location names."""
    return [o for o in location.get_all("object") if isinstance(o, Designator)]


def _distance(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def approach_and_look(interp: Evaluator, location: Designator, pose, task: Task):
    """Least commitment on the way: drive until LOOK_AHEAD before the place, look at the
    location's objects again (closer, so better), resolve the location again, and if its place
    moved by more than REDIRECT_TOLERANCE record `(location-redirected TASK FROM TO P)`. The
    place to go to now."""
    held = set(interp.pm.holding().values())
    yield perform(interp, APPROACH, {Var("location"): pose_term(pose), Var("distance"): LOOK_AHEAD}, task)
    for obj in location_objects(location):
        if obj.name not in held:
            yield look_at(interp, obj, task)
    resolution = interp.resolve(location, task)
    if _distance(resolution.pose, pose) > REDIRECT_TOLERANCE:
        p = Symbol("unknown") if resolution.probability is None else numbers([resolution.probability])[0]
        interp.tree.event(task, List((Symbol("location-redirected"), task.id, pose_term(pose),
                                      pose_term(resolution.pose), p)))
    return resolution.pose


def unseen_objects(interp: Evaluator, location: Designator) -> list[Designator]:
    """The object designators of a location the robot has no belief about yet."""
    return [o for o in location_objects(location) if interp.pm.known_belief(o) is None]


def look_at(interp: Evaluator, obj: Designator, parent: Task):
    """A perceive task for an object a location needs and the robot has not seen yet."""
    def body(t: Task):
        obj.belief = interp.pm.perceive(obj)
        return obj
    goal = List((Symbol("perceive"), obj.description()))
    return interp.run_task("perceive", goal, goal, obj.description(), parent, body)


@special_form("(with-designators ((?VAR DESIGNATOR)...) BODY...)", (1, None),
              _bindings_shape("designator-form"))
def with_designators(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(with-designators ((?VAR DESIGNATOR)...) BODY...)`: bind designators, run BODY."""
    inner = dict(env)
    for var, spec in form[1]:
        inner[var] = yield interp.designator(spec, inner, task)
    return (yield interp.body(form.rest(2), inner, task))


@special_form("(let ((?VAR VALUE)...) BODY...)", (1, None), _bindings_shape("value"))
def let(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(let ((?VAR VALUE)...) BODY...)`: bind values in order (as Lisp's let*), run BODY."""
    inner = dict(env)
    for var, expr in form[1]:
        inner[var] = yield interp.evaluate(expr, inner, task)
    return (yield interp.body(form.rest(2), inner, task))


@special_form("(seq FORM...)", (0, None), _body_shape)
def seq(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(seq FORM...)`: run the forms in order; the value of the last."""
    return (yield interp.body(form.rest(1), env, task))


@special_form("(par FORM...)", (0, None), _body_shape)
def par(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(par FORM...)`: the branches in written order (a run has one timeline); the first
    failure fails the par."""
    return (yield interp.body(form.rest(1), env, task))


@special_form("(if CONDITION THEN [ELSE])", (2, 3), _if_shape)
def if_(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(if CONDITION THEN [ELSE])`: THEN unless CONDITION's value is false (`()`)."""
    _, condition, then, *otherwise = form
    value = yield interp.evaluate(condition, env, task)
    if value is not NIL and value is not None and value is not False:
        return (yield interp.execute(then, env, task))
    return (yield interp.execute(otherwise[0], env, task)) if otherwise else NIL


@special_form("(with-failure-handling ((FAILURE ?e HANDLER...)...) BODY...)", (1, None),
              _handling_shape)
def with_failure_handling(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(with-failure-handling ((CLASS ?e HANDLER...)...) BODY...)`: run BODY; a failure of
    CLASS or below runs its HANDLER, which may retry the body or return a value."""
    clauses, body = form[1], form.rest(2)
    retries = 0
    while True:
        try:
            return (yield interp.body(body, env, task))
        except PlanFailure as failure:
            clause = next((c for c in clauses if is_a(failure.kind, c[0].name)), None)
            if clause is None:
                raise
            _, var, *_ = clause
            try:
                yield interp.body(clause.rest(2), {**env, var: failure.term()}, task)
            except Retry as retry:
                if retries >= retry.limit:
                    raise failure from None
                retries += 1
                continue
            except Return as returned:
                return returned.value
            raise failure


@special_form("(retry [MAX-RETRIES])", (0, 1), _retry_shape, needs_handler=True)
def retry(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(retry [N])`: run the handled body again, at most N times in all (default 1)."""
    raise Retry(form[1] if len(form) > 1 else 1)


@special_form("(return [VALUE])", (0, 1), _return_shape, needs_handler=True)
def return_(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(return [VALUE])`: leave the handled body with VALUE (default `()`)."""
    value = (yield interp.evaluate(form[1], env, task)) if len(form) > 1 else NIL
    raise Return(value)


@special_form("(fail FAILURE-CLASS [MESSAGE])", (1, 2), _fail_shape)
def fail(interp: Evaluator, form: List, env: Env, task: Task | None):
    """`(fail CLASS ["message"])`, or `(fail ?e)` to raise a caught failure again."""
    _, class_code, *message_code = form
    kind = yield interp.evaluate(class_code, env, task)
    if isinstance(kind, List) and len(kind) >= 2 and isinstance(kind[0], Symbol) \
            and isinstance(kind[1], str) and not message_code:
        raise PlanFailure(kind[0].name, kind[1], kind[2] if len(kind) > 2 else None)
    if not isinstance(kind, Symbol) or kind is NIL:
        raise PlanError(f"fail needs a failure class symbol or a failure, not {to_text(to_term(kind))}",
                        form.span_at(1))
    message = (yield interp.evaluate(message_code[0], env, task)) if message_code else ""
    raise PlanFailure(kind.name, message if isinstance(message, str) else to_text(to_term(message)))

