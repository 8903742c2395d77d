"""Pictures of a world: the scene rendered with pybullet's TinyRenderer (no screen needed)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from reasoning.files import atomic_write

if TYPE_CHECKING:
    from projection.world import World


def render(world: "World", width: int = 640, height: int = 480):
    """An RGB image (height x width x 3, uint8) of the scene seen from behind the robot's start.

    Drawn from a visual copy of the world's current state in a client of its own, since the
    simulation itself runs without the robot's visual meshes.
    """
    import numpy as np
    from projection.bullet import pybullet as p

    xs = [t.x for t in world.spec.obstacles()] + [world.robot_pose()[0]]
    ys = [t.y for t in world.spec.obstacles()] + [world.robot_pose()[1]]
    target = ((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2, 0.5)
    span = max(max(xs) - min(xs), max(ys) - min(ys), 2.0)
    client = _visual_copy(world)
    try:
        view = p.computeViewMatrixFromYawPitchRoll(target, 1.2 * span + 1.0, yaw=-60.0, pitch=-45.0,
                                                   roll=0.0, upAxisIndex=2, physicsClientId=client)
        projection = p.computeProjectionMatrixFOV(60.0, width / height, 0.05, 30.0, physicsClientId=client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, projection, renderer=p.ER_TINY_RENDERER,
                                            physicsClientId=client)
    finally:
        p.disconnect(client)
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]


def _visual_copy(world: "World") -> int:
    """A new client holding the world's bodies with their visual shapes, posed as they are now."""
    from projection import scene
    from projection.bullet import connect_direct, pybullet as p

    client = connect_direct()
    scene.build_floor(client)
    for t in world.spec.tables:
        scene.build_table(client, t)
    for w in world.spec.walls:
        scene.build_table(client, w.box(), color=scene.WALL_COLOR)
    for o in world.spec.objects:
        body = scene.build_mug(client, o, 0.0, static=True)
        scene.set_frame_pose(client, body, *scene.get_frame_pose(world.client, world.objects[o.name]))
    robot = scene.build_robot(client, world.robot_pose(), robot=world.robot.description)
    for arm, body in world.robot.arms.items():
        for j in range(p.getNumJoints(body, physicsClientId=world.client)):
            q = p.getJointState(body, j, physicsClientId=world.client)[0]
            p.resetJointState(robot.arms[arm], j, q, physicsClientId=client)
    return client


def save_snapshot(world: "World", path: str | os.PathLike, width: int = 640, height: int = 480) -> None:
    """Write a PNG picture of the scene to `path` (atomically: all or nothing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image

    image = render(world, width, height)
    with atomic_write(path, "wb") as f:
        matplotlib.image.imsave(f, image, format="png")


__all__ = ["render", "save_snapshot"]
