"""Plan runs in the simulation: a plan file and its world loaded, the interpreter run in a
pybullet world, recorded into a trace."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from reasoning.trace import Trace
from rpl.interpreter import Interpreter, RunResult
from rpl.locations import ExplicitPose, FixedLocation, LocationResolver, ResolverChain
from rpl.program import PlanDef, Program, program_from_forms
from rpl.recorder import TraceRecorder
from rpl.sexp import InputError, List, Term, read_file
from rpl.world_modules import WorldProcessModules

if TYPE_CHECKING:
    from projection.specs import WorldSpec
    from projection.world import World


@dataclass(frozen=True)
class PlanInWorld:
    """A plan file read and checked for a run: its forms, program, plan, world file and world,
    and what a trace of a run records of them (`meta`)."""

    forms: List
    program: Program
    plan: PlanDef
    world_file: str
    spec: "WorldSpec"
    meta: dict


def world_meta(path: str | os.PathLike, overrides: Sequence[str] = ()) -> dict:
    """What a trace's meta records of the world file a run was made in: its absolute path
    (`world_file`), its source text (`world_source`) and the overrides, so that the trace
    finds its world (`recorded_world`) from any folder, after it or the file was moved, and
    as it was when the run was made."""
    name = os.fspath(path)
    try:
        with open(name, encoding="utf-8-sig") as f:
            source = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{name}: cannot read file: {getattr(e, 'strerror', None) or e}") from None
    return {"world_file": os.path.abspath(name), "world_source": source, "overrides": list(overrides)}


def recorded_world(meta: Mapping[str, Any], trace_path: str | os.PathLike | None = None) -> "WorldSpec | None":
    """The world a trace was projected in, from its meta (`world_meta`): the world file's
    source it keeps, with its overrides. A trace that keeps no source (one saved before traces
    kept it) names its file, looked for as recorded, then beside the trace file (a relative
    name was relative to the folder the run was made in). None if the meta names no world; an
    InputError if the world cannot be read, or the file is not found (asking for --world)."""
    from projection.worldfile import load_world, world_from_source

    name, source = meta.get("world_file"), meta.get("world_source")
    overrides = [str(o) for o in meta.get("overrides") or []]
    if isinstance(source, str):
        return world_from_source(source, name if isinstance(name, str) else "<trace's world>", overrides)
    if not isinstance(name, str):
        return None
    candidates = [name]
    if trace_path is not None and not os.path.isabs(name):
        folder = os.path.dirname(os.path.abspath(trace_path))
        candidates += [os.path.join(folder, name), os.path.join(folder, os.path.basename(name))]
    found = next((c for c in candidates if os.path.isfile(c)), None)
    if found is None:
        where = f"{os.fspath(trace_path)}: " if trace_path is not None else ""
        raise InputError(f"{where}the trace was projected in the world file {name}, which is not "
                         "found from here nor beside the trace: give --world FILE")
    return load_world(found, overrides)


def load_plan_in_world(plan_file: str | os.PathLike, plan: str | None = None, world: str | None = None,
                       overrides: Sequence[str] = ()) -> PlanInWorld:
    """The checked plan file `plan_file`, its plan `plan` (default: the first def-plan) and its
    world: the world file `world`, else the file's `(use-world "FILE")`, changed by `overrides`
    (`NAME.KEY=VALUE`)."""
    from projection.worldfile import load_world, used_world

    forms = read_file(plan_file)
    program = program_from_forms(forms)
    definition = program.plan(plan) if plan is not None else program.main_plan()
    path = world or used_world(forms)
    if path is None:
        raise InputError(f"{os.fspath(plan_file)}: no world: give --world FILE or put "
                         '(use-world "FILE") in the plan file')
    try:
        spec = load_world(path, list(overrides))
    except InputError as e:
        if not overrides:
            raise
        load_world(path)  # an error of the file itself is reported at its line
        message = e.message if e.message.startswith("--set ") else f"--set {' '.join(overrides)}: {e.message}"
        raise InputError(message) from None  # else the overrides made the error'
    meta = {"plan_file": os.fspath(plan_file), **world_meta(path, overrides)}
    return PlanInWorld(forms, program, definition, path, spec, meta)


STRATEGIES = ("arplace", "fixed")
"""How a run resolves pick-up and put-down locations: with ARPlace (the default) or the
paper's FIXED offset (the baseline)."""


