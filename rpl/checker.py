"""Static checks of plan files: every mistake found before the plan runs, each with its span.

The checker reads the shapes of the special forms from `rpl.forms` (the interpreter's own
table) and walks plan code with an explicit work list, so code may nest as deep as memory
allows. Variables must be bound where they are used, designators must be well formed,
achieves must match some def-goal, handlers must catch failure classes that exist.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from reasoning.unify import from_sexp, unify
from rpl.designators import KINDS, is_designator_form
from rpl.failures import PARENTS
from rpl.forms import FORMS, Part, ShapeError
from rpl.library import library_forms
from rpl.process import ACTIONS
from rpl.sexp import NIL, InputError, List, Span, Symbol, Term, Var, to_text

DEF_PLAN, DEF_GOAL, ACHIEVE, FAIL, POSE, REPLACE = (
    Symbol(n) for n in ("def-plan", "def-goal", "achieve", "fail", "pose", "replace-task-code"))
OWN_HEADS = frozenset({DEF_PLAN, DEF_GOAL, REPLACE})
TASK_FORMS = ("achieve", "perceive", "perform", "at-location")
"""The special forms that make a task (and so may have a replacement), besides plan calls."""


@dataclass(frozen=True)
class Scope:
    """What a form may refer to: the variables bound around it, and whether it is in a handler."""

    bound: frozenset[Var] = frozenset()
    in_handler: bool = False

    def enter(self, part: Part) -> "Scope":
        """The scope of `part` of a special form checked in this scope."""
        bound = self.bound | {v for v in part.binds if not v.is_anonymous}
        return Scope(bound, self.in_handler or part.in_handler)


@dataclass(frozen=True)
class Job:
    """One piece of code to check: its role, the term, where it is, its scope."""

    role: str
    term: Term
    span: Span | None
    scope: Scope
    kind: str | None = None
    who: str = ""


@dataclass
class Checker:
    """Collects the errors of a set of plan files checked together."""

    plans: dict[Symbol, tuple[int, Span | None]] = field(default_factory=dict)
    goal_patterns: list[Term] = field(default_factory=list)
    replacements: list[tuple[List, Span | None]] = field(default_factory=list)
    labels: set[tuple[str, Term]] = field(default_factory=set)
    failure_classes: set[str] = field(default_factory=lambda: {"plan-failure", *PARENTS})
    errors: list[InputError] = field(default_factory=list)

    def error(self, message: str, span: Span | None) -> None:
        """Record one error."""
        self.errors.append(InputError(message, span))

    # -- top level -----------------------------------------------------------------------

    def collect(self, forms: List) -> None:
        """First pass: plan names and arities, goal patterns, failure classes that are raised."""
        for i, form in enumerate(forms):
            if not (isinstance(form, List) and form is not NIL and isinstance(form[0], Symbol)
                    and form[0] in OWN_HEADS):
                continue
            if not form.is_proper:
                self.error(f"a {form[0].name} form cannot have a dotted tail", forms.span_at(i))
            elif form[0] is DEF_PLAN:
                self.collect_plan(form)
            elif form[0] is DEF_GOAL:
                self.collect_goal(form)
            else:
                self.replacements.append((form, forms.span_at(i)))
            self.failure_classes |= raised_classes(form)
            self.labels |= task_labels(form if form[0] is not REPLACE else form.rest(2))

    def collect_plan(self, form: List) -> None:
        """Note a def-plan's name and arity, or its shape errors."""
        usage = "(def-plan NAME (?PARAM...) BODY...)"
        if len(form) < 3:
            return self.error(f"def-plan needs a name and a parameter list: {usage}", form.span)
        name, params = form[1], form[2]
        if isinstance(name, Var):
            return self.error(f"a plan name must be a symbol, not the variable {to_text(name)}", form.span_at(1))
        if not isinstance(name, Symbol):
            what = "a list" if isinstance(name, List) else to_text(name)
            return self.error(f"a plan name must be a symbol, not {what}", form.span_at(1))
        if name in FORMS or name in OWN_HEADS:
            return self.error(f"'{to_text(name)}' is a special form and cannot name a plan", form.span_at(1))
        if name in self.plans:
            return self.error(f"plan '{to_text(name)}' is already defined at {self.plans[name][1]}",
                              form.span_at(1))
        if not isinstance(params, List) or not params.is_proper:
            return self.error(f"def-plan needs a parameter list after the name: {usage}", form.span_at(2))
        for j, p in enumerate(params):
            if not isinstance(p, Var) or p.is_anonymous:
                return self.error(f"a plan parameter must be a variable such as ?x, not {to_text(p)}",
                                  params.span_at(j))
            if p in params[:j]:
                return self.error(f"parameter {to_text(p)} appears twice", params.span_at(j))
        self.plans[name] = (len(params), form.span)

    def collect_goal(self, form: List) -> None:
        """Note a def-goal's pattern, or its shape errors."""
        head = form[1] if len(form) > 1 else None
        if not (isinstance(head, List) and len(head) == 2 and head[0] is ACHIEVE and head.is_proper):
            return self.error("def-goal needs (achieve PATTERN) first: (def-goal (achieve PATTERN) BODY...)",
                              form.span_at(1) if len(form) > 1 else form.span)
        pattern = head[1]
        if not (isinstance(pattern, List) and pattern is not NIL and isinstance(pattern[0], Symbol)):
            return self.error("a goal pattern is a list that starts with a symbol, such as "
                              "(entity-picked-up ?obj)", head.span_at(1))
        self.goal_patterns.append(pattern)

    def check_replacement(self, form: List, span: Span | None) -> None:
        """`(replace-task-code PATH CODE)`: a path the program can have, code of the task's kind."""
        usage = "(replace-task-code PATH CODE)"
        if len(form) != 3:
            return self.error(f"replace-task-code takes a task path and code: {usage}", span)
        _, path, code = form
        parts = list(path) if isinstance(path, List) and path.is_proper else []
        if not parts or not all(isinstance(p, List) and len(p) == 3 and p.is_proper and isinstance(p[0], Symbol)
                                and type(p[2]) is int and p[2] > 0 for p in parts):
            return self.error("a task path is a list of parts (KIND LABEL N), innermost first, such as "
                              "((at-location (a location ...) 1) (achieve (goal ...) 1) (plan main 1))",
                              form.span_at(1))
        root = parts[-1]
        if root[0] is not Symbol("plan") or root[1] not in self.plans:
            return self.error(f"the outermost part of a task path names a plan of the program, "
                              f"not {to_text(root)}", path.span_at(len(parts) - 1))
        for i, part in enumerate(parts[:-1]):
            kind = part[0].name
            if kind == "plan":
                known = part[1] in self.plans
            else:
                known = (kind, part[1]) in self.labels
            if not known:
                return self.error(f"no task of the program has the path part {to_text(part)}",
                                  path.span_at(i))
        kind = parts[0][0].name
        if kind not in TASK_FORMS:
            return self.error(f"only {', '.join(TASK_FORMS)} tasks can have their code replaced, "
                              f"not {article(kind)} {kind} task", path.span_at(0))
        if not (isinstance(code, List) and code is not NIL and code[0] is Symbol(kind)):
            return self.error(f"the code replacing {article(kind)} {kind} task is a ({kind} ...) form, not "
                              f"{to_text(code)}", form.span_at(2))
        self.run(List((form[0], code), None, form.span, (form.span_at(0), form.span_at(2))), 1,
                 Scope(frozenset(variables(code))))

    def check(self, forms: List) -> None:
        """Second pass: the bodies of the well-formed plans and goals of `forms`."""
        for form in forms:
            if not (isinstance(form, List) and form is not NIL and isinstance(form[0], Symbol)
                    and form[0] in OWN_HEADS and form.is_proper):
                continue
            if form[0] is DEF_PLAN and len(form) >= 3 and form[1] in self.plans \
                    and self.plans[form[1]][1] is form.span:
                self.run(form, 3, Scope(frozenset(form[2])))
            elif form[0] is DEF_GOAL and len(form) > 1 and isinstance(form[1], List) \
                    and len(form[1]) == 2 and isinstance(form[1][1], List) and form[1][1] is not NIL:
                bound = frozenset(v for v in variables(form[1][1]) if not v.is_anonymous)
                self.run(form, 2, Scope(bound))

    def run(self, form: List, start: int, scope: Scope) -> None:
        """Check the statements of `form` from item `start` on, and everything inside them."""
        stack = [Job("statement", form[i], form.span_at(i), scope)
                 for i in range(len(form) - 1, start - 1, -1)]
        while stack:
            job = stack.pop()
            stack.extend(reversed(getattr(self, "_" + job.role.replace("-", "_"))(job)))

    # -- roles: each checks one job and returns the jobs inside it ---------------------------

    def _statement(self, job: Job) -> list[Job]:
        form, scope = job.term, job.scope
        if not isinstance(form, List) or form is NIL:
            return [Job("value", form, job.span, scope)]
        if not form.is_proper:
            self.error("a form cannot have a dotted tail", form.span)
            return []
        if is_designator_form(form):
            return [Job("designator-form", form, form.span, scope)]
        head = form[0]
        if not isinstance(head, Symbol):
            self.error(f"a form starts with a symbol, not {to_text(head)}", form.span)
            return []
        special = FORMS.get(head)
        if special is not None:
            if special.needs_handler and not scope.in_handler:
                self.error(f"{special.name} is only allowed in a with-failure-handling handler", form.span)
                return []
            try:
                parts = special.parts(form)
            except ShapeError as e:
                self.errors.append(e)
                return []
            return [Job(p.role, p.term, p.span, scope.enter(p), p.kind, special.name) for p in parts]
        if head in self.plans:
            arity = self.plans[head][0]
            if len(form) - 1 != arity:
                self.error(f"plan '{to_text(head)}' takes {arity} argument(s), given {len(form) - 1}",
                           form.span)
            return [Job("value", form[i], form.span_at(i), scope) for i in range(1, len(form))]
        self.error(f"unknown form '{to_text(head)}'", form.span)
        return []

    def _value(self, job: Job) -> list[Job]:
        form = job.term
        if isinstance(form, Var):
            if form.is_anonymous:
                self.error("?_ stands for nothing and cannot be used as a value", job.span)
            elif form not in job.scope.bound:
                self.error(f"unbound variable {to_text(form)}", job.span)
            return []
        if not isinstance(form, List) or form is NIL:
            return []
        if is_designator_form(form):
            return [Job("designator-form", form, form.span, job.scope)]
        if isinstance(form[0], Symbol) and (form[0] in FORMS or form[0] in self.plans):
            return [Job("statement", form, form.span, job.scope)]
        return [Job("data", form, form.span, job.scope)]

    def _data(self, job: Job) -> list[Job]:
        form, scope = job.term, job.scope
        jobs = []
        for i, item in enumerate(form):
            if isinstance(item, List) and item is not NIL:
                role = "designator-form" if is_designator_form(item) else "data"
                jobs.append(Job(role, item, item.span, scope))
            else:
                jobs.append(Job("value", item, form.span_at(i), scope))
        if form.tail is not NIL:
            jobs.append(Job("value", form.tail, form.span, scope))
        return jobs

    def _pattern(self, job: Job) -> list[Job]:
        if not self.matches_some_goal(job.term):
            self.error(f"no def-goal matches (achieve {to_text(job.term)})", job.span)
        return [Job("data", job.term, job.span, job.scope)]

    def _designator(self, job: Job) -> list[Job]:
        arg = job.term
        if isinstance(arg, List) and is_designator_form(arg):
            return [Job("designator-form", arg, arg.span, job.scope, job.kind)]
        if isinstance(arg, Var):
            return [Job("value", arg, job.span, job.scope)]
        self.error(f"{job.who} needs {article(job.kind)} {job.kind} designator or a variable, "
                   f"not {to_text(arg)}", job.span)
        return []

    def _designator_form(self, job: Job) -> list[Job]:
        form, scope, kind = job.term, job.scope, job.kind
        if not (isinstance(form, List) and is_designator_form(form)):
            self.error(f"{job.who} binds designators such as (an object (type cup)), "
                       f"not {to_text(form)}", job.span)
            return []
        if form[1] not in KINDS:
            self.error(f"unknown designator kind '{to_text(form[1])}' (object, location or action)",
                       form.span_at(1))
            return []
        if not form.is_proper:
            self.error("a designator cannot have a dotted tail", form.span)
            return []
        if kind is not None and form[1].name != kind:
            self.error(f"expected {article(kind)} {kind} designator, "
                       f"found {article(form[1].name)} {form[1].name} designator", form.span)
            return []
        if len(form) == 3 and isinstance(form[2], Var):
            return [Job("value", form[2], form.span_at(2), scope)]
        if form[1].name == "action":
            self.action(form)
        elif form[1].name == "location":
            self.location(form)
        jobs = []
        for i in range(2, len(form)):
            prop = form[i]
            if isinstance(prop, List) and is_designator_form(prop):
                jobs.append(Job("designator-form", prop, prop.span, scope))
            elif isinstance(prop, List) and len(prop) >= 2 and prop.is_proper and isinstance(prop[0], Symbol):
                jobs += [Job("value", prop[j], prop.span_at(j), scope) for j in range(1, len(prop))]
            else:
                self.error(f"a designator property is (key value), not {to_text(prop)}", form.span_at(i))
        return jobs

    def _failure_class(self, job: Job) -> list[Job]:
        name = job.term.name
        if name not in self.failure_classes:
            known = ", ".join(sorted(self.failure_classes))
            self.error(f"unknown failure class {to_text(job.term)}: no handler could ever catch it "
                       f"(classes: {known})", job.span)
        return []

    def action(self, form: List) -> None:
        """An action designator written out: a known (type T) with the properties T needs."""
        props = {p[0]: p for p in form[2:] if isinstance(p, List) and p and isinstance(p[0], Symbol)}
        props.update({p[1]: p for p in form[2:] if is_designator_form(p)})
        kind = props.get(Symbol("type"))
        if kind is None or len(kind) != 2 or not isinstance(kind[1], Symbol):
            return
        if kind[1].name not in ACTIONS:
            self.error(f"unknown action type {to_text(kind[1])} (types: {', '.join(ACTIONS)})", kind.span)
            return
        for key in ACTIONS[kind[1].name]:
            if Symbol(key) not in props:
                self.error(f"a {kind[1].name} action needs ({key} ...)", form.span)
        for key in ("goal", "location"):
            prop = props.get(Symbol(key))
            if isinstance(prop, List) and not is_designator_form(prop):
                self.pose_value(prop)

    def pose_value(self, prop: List) -> None:
        """`(KEY VALUE)` whose value is a pose: a variable, a location designator or (pose X Y YAW)."""
        value = prop[1] if len(prop) == 2 else None
        if isinstance(value, Var) or is_designator_form(value):
            return
        if is_pose_form(value):
            return
        self.error(f"({prop[0].name} ...) takes a variable, a location designator or (pose X Y YAW), "
                   f"not {to_text(prop.rest(1)) if len(prop) != 2 else to_text(value)}", prop.span)

    def location(self, form: List) -> None:
        """A location designator written out: its (pose X Y YAW) has three numbers."""
        for prop in form[2:]:
            if isinstance(prop, List) and prop and prop[0] is POSE and not is_pose_form(prop):
                self.error(f"a location's pose is (pose X Y YAW) with numbers or variables, "
                           f"not {to_text(prop)}", prop.span)

    # -- achieve and goal matching -------------------------------------------------------

    def matches_some_goal(self, pattern: Term) -> bool:
        """True if some def-goal pattern could match `pattern` (its variables as wildcards)."""
        for goal in self.goal_patterns:
            if unify(from_sexp(goal, {}), from_sexp(pattern, {}), []):
                return True
        return False


