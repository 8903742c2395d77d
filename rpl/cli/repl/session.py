"""The state of one REPL session: the engine, the loaded plan and world, the trace queried.

Every call into the plan language and the simulation goes through `load_session_plan`,
`load_session_world` and `run_session_plan`, so that a change of those APIs is adapted here.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Iterator

from rpl.sexp import NIL, InputError, List, Symbol, Term, read_file

# Flaws and transformation rules: the session keeps them for :flaws and :transform.
RULE_FORMS = frozenset({"def-flaw", "def-tr-rule"})
PLAN_FORMS = frozenset({"def-plan", "def-goal"})


def ignored_forms() -> frozenset:
    """The top-level forms clause consulting leaves to other readers."""
    from rpl import toplevel

    return frozenset(h.name for h in toplevel.heads_not_of("reasoning")) | RULE_FORMS


@dataclass
class SessionPlan:
    """A plan file loaded into the session: its checked program and the world it names."""

    path: str
    program: Any  # rpl.program.Program
    world_path: str | None


@dataclass
class SessionWorld:
    """A world file loaded into the session."""

    path: str
    spec: Any  # projection.specs.WorldSpec


@dataclass
class SessionRun:
    """What one plan run left for the session: its trace and how it went."""

    trace: Any  # reasoning.Trace
    success: bool
    failure: str | None
    duration: float
    wall_time: float
    seed: int
    world: str

    def headline(self) -> str:
        """One line like `rpl project` prints first: outcome, times, seed, world."""
        head = "done" if self.success else f"FAILED ({self.failure})"
        return (f"{head}: {self.duration:.1f} s simulated, {self.wall_time:.1f} s wall, "
                f"seed {self.seed}, world {self.world}")


# -- the plan language and the simulation, in one place

def load_session_plan(path: str, forms: List) -> SessionPlan:
    """The checked program of the plan file at `path` (already read as `forms`)."""
    from projection.worldfile import used_world
    from rpl.program import program_from_forms

    return SessionPlan(path, program_from_forms(forms), used_world(forms))


def load_session_world(path: str) -> SessionWorld:
    """The world of the world file at `path`."""
    from projection.worldfile import load_world

    return SessionWorld(path, load_world(path))


def run_session_plan(plan: SessionPlan, world: SessionWorld, seed: int) -> SessionRun:
    """Run the plan's first def-plan in `world` with `seed`; the world is closed after."""
    from rpl.runs import run_plan, world_meta

    main = plan.program.main_plan()
    if main.params:
        raise InputError(f"plan '{main.name.name}' takes {len(main.params)} argument(s); "
                         "the REPL projects plans without arguments (use rpl project --arg)")
    with run_plan(plan.program, world.spec, seed, None,
                  {"plan_file": plan.path, **world_meta(world.path)}) as run:
        return SessionRun(trace=run.trace, success=run.result.success,
                          failure=run.result.why_failed() or None, duration=run.duration,
                          wall_time=run.wall_time, seed=seed, world=world.spec.name)


# -- the session

@dataclass
class Session:
    """One REPL session: what is loaded and the trace that queries see."""

    seed: int = 0
    engine: Any = None  # reasoning.Engine
    plan: SessionPlan | None = None
    world: SessionWorld | None = None
    trace: Any = None
    trace_path: str | None = None  # the file the trace was loaded from, if any
    hy_namespace: dict = field(default_factory=dict)
    rule_files: list[List] = field(default_factory=list)
    threshold: float = 0.85
    _names: dict[str, str] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.engine is None:
            from reasoning import Engine

            self.engine = Engine()
        self.places().install(self.engine)

    # -- ARPlace and the planner

    def model(self):
        """The ARPlace model (the one shipped for the loaded world's robot), loaded on first use."""
        from arplace.online.modelfile import shared_model

        return shared_model(robot=None if self.world is None else self.world.spec.robot.model)

    def world_spec(self):
        """The loaded world, or an error saying that there is none."""
        if self.world is None:
            raise InputError("no world is loaded: :load a plan or world file, or give --world")
        return self.world.spec

    def places(self):
        """ARPlace predicates over this session's world and trace."""
        from rpl.place_predicates import PlaceReasoner

        seed = self.trace.meta.get("seed", 0) if self.trace is not None else 0
        return PlaceReasoner(self.model, self.world_spec, self.threshold, seed if isinstance(seed, int) else 0)

    def rules(self):
        """The shipped rules and the rule files loaded, checked together."""
        from rules.loading import load_rules

        return load_rules(extra=self.rule_files)

    def load(self, path: str, keep_world: bool = False) -> str:
        """Load a plan, clause, rule or world file; a plan file's world too (unless
        `keep_world`). Returns one line saying what was loaded."""
        forms = read_file(path)
        heads = form_heads(forms)
        if RULE_FORMS & heads.keys():
            self.add_rules(forms)
        plan = world = None
        if PLAN_FORMS & heads.keys():
            plan = load_session_plan(path, forms)
            if plan.world_path is not None and not keep_world:
                world = load_session_world(plan.world_path)
        elif "def-world" in heads:
            world = load_session_world(path)
        self.engine.consult_forms(forms, file=path, ignore=ignored_forms())
        if plan is not None:
            self.plan = plan
        if world is not None:
            self.world = world
        self._names = None
        return load_line(path, heads, world)

    def add_rules(self, forms: List) -> None:
        """Take the flaws and rules of a file (checked with those loaded before)."""
        from rules.loading import load_rules

        load_rules(extra=[*self.rule_files, forms])
        self.rule_files.append(forms)

    def consult(self, path: str) -> str:
        """Consult the clauses of the file at `path` (consulting it again replaces them), and
        take its flaws and rules. Returns one line saying what the file held."""
        forms = read_file(path)
        if RULE_FORMS & form_heads(forms).keys():
            self.add_rules(forms)
        self.engine.consult_forms(forms, file=path, ignore=ignored_forms())
        return load_line(path, form_heads(forms), None)

    def use_world(self, path: str) -> None:
        """Project in the world of the file at `path` from now on."""
        self.world = load_session_world(path)
        self._names = None

    def use_trace_file(self, path: str) -> None:
        """Query the trace saved at `path`; with no world loaded, the world it was projected in
        (`rpl.runs.recorded_world`) becomes the session's."""
        from reasoning import Trace
        from rpl.runs import recorded_world

        trace = Trace.load(path)
        if self.world is None:
            try:
                spec = recorded_world(trace.meta, path)
            except InputError:  # an old trace whose world file is gone: :place asks for a world
                spec = None
            if spec is not None:
                self.world = SessionWorld(str(trace.meta.get("world_file", path)), spec)
        self._use_trace(trace)
        self.trace_path = path

    def project(self, seed: int | None = None) -> SessionRun:
        """Project the loaded plan (with `seed`, default the session's) and query its trace."""
        if self.plan is None:
            raise InputError("no plan is loaded: give rpl repl a PLAN or use :load FILE")
        world = self.world
        if world is None:
            raise InputError(f"{self.plan.path}: no world: give --world FILE, :load a world "
                             'file or put (use-world "FILE") in the plan file')
        run = run_session_plan(self.plan, world, self.seed if seed is None else seed)
        self._use_trace(run.trace)
        self.trace_path = None
        return run

    def _use_trace(self, trace) -> None:
        self.trace = trace
        self.engine.use_trace(trace)
        self._names = None

    def completion_names(self) -> dict[str, str]:
        """Every name worth completing, mapped to what it is (`built-in`, `plan`, `object`, ...)."""
        names = predicate_names(self.engine)
        if self._names is None:
            self._names = loaded_names(self.plan, self.world, self.trace)
        for name, kind in self._names.items():
            names.setdefault(name, kind)
        return names


