"""Building pybullet bodies (tables, mugs, the robot of a description) in a given client.

Shared by the physics world and the robot's planning scene, so both hold the same geometry.
The robot comes from its description (`projection.robots`); `DEFAULT` is the
default robot's (`two-panda`), for code that has no world at hand. pybullet is imported
here, not in the package's `__init__`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from projection.bullet import pybullet as p

from projection.geometry import Pose2D, compose, matrix_from_quat, quat_from_yaw, yaw_from_quat
from projection.robotfile import shipped_robot
from projection.robots import ArmIndices, Robot, joint_infos, resolve_arm
from projection.specs import ObjectSpec, TableSpec

DATA_DIR = os.path.join(os.path.dirname(__file__), "data")
"""Meshes and URDFs shipped with the package."""

DEFAULT = shipped_robot()
"""The default robot's description (projection/data/robots/two-panda.rpl)."""

TABLE_FRICTION = 0.6


def arm_link_points(client: int, held: int, arm: int, links: tuple[int, ...], distance: float) -> list:
    """Closest points (within `distance`) of a held object to the links of its arm it must not
    touch (`links`: its chain, not the hand)."""
    held_box = p.getAABB(held, -1, physicsClientId=client)
    return [cp for link in links
            if boxes_overlap(held_box, p.getAABB(arm, link, physicsClientId=client), distance)
            for cp in p.getClosestPoints(held, arm, distance, linkIndexB=link, physicsClientId=client)]


Box = tuple[tuple[float, float, float], tuple[float, float, float]]
"""An axis-aligned box: (low corner, high corner)."""


def union_box(boxes) -> Box:
    """The axis-aligned box around boxes."""
    lows, highs = zip(*boxes)
    return tuple(map(min, zip(*lows))), tuple(map(max, zip(*highs)))


def body_box(client: int, body: int, first_link: int = -1) -> Box:
    """The box around a body's links from `first_link` on (Bullet's boxes, margins included:
    bodies whose boxes are apart cannot touch)."""
    links = range(first_link, p.getNumJoints(body, physicsClientId=client))
    return union_box(p.getAABB(body, j, physicsClientId=client) for j in links)


def boxes_overlap(a: Box, b: Box, margin: float = 0.0) -> bool:
    """Whether two boxes come within `margin` of each other."""
    (alo, ahi), (blo, bhi) = a, b
    return all(blo[i] <= ahi[i] + margin and alo[i] <= bhi[i] + margin for i in range(3))


@dataclass
class RobotBodies:
    """pybullet ids of the robot's parts in one client, its description, and each arm's
    joint and link indices."""

    base: int
    arms: dict[str, int]
    link_names: dict[tuple[int, int], str]
    description: Robot
    indices: dict[str, ArmIndices]


def set_frame_pose(client: int, body: int, position: tuple[float, float, float],
                   quaternion: tuple[float, float, float, float]) -> None:
    """Place a body's base *link frame* (not its centre of mass) and zero its velocity."""
    local_pos, local_orn = p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]
    com_pos, com_orn = p.multiplyTransforms(position, quaternion, local_pos, local_orn)
    p.resetBasePositionAndOrientation(body, com_pos, com_orn, physicsClientId=client)
    p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=client)


def tcp_transform(client: int, bodies: RobotBodies, arm: str) -> np.ndarray:
    """World transform (4x4) of an arm's TCP as the arm stands in `client`."""
    state = p.getLinkState(bodies.arms[arm], bodies.indices[arm].tool, computeForwardKinematics=1,
                           physicsClientId=client)
    t = np.eye(4)
    t[:3, :3] = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    t[:3, 3] = state[4]
    return t


def get_frame_pose(client: int, body: int) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Position and quaternion of a body's base link frame."""
    com_pos, com_orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    local_pos, local_orn = p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]
    inv_pos, inv_orn = p.invertTransform(local_pos, local_orn)
    return p.multiplyTransforms(com_pos, com_orn, inv_pos, inv_orn)


def planar_frame_pose(client: int, body: int) -> tuple[float, float, float, float]:
    """(x, y, z, yaw) of a body's base link frame."""
    pos, orn = get_frame_pose(client, body)
    return (pos[0], pos[1], pos[2], yaw_from_quat(orn))


def is_upright(client: int, body: int, tolerance: float = 0.3) -> bool:
    """Whether a body's z axis is within `tolerance` rad of vertical."""
    _, orn = get_frame_pose(client, body)
    return math.acos(max(-1.0, min(1.0, matrix_from_quat(orn)[2, 2]))) < tolerance