def is_pose_form(term: Term) -> bool:
    """True for `(pose X Y YAW)` with each of X, Y, YAW a number or a variable."""
    return (isinstance(term, List) and len(term) == 4 and term.is_proper and term[0] is POSE
            and all(isinstance(v, Var) or (isinstance(v, (int, float)) and not isinstance(v, bool))
                    for v in term[1:]))


def task_labels(form: Term) -> set[tuple[str, Term]]:
    """(kind, label) of every task-making form inside `form`, as path parts name them."""
    found, stack = {("achieve", NAVIGATE_LABEL)}, [form]
    while stack:
        t = stack.pop()
        if isinstance(t, List) and t is not NIL:
            head = t[0]
            if isinstance(head, Symbol) and head.name in TASK_FORMS and len(t) >= 2:
                label = t[1]
                if head.name == "at-location" and isinstance(label, List) and len(label) == 1:
                    label = label[0]
                found.add((head.name, label))
            stack.extend(t)
    return found


NAVIGATE_LABEL = List((Symbol("loc"), Symbol("robot"), Var("location")))
"""The label of the achieve an at-location runs to drive there (`rpl.forms.NAVIGATE`)."""


def raised_classes(form: Term) -> set[str]:
    """The failure classes `(fail CLASS ...)` forms inside `form` raise."""
    found, stack = set(), [form]
    while stack:
        t = stack.pop()
        if isinstance(t, List) and t is not NIL:
            if t[0] is FAIL and len(t) >= 2 and isinstance(t[1], Symbol) and t[1] is not NIL:
                found.add(t[1].name)
            stack.extend(t)
    return found


