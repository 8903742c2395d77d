"""Learning trials: navigate-reach-grasp-lift from a given base pose, without reloading the scene.

Between trials the world goes back to its saved initial state with pybullet's restoreState,
after moving the movable bodies far away and running collision detection once, because
restoreState keeps Bullet's cached contacts and outcomes then depend on the previous trial.
"""

from __future__ import annotations

from dataclasses import dataclass

from projection import navigation, scene
from projection.arm import motion
from projection.arm.manipulation import pick_up
from projection.belief import Belief
from projection.geometry import Pose2D, quat_from_yaw
from projection.world import World


@dataclass(frozen=True)
class TrialOutcome:
    """Result of one trial: success, the failure reason, simulated duration, what was hit."""

    success: bool
    reason: str
    duration: float
    collisions: tuple[tuple[str, str], ...]
    object_height: float
    object_pose: tuple[float, float, float, float]


def place_object(world: World, name: str, pose: Pose2D) -> None:
    """Stand an object upright at a true pose on whatever table is under it."""
    table = world.table_under(pose[0], pose[1])
    if table is None:
        raise ValueError(f"object pose ({pose[0]:.3f}, {pose[1]:.3f}) is not on a table")
    scene.set_frame_pose(world.client, world.objects[name], (pose[0], pose[1], table.height),
                         quat_from_yaw(pose[2]))


def run_trial(world: World, base_pose: Pose2D, object_pose: Pose2D, arm: str, grasp: str = "side",
              *, object_name: str | None = None, believed_base_pose: Pose2D | None = None,
              believed_object_pose: Pose2D | None = None) -> TrialOutcome:
    """One navigate-reach-grasp-lift trial from a reset world; deterministic in its inputs.

    The robot stands at `base_pose` (true) and believes `believed_base_pose` (default: the
    truth); the object stands at `object_pose` and is believed at `believed_object_pose`.
    """
    name = object_name or world.spec.objects[0].name
    world.reset()
    place_object(world, name, object_pose)
    navigation.teleport(world, base_pose)
    world.beliefs.arrive(believed_base_pose or tuple(base_pose))
    world.step(6)
    world.clock.reset()  # the object settling on the table is not part of the trial
    collisions = motion.CollisionLog(world)
    collisions.add(motion.kinematic_collisions(world))
    believed = believed_object_pose or tuple(object_pose)
    world.beliefs.update(name, Belief(name, tuple(believed)))
    outcome = pick_up(world, name, arm, believed, grasp)
    hits = tuple(sorted({(r.data["link"], r.data["b"]) for r in world.log if r.kind == "collision"}))
    return TrialOutcome(outcome.success, outcome.reason, round(world.clock.now(), 6), hits,
                        world.object_height_above_table(name), world.object_pose(name))
