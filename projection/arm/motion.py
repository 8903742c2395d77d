"""Executing arm motions, with collision monitoring and a protective stop.

Contact-rich motions (approach, lift, place, holding) run in the physics: joint targets are
interpolated at a capped joint speed (jumping to a target overshoots and knocks objects over),
and contacts of the robot with tables, the floor, objects or the other arm (contact points
with negative distance beyond a small tolerance) are `collision` events; the motion then stops
where it is, as a real arm's protective stop would. Free-space (transit) motions are timed at
the arm's joint speed limits and, in a fast world, executed kinematically like the base: the
arm and what it holds are stepped along the joint path with an overlap check every
KINEMATIC_CHECK_STEP, and the clock advances by the motion's duration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from projection.bullet import pybullet as p

from projection import scene
from projection.geometry import quat_from_matrix, transform

if TYPE_CHECKING:
    from projection.world import World

COLLISION_TOLERANCE = 5e-4
"""Penetration (m) below which a touching contact is not a collision."""

CARTESIAN_SPEED = 0.75  # rad/s, approach, lift and place
CHECK_INTERVAL = 1.0 / 120.0  # s of physics between contact checks
SETTLE_LIMIT = 0.2      # s an arm is given to reach its commanded configuration
KINEMATIC_CHECK_STEP = 0.04  # rad between overlap checks of a kinematic transit


def check_every(world: "World") -> int:
    """Physics steps between contact checks (CHECK_INTERVAL at the world's step)."""
    return max(1, round(CHECK_INTERVAL / world.time_step))


def joint_speed_limits(world: "World", arm: str) -> np.ndarray:
    """An arm's joint speed limits (rad/s, from its URDF): free-space motions run at them."""
    from projection.arm.kinematics import arm_kinematics

    return arm_kinematics(world.robot.description.arm(arm)).velocity


def transit_duration(q0: np.ndarray, q1: np.ndarray, limits: np.ndarray) -> float:
    """Seconds a free-space motion from q0 to q1 takes with every joint within its speed
    limit (`limits`, rad/s)."""
    return float((np.abs(np.asarray(q1) - np.asarray(q0)) / limits).max())


@dataclass(frozen=True)
class Allowance:
    """Contacts that are not collisions: an object touched by one arm's fingers or whole hand."""

    arm: str | None = None
    obj: str | None = None
    whole_arm: bool = False


def robot_collisions(world: "World", allow: Allowance) -> list[tuple[str, str, float]]:
    """Current robot contacts that are collisions, as (robot link, other, depth)."""
    found = []
    robot_bodies = [world.robot.base, *world.robot.arms.values()]
    held = {h.name: arm for arm, h in world.held.items()}
    for body in robot_bodies:
        for cp in p.getContactPoints(bodyA=body, physicsClientId=world.client):
            if cp[8] >= -COLLISION_TOLERANCE:
                continue
            other, link = cp[2], cp[3]
            if world.is_robot_body(other):
                if other == body:
                    continue
                name = next(a for a, b in world.robot.arms.items() if b == other) + "-arm"
            else:
                name = world.body_name(other)
                if _allowed(world, body, link, name, allow, held):
                    continue
            found.append((world.robot.link_names.get((body, link), "robot"), name, -cp[8]))
    return found


def _allowed(world: "World", body: int, link: int, name: str, allow: Allowance,
             held: dict[str, str]) -> bool:
    if name in held and world.robot.arms[held[name]] == body and link not in world.robot.indices[held[name]].links:
        return True
    if allow.arm is None or name != allow.obj or world.robot.arms[allow.arm] != body:
        return False
    return allow.whole_arm or link in world.robot.indices[allow.arm].fingers


def near_bodies(world: "World", bodies: list[int]) -> set[int]:
    """The bodies whose boxes overlap the box around `bodies` (one broadphase query): only they
    can touch them, so only they need a closest-point query."""
    box = scene.union_box(scene.body_box(world.client, b) for b in bodies)
    return {hit[0] for hit in p.getOverlappingObjects(*box, physicsClientId=world.client) or ()}


def base_collisions(world: "World", near: set[int] | None = None) -> list[tuple[str, str, float]]:
    """Overlaps of the (kinematic) base with tables, walls and objects, by closest-point query
    (of the bodies in `near`, if given)."""
    found = []
    for name, body in list(world.static_bodies().items()) + list(world.objects.items()):
        if near is not None and body not in near:
            continue
        for cp in p.getClosestPoints(world.robot.base, body, 0.0, physicsClientId=world.client):
            if cp[8] < -COLLISION_TOLERANCE:
                found.append(("base", name, -cp[8]))
                break
    return found


def kinematic_collisions(world: "World") -> list[tuple[str, str, float]]:
    """Overlaps of any robot part (and held objects) with tables and non-held objects, by query.

    Used for kinematic (teleported) motions, where the solver produces no contacts.
    """
    held = {h.name for h in world.held.values()}
    movers = [(world.robot.arms[a], f"{a}_arm") for a in world.robot.description.arm_names]
    movers += [(world.objects[n], n) for n in held]
    near = near_bodies(world, [world.robot.base] + [body for body, _ in movers])
    found = base_collisions(world, near)
    for body, label in movers:
        for name, other in list(world.static_bodies().items()) + list(world.objects.items()):
            if name in held or other == body or other not in near:
                continue
            for cp in p.getClosestPoints(body, other, 0.0, physicsClientId=world.client):
                if cp[8] < -COLLISION_TOLERANCE:
                    link = world.robot.link_names.get((body, cp[3]), label)
                    found.append((link, name, -cp[8]))
                    break
    return found


class CollisionLog:
    """Records each (robot link, other) collision once per operation as a `collision` event."""

    def __init__(self, world: "World") -> None:
        self.world = world
        self.seen: set[tuple[str, str]] = set()

    def add(self, collisions: list[tuple[str, str, float]]) -> bool:
        """Record new collisions; True if there were any collisions at all."""
        for link, other, depth in collisions:
            if (link, other) not in self.seen:
                self.seen.add((link, other))
                self.world.log.record("collision", a="robot", b=other, link=link, depth=round(depth, 5))
        return bool(collisions)

    @property
    def any(self) -> bool:
        """Whether a collision was recorded."""
        return bool(self.seen)


def move_arm(world: "World", arm: str, targets: list[np.ndarray], speed: float,
             allow: Allowance, collisions: CollisionLog, stop_on_collision: bool = True) -> bool:
    """Drive an arm through joint targets in the physics at `speed` (rad/s, the fastest joint);
    False if a collision stopped it."""
    return _step_through(world, arm, targets, lambda q0, q1: float(np.abs(q1 - q0).max()) / speed,
                         allow, collisions, stop_on_collision)


def transit(world: "World", arm: str, targets: list[np.ndarray], allow: Allowance,
            collisions: CollisionLog, stop_on_collision: bool = True, physical: bool = False) -> bool:
    """A free-space motion through joint targets at the joint speed limits: kinematic in a fast
    world unless `physical` (a motion that may drag something along), stepped in the physics
    otherwise; False if a collision stopped it."""
    if world.fast and not physical:
        return _kinematic(world, arm, targets, allow, collisions, stop_on_collision)
    limits = joint_speed_limits(world, arm)
    return _step_through(world, arm, targets, lambda q0, q1: transit_duration(q0, q1, limits),
                         allow, collisions, stop_on_collision)


def _step_through(world: "World", arm: str, targets: list[np.ndarray], duration, allow: Allowance,
                  collisions: CollisionLog, stop_on_collision: bool) -> bool:
    q = world.commanded[arm].copy()
    every = check_every(world)
    for target in targets:
        target = np.asarray(target, dtype=float)
        n = max(1, math.ceil(duration(q, target) / world.time_step))
        for k in range(1, n + 1):
            world.command_arm(arm, q + (target - q) * (k / n))
            world.step()
            if k % every == 0 and collisions.add(robot_collisions(world, allow)):
                if stop_on_collision:
                    world.command_arm(arm, scene.arm_config(world.client, world.robot, arm))
                    return False
        q = target
    return settle(world, arm, allow, collisions, stop_on_collision)


def _kinematic(world: "World", arm: str, targets: list[np.ndarray], allow: Allowance,
               collisions: CollisionLog, stop_on_collision: bool) -> bool:
    body = world.robot.arms[arm]
    held = world.held.get(arm)
    carried = (np.linalg.inv(tcp_transform(world, arm)) @ object_transform(world, held.name)
               if held is not None else None)
    q = world.commanded[arm].copy()
    limits = joint_speed_limits(world, arm)
    for target in targets:
        target = np.asarray(target, dtype=float)
        seconds = transit_duration(q, target, limits)
        n = max(1, math.ceil(float(np.abs(target - q).max()) / KINEMATIC_CHECK_STEP))
        for k in range(1, n + 1):
            qk = q + (target - q) * (k / n)
            p.resetJointStatesMultiDof(body, list(world.robot.indices[arm].joints), [[float(v)] for v in qk],
                                       targetVelocities=[[0.0]] * len(qk), physicsClientId=world.client)
            if carried is not None:
                t = tcp_transform(world, arm) @ carried
                scene.set_frame_pose(world.client, world.objects[held.name], tuple(t[:3, 3]),
                                     quat_from_matrix(t[:3, :3]))
            if collisions.add(arm_overlaps(world, arm, allow)) and stop_on_collision:
                world.clock.advance(seconds * k / n)
                world.command_arm(arm, qk)
                return False
        world.clock.advance(seconds)
        q = target
    world.command_arm(arm, q)
    return True


def arm_overlaps(world: "World", arm: str, allow: Allowance) -> list[tuple[str, str, float]]:
    """Overlaps of one arm (and what it holds) with the tables, walls, objects, the base and the
    other arm (and what that holds), by closest-point query, as (robot link, other, depth)."""
    body = world.robot.arms[arm]
    held = {a: h.name for a, h in world.held.items()}
    movers = [(body, None)] + ([(world.objects[held[arm]], held[arm])] if arm in held else [])
    others = [(b, n) for n, b in world.static_bodies().items()]
    others += [(b, n) for n, b in world.objects.items() if n not in held.values()]
    others.append((world.robot.base, "base"))
    for other_arm, other_body in world.robot.arms.items():
        if other_arm != arm:
            others.append((other_body, f"{other_arm}-arm"))
            if other_arm in held:
                others.append((world.objects[held[other_arm]], held[other_arm]))
    found = []
    if arm in held:
        found += held_touching_arm(world, arm)
    for mover, mover_name in movers:
        near = near_bodies(world, [mover])
        for other, name in others:
            if other not in near:
                continue
            for cp in p.getClosestPoints(mover, other, 0.0, physicsClientId=world.client):
                if cp[8] >= -COLLISION_TOLERANCE:
                    continue
                if mover == body and (cp[3] == -1 and other == world.robot.base):
                    continue  # link0 stands on the base
                if mover == body and name == allow.obj and allow.arm == arm and (
                        allow.whole_arm or cp[3] in world.robot.indices[arm].fingers):
                    continue
                link = (world.robot.link_names.get((body, cp[3]), f"{arm}_arm") if mover == body
                        else mover_name)
                found.append((link, name, -cp[8]))
                break
    return found


def held_touching_arm(world: "World", arm: str) -> list[tuple[str, str, float]]:
    """Overlaps of the object an arm holds with that arm's own links other than the hand."""
    body, name = world.robot.arms[arm], world.held[arm].name
    deepest: dict[int, float] = {}
    for cp in scene.arm_link_points(world.client, world.objects[name], body,
                                   world.robot.indices[arm].links, 0.0):
        if cp[8] < -COLLISION_TOLERANCE:
            deepest[cp[4]] = max(deepest.get(cp[4], 0.0), -cp[8])
    return [(world.robot.link_names.get((body, link), f"{arm}_arm"), name, depth)
            for link, depth in sorted(deepest.items())]


def settle(world: "World", arm: str, allow: Allowance, collisions: CollisionLog,
           stop_on_collision: bool = True, tol: float = 0.01) -> bool:
    """Step until the arm reaches its commanded configuration (or SETTLE_LIMIT); False on
    collision."""
    for k in range(round(SETTLE_LIMIT / world.time_step)):
        if np.abs(scene.arm_config(world.client, world.robot, arm) - world.commanded[arm]).max() < tol:
            break
        world.step()
        if collisions.add(robot_collisions(world, allow)) and stop_on_collision:
            return False
    return True


def wait(world: "World", seconds: float, allow: Allowance, collisions: CollisionLog) -> bool:
    """Step the physics for a while (gripper closing, holding); False on collision."""
    steps, every = max(1, round(seconds / world.time_step)), check_every(world)
    ok = True
    for k in range(1, steps + 1):
        world.step()
        if k % every == 0 and collisions.add(robot_collisions(world, allow)):
            ok = False
    return ok


def fingers_touch(world: "World", arm: str, obj: str) -> bool:
    """Whether both fingers of an arm touch an object."""
    body, other = world.robot.arms[arm], world.objects[obj]
    return all(p.getContactPoints(body, other, link, -1, physicsClientId=world.client)
               for link in world.robot.indices[arm].fingers)


def tcp_transform(world: "World", arm: str) -> np.ndarray:
    """True world transform (4x4) of an arm's TCP."""
    return scene.tcp_transform(world.client, world.robot, arm)


def object_transform(world: "World", name: str) -> np.ndarray:
    """True world transform (4x4) of an object's frame."""
    pos, orn = scene.get_frame_pose(world.client, world.objects[name])
    return transform(np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3), pos)