def variables(term: Term) -> list[Var]:
    """The variables of `term`, in order of appearance."""
    out: list[Var] = []
    stack = [term]
    while stack:
        t = stack.pop()
        if isinstance(t, Var):
            out.append(t)
        elif isinstance(t, List) and t is not NIL:
            stack.append(t.tail)
            stack.extend(reversed(t))
    return out


def article(word: str | None) -> str:
    """`a` or `an` before `word`."""
    return "an" if word and word[0] in "aeiou" else "a"


def check_plan_files(files: Sequence[List]) -> list[InputError]:
    """Every error in the plan forms (def-plan, def-goal) of `files`, each the forms of one file."""
    checker = Checker()
    for forms in files:
        checker.collect(forms)
    checker.collect(library_forms())
    for forms in files:
        checker.check(forms)
    for form, span in checker.replacements:
        checker.check_replacement(form, span)
    return checker.errors


RUNS_ITS_BODY = {Symbol("seq"): 1, Symbol("par"): 1, Symbol("let"): 2, Symbol("with-designators"): 2}
"""Forms that run every form of their body, and where the body starts."""


def unconditional_recursion(files: Sequence[List]) -> list[InputError]:
    """A warning for every plan that calls itself, directly or through other plans, before any
    form could stop it (`(def-plan foo () (foo))`): each run of it nests plans until the
    interpreter's depth limit ends it."""
    calls: dict[Symbol, set[Symbol]] = {}
    spans: dict[Symbol, Span | None] = {}
    for forms in files:
        for form in forms:
            if (isinstance(form, List) and form is not NIL and form[0] is DEF_PLAN and form.is_proper
                    and len(form) >= 3 and isinstance(form[1], Symbol) and form[1] not in calls):
                calls[form[1]] = _calls_first(form[3:])
                spans[form[1]] = form.span
    warnings = []
    for plan in calls:
        path = _cycle(plan, calls)
        if path:
            through = "" if len(path) == 1 else " through " + ", ".join(p.name for p in path[1:])
            warnings.append(InputError(f"warning: plan '{plan.name}' calls itself{through} before "
                                       "anything can stop it: every run of it nests until the "
                                       "depth limit", spans[plan]))
    return warnings


def _calls_first(body: Sequence[Term]) -> set[Symbol]:
    """The plans a body surely calls: its forms and those of the seq, par and let inside it."""
    out: set[Symbol] = set()
    stack = list(body)
    while stack:
        form = stack.pop()
        if not (isinstance(form, List) and form is not NIL and isinstance(form[0], Symbol)
                and form.is_proper):
            continue
        start = RUNS_ITS_BODY.get(form[0])
        if start is not None:
            stack.extend(form[start:])
        elif form[0] not in FORMS:
            out.add(form[0])
    return out


def _cycle(plan: Symbol, calls: dict[Symbol, set[Symbol]]) -> list[Symbol]:
    """The plans from `plan` back to itself along sure calls ([] if there is no such cycle)."""
    stack, seen = [(plan, [plan])], set()
    while stack:
        at, path = stack.pop()
        for callee in sorted(calls.get(at, ()), key=lambda s: s.name):
            if callee is plan:
                return path
            if callee in calls and callee not in seen:
                seen.add(callee)
                stack.append((callee, path + [callee]))
    return []
