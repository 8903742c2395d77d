"""Building pybullet bodies (tables, mugs, the two-armed robot) in a given client.

Shared by the physics world and the robot's planning scene, so both hold the same geometry.
pybullet is imported here, not in the package's `__init__`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from projection.bullet import pybullet as p
import pybullet_data

from projection.geometry import Pose2D, compose, matrix_from_quat, quat_from_yaw, yaw_from_quat
from projection.specs import ROBOT_RADIUS, ObjectSpec, TableSpec

DATA_DIR = os.path.join(os.path.dirname(__file__), "data")
"""Meshes and URDFs shipped with the package."""

ARMS = ("left", "right")
"""Names of the robot's arms."""

BASE_HEIGHT = 0.5
ARM_MOUNTS = {"left": (0.12, 0.2, BASE_HEIGHT), "right": (0.12, -0.2, BASE_HEIGHT)}
"""Panda link0 positions in the base frame (x forward, y left)."""

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
TCP_LINK_INDEX = 11
FINGER_OPEN = 0.04
ARM_LINKS = (-1, *range(7))
"""The Panda links a held object must not touch: link0 to link7 (the hand and fingers may)."""

IDLE_POSES = {"left": (0.0, -1.76, 0.0, -3.0, 0.0, 1.4, 0.785),
              "right": (0.0, -1.76, 0.0, -3.0, 0.0, 1.4, 0.785)}
"""Idle (tucked) arm configurations: folded above the base, within about 0.45 m of its centre.

Measured on the 11 x 17 grid (mug 15 cm from the edge, handle facing the robot, right arm):
with the left arm tucked 64 cells succeed, with it leaning outward
(±1.57, 0.8, 0, -2.0, 0, 2.5, 0.785) only 49, and outward arms hit tables while driving.
"""

CARRY_TCP = {"left": (0.30, 0.28, 1.05), "right": (0.30, -0.28, 1.05)}
"""TCP position (base frame) an arm holding an object is pulled back to before driving."""

TABLE_FRICTION = 0.6
FINGER_FRICTION = 1.0


def arm_link_points(client: int, held: int, arm: int, distance: float) -> list:
    """Closest points (within `distance`) of a held object to the links of its arm it must not
    touch (ARM_LINKS: all but the hand)."""
    held_box = p.getAABB(held, -1, physicsClientId=client)
    return [cp for link in ARM_LINKS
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
    """pybullet ids of the robot's parts in one client."""

    base: int
    arms: dict[str, int]
    link_names: dict[tuple[int, int], str]


def set_frame_pose(client: int, body: int, position: tuple[float, float, float],
                   quaternion: tuple[float, float, float, float]) -> None:
    """Place a body's base *link frame* (not its centre of mass) and zero its velocity."""
    local_pos, local_orn = p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]
    com_pos, com_orn = p.multiplyTransforms(position, quaternion, local_pos, local_orn)
    p.resetBasePositionAndOrientation(body, com_pos, com_orn, physicsClientId=client)
    p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=client)


def tcp_transform(client: int, bodies: RobotBodies, arm: str) -> np.ndarray:
    """World transform (4x4) of an arm's TCP as the arm stands in `client`."""
    state = p.getLinkState(bodies.arms[arm], TCP_LINK_INDEX, computeForwardKinematics=1,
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


def _base_body(client: int, visual: bool, height: float) -> int:
    col = p.createCollisionShape(p.GEOM_CYLINDER, radius=ROBOT_RADIUS, height=height,
                                 collisionFramePosition=(0, 0, height / 2), physicsClientId=client)
    vis = -1
    if visual:
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=ROBOT_RADIUS, length=BASE_HEIGHT,
                                  visualFramePosition=(0, 0, BASE_HEIGHT / 2),
                                  rgbaColor=(0.3, 0.3, 0.35, 1.0), physicsClientId=client)
    return p.createMultiBody(0, col, vis, physicsClientId=client)


def build_robot(client: int, pose: Pose2D, visual: bool = True,
                base_height: float = BASE_HEIGHT) -> RobotBodies:
    """The round base (mass 0, moved kinematically) with a Panda arm per side, idle poses set.

    Without `visual` the Panda's visual meshes are not loaded (they are 90 % of its load time
    and only pictures need them). `base_height` below BASE_HEIGHT leaves a gap under the arm
    mounts (for collision queries).
    """
    base = _base_body(client, visual, base_height)
    urdf = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
    flags = p.URDF_USE_INERTIA_FROM_FILE | (0 if visual else p.URDF_IGNORE_VISUAL_SHAPES)
    arms, names = {}, {(base, -1): "base"}
    for arm in ARMS:
        body = p.loadURDF(urdf, useFixedBase=True, flags=flags, physicsClientId=client)
        arms[arm] = body
        names[(body, -1)] = f"{arm}_panda_link0"
        for j in range(p.getNumJoints(body, physicsClientId=client)):
            link = p.getJointInfo(body, j, physicsClientId=client)[12].decode()
            names[(body, j)] = f"{arm}_{link}"
        for j in FINGER_JOINTS:
            p.changeDynamics(body, j, lateralFriction=FINGER_FRICTION, physicsClientId=client)
    bodies = RobotBodies(base, arms, names)
    place_robot(client, bodies, pose)
    for arm in ARMS:
        set_arm_config(client, bodies.arms[arm], IDLE_POSES[arm], FINGER_OPEN)
    return bodies


def place_robot(client: int, bodies: RobotBodies, pose: Pose2D) -> None:
    """Teleport the base and both arm mounts to a planar pose (joint angles unchanged)."""
    set_frame_pose(client, bodies.base, (pose[0], pose[1], 0.0), quat_from_yaw(pose[2]))
    for arm, body in bodies.arms.items():
        mx, my, mz = ARM_MOUNTS[arm]
        x, y, _ = compose(pose, (mx, my, 0.0))
        set_frame_pose(client, body, (x, y, mz), quat_from_yaw(pose[2]))


def set_arm_config(client: int, body: int, q: tuple[float, ...] | np.ndarray, fingers: float) -> None:
    """Reset the arm's joints (and both fingers to `fingers` each) with zero velocity."""
    for j, v in zip(ARM_JOINTS, q):
        p.resetJointState(body, j, float(v), 0.0, physicsClientId=client)
    for j in FINGER_JOINTS:
        p.resetJointState(body, j, fingers, 0.0, physicsClientId=client)


def arm_config(client: int, body: int) -> np.ndarray:
    """Current joint positions (7) of an arm."""
    return np.array([s[0] for s in p.getJointStates(body, ARM_JOINTS, physicsClientId=client)])


def mount_transform(pose: Pose2D, arm: str) -> np.ndarray:
    """4x4 transform of an arm's link0 in the world for a base pose."""
    mx, my, mz = ARM_MOUNTS[arm]
    x, y, yaw = compose(pose, (mx, my, 0.0))
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, mz], [0, 0, 0, 1.0]])
