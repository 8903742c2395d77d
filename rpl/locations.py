"""Location resolution: turning `(a location ...)` into a pose when the plan reaches it.

A resolver is a strategy that answers for some location designators: `(a location (pose X Y
YAW))` (ExplicitPose), the paper's FIXED offset from an object (FixedLocation), ARPlace. It
returns a `Resolution`: the pose, the probability of success it expects (if it knows one) and
other candidates it considered; the interpreter records the choice in the trace. A strategy
that handles a location but has no answer for it says why (`Unavailable`, with `Note`s): the
next strategy is tried, and the notes are recorded as trace events `(KIND TASK OBJECT REASON)`
and collected, one line each, in `ResolverChain.warnings`: nothing falls back silently.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Protocol, Sequence

from rpl.designators import Designator
from rpl.failures import MissingArm, PlanFailure
from rpl.poses import Belief, Pose2D
from rpl.process import ProcessModules, pose_of
from rpl.sexp import List, Symbol


@dataclass(frozen=True)
class Note:
    """What a strategy says about one object of a location: recorded as the trace event
    `(KIND TASK OBJECT REASON)` (e.g. `(arplace-unavailable 7 cup-1 outside-learned-range)`);
    `text` is the one-line warning a run prints once."""

    kind: str
    obj: str
    reason: str
    text: str


@dataclass(frozen=True)
class Unavailable:
    """A strategy's answer that it handles a location but has no pose for it, and why.

    `probability` is what the strategy still knows of every pose: 0.0 when no pose can succeed
    (every place from which the grasp could succeed is blocked); None when it does not know.
    The pose another strategy then chooses carries it."""

    notes: tuple[Note, ...]
    probability: float | None = None


@dataclass(frozen=True)
class Resolution:
    """A resolved location: the pose, the expected probability of success, other candidates,
    the strategy that chose it and what the strategies said on the way (`notes`)."""

    pose: Pose2D
    probability: float | None = None
    candidates: tuple[tuple[Pose2D, float], ...] = ()
    strategy: str = ""
    notes: tuple[Note, ...] = ()


class Unresolved(PlanFailure):
    """A `location-not-resolved` failure, with what the strategies said on the way (`notes`)."""

    def __init__(self, message: str, notes: tuple[Note, ...] = ()):
        super().__init__("location-not-resolved", message)
        self.notes = notes


class LocationResolver(Protocol):
    """A strategy that turns some location designators into poses."""

    def resolve(self, location: Designator, pm: ProcessModules) -> Resolution | Unavailable | None:
        """The resolution of `location` for the robot behind `pm`; `Unavailable` if this
        strategy handles it but has no answer; None if it does not handle it."""


class ExplicitPose:
    """Resolves `(a location (pose X Y YAW))` to that pose (a location with no purpose `to`),
    and `(a location (pose DX DY YAW) (relative-to O))` to the pose DX, DY (world axes) from
    where the robot believes the object O is now, turned to YAW: a place given relative to an
    object (a target the object's uncertainty carries over to)."""

    def resolve(self, location: Designator, pm: ProcessModules | None) -> Resolution | None:
        """The given pose, if the designator has one and names no purpose."""
        pose = location.get("pose")
        if pose is None or location.get("to") is not None:
            return None
        value = tuple(pose) if isinstance(pose, List) and len(pose) == 3 else pose
        given = pose_of(value, location.span)
        anchor = anchor_belief(location, pm)
        if anchor is not None:
            given = (anchor.mean[0] + given[0], anchor.mean[1] + given[1], given[2])
        return Resolution(given, strategy="pose")


def anchor_belief(location: Designator, pm: ProcessModules | None) -> Belief | None:
    """What the robot believes of the object a location is given `(relative-to O)`; None for a
    location given in the world; a failure if O has not been perceived."""
    anchor = location.get("relative-to")
    if anchor is None:
        return None
    if not isinstance(anchor, Designator) or anchor.kind is not Symbol("object"):
        raise PlanFailure("location-not-resolved", f"{location}: (relative-to O) takes an object designator")
    belief = anchor.belief if pm is None else pm.known_belief(anchor)
    if belief is None:
        raise PlanFailure("location-not-resolved", f"{anchor} has not been perceived")
    return belief


class FixedLocation:
    """The paper's FIXED strategy: stand at a fixed offset from where the hand must go.

    `(a location (to pick-up) (the object O) (arm A))`: from the perceived object;
    `(a location (to put-down) (a location (pose X Y YAW)) (arm A))`: from the place the object
    is to be put. Facing the nearest table edge, never closer to a table than the robot's
    radius. Locations for several objects are left to other strategies. Without `(arm A)` the
    arm is the one the process modules will choose, so that the base stands where that arm
    reaches. Needs process modules with a world map (`pm.spec`).
    """

    def resolve(self, location: Designator, pm: ProcessModules) -> Resolution | None:
        """The FIXED base pose for a one-object pick-up or put-down location."""
        from projection.locations import fixed_base_pose

        target = self.target(location)
        if target is None or pm.spec is None:
            return None
        try:
            pose = fixed_base_pose(pm.spec, target, self.arm(location, pm))
        except ValueError as e:
            raise PlanFailure("location-not-resolved", str(e)) from None
        return Resolution(tuple(pose), strategy="fixed")  # type: ignore[arg-type]

    @staticmethod
    def arm(location: Designator, pm: ProcessModules) -> str:
        """The location's `(arm A)`, else the arm the process modules would use."""
        arm = location.get("arm")
        if isinstance(arm, Symbol) and arm.name in pm.arms:
            return arm.name
        if is_pick_up_location(location):
            return pm.choose_arm(next(location.get_all("object")), picking=True)
        holding = list(pm.holding())
        return holding[0] if len(holding) == 1 else pm.arms[0]

    @staticmethod
    def target(location: Designator) -> Pose2D | None:
        """Where the hand must go: the perceived object, or the place to put it."""
        if is_pick_up_location(location):
            objects = [o for o in location.get_all("object") if isinstance(o, Designator)]
            if len(objects) != 1:
                return None
            if objects[0].belief is None:
                raise PlanFailure("location-not-resolved", f"{objects[0]} has not been perceived")
            return objects[0].belief.mean
        if is_put_down_location(location):
            places = [p for p in location.get_all("location") if isinstance(p, Designator)]
            if len(places) != 1 or places[0].get("pose") is None:
                return None
            explicit = ExplicitPose().resolve(places[0], None)  # type: ignore[arg-type]
            return explicit.pose if explicit else None
        return None


class ResolverChain:
    """Tries resolvers in order; the first that answers wins. What the strategies said on the
    way (their notes) goes with the answer, and into `warnings`: one line per distinct note."""

    def __init__(self, resolvers: Sequence[LocationResolver]):
        self.resolvers = list(resolvers)
        self.warnings: list[str] = []

    def resolve(self, location: Designator, pm: ProcessModules) -> Resolution:
        """The resolution of `location`, or a `location-not-resolved` failure (`Unresolved`);
        a PlanError if it names an arm the robot does not have."""
        if pm is not None:  # (resolvers tried without process modules: nothing to check against)
            check_arms(location, pm)
        notes: list[Note] = []
        known: float | None = None     # what an unavailable strategy knows of every pose
        for resolver in self.resolvers:
            try:
                answer = resolver.resolve(location, pm)
            except PlanFailure as e:
                if not notes:
                    raise
                self.warn(notes, "no other strategy resolves the location")
                raise Unresolved(e.message or e.kind, tuple(notes)) from None
            if isinstance(answer, Unavailable):
                notes += answer.notes
                known = answer.probability if known is None else known
            elif answer is not None:
                self.warn(notes, "standing at the FIXED offset instead" if answer.strategy == "fixed"
                          else f"resolved by the {answer.strategy or 'next'} strategy instead")
                self.warn(answer.notes)
                p = answer.probability if answer.probability is not None else known
                return dataclasses.replace(answer, probability=p, notes=tuple(notes) + answer.notes)
        self.warn(notes, "no other strategy resolves the location")
        why = "; ".join(n.text for n in notes)
        raise Unresolved(f"no strategy resolves {location}" + (f" ({why})" if why else ""), tuple(notes))

    def warn(self, notes: Sequence[Note], then: str = "") -> None:
        """Add the notes' lines (with what happened next) to `warnings`, each line once."""
        for note in notes:
            line = f"{note.text}; {then}" if then else note.text
            if line not in self.warnings:
                self.warnings.append(line)


def check_arms(location: Designator, pm: ProcessModules) -> None:
    """A MissingArm if `location` names an `(arm A)` the process modules' robot does not have."""
    for arm in location.get_all("arm"):
        if isinstance(arm, Symbol) and arm.name not in pm.arms:
            raise MissingArm(f"location {location}", pm.robot, arm.name, pm.arms, location.span)


def is_pick_up_location(location: Designator) -> bool:
    """True for `(a location (to pick-up) ...)` for pick-ups only (no put-down with them)."""
    return set(location.get_all("to")) == {Symbol("pick-up")}


def is_put_down_location(location: Designator) -> bool:
    """True for `(a location (to put-down) ...)` for put-downs only (no pick-up with them)."""
    return set(location.get_all("to")) == {Symbol("put-down")}
