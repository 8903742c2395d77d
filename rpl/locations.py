"""Location resolution: turning `(a location ...)` into a pose when the plan reaches it."""

from __future__ import annotations

import math
from typing import Protocol, Sequence

from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.process import Pose, pose_of
from rpl.sexp import List, Symbol


class LocationResolver(Protocol):
    """A strategy that turns some location designators into poses."""

    def resolve(self, location: Designator) -> Pose | None:
        """The pose for `location`, or None if this strategy does not handle it."""


class ExplicitPose:
    """Resolves `(a location (pose X Y YAW))` to that pose (a location with no purpose `to`)."""

    def resolve(self, location: Designator) -> Pose | None:
        """The given pose, if the designator has one and names no purpose."""
        pose = location.get("pose")
        if pose is None or location.get("to") is not None:
            return None
        return pose_of(tuple(pose) if isinstance(pose, List) and len(pose) == 3 else pose)


class OffsetFromObjects:
    """Stands `distance` metres from the perceived objects along `approach_yaw`, facing them.

    For `(a location (to pick-up) (the object ...)...)` in worlds without tables (tests, the
    in-memory process modules); with several objects it faces their centroid.
    """

    def __init__(self, distance: float = 0.6, approach_yaw: float = math.pi):
        self.distance, self.approach_yaw = distance, approach_yaw

    def resolve(self, location: Designator) -> Pose | None:
        """A pose in front of the location's objects, if they have been perceived."""
        objects = [o for o in location.get_all("object") if isinstance(o, Designator)]
        if not objects:
            return None
        missing = [o for o in objects if o.belief is None]
        if missing:
            raise PlanFailure("location-not-resolved", f"{missing[0]} has not been perceived")
        x = sum(o.belief.pose[0] for o in objects) / len(objects)
        y = sum(o.belief.pose[1] for o in objects) / len(objects)
        bx = x + self.distance * math.cos(self.approach_yaw)
        by = y + self.distance * math.sin(self.approach_yaw)
        return (bx, by, math.atan2(y - by, x - bx))


class ResolverChain:
    """Tries resolvers in order; the first that answers wins."""

    def __init__(self, resolvers: Sequence[LocationResolver]):
        self.resolvers = list(resolvers)

    def resolve(self, location: Designator) -> Pose:
        """The pose of `location`, or a `location-not-resolved` failure."""
        for resolver in self.resolvers:
            pose = resolver.resolve(location)
            if pose is not None:
                return pose
        raise PlanFailure("location-not-resolved", f"no strategy resolves {location}")


def is_pick_up_location(location: Designator) -> bool:
    """True for `(a location (to pick-up) ...)`."""
    return location.get("to") is Symbol("pick-up")


def is_put_down_location(location: Designator) -> bool:
    """True for `(a location (to put-down) ...)`."""
    return location.get("to") is Symbol("put-down")
