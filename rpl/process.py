"""Process modules: the only way a plan reaches the world (a simulation or a robot)."""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

from rpl.designators import Belief, Designator, to_term
from rpl.failures import PlanFailure
from rpl.sexp import List, Symbol, to_text
from rpl.tasks import Clock, SimClock

Pose = tuple[float, float, float]


def pose_of(value: Any) -> Pose:
    """A pose (x, y, yaw) from `(pose X Y YAW)`, a resolved location designator or a 3-tuple."""
    if isinstance(value, Designator) and value.pose is not None:
        return value.pose
    if isinstance(value, List) and len(value) == 4 and value[0] is Symbol("pose"):
        value = tuple(value[1:])
    if isinstance(value, tuple) and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
    ):
        return (float(value[0]), float(value[1]), float(value[2]))
    raise PlanFailure("location-not-resolved", f"not a pose (x y yaw, finite numbers): {to_text(to_term(value))}")


def numbers(values: Sequence[float]) -> tuple[float, ...]:
    """Floats to the micrometre (or microradian), without negative zeros, for terms."""
    return tuple(round(float(v), 6) + 0.0 for v in values)


def pose_term(pose: Sequence[float]) -> List:
    """The term `(pose X Y YAW)` (or `(pose X Y Z YAW)`)."""
    return List((Symbol("pose"), *numbers(pose)))


def name_of(value: Any) -> str:
    """The name of an object designator (perceived or given) or of a symbol."""
    if isinstance(value, Designator) and value.name is not None:
        return str(value.name)
    if isinstance(value, Symbol):
        return value.name
    if isinstance(value, str):
        return value
    raise PlanFailure("object-not-found", f"no object named by {value}")


class ProcessModules:
    """The world as the interpreter sees it; subclasses implement the primitive actions.

    `perform` dispatches an action designator on its `(type ...)`: navigate (goal), pick-up
    (object, arm), put-down (object, arm, location). An action without `(arm ...)` leaves the
    choice to the process modules (`choose_arm`). Every method raises `PlanFailure` on failure
    and lets time pass on `clock`.
    """

    clock: Clock

    def robot_pose(self) -> Pose:
        """Where the robot believes it is."""
        raise NotImplementedError

    def perceive(self, designator: Designator) -> Belief:
        """Find the object `designator` describes and estimate its pose."""
        raise NotImplementedError

    def navigate(self, pose: Pose) -> None:
        """Drive the base to `pose`."""
        raise NotImplementedError

    def pick_up(self, obj: Designator, arm: str) -> None:
        """Grasp and lift the perceived object `obj` with `arm`."""
        raise NotImplementedError

    def put_down(self, obj: Designator, arm: str, pose: Pose) -> None:
        """Put the object held in `arm` down at `pose`."""
        raise NotImplementedError

    def holding(self) -> dict[str, str]:
        """Object names by the arm that holds them."""
        raise NotImplementedError

    def choose_arm(self, obj: Designator, picking: bool) -> str:
        """The arm for an action that names none: the free one for a pick-up (right first),
        the one holding `obj` for a put-down."""
        held = self.holding()
        if not picking:
            arm = next((a for a, name in held.items() if name == name_of(obj)), None)
            if arm is None:
                raise PlanFailure("put-down-failed", f"no arm holds {name_of(obj)}")
            return arm
        arm = next((a for a in ("right", "left") if a not in held), None)
        if arm is None:
            raise PlanFailure("grasp-failed", "both arms are full")
        return arm

    def perform(self, action: Designator) -> Any:
        """Run the primitive that action designator `action` describes."""
        kind = action.get("type")
        handler: Callable[[Designator], Any] | None = {
            Symbol("navigate"): lambda a: self.navigate(pose_of(a.get("goal"))),
            Symbol("pick-up"): lambda a: self.pick_up(self._object(a), self._arm(a, True)),
            Symbol("put-down"): lambda a: self.put_down(
                self._object(a), self._arm(a, False), pose_of(a.get("location"))
            ),
        }.get(kind)
        if handler is None:
            raise PlanFailure("unknown-action", f"no process module performs actions of type {kind}")
        return handler(action)

    @staticmethod
    def _object(action: Designator) -> Designator:
        obj = action.get("object")
        if not isinstance(obj, Designator):
            raise PlanFailure("object-not-found", f"action {action} names no object designator")
        return obj

    def _arm(self, action: Designator, picking: bool) -> str:
        arm = action.get("arm")
        if arm is None:
            return self.choose_arm(self._object(action), picking)
        if arm not in (Symbol("left"), Symbol("right")):
            raise PlanFailure("manipulation-failed", f"action {action}: the arm is left or right, not {arm}")
        return arm.name


