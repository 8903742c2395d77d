"""Static checks of rule files: malformed flaws and rules, each error with its span.

A def-tr-rule must name a flaw that is defined (in the files checked together or the shipped
library), have as many output-plan forms as input-schema conjunctions, name in each
conjunction the task it replaces (`(task-goal ?task ...)`), replace it with code of the same
kind, and use in its output only variables that something binds: the flaw's query, the input
schema, the transformation (which binds the variables it names as "?name" strings or :?name
keys), or a binding form of the output code itself (let, with-designators, handlers).
"""

from __future__ import annotations

from typing import Sequence

from reasoning.check import check_goal
from rpl.checker import article, variables
from rpl.forms import FORMS, ShapeError
from rpl.sexp import NIL, InputError, Keyword, List, Span, Symbol, Term, Var, to_text

from rules.library import library_forms
from rules.ruleset import DEF_FLAW, DEF_TR_RULE, REQUIRED_KEYS, RULE_KEYS, USAGE, replaced_task_var, rule_keys

BINDING_FORMS = {"let", "with-designators"}
TASK_KINDS = ("achieve", "perceive", "perform", "at-location")


def check_files(files: Sequence[List]) -> list[InputError]:
    """Every error in the def-flaw and def-tr-rule forms of `files` (each one file's forms); a
    rule may name a flaw of these files or of the shipped library."""
    errors: list[InputError] = []
    flaws: dict[Symbol, List] = {}
    rules: list[tuple[List, Span | None]] = []
    for forms in files:
        for i, form in enumerate(forms):
            if not (isinstance(form, List) and form is not NIL and form[0] in (DEF_FLAW, DEF_TR_RULE)):
                continue
            try:
                if form[0] is DEF_FLAW:
                    check_flaw(form, forms.span_at(i))
                    if form[1] in flaws:
                        raise InputError(f"flaw {to_text(form[1])} is already defined at "
                                         f"{flaws[form[1]].span}", form.span_at(1))
                    flaws[form[1]] = form
                else:
                    rules.append((form, forms.span_at(i)))
            except InputError as e:
                errors.append(e)
    for forms in library_forms():
        for form in forms:
            if isinstance(form, List) and form is not NIL and form[0] is DEF_FLAW and len(form) == 3:
                flaws.setdefault(form[1], form)
    for form, span in rules:
        try:
            check_rule(form, span, flaws)
        except InputError as e:
            errors.append(e)
    return errors


def check_flaw(form: List, span: Span | None) -> None:
    """`(def-flaw NAME QUERY)` with a symbol name and a well-formed query."""
    if len(form) != 3 or not form.is_proper:
        raise InputError("a flaw is (def-flaw NAME QUERY)", span)
    if not isinstance(form[1], Symbol) or form[1] is NIL:
        raise InputError(f"a flaw's name is a symbol, not {to_text(form[1])}", form.span_at(1))
    check_goal(form[2], form.span_at(2))


def check_rule(form: List, span: Span | None, flaws: dict[Symbol, List]) -> None:
    """A def-tr-rule's shape, flaw, schema and output plan (see the module docstring)."""
    if len(form) < 2 or not form.is_proper or not isinstance(form[1], Symbol) or form[1] is NIL:
        raise InputError(f"a rule is {USAGE}", span)
    keys = _keys(form)
    flaw = keys["flaw"]
    if not isinstance(flaw, Symbol) or flaw not in flaws:
        known = ", ".join(sorted(to_text(f) for f in flaws)) or "none"
        raise InputError(f"rule {to_text(form[1])}: no flaw named {to_text(flaw)} (flaws: {known})",
                         _span_of(form, "flaw"))
    schema, plan = keys["input-schema"], keys["output-plan"]
    for key, value in (("input-schema", schema), ("output-plan", plan)):
        if not isinstance(value, List) or not value.is_proper or value is NIL:
            raise InputError(f"rule {to_text(form[1])}: :{key} is a non-empty list", _span_of(form, key))
    if len(schema) != len(plan):
        raise InputError(f"rule {to_text(form[1])}: the input schema has {len(schema)} conjunctions and "
                         f"the output plan {len(plan)} forms; each output form replaces the task of "
                         "the conjunction at its position", _span_of(form, "output-plan"))
    bound = set(variables(flaws[flaw][2]))
    for i, conjunction in enumerate(schema):
        check_goal(conjunction, schema.span_at(i))
        task = replaced_task_var(conjunction)
        if task is None:
            raise InputError(f"rule {to_text(form[1])}: input-schema conjunction {i + 1} names no task to "
                             "replace: it needs a goal (task-goal ?task PATTERN)", schema.span_at(i))
        bound |= set(variables(conjunction))
    if "transformation" in keys:
        bound |= transformation_binds(keys["transformation"])
    for i, code in enumerate(plan):
        check_output(form[1], code, plan.span_at(i), schema[i], bound)


