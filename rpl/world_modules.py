"""Process modules that perform a plan's primitives in a projection `World`.

The robot decides on its beliefs (its believed base pose, perceived object poses); the physics
decides the outcome. Each operation's new log records are copied into the trace as they
happen (`rpl.world_log`), and a failed operation is the plan failure of its class, the
operation's reason (`projection.operation.REASONS`) its cause.

Perception looks with the head camera and perceives every object in view; the robot keeps one
belief per object name (the world's belief store), and a designator's belief comes from it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import projection
from projection.belief import Belief, BeliefStore
from projection.geometry import Pose2D
from reasoning.trace import Trace
from rpl.clock import WorldClock
from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.process import ProcessModules, name_of, pose_term
from rpl.sexp import Symbol, to_text
from rpl.world_log import record_log

if TYPE_CHECKING:
    from projection.outcome import Outcome
    from projection.specs import WorldSpec
    from projection.world import World

FAILURES = {"navigate": "navigation-failed", "perceive": "object-not-found",
            "pick-up": "grasp-failed", "put-down": "put-down-failed"}
"""The plan failure class of each failed operation."""


class WorldProcessModules(ProcessModules):
    """The plan's primitives performed in a projection `World`, its log copied into `trace`.

    With `reperceive` (the default) a pick-up first looks at the object again from where the
    robot stands, as a real robot's grasping routine does, so the grasp is planned on a
    close-range estimate while the base pose still came from the belief the location was
    resolved with.
    """

    def __init__(self, world: "World", trace: Trace | None = None, reperceive: bool = True):
        self.world = world
        self.trace = trace
        self.reperceive = reperceive
        self.clock = WorldClock(world)
        self._carry_key: tuple | None = None
        self._carry: dict = {}
        self._copied = 0
        self.copy_log()

    @property
    def spec(self) -> "WorldSpec":
        """The world's map: tables, walls, objects as first placed, noise model."""
        return self.world.spec

    def copy_log(self) -> None:
        """Copy the world's new log records into the trace."""
        if self.trace is not None:
            for record in self.world.log[self._copied:]:
                record_log(self.trace, record)
        self._copied = len(self.world.log)

    def _outcome(self, action: str, outcome: "Outcome", subject: str) -> "Outcome":
        self.copy_log()
        if not outcome.success:
            raise PlanFailure(FAILURES[action], f"{action} {subject}: {outcome.reason}",
                              Symbol(outcome.reason) if outcome.reason else None)
        return outcome

    def robot_pose(self) -> Pose2D:
        """Where the robot believes it is."""
        return tuple(self.world.beliefs.robot)  # type: ignore[return-value]

    def holding(self) -> dict[str, str]:
        """Object names by the arm that holds them."""
        return {arm: held.name for arm, held in self.world.held.items()}

    @property
    def beliefs(self) -> BeliefStore:
        """The robot's belief store: the latest belief of every object it has seen, by name."""
        return self.world.beliefs

    def belief_of(self, designator: Designator) -> Belief | None:
        """The stored belief of the object a designator names (None if never seen)."""
        name = designator.name
        return self.world.beliefs.get(str(name)) if name is not None else None

    def known_belief(self, obj: Designator) -> Belief | None:
        """The designator's belief, else the belief store's for the object's name."""
        return obj.belief if obj.belief is not None else self.belief_of(obj)

    @property
    def arms(self) -> tuple[str, ...]:  # type: ignore[override]
        """The robot's arms, rightmost mount first (the order a free arm is chosen in)."""
        return self.world.robot.description.arms_by_side

    @property
    def robot(self) -> str:  # type: ignore[override]
        """The robot's description name."""
        return self.world.robot.description.name

    @property
    def seed(self) -> int:
        """The seed of the world's noise; strategies derive their random choices from it."""
        return self.world.seed

    def object_for(self, designator: Designator) -> str:
        """The world object a designator describes: by name, else the nearest free one of its
        type by what the robot knows (its beliefs, else the map's poses), from where it
        believes it stands."""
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
        x, y, _ = self.world.beliefs.robot

        def distance(o) -> float:
            ox, oy, _ = self.world.beliefs[o.name].mean if o.name in self.world.beliefs else o.pose
            return math.hypot(ox - x, oy - y)

        return min(candidates, key=distance).name

    def perceive(self, designator: Designator) -> Belief:
        """Look for the object with the head camera; every object in view is perceived into
        the belief store, and the designated one's belief is returned."""
        name = self.object_for(designator)
        return self._outcome("perceive", projection.perceive(self.world, name), name).belief

    def navigate(self, pose: Pose2D, stop_before: float = 0.0) -> None:
        """Drive to `pose` around the tables (or stop `stop_before` metres of path before it)."""
        self._outcome("navigate", projection.navigate(self.world, pose, stop_before),
                      f"to {to_text(pose_term(pose))}")

    def pick_up(self, obj: Designator, arm: str) -> None:
        """Grasp the object by its handle and lift it."""
        name = name_of(obj)
        if self.reperceive:
            obj.belief = self.perceive(obj)
        believed = obj.belief.mean if obj.belief is not None else None
        self._outcome("pick-up", projection.pick_up(self.world, name, arm, believed),
                      f"{name} with the {arm} arm")

    def can_pick_from(self, name: str, arm: str, base: Pose2D, believed: Pose2D) -> bool | None:
        """Whether, standing at `base`, `arm` could grasp `name` believed at `believed`: its
        grasp and lift planned in the planning scene, nothing moved; None while the arm holds
        something (the pick-up fails for that, wherever the robot stands)."""
        if arm in self.world.held:
            return None
        return projection.can_pick_from(self.world, name, arm, base, believed)

    def can_see_from(self, name: str, base: Pose2D, believed: Pose2D) -> bool | None:
        """Whether the close-range look before a pick-up, from `base`, would see `name` believed
        at `believed` past the robot's own arms, the tables, walls and other objects, nothing
        moved; None without `reperceive` (the pick-up takes no look)."""
        if not self.reperceive:
            return None
        return projection.can_see_from(self.world, name, base, believed, self._carried())

    def _carried(self) -> dict:
        """The carry configurations of the arms that hold something, as `stow_arms` would take
        them from here (worked out once between two operations: the checks record nothing and
        move nothing)."""
        w = self.world
        key = (len(w.log), w.clock.now())
        if self._carry_key != key:
            self._carry_key, self._carry = key, projection.carried_configs(w)
        return self._carry

    def can_put_down_from(self, name: str, arm: str, base: Pose2D, target: Pose2D) -> bool | None:
        """Whether, standing at `base`, `arm` could set `name` down at `target`: its placing
        planned in the planning scene, nothing moved; None while the arm does not hold `name`
        yet (a put-down after a pick-up from the same place)."""
        held = self.world.held.get(arm)
        if held is None or held.name != name:
            return None
        return projection.can_put_down_from(self.world, name, arm, base, target)

    def put_down(self, obj: Designator, arm: str, pose: Pose2D) -> None:
        """Put the object held in `arm` down at `pose`."""
        name = name_of(obj)
        self._outcome("put-down", projection.put_down(self.world, name, arm, pose),
                      f"{name} from the {arm} arm")