def build_floor(client: int) -> int:
    """A static plane at z = 0."""
    shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    body = p.createMultiBody(0, shape, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
    return body


TABLE_COLOR = (0.7, 0.55, 0.35, 1.0)
WALL_COLOR = (0.85, 0.85, 0.82, 1.0)


def build_table(client: int, spec: TableSpec, visual: bool = True,
                color: tuple[float, float, float, float] = TABLE_COLOR) -> int:
    """A static solid table (counter) or wall box: one box per rectangle, floor to the top."""
    rects = spec.rects()
    half = [(r[2] / 2.0, r[3] / 2.0, spec.height / 2.0) for r in rects]
    centres = [(r[0], r[1], spec.height / 2.0) for r in rects]
    col = p.createCollisionShapeArray([p.GEOM_BOX] * len(rects), halfExtents=half,
                                      collisionFramePositions=centres, physicsClientId=client)
    vis = -1
    if visual:
        vis = p.createVisualShapeArray([p.GEOM_BOX] * len(rects), halfExtents=half,
                                       visualFramePositions=centres,
                                       rgbaColors=[color] * len(rects),
                                       physicsClientId=client)
    body = p.createMultiBody(0, col, vis, (spec.x, spec.y, 0.0), quat_from_yaw(spec.yaw),
                             physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
    return body


def build_mug(client: int, spec: ObjectSpec, z: float, static: bool = False) -> int:
    """A handled mug standing at the spec's pose with its bottom at height z."""
    flags = p.URDF_USE_INERTIA_FROM_FILE
    body = p.loadURDF(os.path.join(DATA_DIR, "mug.urdf"), flags=flags, useFixedBase=static,
                      physicsClientId=client)
    if not static:
        scale = spec.mass / 0.25
        inertia = p.getDynamicsInfo(body, -1, physicsClientId=client)[2]
        p.changeDynamics(body, -1, mass=spec.mass, localInertiaDiagonal=[v * scale for v in inertia],
                         physicsClientId=client)
    set_frame_pose(client, body, (spec.x, spec.y, z), quat_from_yaw(spec.yaw))
    return body


def _base_body(client: int, visual: bool, height: float, robot: Robot) -> int:
    col = p.createCollisionShape(p.GEOM_CYLINDER, radius=robot.radius, height=height,
                                 collisionFramePosition=(0, 0, height / 2), physicsClientId=client)
    vis = -1
    if visual:
        full = robot.base.height
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=robot.radius, length=full,
                                  visualFramePosition=(0, 0, full / 2),
                                  rgbaColor=(0.3, 0.3, 0.35, 1.0), physicsClientId=client)
    return p.createMultiBody(0, col, vis, physicsClientId=client)


def build_robot(client: int, pose: Pose2D, visual: bool = True, base_height: float | None = None,
                robot: Robot = DEFAULT) -> RobotBodies:
    """The round base (mass 0, moved kinematically) with the description's arms, idle poses set.

    Without `visual` the arms' visual meshes are not loaded (they are 90 % of a Panda's load
    time and only pictures need them). `base_height` below the description's leaves a gap under
    the arm mounts (for collision queries).
    """
    base = _base_body(client, visual, robot.base.height if base_height is None else base_height, robot)
    flags = p.URDF_USE_INERTIA_FROM_FILE | (0 if visual else p.URDF_IGNORE_VISUAL_SHAPES)
    arms, names, indices = {}, {(base, -1): "base"}, {}
    for arm in robot.arms:
        body = p.loadURDF(arm.urdf, useFixedBase=True, flags=flags, physicsClientId=client)
        arms[arm.name] = body
        root = p.getBodyInfo(body, physicsClientId=client)[0].decode()
        names[(body, -1)] = f"{arm.name}_{root}"
        joints = joint_infos(p, client, body)
        for j, info in enumerate(joints):
            names[(body, j)] = f"{arm.name}_{info.link}"
        indices[arm.name] = resolve_arm(arm, root, joints)
        for j in indices[arm.name].fingers:
            p.changeDynamics(body, j, lateralFriction=arm.gripper.friction, physicsClientId=client)
    bodies = RobotBodies(base, arms, names, robot, indices)
    place_robot(client, bodies, pose)
    for arm in robot.arms:
        set_arm_config(client, bodies, arm.name, arm.idle, arm.gripper.open)
    return bodies


def place_robot(client: int, bodies: RobotBodies, pose: Pose2D) -> None:
    """Teleport the base and every arm mount to a planar pose (joint angles unchanged)."""
    set_frame_pose(client, bodies.base, (pose[0], pose[1], 0.0), quat_from_yaw(pose[2]))
    for arm, body in bodies.arms.items():
        mx, my, mz = bodies.description.arm(arm).mount
        x, y, _ = compose(pose, (mx, my, 0.0))
        set_frame_pose(client, body, (x, y, mz), quat_from_yaw(pose[2]))


def set_arm_config(client: int, bodies: RobotBodies, arm: str, q: tuple[float, ...] | np.ndarray,
                   fingers: float) -> None:
    """Reset an arm's chain joints (and each finger to `fingers`) with zero velocity."""
    body, indices = bodies.arms[arm], bodies.indices[arm]
    for j, v in zip(indices.joints, q):
        p.resetJointState(body, j, float(v), 0.0, physicsClientId=client)
    for j in indices.fingers:
        p.resetJointState(body, j, fingers, 0.0, physicsClientId=client)


def arm_config(client: int, bodies: RobotBodies, arm: str) -> np.ndarray:
    """Current positions of an arm's chain joints."""
    return np.array([s[0] for s in p.getJointStates(bodies.arms[arm], bodies.indices[arm].joints,
                                                    physicsClientId=client)])


def mount_transform(pose: Pose2D, arm: str, robot: Robot = DEFAULT) -> np.ndarray:
    """4x4 transform of an arm's root link in the world for a base pose."""
    mx, my, mz = robot.arm(arm).mount
    x, y, yaw = compose(pose, (mx, my, 0.0))
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, mz], [0, 0, 0, 1.0]])
