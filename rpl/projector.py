"""Projection of a plan: the interpreter run in a pybullet world, recorded into a trace."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

from reasoning.trace import Trace
from rpl.designators import Belief, Designator
from rpl.failures import PlanFailure
from rpl.interpreter import Interpreter, RunResult
from rpl.locations import ExplicitPose, ResolverChain, is_pick_up_location, is_put_down_location
from rpl.process import Pose, ProcessModules, name_of, numbers, pose_of, pose_term
from rpl.program import Program
from rpl.recorder import TraceRecorder
from rpl.sexp import List, Symbol

S = Symbol
FAILURES = {"navigate": "navigation-failed", "perceive": "object-not-found",
            "pick-up": "grasp-failed", "put-down": "put-down-failed"}


class WorldClock:
    """The simulated clock of a projection world, to the microsecond as its log records are."""

    def __init__(self, world: Any):
        self.world = world

    def now(self) -> float:
        """The world's simulated time in seconds."""
        return round(self.world.time, 6)


def _matrix(rows: Sequence[Sequence[float]]) -> List:
    return List(List(numbers(row)) for row in rows)


def record_log(trace: Trace, record: Any) -> None:
    """Write one projection log record into the trace as a fluent change or an event.

    Fluents: `(loc robot (pose X Y YAW))` (true), `(believed-loc robot (pose X Y YAW))`,
    `(loc OBJ (pose X Y Z YAW))` (true; Z of the object's bottom), `(believed-loc OBJ (pose X Y YAW))`,
    `(object-in-hand OBJ ARM)`. Events: `(collision robot B)`, `(object-perceived OBJ POSE COV)`,
    `(object-lifted OBJ ARM)`, `(object-dropped OBJ ARM)`.
    """
    d, t = record.data, record.time
    if record.kind == "robot-pose":
        trace.set_value(List((S("loc"), S("robot"))), pose_term(d["pose"]), t)
        trace.set_value(List((S("believed-loc"), S("robot"))), pose_term(d["belief"]), t)
    elif record.kind == "object-pose":
        trace.set_value(List((S("loc"), S(d["object"]))), pose_term(d["pose"]), t)
    elif record.kind == "object-in-hand":
        trace.assert_fluent(List((S("object-in-hand"), S(d["object"]), S(d["arm"]))), t)
    elif record.kind == "object-released":
        trace.retract_fluent(List((S("object-in-hand"), S(d["object"]), S(d["arm"]))), t)
    elif record.kind == "collision":
        trace.add_event(List((S("collision"), S(d["a"]), S(d["b"]))), t)
    elif record.kind == "object-perceived":
        trace.set_value(List((S("believed-loc"), S(d["object"]))), pose_term(d["mean"]), t)
        trace.add_event(List((S("object-perceived"), S(d["object"]), pose_term(d["mean"]), _matrix(d["cov"]))), t)
    elif record.kind in ("object-lifted", "object-dropped"):
        trace.add_event(List((S(record.kind), S(d["object"]), S(d["arm"]))), t)


class WorldProcessModules(ProcessModules):
    """The plan's primitives performed in a projection `World`, its log copied into `trace`.

    With `reperceive` (the default) a pick-up first looks at the object again from where the
    robot stands, as a real robot's grasping routine does, so the grasp is planned on a
    close-range estimate while the base pose still came from the belief the location was
    resolved with.
    """

    def __init__(self, world: Any, trace: Trace | None = None, reperceive: bool = True):
        self.world = world
        self.trace = trace
        self.reperceive = reperceive
        self.clock = WorldClock(world)
        self._copied = 0
        self.copy_log()

    def copy_log(self) -> None:
        """Copy the world's new log records into the trace."""
        if self.trace is not None:
            for record in self.world.log[self._copied:]:
                record_log(self.trace, record)
        self._copied = len(self.world.log)

    def _outcome(self, action: str, outcome: Any, subject: str) -> Any:
        self.copy_log()
        if not outcome.success:
            raise PlanFailure(FAILURES[action], f"{action} {subject}: {outcome.reason}",
                              S(outcome.reason) if outcome.reason else None)
        return outcome

    def robot_pose(self) -> Pose:
        """Where the robot believes it is."""
        return tuple(self.world.robot_belief)  # type: ignore[return-value]

    def holding(self) -> dict[str, str]:
        """Object names by the arm that holds them."""
        return {arm: held.name for arm, held in self.world.held.items()}

    def object_for(self, designator: Designator) -> str:
        """The world object a designator describes: by name, else the nearest free one of its type."""
        objects = self.world.spec.objects
        name = designator.name
        if name is not None:
            if all(o.name != name for o in objects):
                raise PlanFailure("object-not-found", f"the world has no object named {name}")
            return name
        kind = designator.get("type")
        held = {h.name for h in self.world.held.values()}
        candidates = [o for o in objects if (kind is None or o.type == getattr(kind, "name", kind))
                      and o.name not in held]
        if not candidates:
            raise PlanFailure("object-not-found", f"no object matches {designator}")
        # the camera measures distances from where the robot truly is, whatever it believes
        x, y, _ = self.world.robot_pose()
        return min(candidates, key=lambda o: math.hypot(o.x - x, o.y - y)).name

    def perceive(self, designator: Designator) -> Belief:
        """Look for the object and estimate its pose."""
        name = self.object_for(designator)
        outcome = self._outcome("perceive", self.world.perceive(name), name)
        return Belief(name, tuple(outcome.belief.mean), outcome.belief.cov)

    def navigate(self, pose: Pose) -> None:
        """Drive to `pose` around the tables."""
        self._outcome("navigate", self.world.navigate(pose), f"to ({pose[0]:.3f}, {pose[1]:.3f}, {pose[2]:.3f})")

    def pick_up(self, obj: Designator, arm: str) -> None:
        """Grasp the object by its handle and lift it."""
        name = name_of(obj)
        if self.reperceive:
            obj.belief = self.perceive(obj)
        believed = obj.belief.pose if obj.belief is not None else None
        self._outcome("pick-up", self.world.pick_up(name, arm, believed), f"{name} with the {arm} arm")

    def put_down(self, obj: Designator, arm: str, pose: Pose) -> None:
        """Put the object held in `arm` down at `pose`."""
        name = name_of(obj)
        self._outcome("put-down", self.world.put_down(name, arm, pose), f"{name} from the {arm} arm")