class InMemoryProcessModules(ProcessModules):
    """A world of named objects and a robot with scripted outcomes and durations, for tests.

    `outcomes` maps an action type (navigate, perceive, pick-up, put-down) to a list consumed
    in order: None succeeds, a string fails with that failure class. `durations` gives the
    simulated seconds each action takes. Every call is appended to `log`.
    """

    DURATIONS = {"navigate": 10.0, "perceive": 1.0, "pick-up": 4.0, "put-down": 4.0}

    def __init__(
        self,
        objects: dict[str, dict[str, Any]],
        robot_pose: Pose = (0.0, 0.0, 0.0),
        durations: dict[str, float] | None = None,
        outcomes: dict[str, list[str | None]] | None = None,
        clock: SimClock | None = None,
    ):
        self.objects = {name: dict(props) for name, props in objects.items()}
        self.pose = robot_pose
        self.durations = {**self.DURATIONS, **(durations or {})}
        self.outcomes = {k: list(v) for k, v in (outcomes or {}).items()}
        self.clock = clock or SimClock()
        self.holding_arms: dict[str, str] = {}
        self.log: list[tuple[float, str, tuple]] = []

    def _act(self, action: str, *args: Any) -> None:
        self.log.append((self.clock.now(), action, args))
        self.clock.advance(self.durations[action])
        queue = self.outcomes.get(action)
        failure = queue.pop(0) if queue else None
        if failure is not None:
            raise PlanFailure(failure, f"{action} {' '.join(map(str, args))} failed (scripted)")

    def robot_pose(self) -> Pose:
        """Where the robot is (the in-memory robot knows exactly)."""
        return self.pose

    def holding(self) -> dict[str, str]:
        """Object names by the arm that holds them."""
        return dict(self.holding_arms)

    def perceive(self, designator: Designator) -> Belief:
        """The first object whose properties match the designator's name and type."""
        wanted = {k.name: v for k, (v, *_) in designator.properties if k.name in ("name", "type")}
        for name, props in self.objects.items():
            have = {"name": Symbol(name), "type": Symbol(str(props.get("type", "")))}
            if all(have.get(k) == v for k, v in wanted.items()):
                self._act("perceive", name)
                return Belief(name, tuple(props["pose"]), ((0.0,) * 3,) * 3)
        self._act("perceive", designator)
        raise PlanFailure("object-not-found", f"no object matches {designator}")

    def navigate(self, pose: Pose) -> None:
        """Move the robot to `pose` after the navigate duration."""
        self._act("navigate", pose)
        self.pose = pose

    def pick_up(self, obj: Designator, arm: str) -> None:
        """Take the object into `arm`."""
        name = name_of(obj)
        if arm in self.holding_arms:
            raise PlanFailure("grasp-failed", f"the {arm} arm already holds {self.holding_arms[arm]}")
        self._act("pick-up", name, arm)
        self.holding_arms[arm] = name

    def put_down(self, obj: Designator, arm: str, pose: Pose) -> None:
        """Put the object in `arm` down at `pose`."""
        name = name_of(obj)
        if self.holding_arms.get(arm) != name:
            raise PlanFailure("put-down-failed", f"the {arm} arm does not hold {name}")
        self._act("put-down", name, arm, pose)
        del self.holding_arms[arm]
        self.objects[name]["pose"] = pose


def within(a: Pose, b: Pose, distance: float, angle: float) -> bool:
    """True if pose `a` is within `distance` metres and `angle` radians of pose `b`."""
    dyaw = (a[2] - b[2] + math.pi) % (2 * math.pi) - math.pi
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= distance and abs(dyaw) <= angle
