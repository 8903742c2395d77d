"""Projection of a plan: the interpreter run in a pybullet world, recorded into a trace."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

from reasoning.trace import Trace
from rpl.interpreter import Interpreter, RunResult
from rpl.locations import ExplicitPose, FixedLocation, LocationResolver, ResolverChain
from rpl.program import Program
from rpl.recorder import TraceRecorder
from rpl.world_modules import WorldProcessModules

if TYPE_CHECKING:
    from projection.specs import WorldSpec
    from projection.world import World

DEFAULT_RESOLVERS: tuple[LocationResolver, ...] = (ExplicitPose(), FixedLocation())
"""Location strategies of a projection unless told otherwise: explicit poses, then FIXED."""


@dataclass
class Projection:
    """A projected plan run: its result, its trace, its world and how long it took.

    Closing it (or leaving its `with` block) closes the world, unless the world was lent by
    the caller (`project(..., world=w)`), who closes it.
    """

    result: RunResult
    trace: Trace
    world: "World"
    wall_time: float
    owns_world: bool = True

    @property
    def duration(self) -> float:
        """Simulated seconds from start to end."""
        return self.trace.end_time or 0.0

    def close(self) -> None:
        """Close the world if this projection made it."""
        if self.owns_world:
            self.world.close()

    def __enter__(self) -> "Projection":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def project(program: Program, spec: "WorldSpec", seed: int = 0, plan: str | None = None,
            meta: dict | None = None, world: "World | None" = None, args: Sequence[Any] = (),
            resolvers: Sequence[LocationResolver] = DEFAULT_RESOLVERS) -> Projection:
    """Run `plan` of `program` with `args` in a new pybullet world of `spec` (or in `world`,
    reset first), resolving locations with `resolvers` in order, and record a trace."""
    from projection.world import World

    started = time.perf_counter()
    owns = world is None
    if world is None:
        world = World(spec, seed)
    else:
        if world.spec != spec:
            raise ValueError(f"project: the world lent is of world {world.spec.name}, not of the spec given")
        world.reset(seed)
    trace = Trace({"seed": seed, "world": spec.name, **(meta or {})})
    pms = WorldProcessModules(world, trace)
    interpreter = Interpreter(program, pms, ResolverChain(resolvers), [TraceRecorder(trace)])
    try:
        result = interpreter.run(plan, args)
    except BaseException:
        if owns:
            world.close()
        raise
    pms.copy_log()
    trace.end(max(pms.clock.now(), trace.last_time))
    return Projection(result, trace, world, time.perf_counter() - started, owns)