class FixedLocation:
    """The paper's FIXED strategy: stand at a fixed offset from where the hand must go.

    `(a location (to pick-up) (the object O) (arm A))`: from the perceived object;
    `(a location (to put-down) (a location (pose X Y YAW)) (arm A))`: from the place the object
    is to be put. Facing the nearest table edge, never closer to a table than the robot's
    radius. Locations for several objects are left to other strategies. Without `(arm A)` the
    arm is the one the process modules will choose, so that the base stands where that arm
    reaches.
    """

    def __init__(self, spec: Any, process_modules: ProcessModules):
        self.spec = spec
        self.pm = process_modules

    def resolve(self, location: Designator) -> Pose | None:
        """The FIXED base pose for a one-object pick-up or put-down location."""
        from projection.locations import fixed_base_pose

        target = self.target(location)
        if target is None:
            return None
        try:
            return tuple(fixed_base_pose(self.spec, target, self.arm(location)))  # type: ignore[return-value]
        except ValueError as e:
            raise PlanFailure("location-not-resolved", str(e)) from None

    def arm(self, location: Designator) -> str:
        """The location's `(arm A)`, else the arm the process modules would use."""
        arm = location.get("arm")
        if isinstance(arm, Symbol) and arm.name in ("left", "right"):
            return arm.name
        if is_pick_up_location(location):
            return self.pm.choose_arm(next(location.get_all("object")), picking=True)
        holding = list(self.pm.holding())
        return holding[0] if len(holding) == 1 else "right"

    @staticmethod
    def target(location: Designator) -> Pose | None:
        """Where the hand must go: the perceived object, or the place to put it."""
        if is_pick_up_location(location):
            objects = [o for o in location.get_all("object") if isinstance(o, Designator)]
            if len(objects) != 1:
                return None
            if objects[0].belief is None:
                raise PlanFailure("location-not-resolved", f"{objects[0]} has not been perceived")
            return objects[0].belief.pose
        if is_put_down_location(location):
            places = [p for p in location.get_all("location") if isinstance(p, Designator)]
            if len(places) != 1 or places[0].get("pose") is None:
                return None
            return pose_of(ExplicitPose().resolve(places[0]))
        return None


@dataclass
class Projection:
    """A projected plan run: its result, its trace and how long it took."""

    result: RunResult
    trace: Trace
    world: Any
    wall_time: float

    @property
    def duration(self) -> float:
        """Simulated seconds from start to end."""
        return self.trace.end_time or 0.0


def project(program: Program, spec: Any, seed: int = 0, plan: str | None = None,
            meta: dict | None = None, world: Any = None, args: Sequence[Any] = ()) -> Projection:
    """Run `plan` of `program` with `args` in a new pybullet world of `spec` (or in `world`),
    recording a trace."""
    from projection.world import World

    started = time.perf_counter()
    world = world or World(spec, seed)
    trace = Trace({"seed": seed, "world": spec.name, **(meta or {})})
    pms = WorldProcessModules(world, trace)
    resolver = ResolverChain([ExplicitPose(), FixedLocation(spec, pms)])
    result = Interpreter(program, pms, resolver, [TraceRecorder(trace)]).run(plan, args)
    pms.copy_log()
    trace.end(max(pms.clock.now(), trace.last_time))
    return Projection(result, trace, world, time.perf_counter() - started)
