"""The robot's pan-tilt head camera: where it looks and what it can see from there.

A Kinect-like camera on a head above the base centre (the paper's PR2 has one), where the
robot's description puts it (`projection.robots.Camera`). The head pans
and tilts towards a point; an object is seen when its centre lies in the field of view, within
range, and at least MIN_VISIBLE_FRACTION of the rays from the camera to points inside the
object (pybullet's batched ray test) reach it first: a wall, a table, another object or the
robot's own arm in between hides it.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

from projection.geometry import Pose2D, compose, relative, wrap_angle
from projection.robotfile import shipped_robot
from projection.robots import Camera, Robot

if TYPE_CHECKING:
    from projection.scene import RobotBodies
    from projection.world import World

CAMERA = shipped_robot().camera
"""The default robot's camera, as its description gives it: the position in the base frame
(m), the field of view (degrees), the head's joint ranges (rad: pan about the vertical, 0
straight ahead, positive to the left; tilt about the horizontal, negative looks down) and
speed (rad/s; a turn takes its larger angle over it)."""

HEAD_POSITION = CAMERA.position
"""The default robot's camera in the base frame (m)."""

SIGHT_POINTS = ((0.0, 0.0, 0.02), (0.0, 0.0, 0.05), (0.0, 0.0, 0.08), (0.0, 0.077, 0.05))
"""Points inside a mug (its frame: axis at three heights, the handle's bar) that rays aim at;
two more lie 2.5 cm to either side of the axis as the camera sees it."""

SIDE_OFFSET = 0.025
MIN_VISIBLE_FRACTION = 0.5
"""An object is seen when at least this fraction of its rays reach it."""

Head = tuple[float, float]
"""The head's (pan, tilt) in rad."""


Offset = Sequence[float]
"""Where the camera stands in the base frame (m): its description's `position`, or for a camera
on a link, where that link holds it now (`mount_offset`)."""


def camera_position(base: Pose2D, camera: Camera = CAMERA, at: Offset | None = None) -> np.ndarray:
    """The camera's world position for a base pose (standing at `at` in the base frame; default
    its description's position)."""
    at = camera.position if at is None else at
    x, y, _ = compose(base, (at[0], at[1], 0.0))
    return np.array([x, y, at[2]])


def mount_offset(client: int, bodies: "RobotBodies", camera: Camera) -> Offset | None:
    """Where a camera on a link stands in the base frame of the robot `bodies` of `client` as
    its arms stand now; None for a camera on the base (its position is its description's)."""
    if camera.link is None:
        return None
    from projection.bullet import pybullet as p
    from projection.scene import get_frame_pose

    arm, link = camera.link
    body = bodies.arms[arm]
    index = next((j for (b, j), name in bodies.link_names.items() if b == body and name == f"{arm}_{link}"), -1)
    if index == -1:
        position, orientation = get_frame_pose(client, body)
    else:
        state = p.getLinkState(body, index, computeForwardKinematics=1, physicsClientId=client)
        position, orientation = state[4], state[5]
    rot = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    world = np.asarray(position) + rot @ np.asarray(camera.position, dtype=float)
    base_position, base_orientation = get_frame_pose(client, bodies.base)
    yaw = 2.0 * math.atan2(base_orientation[2], base_orientation[3])
    x, y, _ = relative((base_position[0], base_position[1], yaw), (float(world[0]), float(world[1]), 0.0))
    return (x, y, float(world[2]))


@functools.lru_cache(maxsize=8)
def idle_offset(robot: "Robot") -> Offset:
    """Where a robot's camera stands in its base frame with its arms idle (a camera on the base:
    its description's position)."""
    if robot.camera.link is None:
        return robot.camera.position
    from projection.bullet import connect_direct, pybullet as p
    from projection.scene import build_robot

    client = connect_direct()
    try:
        at = mount_offset(client, build_robot(client, (0.0, 0.0, 0.0), visual=False, robot=robot), robot.camera)
    finally:
        p.disconnect(client)
    return at  # type: ignore[return-value]


