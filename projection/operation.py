"""Process-module operations recorded one way: a start record, a finish record, an Outcome.

Every operation (navigate, perceive, pick-up, put-down) logs `(operation NAME started)` when it
begins and `succeeded` or `failed` with a reason when it ends; the reason is one of `REASONS`,
the one vocabulary that failures in the trace and plan flaws match on.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from projection.belief import Belief
from projection.outcome import Outcome

if TYPE_CHECKING:
    from projection.world import World

REASONS: dict[str, str] = {
    # any operation that moves the robot
    "collision": "the robot (base, arm or a held object) touched a table, wall, object or its "
                 "other arm; the motion stopped where it was",
    # navigate
    "not-a-pose": "the navigation goal has a coordinate that is not a finite number",
    "goal-in-obstacle": "the navigation goal lies inside a table or wall",
    "off-map": "the navigation goal is farther than navigation.MAP_REACH from every table and wall",
    "no-path": "no collision-free path for the base to the goal",
    # perceive
    "out-of-range": "the object is farther from the camera than the noise model's max_range",
    "not-in-view": "the object is outside the camera's field of view with the head turned as far "
                   "as it goes towards where the object was expected",
    "occluded": "too few rays from the camera reach the object: a wall, table, object or the "
                "robot itself is in between",
    # pick-up
    "unknown-pose": "a pick-up of an object the robot has no belief about",
    "hand-occupied": "the arm already holds an object",
    "unreachable": "no inverse-kinematics solution reaches any grasp (or place) pose",
    "blocked": "the arm reaches the pose, but every solution collides or the motion planner "
               "found no collision-free path to it within its budget",
    "missed": "the fingers closed on nothing: the object was not between them",
    "slipped": "the object was between the fingers but did not end up lifted",
    # put-down
    "not-holding": "a put-down of an object the arm does not hold",
    "not-on-table": "the put-down target is not on a table",
    "fell": "the placed object is not upright",
    "misplaced": "the placed object is not on the table within manipulation.PLACE_TOLERANCE of "
                 "the target",
}
"""Every failure reason an operation can report, with what it means."""


class Operation:
    """One running operation of a World: logs its start on creation, its end on `succeed`/`fail`."""

    def __init__(self, world: "World", name: str, args: tuple) -> None:
        self.world = world
        self.name = name
        self.args = args
        self.start = world.clock.now()
        world.log.record("operation", name=name, status="started", reason="", args=args)

    def succeed(self, belief: Belief | None = None, **details: object) -> Outcome:
        """Log the success and return its Outcome."""
        return self._finish(True, "", belief, details)

    def fail(self, reason: str, **details: object) -> Outcome:
        """Log the failure with a reason from REASONS and return its Outcome."""
        if reason not in REASONS:
            raise ValueError(f"unknown failure reason {reason!r} (reasons: {', '.join(REASONS)})")
        return self._finish(False, reason, None, details)

    def _finish(self, success: bool, reason: str, belief: Belief | None,
                details: dict[str, object]) -> Outcome:
        log = self.world.log
        log.record_moved_objects(self.world.object_poses())
        log.record("operation", name=self.name, status="succeeded" if success else "failed",
                   reason=reason, args=self.args)
        return Outcome(success, reason, self.world.clock.now() - self.start, belief, details)
