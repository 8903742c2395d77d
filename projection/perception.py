"""Perception process module: a look with the head camera, noisy pose estimates of all it sees.

`perceive(world, name)` turns the head towards where the robot expects the object (its belief,
else the map's pose for it; simulated time for the turn), looks (PERCEIVE_TIME), and estimates
the pose of every object the camera sees (`projection.camera`): each with its own noise, each
stored in the robot's belief store (`world.beliefs`, by object name) and logged as an
`object-perceived` record. The operation fails when the designated object is not seen.

An object is measured relative to the robot's *true* pose (the camera sees what is there) with
Gaussian noise growing with the distance from the camera, worst in yaw (the handle is hard to
see), and expressed in the world through the robot's *believed* pose, so localization error
propagates into object beliefs as on a real robot. The reported covariance is the measurement
noise plus the uncertainty of the robot's believed pose propagated through the pose
composition: none at the start, where the robot knows its pose, Σ_rob after an arrival
(`BeliefStore.robot_cov`; adding Σ_rob to a look from the start made those beliefs twice as wide
in position as their error at high noise, and the places' P too low).

Repeated looks from one stand (the robot has not driven in between) fuse in the robot frame:
an information (Kalman) update of the relative estimates, the pose uncertainty added once, the new estimate
alone if the two disagree beyond the 99.9 % gate (the object moved). A look from a new stand
replaces the old estimate: the two carry different localization errors, and a world-frame
fusion that treated them as independent noise put a mix of both into the grasp's frame (it
made 5 of 40 noisy Plan-A runs miss a grasp; see the projection notes).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from projection import camera
from projection.belief import Belief, View
from projection.geometry import Pose2D, compose, compose_jacobians, relative, wrap_angle
from projection.operation import Operation
from projection.outcome import Outcome
from projection.specs import MUG_HEIGHT

if TYPE_CHECKING:
    from projection.world import World

PERCEIVE_TIME = 1.0     # simulated seconds a look takes once the head points the right way
GATE = 16.27            # chi-square, 3 degrees of freedom, 99.9 %
SINGULAR = 1e-18        # determinant below which two estimates cannot be weighed


def measurement_std(world: "World", distance: float) -> np.ndarray:
    """Standard deviations (x, y, yaw) of one measurement at a distance from the camera."""
    n = world.noise
    pos = n.pos_std + n.pos_std_per_m * distance
    return np.array([pos, pos, n.yaw_std + n.yaw_std_per_m * distance])


def _measure(world: "World", name: str, distance: float) -> View:
    x, y, _, yaw = world.object_pose(name)
    rel = relative(world.robot_pose(), (x, y, yaw))
    std = measurement_std(world, distance)
    noise = world.perception_rng.normal(0.0, 1.0, 3) * std
    z = (rel[0] + noise[0], rel[1] + noise[1], wrap_angle(rel[2] + noise[2]))
    return View(world.beliefs.stand, z, np.diag(std ** 2))


def fuse(prior: View, new: View) -> View:
    """Information-weighted fusion of two estimates from one stand; the new one alone if they
    disagree beyond the gate."""
    p1, p2 = prior.cov, new.cov
    e = np.array(new.mean) - np.array(prior.mean)
    e[2] = wrap_angle(e[2])
    s = p1 + p2
    if np.linalg.det(s) <= SINGULAR or float(e @ np.linalg.solve(s, e)) > GATE:
        return new
    k = p1 @ np.linalg.inv(s)
    mean = np.array(prior.mean) + k @ e
    cov = (np.eye(3) - k) @ p1
    return View(new.stand, (float(mean[0]), float(mean[1]), wrap_angle(float(mean[2]))), (cov + cov.T) / 2)


def belief_of(world: "World", name: str, view: View) -> Belief:
    """The world-frame belief of a view through the robot's believed pose, that pose's
    uncertainty included."""
    belief = world.beliefs.robot
    mean = compose(belief, view.mean)
    ja, jb = compose_jacobians(belief, view.mean)
    c, s = math.cos(belief[2]), math.sin(belief[2])
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    cov_rob = rot @ np.array(world.beliefs.robot_cov) @ rot.T
    cov = ja @ cov_rob @ ja.T + jb @ view.cov @ jb.T
    return Belief(name, mean, tuple(tuple(float(v) for v in row) for row in cov))  # type: ignore[arg-type]


def expected_point(world: "World", name: str) -> np.ndarray:
    """Where the robot expects an object's centre: its belief, else the map's pose for it."""
    pose = world.beliefs[name].mean if name in world.beliefs else world.spec.object(name).pose
    return np.array([pose[0], pose[1], world.standing_height(name, pose[0], pose[1]) + MUG_HEIGHT / 2])


def perceive(world: "World", name: str) -> Outcome:
    """Turn the head to the object, look, and perceive every object in view; fails with
    `out-of-range`, `not-in-view` or `occluded` when the designated object is not seen."""
    if name not in world.objects:
        raise ValueError(f"unknown object {name!r} (objects: {', '.join(world.objects)})")
    op = Operation(world, "perceive", (name,))
    described = world.robot.description.camera
    at = camera.mount_offset(world.client, world.robot, described)
    head = camera.aim(world.beliefs.robot, expected_point(world, name), described, at)
    world.clock.advance(camera.turn_time(world.head, head, described))
    world.turn_head(head)
    world.clock.advance(PERCEIVE_TIME)
    held = {h.name for h in world.held.values()}
    others = sorted(n for n in world.objects if n != name and n not in held)
    seen = camera.look(world, [name, *others], world.noise.max_range)
    for obj in [name, *others]:
        status, distance = seen[obj]
        if status != "visible":
            continue
        view = _measure(world, obj, distance)
        prior = world.beliefs.view(obj)
        if prior is not None and prior.stand == view.stand:
            view = fuse(prior, view)
        belief = belief_of(world, obj, view)
        world.beliefs.update(obj, belief, view)
        world.log.record("object-perceived", object=obj, mean=belief.mean, cov=belief.cov,
                         distance=round(distance, 4))
    status, distance = seen[name]
    if status != "visible":
        return op.fail(status, distance=distance)
    return op.succeed(world.beliefs[name], distance=distance,
                      seen=tuple(o for o in [name, *others] if seen[o][0] == "visible"))


def can_see_from(world: "World", name: str, base: Pose2D, believed: Pose2D,
                 carried: "dict[str, np.ndarray] | None" = None) -> bool:
    """Whether a look from `base` (a believed base pose) would see object `name` believed at
    `believed` (x, y, yaw): the head aimed at it, it in view and range, and enough of the
    camera's sight rays reaching it past the robot's own body, the tables, walls and other
    objects (where they are believed), in the planning scene. The arms stand as they will:
    where the robot drives to `base`, free arms idle and arms that hold something in their
    carry configurations (`carried`, default `carried_configs(world)`); where it stands there
    already, as they are. Nothing moves, no time passes, and the world's random streams are
    left alone."""
    from projection.arm.manipulation import carried_configs, check_scene, restore_scene

    if name not in world.objects:
        raise ValueError(f"unknown object {name!r} (objects: {', '.join(world.objects)})")
    described = world.robot.description.camera
    if _drives_to(world, base):
        carried = carried_configs(world) if carried is None else carried
        check_scene(world, base, {name: believed}, tuple(world.held), carried)
    else:
        check_scene(world, base, {name: believed}, world.robot.description.arm_names)
    try:
        scene = world.planning_scene
        x, y, yaw = (float(v) for v in believed)
        z = world.standing_height(name, x, y)
        at = camera.mount_offset(scene.client, scene.robot, described)
        head = camera.aim(base, (x, y, z + MUG_HEIGHT / 2), described, at)
        return camera.sight_status(scene.client, base, head, described, (x, y, z, yaw),
                                   scene.objects[name], world.noise.max_range, at) == "visible"
    finally:
        restore_scene(world)


def _drives_to(world: "World", base: Pose2D) -> bool:
    """Whether navigating to `base` from where the robot believes it stands moves the base."""
    from projection.navigation import GOAL_TOLERANCE, GOAL_YAW_TOLERANCE

    here = world.beliefs.robot
    return (math.hypot(base[0] - here[0], base[1] - here[1]) > GOAL_TOLERANCE
            or abs(wrap_angle(base[2] - here[2])) > GOAL_YAW_TOLERANCE)