def aim(base: Pose2D, point: Sequence[float], camera: Camera = CAMERA, at: Offset | None = None) -> Head:
    """The (pan, tilt), within the head's limits, that centres `point` for a base pose."""
    cam = camera_position(base, camera, at)
    d = np.asarray(point, dtype=float) - cam
    pan = wrap_angle(math.atan2(d[1], d[0]) - base[2])
    tilt = math.atan2(d[2], math.hypot(d[0], d[1]))
    (pan_lo, pan_hi), (tilt_lo, tilt_hi) = camera.pan, camera.tilt
    return (min(max(pan, pan_lo), pan_hi), min(max(tilt, tilt_lo), tilt_hi))


def turn_time(start: Head, end: Head, camera: Camera = CAMERA) -> float:
    """Seconds the head needs to turn from `start` to `end`."""
    return max(abs(wrap_angle(end[0] - start[0])), abs(end[1] - start[1])) / camera.speed


def field_of_view(camera: Camera = CAMERA) -> tuple[float, float]:
    """The camera's horizontal and vertical opening angles (rad)."""
    return (math.radians(camera.fov[0]), math.radians(camera.fov[1]))


def in_field_of_view(base: Pose2D, head: Head, point: Sequence[float], camera: Camera = CAMERA,
                     at: Offset | None = None) -> bool:
    """Whether `point` lies in the camera's field of view for a base pose and head angles."""
    cam = camera_position(base, camera, at)
    d = np.asarray(point, dtype=float) - cam
    horizontal = wrap_angle(math.atan2(d[1], d[0]) - base[2] - head[0])
    vertical = math.atan2(d[2], math.hypot(d[0], d[1])) - head[1]
    fov = field_of_view(camera)
    return abs(horizontal) <= fov[0] / 2 and abs(vertical) <= fov[1] / 2


def sight_points(pose: Sequence[float], camera: np.ndarray) -> np.ndarray:
    """The points (N x 3) inside an object at (x, y, z of its bottom, yaw) that rays aim at."""
    x, y, z, yaw = pose
    points = [(*compose((x, y, yaw), (px, py, 0.0))[:2], z + pz) for px, py, pz in SIGHT_POINTS]
    d = np.array([x, y]) - camera[:2]
    side = np.array([-d[1], d[0]]) / max(float(np.linalg.norm(d)), 1e-9)
    points += [(x + s * SIDE_OFFSET * side[0], y + s * SIDE_OFFSET * side[1], z + 0.05) for s in (-1, 1)]
    return np.array(points)


def centre(pose: Sequence[float]) -> np.ndarray:
    """An object's centre (half way up its axis) from (x, y, z of its bottom, yaw)."""
    return np.array([pose[0], pose[1], pose[2] + 0.05])


def look(world: "World", names: Sequence[str], max_range: float) -> dict[str, tuple[str, float]]:
    """What the camera of `world` sees now, per object: ("visible" | "not-in-view" |
    "out-of-range" | "occluded", distance from the camera to its centre in m)."""
    base, camera = world.robot_pose(), world.robot.description.camera
    at = mount_offset(world.client, world.robot, camera)
    cam = camera_position(base, camera, at)
    status: dict[str, tuple[str, float]] = {}
    for name in names:
        pose = world.object_pose(name)
        distance = float(np.linalg.norm(centre(pose) - cam))
        status[name] = (sight_status(world.client, base, world.head, camera, pose, world.objects[name],
                                     max_range, at), distance)
    return status


def sight_status(client: int, base: Pose2D, head: Head, camera: Camera, pose: Sequence[float],
                 body: int, max_range: float, at: Offset | None = None) -> str:
    """What a camera at `base` (standing at `at` in the base frame) with the head at `head`
    would see of one object at `pose` (x, y, z of its bottom, yaw) that is body `body` of the
    pybullet client `client`: "visible", "out-of-range", "not-in-view" or "occluded", by
    `look`'s rules."""
    from projection.bullet import pybullet as p

    cam = camera_position(base, camera, at)
    if float(np.linalg.norm(centre(pose) - cam)) > max_range:
        return "out-of-range"
    if not in_field_of_view(base, head, centre(pose), camera, at):
        return "not-in-view"
    targets = sight_points(pose, cam)
    hits = p.rayTestBatch([cam.tolist()] * len(targets), targets.tolist(), physicsClientId=client)
    seen = sum(hit[0] == body for hit in hits)
    return "visible" if seen >= MIN_VISIBLE_FRACTION * len(targets) else "occluded"