def form_heads(forms: List) -> Counter:
    """How many top-level forms of each head (`def-plan`, `<-`, ...) `forms` holds."""
    return Counter(h for h in map(head_name, forms) if h is not None)


def load_line(path: str, heads: Counter, world: SessionWorld | None) -> str:
    """The line that says what loading a file found: `plan.rpl: 1 plan, 2 goals; world w (w.rpl)`."""
    from rpl.cli.check import summary

    line = f"{path}: {summary(heads)}"
    if world is not None:
        line += f"; world {world.spec.name} ({world.path})"
    return line


def head_name(form: Term) -> str | None:
    """The name of a top-level form's head symbol, if it has one."""
    if isinstance(form, List) and form is not NIL and type(form[0]) is Symbol:
        return form[0].name
    return None


# -- names for completion

def predicate_names(engine) -> dict[str, str]:
    """The callable predicates of `engine` by name, each with its kind (`control`, `trace`,
    `built-in`, `python`, `clause` or `dynamic`)."""
    names: dict[str, str] = {}
    for predicate in engine.predicates():
        names.setdefault(predicate.name, predicate.kind)
    return names


def loaded_names(plan: SessionPlan | None, world: SessionWorld | None, trace) -> dict[str, str]:
    """Plan and goal names, designator keys, object names, fluents and events of the session."""
    names: dict[str, str] = {}
    if plan is not None:
        for name in plan.program.plans:
            names.setdefault(name.name, "plan")
        for goal in plan.program.goals:
            head = head_name(goal.pattern)
            if head is not None:
                names.setdefault(head, "goal")
        forms = [p.form for p in plan.program.plans.values()] + [g.form for g in plan.program.goals]
        for key in designator_keys(forms):
            names.setdefault(key, "key")
    if world is not None:
        spec = world.spec
        for kind, items in (("object", spec.objects), ("table", spec.tables), ("wall", spec.walls)):
            for item in items:
                names.setdefault(item.name, kind)
        names.setdefault("robot", "object")
    if trace is not None:
        for key in designator_keys([t.goal for t in trace.tasks.values()]):
            names.setdefault(key, "key")
        for interval in trace.intervals():
            fluent = interval.fluent
            if head_name(fluent) is not None:
                names.setdefault(fluent[0].name, "fluent")
                if len(fluent) > 1 and type(fluent[1]) is Symbol:
                    names.setdefault(fluent[1].name, "object")
        for event in trace.events:
            if head_name(event.term) is not None:
                names.setdefault(event.term[0].name, "event")
    return names


def designator_keys(terms) -> Iterator[str]:
    """The property keys of every designator `(a|an|the KIND (KEY ...)...)` inside `terms`."""
    from rpl.designators import is_designator_form

    stack = list(terms)
    while stack:
        t = stack.pop()
        if not isinstance(t, List) or t is NIL:
            continue
        if is_designator_form(t):
            for prop in t[2:]:
                if is_designator_form(prop):  # a nested designator is keyed by its kind
                    yield prop[1].name
                elif head_name(prop) is not None:
                    yield prop[0].name
        stack.extend(t)
        if t.tail is not NIL:
            stack.append(t.tail)

