"""Learning trials of put-downs: from a given base pose, holding a mug, put it down at a target.

The grasped state is set up deterministically: once per (world spec, arm, other hand) a real
pick-up in a fresh world leaves a mug in the arm's hand at the carry pose (`pick_up`, then
`stow_arms`, as a plan does before driving), with the other hand free or, after a second real
pick-up, holding a second mug; that state (`CarryState`: both arms' configurations, the held
mugs' poses in their hands) is then put into the trial's world after its reset. The world goes
back to its initial state between trials as in `projection.pickup_trials` (restoreState after
clearing Bullet's cached contacts, `World.reset`).

A trial succeeds when `put_down` does: the mug stands upright on the table within
`PLACE_TOLERANCE` of the target, without a collision. A stand where the base or a held mug
overlaps a table fails ("collision") without a put-down, as a pick-up trial's does.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from projection import navigation, scene
from projection.bullet import pybullet as p
from projection.arm import motion
from projection.arm.manipulation import pick_up, put_down, stow_arms
from projection.arm.planning_scene import Held
from projection.belief import Belief
from projection.geometry import Pose2D, quat_from_matrix
from projection.locations import (Edge, base_pose_from_features, fixed_offset, nearest_edge,
                                  object_pose_from_features)
from projection.pickup_trials import TrialOutcome, place_object
from projection.robots import Robot
from projection.specs import WorldSpec
from projection.world import SOLVER_ITERATIONS, World

OTHER_HAND = ("free", "holding")
"""What the other hand does during a put-down trial."""

PICKED = "cup-1"
"""The mug put down (held in the trial's arm)."""

CARRIED = "cup-2"
"""The mug in the other hand when it holds one."""

GRIP_STEPS = 12
"""Physics steps after the mugs are put into the hands, so that the grips settle."""

REFERENCE_POSE = (0.15, 0.0)
"""(Δx_obj, Δψ_obj) of the mugs the reference pick-ups grasp (handle facing the robot), from
the FIXED strategy's base for each arm."""


@dataclass(frozen=True)
class CarryState:
    """What a pick-up and the stow before driving leave: both arms' configurations and finger
    positions, and the held mugs' poses in their hands (by arm)."""

    configs: dict[str, np.ndarray]
    fingers: dict[str, float]
    held: dict[str, Held]


def other_arm(robot: Robot, arm: str) -> str:
    """The arm that holds the second mug while `arm` puts one down: the robot's first other
    arm, rightmost mount first (a ValueError for a one-armed robot)."""
    others = [a for a in robot.arms_by_side if a != arm]
    if not others:
        raise ValueError(f"robot {robot.name} has one arm: no other hand to hold a second mug")
    return others[0]


@functools.lru_cache(maxsize=8)
def carry_state(spec: WorldSpec, arm: str, other_hand: str = "free",
                solver_iterations: int = SOLVER_ITERATIONS) -> CarryState:
    """The state real pick-ups leave in a fresh world of `spec` (table-1's near edge in front):
    PICKED in `arm` and, with `other_hand` "holding", CARRIED in the other arm, both stowed."""
    robot = spec.robot_description
    arms = robot.arm_names
    if arm not in arms:
        raise ValueError(f"unknown arm {arm!r} (arms: {', '.join(arms)})")
    if other_hand not in OTHER_HAND:
        raise ValueError(f"unknown other_hand {other_hand!r} (one of: {', '.join(OTHER_HAND)})")
    order = [(arm, PICKED)] + ([(other_arm(robot, arm), CARRIED)] if other_hand == "holding" else [])
    with World(spec, seed=0, solver_iterations=solver_iterations) as world:
        edge = nearest_edge(spec.tables[0], 0.0, 0.0)
        for hand, name in order:
            _reference_pick(world, edge, hand, name)
        fingers = {a: float(np.mean([s[0] for s in p.getJointStates(
            world.robot.arms[a], world.robot.indices[a].fingers, physicsClientId=world.client)]))
            for a in world.held}
        return CarryState({a: world.commanded[a].copy() for a in world.robot.description.arm_names}, fingers,
                          dict(world.held))


def _reference_pick(world: World, edge: Edge, arm: str, name: str) -> None:
    pose = object_pose_from_features(edge, *REFERENCE_POSE)
    place_object(world, name, pose)
    navigation.teleport(world, base_pose_from_features(edge, *fixed_offset(world.robot.description.arm(arm))))
    world.beliefs.arrive(world.robot_pose())
    world.step(6)
    world.beliefs.update(name, Belief(name, tuple(pose)))
    outcome = pick_up(world, name, arm, pose)
    if not outcome.success:
        raise RuntimeError(f"the reference pick-up of {name} with the {arm} arm failed "
                           f"({outcome.reason}): no carry state for put-down trials")
    stow_arms(world, motion.CollisionLog(world))
    if arm not in world.held:
        raise RuntimeError(f"the {arm} arm dropped {name} while stowing: no carry state")


def hold(world: World, carry: CarryState) -> None:
    """Put the carry state into a reset world whose robot stands where the trial wants it."""
    for arm, q in carry.configs.items():
        held = carry.held.get(arm)
        fingers = carry.fingers[arm] if held else world.robot.description.arm(arm).gripper.open
        scene.set_arm_config(world.client, world.robot, arm, q, fingers)
        world.command_arm(arm, q)
        world.command_gripper(arm, closed=held is not None)
    for arm, held in carry.held.items():
        t = motion.tcp_transform(world, arm) @ held.tcp_to_object
        scene.set_frame_pose(world.client, world.objects[held.name], tuple(t[:3, 3]),
                             quat_from_matrix(t[:3, :3]))
        world.hold(arm, held)


def run_put_down_trial(world: World, base_pose: Pose2D, target: Pose2D, arm: str,
                       other_hand: str = "free", *, carry: CarryState | None = None,
                       believed_base_pose: Pose2D | None = None) -> TrialOutcome:
    """One put-down trial from a reset world; deterministic in its inputs.

    The robot stands at `base_pose` (true; believed at `believed_base_pose`, default the
    truth) holding PICKED in `arm` (and CARRIED in the other arm with `other_hand` "holding")
    as `carry` leaves them (default: `carry_state` of the world's spec), and puts PICKED down
    at `target` (x, y, yaw of the mug).
    """
    carry = carry or carry_state(world.spec, arm, other_hand)
    if set(carry.held) != {arm} | ({other_arm(world.robot.description, arm)} if other_hand == "holding" else set()):
        raise ValueError(f"the carry state holds mugs in {sorted(carry.held)}, not in the {arm} "
                         f"arm with the other hand {other_hand}")
    world.reset()
    navigation.teleport(world, base_pose)
    hold(world, carry)
    world.beliefs.arrive(believed_base_pose or tuple(base_pose))
    world.step(GRIP_STEPS)
    lost = [(hand, held.name) for hand, held in carry.held.items()
            if not motion.fingers_touch(world, hand, held.name)]
    world.clock.reset()  # the grip settling is not part of the trial
    standing = not motion.CollisionLog(world).add(motion.kinematic_collisions(world))
    if lost and standing:  # nothing pushed the mug out of the hand: the carry state is broken
        raise RuntimeError(f"the {lost[0][0]} hand lost {lost[0][1]} while its grip settled")
    # A robot cannot stand where its base or what it carries overlaps a table (a plan's drive
    # would not end there; a carried mug inside a high table falls from the hand): that is a
    # failed trial, as for a pick-up.
    success, reason = False, "collision"
    if standing:
        outcome = put_down(world, PICKED, arm, target)
        success, reason = outcome.success, outcome.reason
    hits = tuple(sorted({(r.data["link"], r.data["b"]) for r in world.log if r.kind == "collision"}))
    return TrialOutcome(success, reason, round(world.clock.now(), 6), hits,
                        world.object_height_above_table(PICKED), world.object_pose(PICKED))

