"""Static checks of plan files: every mistake found before the plan runs, each with its span."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterable

from reasoning.unify import from_sexp, unify
from rpl.designators import KINDS, is_designator_form
from rpl.sexp import NIL, InputError, List, Span, Symbol, Term, Var, to_text

S = Symbol
TOP_LEVEL = frozenset({S("def-plan"), S("def-goal")})


@dataclass(frozen=True)
class Scope:
    """What a form may refer to: the variables bound around it, and whether it is in a handler."""

    bound: frozenset[Var] = frozenset()
    in_handler: bool = False

    def bind(self, *variables: Var) -> "Scope":
        """This scope with `variables` bound too."""
        return Scope(self.bound | {v for v in variables if not v.is_anonymous}, self.in_handler)

    def handler(self, variable: Var) -> "Scope":
        """The scope of a failure handler that sees the failure as `variable`."""
        return Scope(self.bind(variable).bound, True)


@dataclass
class Checker:
    """Collects the errors of a set of plan files checked together."""

    ignore: frozenset[Symbol] = frozenset()
    plans: dict[Symbol, tuple[int, Span | None]] = field(default_factory=dict)
    goal_patterns: list[Term] = field(default_factory=list)
    errors: list[InputError] = field(default_factory=list)

    def error(self, message: str, span: Span | None) -> None:
        """Record one error."""
        self.errors.append(InputError(message, span))

    # -- top level -----------------------------------------------------------------------

    def collect(self, forms: List) -> None:
        """First pass: the names and arities of plans, the patterns of goals."""
        for i, form in enumerate(forms):
            span = forms.span_at(i)
            if not isinstance(form, List) or form is NIL:
                self.error(f"expected a top-level form such as (def-plan ...), found {to_text(form)}", span)
            elif not form.is_proper and form[0] in TOP_LEVEL:
                self.error(f"a {form[0].name} form cannot have a dotted tail", span)
            elif not isinstance(form[0], Symbol):
                self.error(f"a top-level form starts with a symbol, not {to_text(form[0])}", span)
            elif form[0] is S("def-plan"):
                self.collect_plan(form)
            elif form[0] is S("def-goal"):
                self.collect_goal(form)
            elif form[0] not in self.ignore:
                self.error(f"unknown top-level form '{form[0].name}'", span)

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
        if name in SPECIAL_FORMS or name in TOP_LEVEL:
            return self.error(f"'{name.name}' is a special form and cannot name a plan", form.span_at(1))
        if name in self.plans:
            return self.error(f"plan '{name.name}' is already defined at {self.plans[name][1]}", form.span_at(1))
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
        if not (isinstance(head, List) and len(head) == 2 and head[0] is S("achieve") and head.is_proper):
            return self.error("def-goal needs (achieve PATTERN) first: (def-goal (achieve PATTERN) BODY...)",
                              form.span_at(1) if len(form) > 1 else form.span)
        pattern = head[1]
        if not (isinstance(pattern, List) and pattern is not NIL and isinstance(pattern[0], Symbol)):
            return self.error("a goal pattern is a list that starts with a symbol, such as "
                              "(entity-picked-up ?obj)", head.span_at(1))
        self.goal_patterns.append(pattern)

    def check(self, forms: List) -> None:
        """Second pass: the bodies of the well-formed plans and goals of `forms`."""
        for form in forms:
            if not isinstance(form, List) or form is NIL or not isinstance(form[0], Symbol) \
                    or not form.is_proper:
                continue
            if form[0] is S("def-plan") and len(form) >= 3 and form[1] in self.plans \
                    and self.plans[form[1]][1] is form.span:
                self.body(form, 3, Scope().bind(*form[2]))
            elif form[0] is S("def-goal") and len(form) > 1 and isinstance(form[1], List) \
                    and len(form[1]) == 2 and isinstance(form[1][1], List) and form[1][1] is not NIL:
                self.body(form, 2, Scope().bind(*variables(form[1][1])))

    # -- statements ----------------------------------------------------------------------

    def body(self, form: List, start: int, scope: Scope) -> None:
        """The statements of `form` from item `start` on."""
        for i in range(start, len(form)):
            self.statement(form[i], form.span_at(i), scope)

    def statement(self, form: Term, span: Span | None, scope: Scope) -> None:
        """A form run for its effect (its value may be used too)."""
        if not isinstance(form, List) or form is NIL:
            return self.value(form, span, scope)
        head = form[0]
        if not form.is_proper:
            return self.error("a form cannot have a dotted tail", form.span)
        if is_designator_form(form):
            return self.designator(form, scope)
        if not isinstance(head, Symbol):
            return self.error(f"a form starts with a symbol, not {to_text(head)}", form.span)
        check = FORM_CHECKS.get(head.name)
        if check is not None:
            return check(self, form, scope)
        if head in self.plans:
            return self.plan_call(form, scope)
        self.error(f"unknown form '{head.name}'", form.span)

    def plan_call(self, form: List, scope: Scope) -> None:
        """`(PLAN ARG...)` with as many arguments as the plan has parameters."""
        arity = self.plans[form[0]][0]
        if len(form) - 1 != arity:
            self.error(f"plan '{form[0].name}' takes {arity} argument(s), given {len(form) - 1}", form.span)
        for i in range(1, len(form)):
            self.value(form[i], form.span_at(i), scope)

    def value(self, form: Term, span: Span | None, scope: Scope) -> None:
        """An expression whose value is used: a variable, a designator, a form or data."""
        if isinstance(form, Var):
            if form.is_anonymous:
                self.error("?_ stands for nothing and cannot be used as a value", span)
            elif form not in scope.bound:
                self.error(f"unbound variable {to_text(form)}", span)
        elif isinstance(form, List) and form is not NIL:
            if is_designator_form(form):
                self.designator(form, scope)
            elif isinstance(form[0], Symbol) and (form[0] in SPECIAL_FORMS or form[0] in self.plans):
                self.statement(form, form.span, scope)
            else:
                self.data(form, scope)

    def data(self, form: List, scope: Scope) -> None:
        """A list taken as data, such as a goal pattern: bound variables, checked designators."""
        for i, item in enumerate(form):
            if isinstance(item, List) and item is not NIL:
                if is_designator_form(item):
                    self.designator(item, scope)
                else:
                    self.data(item, scope)
            else:
                self.value(item, form.span_at(i), scope)
        if form.tail is not NIL:
            self.value(form.tail, form.span, scope)

    # -- designators ---------------------------------------------------------------------

    def designator(self, form: List, scope: Scope, kind: str | None = None) -> None:
        """`(a|an|the KIND PROPERTY...)` with known KIND and `(key value...)` properties."""
        if form[1] not in KINDS:
            return self.error(f"unknown designator kind '{to_text(form[1])}' "
                              "(object, location or action)", form.span_at(1))
        if not form.is_proper:
            return self.error("a designator cannot have a dotted tail", form.span)
        if kind is not None and form[1].name != kind:
            return self.error(f"expected {article(kind)} {kind} designator, "
                              f"found {article(form[1].name)} {form[1].name} designator", form.span)
        if len(form) == 3 and isinstance(form[2], Var):
            return self.value(form[2], form.span_at(2), scope)
        for i in range(2, len(form)):
            prop = form[i]
            if isinstance(prop, List) and is_designator_form(prop):
                self.designator(prop, scope)
            elif isinstance(prop, List) and len(prop) >= 2 and prop.is_proper and isinstance(prop[0], Symbol):
                for j in range(1, len(prop)):
                    self.value(prop[j], prop.span_at(j), scope)
            else:
                self.error(f"a designator property is (key value), not {to_text(prop)}", form.span_at(i))

    def designator_arg(self, arg: Term, span: Span | None, kind: str, scope: Scope, who: str) -> None:
        """An argument that must be a `kind` designator or a variable holding one."""
        if isinstance(arg, List) and is_designator_form(arg):
            self.designator(arg, scope, kind)
        elif isinstance(arg, Var):
            self.value(arg, span, scope)
        else:
            self.error(f"{who} needs {article(kind)} {kind} designator or a variable, "
                       f"not {to_text(arg)}", span)

    # -- achieve and goal matching -------------------------------------------------------

    def matches_some_goal(self, pattern: Term) -> bool:
        """True if some def-goal pattern could match `pattern` (its variables as wildcards)."""
        for goal in self.goal_patterns:
            if unify(from_sexp(goal, {}), from_sexp(pattern, {}), []):
                return True
        return False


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


def article(word: str) -> str:
    """`a` or `an` before `word`."""
    return "an" if word[0] in "aeiou" else "a"


def arity(name: str, low: int, high: int | None, usage: str) -> Callable:
    """A decorator: check that form `name` has between `low` and `high` arguments first."""
    def wrap(check: Callable[[Checker, List, Scope], None]):
        def checked(self: Checker, form: List, scope: Scope) -> None:
            n = len(form) - 1
            if n < low:
                return self.error(f"{name} is missing {'an argument' if low - n == 1 else 'arguments'}: {usage}",
                                  form.span)
            if high is not None and n > high:
                return self.error(f"{name} has too many arguments: {usage}", form.span)
            check(self, form, scope)
        FORM_CHECKS[name] = checked
        return checked
    return wrap


FORM_CHECKS: dict[str, Callable[[Checker, List, Scope], None]] = {}


@arity("achieve", 1, 1, "(achieve GOAL-PATTERN)")
def _achieve(self: Checker, form: List, scope: Scope) -> None:
    pattern = form[1]
    if isinstance(pattern, Var):
        return self.value(pattern, form.span_at(1), scope)
    if not (isinstance(pattern, List) and pattern is not NIL and isinstance(pattern[0], Symbol)):
        return self.error("achieve needs a goal pattern such as (entity-picked-up ?obj), "
                          f"not {to_text(pattern)}", form.span_at(1))
    self.data(pattern, scope)
    if not self.matches_some_goal(pattern):
        self.error(f"no def-goal matches (achieve {to_text(pattern)})", form.span_at(1))


@arity("perceive", 1, 1, "(perceive OBJECT-DESIGNATOR)")
def _perceive(self: Checker, form: List, scope: Scope) -> None:
    self.designator_arg(form[1], form.span_at(1), "object", scope, "perceive")


@arity("perform", 1, 1, "(perform ACTION-DESIGNATOR)")
def _perform(self: Checker, form: List, scope: Scope) -> None:
    self.designator_arg(form[1], form.span_at(1), "action", scope, "perform")


@arity("at-location", 1, None, "(at-location (LOCATION-DESIGNATOR) BODY...)")
def _at_location(self: Checker, form: List, scope: Scope) -> None:
    loc = form[1]
    if not (isinstance(loc, List) and len(loc) == 1 and loc.is_proper):
        return self.error("at-location needs its location in parentheses: "
                          "(at-location (LOCATION-DESIGNATOR) BODY...)", form.span_at(1))
    self.designator_arg(loc[0], loc.span_at(0), "location", scope, "at-location")
    self.body(form, 2, scope)


def _bindings(self: Checker, form: List, scope: Scope, check_value: Callable) -> Scope | None:
    bindings = form[1]
    usage = f"({form[0].name} ((?VAR VALUE)...) BODY...)"
    if not isinstance(bindings, List) or not bindings.is_proper:
        self.error(f"{form[0].name} needs a list of bindings: {usage}", form.span_at(1))
        return None
    for i, b in enumerate(bindings):
        if not (isinstance(b, List) and len(b) == 2 and b.is_proper and isinstance(b[0], Var)
                and not b[0].is_anonymous):
            self.error(f"a binding is (?VAR VALUE), not {to_text(b)}", bindings.span_at(i))
            return None
        check_value(b[1], b.span_at(1), scope)
        scope = scope.bind(b[0])
    return scope


@arity("with-designators", 1, None, "(with-designators ((?VAR DESIGNATOR)...) BODY...)")
def _with_designators(self: Checker, form: List, scope: Scope) -> None:
    def designator_value(value: Term, span: Span | None, scope: Scope) -> None:
        if isinstance(value, List) and is_designator_form(value):
            self.designator(value, scope)
        else:
            self.error(f"with-designators binds designators such as (an object (type cup)), "
                       f"not {to_text(value)}", span)
    inner = _bindings(self, form, scope, designator_value)
    if inner is not None:
        self.body(form, 2, inner)


@arity("let", 1, None, "(let ((?VAR VALUE)...) BODY...)")
def _let(self: Checker, form: List, scope: Scope) -> None:
    inner = _bindings(self, form, scope, self.value)
    if inner is not None:
        self.body(form, 2, inner)


@arity("seq", 0, None, "(seq FORM...)")
def _seq(self: Checker, form: List, scope: Scope) -> None:
    self.body(form, 1, scope)


FORM_CHECKS["par"] = lambda self, form, scope: self.body(form, 1, scope)


@arity("if", 2, 3, "(if CONDITION THEN [ELSE])")
def _if(self: Checker, form: List, scope: Scope) -> None:
    self.value(form[1], form.span_at(1), scope)
    self.body(form, 2, scope)


@arity("with-failure-handling", 1, None, "(with-failure-handling ((FAILURE ?e HANDLER...)...) BODY...)")
def _with_failure_handling(self: Checker, form: List, scope: Scope) -> None:
    clauses = form[1]
    if not isinstance(clauses, List) or not clauses.is_proper:
        return self.error("with-failure-handling needs a list of handlers: "
                          "((FAILURE ?e HANDLER...)...)", form.span_at(1))
    for i, clause in enumerate(clauses):
        if not (isinstance(clause, List) and len(clause) >= 2 and clause.is_proper
                and isinstance(clause[0], Symbol) and isinstance(clause[1], Var)):
            self.error(f"a handler is (FAILURE-CLASS ?e HANDLER...), not {to_text(clause)}",
                       clauses.span_at(i))
            continue
        self.body(clause, 2, scope.handler(clause[1]))
    self.body(form, 2, scope)


@arity("retry", 0, 1, "(retry [MAX-RETRIES])")
def _retry(self: Checker, form: List, scope: Scope) -> None:
    if not scope.in_handler:
        return self.error("retry is only allowed in a with-failure-handling handler", form.span)
    if len(form) == 2 and not (type(form[1]) is int and form[1] > 0):
        self.error(f"retry takes a positive number of retries, not {to_text(form[1])}", form.span_at(1))


@arity("return", 0, 1, "(return [VALUE])")
def _return(self: Checker, form: List, scope: Scope) -> None:
    if not scope.in_handler:
        return self.error("return is only allowed in a with-failure-handling handler", form.span)
    if len(form) == 2:
        self.value(form[1], form.span_at(1), scope)


@arity("fail", 1, 2, "(fail FAILURE-CLASS [MESSAGE]) or (fail ?e) in a handler")
def _fail(self: Checker, form: List, scope: Scope) -> None:
    if not isinstance(form[1], (Symbol, Var)) or form[1] is NIL:
        return self.error(f"fail needs a failure class symbol, not {to_text(form[1])}", form.span_at(1))
    for i in range(1, len(form)):
        self.value(form[i], form.span_at(i), scope)


SPECIAL_FORMS = frozenset(map(Symbol, FORM_CHECKS))


def check_forms(files: Iterable[List], ignore: frozenset[Symbol] = frozenset()) -> list[InputError]:
    """Every error in the plan forms of `files` (each the forms of one file), in file order."""
    from rpl.program import library_forms

    files = list(files)
    checker = Checker(ignore)
    for forms in files:
        checker.collect(forms)
    checker.collect(library_forms())
    for forms in files:
        for i, form in enumerate(forms):
            try:
                checker.check(List((form,), None, forms.span, (forms.span_at(i),)))
            except RecursionError:
                checker.error("forms nested too deeply to check", forms.span_at(i))
    return sorted(checker.errors, key=error_order(files))


def error_order(files: list[List]) -> Callable[[InputError], tuple]:
    """Sort key: errors by file (in the given order), then line and column."""
    order = {forms.span.file if forms.span else None: i for i, forms in enumerate(files)}

    def key(e: InputError) -> tuple:
        s = e.span
        return (order.get(s.file, len(order)), s.line, s.column) if s else (len(order), 0, 0)
    return key
