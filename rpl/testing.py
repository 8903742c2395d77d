"""Test doubles: process modules over a scripted in-memory world, and a location resolver for
worlds without tables. For tests and examples that need no physics."""

from __future__ import annotations

import math
from typing import Any

from projection.belief import Belief
from rpl.poses import Pose2D
from reasoning.trace import Trace
from rpl.clock import SimClock
from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.locations import Resolution
from rpl.process import ProcessModules, name_of, pose_term
from rpl.sexp import List, Symbol


class InMemoryProcessModules(ProcessModules):
    """A world of named objects and a robot with scripted outcomes and durations, for tests.

    `outcomes` maps an action type (navigate, perceive, pick-up, put-down) to a list consumed
    in order: None succeeds, a string fails with that failure class. `durations` gives the
    simulated seconds each action takes. Every call is appended to `log`. Given a `trace`, the
    robot's pose is recorded there as the fluent `(loc robot (pose X Y YAW))`, as a run in the
    simulation records it; `arrival_error` (dx, dy, dyaw) is added to every navigation's goal.
    `spec` and `seed` are the world map and seed the location strategies see (none, 0).
    """

    DURATIONS = {"navigate": 10.0, "perceive": 1.0, "pick-up": 4.0, "put-down": 4.0}

    def __init__(
        self,
        objects: dict[str, dict[str, Any]],
        robot_pose: Pose2D = (0.0, 0.0, 0.0),
        durations: dict[str, float] | None = None,
        outcomes: dict[str, list[str | None]] | None = None,
        clock: SimClock | None = None,
        trace: Trace | None = None,
        arrival_error: Pose2D = (0.0, 0.0, 0.0),
        spec: Any = None,
        seed: int = 0,
    ):
        self.objects = {name: dict(props) for name, props in objects.items()}
        self.pose = robot_pose
        self.durations = {**self.DURATIONS, **(durations or {})}
        self.outcomes = {k: list(v) for k, v in (outcomes or {}).items()}
        self.clock = clock or SimClock()
        self.holding_arms: dict[str, str] = {}
        self.log: list[tuple[float, str, tuple]] = []
        self.trace = trace
        self.arrival_error = arrival_error
        self.spec, self.seed = spec, seed
        self._record_pose()

    def _record_pose(self) -> None:
        if self.trace is not None:
            self.trace.set_value(List((Symbol("loc"), Symbol("robot"))), pose_term(self.pose),
                                 self.clock.now())

    def _act(self, action: str, *args: Any) -> None:
        self.log.append((self.clock.now(), action, args))
        self.clock.advance(self.durations[action])
        queue = self.outcomes.get(action)
        failure = queue.pop(0) if queue else None
        if failure is not None:
            raise PlanFailure(failure, f"{action} {' '.join(map(str, args))} failed (scripted)")

    def robot_pose(self) -> Pose2D:
        """Where the robot believes it is: the goal of its last navigation."""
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
                return Belief(name, tuple(props["pose"]))
        self._act("perceive", designator)
        raise PlanFailure("object-not-found", f"no object matches {designator}")

    def navigate(self, pose: Pose2D, stop_before: float = 0.0) -> None:
        """Move the robot to `pose` (plus `arrival_error`) after the navigate duration; with
        `stop_before`, to the point that far before it on the straight line."""
        self._act("navigate", pose)
        d = math.hypot(pose[0] - self.pose[0], pose[1] - self.pose[1])
        if stop_before > 0 and d > stop_before:
            f = 1 - stop_before / d
            pose = (self.pose[0] + (pose[0] - self.pose[0]) * f, self.pose[1] + (pose[1] - self.pose[1]) * f,
                    math.atan2(pose[1] - self.pose[1], pose[0] - self.pose[0]))
        e = self.arrival_error
        self.pose = pose
        if self.trace is not None:
            true = (pose[0] + e[0], pose[1] + e[1], pose[2] + e[2])
            self.trace.set_value(List((Symbol("loc"), Symbol("robot"))), pose_term(true),
                                 self.clock.now())

    def pick_up(self, obj: Designator, arm: str) -> None:
        """Take the object into `arm`."""
        name = name_of(obj)
        if arm in self.holding_arms:
            raise PlanFailure("grasp-failed", f"the {arm} arm already holds {self.holding_arms[arm]}")
        self._act("pick-up", name, arm)
        self.holding_arms[arm] = name

    def put_down(self, obj: Designator, arm: str, pose: Pose2D) -> None:
        """Put the object in `arm` down at `pose`."""
        name = name_of(obj)
        if self.holding_arms.get(arm) != name:
            raise PlanFailure("put-down-failed", f"the {arm} arm does not hold {name}")
        self._act("put-down", name, arm, pose)
        del self.holding_arms[arm]
        self.objects[name]["pose"] = pose


class OffsetFromObjects:
    """Stands `distance` metres from the perceived objects along `approach_yaw`, facing them.

    For `(a location (to pick-up) (the object ...)...)` in worlds without tables; with several
    objects it faces their centroid.
    """

    def __init__(self, distance: float = 0.6, approach_yaw: float = math.pi):
        self.distance, self.approach_yaw = distance, approach_yaw

    def resolve(self, location: Designator, pm: ProcessModules) -> Resolution | None:
        """A pose in front of the location's objects, if they have been perceived."""
        objects = [o for o in location.get_all("object") if isinstance(o, Designator)]
        if not objects:
            return None
        missing = [o for o in objects if o.belief is None]
        if missing:
            raise PlanFailure("location-not-resolved", f"{missing[0]} has not been perceived")
        x = sum(o.belief.mean[0] for o in objects) / len(objects)
        y = sum(o.belief.mean[1] for o in objects) / len(objects)
        bx = x + self.distance * math.cos(self.approach_yaw)
        by = y + self.distance * math.sin(self.approach_yaw)
        return Resolution((bx, by, math.atan2(y - by, x - bx)))