def location_strategy(strategy: str = "arplace", model_path: str | None = None,
                      robot: str | None = None) -> tuple[LocationResolver, ...]:
    """The location resolvers of a strategy, in the order they are tried: explicit poses first;
    with ARPlace, locations that name a put-down (alone or with other actions), then pick-ups,
    through the learned model (`model_path`, default: the model shipped for `robot`, see
    `arplace.online.modelfile.shipped_model_path`), and FIXED for what the model has no place
    for (with a warning of the run, see `ResolverChain`)."""
    if strategy == "fixed":
        return (ExplicitPose(), FixedLocation())
    if strategy != "arplace":
        raise ValueError(f"unknown location strategy {strategy!r} (strategies: {', '.join(STRATEGIES)})")
    if model_path is None and robot is not None:
        from arplace.online.modelfile import shipped_model_path

        model_path = shipped_model_path(robot)
    return (ExplicitPose(), _put_down(model_path), _arplace(model_path), FixedLocation())


def _put_down(model_path: str | None) -> LocationResolver:
    from rpl.put_down_locations import default_strategy

    return default_strategy(model_path)


def _arplace(model_path: str | None) -> LocationResolver:
    from rpl.arplace_locations import default_strategy

    return default_strategy(model_path)


@dataclass
class Run:
    """A plan run in the simulation: its result, its trace, its world and how long it took.

    Closing it (or leaving its `with` block) closes the world, unless the world was lent by
    the caller (`run_plan(..., world=w)`), who closes it.
    """

    result: RunResult
    trace: Trace
    world: "World"
    wall_time: float
    owns_world: bool = True

    @property
    def warnings(self) -> list[str]:
        """What the run warns of, one line each (the trace meta's "warnings"): objects ARPlace
        had no place for, tables its probabilities are not calibrated for."""
        return list(self.trace.meta.get("warnings", []))

    @property
    def duration(self) -> float:
        """Simulated seconds from start to end."""
        return self.trace.end_time or 0.0

    def close(self) -> None:
        """Close the world if this run made it."""
        if self.owns_world:
            self.world.close()

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_plan(program: Program, spec: "WorldSpec", seed: int = 0, plan: str | None = None,
             meta: dict | None = None, world: "World | None" = None, args: Sequence[Any] = (),
             resolvers: Sequence[LocationResolver] | None = None,
             replacements: Mapping[Term, Term] | None = None) -> Run:
    """Run `plan` of `program` with `args` in a new pybullet world of `spec` (or in `world`),
    resolving locations with `resolvers` in order (default: `location_strategy()`, ARPlace
    with the model shipped for the world's robot), with the code `replacements` by task path (default: the
    program's own), and record a trace (its meta's "warnings": what the location strategies
    warned of, one line each)."""
    from projection.world import World
    from rpl.arplace_locations import model_robot_mismatch

    if resolvers is None:
        resolvers = location_strategy(robot=spec.robot.model)
    for resolver in resolvers:
        why = model_robot_mismatch(getattr(resolver, "model", None), spec.robot.model)
        if why:
            raise InputError(why)
    started = time.perf_counter()
    owns = world is None
    if world is None:
        world = World(spec, seed)
    else:
        if world.spec != spec:
            raise ValueError(f"run_plan: the world lent is of world {world.spec.name}, not of the spec given")
        world.reset(seed)
    trace = Trace({"seed": seed, "world": spec.name, **(meta or {})})
    pms = WorldProcessModules(world, trace)
    chain = ResolverChain(resolvers)
    interpreter = Interpreter(program, pms, chain, [TraceRecorder(trace)], replacements=replacements)
    try:
        result = interpreter.run(plan, args)
    except BaseException:
        if owns:
            world.close()
        raise
    pms.copy_log()
    if chain.warnings:
        trace.meta["warnings"] = list(chain.warnings)
    trace.end(max(pms.clock.now(), trace.last_time))
    return Run(result, trace, world, time.perf_counter() - started, owns)