def check_output(rule: Symbol, code: Term, span: Span | None, conjunction: Term, bound: set[Var]) -> None:
    """An output form: a task form of the replaced task's kind, every variable bound."""
    kind = _pattern_kind(conjunction)
    if not (isinstance(code, List) and code is not NIL and isinstance(code[0], Symbol)
            and code[0].name in TASK_KINDS):
        raise InputError(f"rule {to_text(rule)}: an output-plan form is a task form "
                         f"({', '.join(TASK_KINDS)}), not {to_text(code)[:60]}", span)
    if kind is not None and code[0].name != kind:
        raise InputError(f"rule {to_text(rule)}: the output form replaces {article(kind)} {kind} task, so it is an "
                         f"({kind} ...) form, not ({code[0].name} ...)", span)
    if code.is_proper and code[0] in FORMS:
        try:
            FORMS[code[0]].parts(code)
        except ShapeError as e:
            raise InputError(f"rule {to_text(rule)}: {e.message}", e.span or span) from None
    introduced = introduced_vars(code)
    for var in variables(code):
        if not var.is_anonymous and var not in bound and var not in introduced:
            raise InputError(f"rule {to_text(rule)}: nothing binds {to_text(var)} in the output plan "
                             "(not the flaw, the input schema, the transformation nor the code)",
                             _var_span(code, var) or span)


def transformation_binds(expr: Term) -> set[Var]:
    """The variables a transformation names as "?name" strings or :?name keywords."""
    found: set[Var] = set()
    stack = [expr]
    while stack:
        t = stack.pop()
        if isinstance(t, List):
            stack.extend(t)
        elif isinstance(t, str) and t.startswith("?") and len(t) > 1:
            found.add(Var(t[1:].lower()))
        elif isinstance(t, Keyword) and t.name.startswith("?") and len(t.name) > 1:
            found.add(Var(t.name[1:]))
    return found


def introduced_vars(code: Term) -> set[Var]:
    """Variables that binding forms inside `code` introduce (let, with-designators, handlers)."""
    found: set[Var] = set()
    stack = [code]
    while stack:
        t = stack.pop()
        if not isinstance(t, List) or t is NIL:
            continue
        head = t[0]
        if isinstance(head, Symbol) and len(t) > 1 and isinstance(t[1], List):
            if head.name in BINDING_FORMS:
                found |= {b[0] for b in t[1] if isinstance(b, List) and b and isinstance(b[0], Var)}
            elif head.name == "with-failure-handling":
                found |= {c[1] for c in t[1] if isinstance(c, List) and len(c) > 1 and isinstance(c[1], Var)}
        stack.extend(t)
        if t.tail is not NIL:
            stack.append(t.tail)
    return found


def _keys(form: List) -> dict[str, Term]:
    items = list(range(2, len(form)))
    if len(items) % 2:
        raise InputError(f"rule {to_text(form[1])}: every :key needs a value: {USAGE}", form.span)
    for i in items[::2]:
        key = form[i]
        if not isinstance(key, Keyword) or key.name not in RULE_KEYS:
            raise InputError(f"rule {to_text(form[1])}: expected one of "
                             f"{', '.join(':' + k for k in RULE_KEYS)}, not {to_text(key)}", form.span_at(i))
    keys = rule_keys(form)
    missing = [k for k in REQUIRED_KEYS if k not in keys]
    if missing:
        raise InputError(f"rule {to_text(form[1])} needs :{missing[0]}: {USAGE}", form.span)
    return keys


def _span_of(form: List, key: str) -> Span | None:
    for i in range(2, len(form) - 1):
        if form[i] is Keyword(key):
            return form.span_at(i + 1)
    return form.span


def _pattern_kind(conjunction: Term) -> str | None:
    """The kind of task the replaced task's task-goal pattern matches, if it says."""
    task = replaced_task_var(conjunction)
    goals = list(conjunction[1:]) if conjunction and conjunction[0] is Symbol("and") else [conjunction]
    for goal in goals:
        if isinstance(goal, List) and len(goal) == 3 and goal[1] is task and isinstance(goal[2], List) \
                and goal[2] and isinstance(goal[2][0], Symbol) and goal[2][0].name in TASK_KINDS:
            return goal[2][0].name
    return None


def _var_span(code: Term, var: Var) -> Span | None:
    stack = [code]
    while stack:
        t = stack.pop()
        if isinstance(t, List) and t is not NIL:
            for i, item in enumerate(t):
                if item is var:
                    return t.span_at(i)
                stack.append(item)
            if t.tail is var:
                return t.span
    return None
