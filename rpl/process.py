"""Process modules: the only way a plan reaches the world (a simulation or a robot)."""

from __future__ import annotations

import math
from typing import Any, Sequence

from rpl.clock import Clock
from rpl.designators import Designator, to_term
from rpl.failures import MissingArm, PlanError, PlanFailure
from rpl.poses import Belief, Pose2D, wrap_angle
from rpl.sexp import List, Span, Symbol, to_text


def pose_of(value: Any, span: Span | None = None) -> Pose2D:
    """A pose (x, y, yaw) from `(pose X Y YAW)`, a resolved location designator or a 3-tuple;
    anything else is a mistake in the plan (a PlanError at `span`)."""
    if isinstance(value, Designator) and value.pose is not None:
        return value.pose
    if isinstance(value, List) and len(value) == 4 and value[0] is Symbol("pose"):
        value = tuple(value[1:])
    if type(value) is tuple and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
    ):
        return (float(value[0]), float(value[1]), float(value[2]))
    raise PlanError(f"not a pose: {to_text(to_term(value))} (a pose is (pose X Y YAW) with finite "
                    "numbers, or a location designator)", span)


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


ACTIONS: dict[str, tuple[str, ...]] = {
    "navigate": ("goal",),  # and (stop-before D) to stop D metres of the way before the goal
    "pick-up": ("object",),
    "put-down": ("object", "location"),
}
"""The primitive action types and the properties each needs (besides the optional `arm`)."""

ARMS = ("right", "left")
"""The arms of process modules that have no robot description (test fakes), right first."""


class ProcessModules:
    """The world as the interpreter sees it; subclasses implement the primitive actions.

    `perform` dispatches an action designator on its `(type ...)`: navigate (goal), pick-up
    (object, arm), put-down (object, arm, location). An action without `(arm ...)` leaves the
    choice to the process modules (`choose_arm`). Every method raises `PlanFailure` on failure
    and lets time pass on `clock`.
    """

    clock: Clock
    spec: Any = None
    """The world's map (a `projection.specs.WorldSpec`) for the location strategies that need
    one (FIXED, ARPlace); None if the process modules have none."""
    seed: int = 0
    """Seeds the random choices of location strategies (with the location resolved)."""
    arms: tuple[str, ...] = ARMS
    """The robot's arms, in the order a pick-up that names none takes a free one."""
    robot: str = "the robot"
    """The robot's name, for messages."""

    def robot_pose(self) -> Pose2D:
        """Where the robot believes it is."""
        raise NotImplementedError

    def perceive(self, designator: Designator) -> Belief:
        """Find the object `designator` describes and estimate its pose."""
        raise NotImplementedError

    def navigate(self, pose: Pose2D, stop_before: float = 0.0) -> None:
        """Drive the base to `pose`, or stop `stop_before` metres of the way before it."""
        raise NotImplementedError

    def pick_up(self, obj: Designator, arm: str) -> None:
        """Grasp and lift the perceived object `obj` with `arm`."""
        raise NotImplementedError

    def put_down(self, obj: Designator, arm: str, pose: Pose2D) -> None:
        """Put the object held in `arm` down at `pose`."""
        raise NotImplementedError

    def holding(self) -> dict[str, str]:
        """Object names by the arm that holds them."""
        raise NotImplementedError

    def can_pick_from(self, name: str, arm: str, base: Pose2D, believed: Pose2D) -> bool | None:
        """Whether, standing at `base`, `arm` could grasp the object `name` believed at
        `believed` (its arm motion planned in the robot's belief of the world); None if the
        process modules cannot tell."""
        return None

    def can_put_down_from(self, name: str, arm: str, base: Pose2D, target: Pose2D) -> bool | None:
        """Whether, standing at `base`, `arm` could set the object `name` down at `target`; None
        if the process modules cannot tell."""
        return None

    def can_see_from(self, name: str, base: Pose2D, believed: Pose2D) -> bool | None:
        """Whether the look a pick-up takes before it grasps, from `base`, would see the object
        `name` believed at `believed`; None if the process modules cannot tell (or the pick-up
        takes no look)."""
        return None

    def known_belief(self, obj: Designator) -> Belief | None:
        """What the robot believes about the object `obj` describes: its designator's belief,
        else what the robot's belief store holds for an object of that name."""
        return obj.belief

    def choose_arm(self, obj: Designator, picking: bool) -> str:
        """The arm for an action that names none: the first free one of `arms` for a pick-up,
        the one holding `obj` for a put-down."""
        held = self.holding()
        if not picking:
            arm = next((a for a, name in held.items() if name == name_of(obj)), None)
            if arm is None:
                raise PlanFailure("put-down-failed", f"no arm holds {name_of(obj)}")
            return arm
        arm = next((a for a in self.arms if a not in held), None)
        if arm is None:
            full = {1: "the arm is full", 2: "both arms are full"}.get(len(self.arms), "every arm is full")
            raise PlanFailure("grasp-failed", full)
        return arm

    def perform(self, action: Designator) -> Any:
        """Run the primitive that action designator `action` describes."""
        kind = check_action(action, self.arms, self.robot)
        if kind == "navigate":
            stop = action.get("stop-before")
            if stop is not None and not (isinstance(stop, (int, float)) and not isinstance(stop, bool)
                                         and 0 <= stop < 100):
                raise PlanError(f"action {action}: (stop-before D) takes a distance in metres", action.span)
            return self.navigate(pose_of(action.get("goal"), action.span), float(stop or 0.0))
        obj = action.get("object")
        if not isinstance(obj, Designator) or obj.kind is not Symbol("object"):
            raise PlanError(f"action {action}: (object O) must hold an object designator", action.span)
        picking = kind == "pick-up"
        arm = action.get("arm")
        arm = self.choose_arm(obj, picking) if arm is None else arm.name
        if picking:
            return self.pick_up(obj, arm)
        return self.put_down(obj, arm, pose_of(action.get("location"), action.span))


def check_action(action: Designator, arms: tuple[str, ...] = ARMS, robot: str = "the robot") -> str:
    """The type of a well-formed action designator whose arm (if any) is one of `arms`, those of
    `robot`; a PlanError names what is wrong."""
    kind = action.get("type")
    if not isinstance(kind, Symbol) or kind.name not in ACTIONS:
        known = ", ".join(ACTIONS)
        raise PlanError(f"action {action}: no process module performs actions of type "
                        f"{to_text(to_term(kind)) if kind is not None else '(none given)'} "
                        f"(types: {known})", action.span)
    missing = [key for key in ACTIONS[kind.name] if action.get(key) is None]
    if missing:
        raise PlanError(f"action {action}: a {kind.name} action needs ({missing[0]} ...)", action.span)
    arm = action.get("arm")
    if arm is not None and not (isinstance(arm, Symbol) and arm.name in arms):
        raise MissingArm(f"action {action}", robot, to_text(to_term(arm)), arms, action.span)
    return kind.name


def within(a: Pose2D, b: Pose2D, distance: float, angle: float) -> bool:
    """True if pose `a` is within `distance` metres and `angle` radians of pose `b`."""
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= distance and abs(wrap_angle(a[2] - b[2])) <= angle
