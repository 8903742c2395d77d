"""Navigation process module: a base that backs away from the edge, turns, drives, turns, approaches.

The path is planned on the map (the tables) with A* over a floor grid, inflated by the robot's
radius plus a clearance, from the robot's believed pose. The base is kinematic: it is moved along
the path, every sample is checked for overlaps with tables and objects, and the clock advances by
path length / speed + turning / angular speed + a settle time. At arrival the true pose is the
goal plus a seeded Gaussian localization error Σ_rob (robot frame); the belief is the goal, off
by Σ_rob (`BeliefStore.robot_cov`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from projection import scene
from projection.arm import motion
from projection.arm.manipulation import stow_arms
from projection.arm.motion import object_transform, tcp_transform
from projection.floor_grid import CLEARANCE, REGION_MARGIN, FloorGrid, backed_off, leaving_point
from projection.geometry import Pose2D, compose, quat_from_matrix, relative, wrap_angle
from projection.operation import Operation
from projection.outcome import Outcome
from projection.specs import ROBOT_RADIUS

if TYPE_CHECKING:
    from projection.world import World

LINEAR_SPEED = 0.3       # m/s
ANGULAR_SPEED = 0.8      # rad/s
SETTLE_TIME = 1.0        # s at arrival (physics is stepped for SETTLE_STEPPED of it)
SETTLE_STEPPED = 0.25
PATH_CHECK_SPACING = 0.1
GOAL_TOLERANCE = 0.01    # m: a goal this close to the start (and GOAL_YAW_TOLERANCE in yaw) is reached
GOAL_YAW_TOLERANCE = 0.02
FAILED_SEARCH_TIME = 0.5  # simulated seconds charged for a path search that found nothing
MAP_REACH = 10.0         # goals farther than this from every table and wall are off the map (m)


@dataclass(frozen=True)
class Path:
    """A planned base motion: waypoints (x, y, yaw) and its length, turning and duration."""

    waypoints: tuple[Pose2D, ...]
    length: float
    turning: float

    @property
    def duration(self) -> float:
        """Simulated seconds to drive it, settle included."""
        return self.length / LINEAR_SPEED + self.turning / ANGULAR_SPEED + SETTLE_TIME


def truncated(path: Path, length: float) -> Path:
    """The first `length` metres of a path (its turns on the way kept); the end faces the way
    it was driving."""
    poses, done = [path.waypoints[0]], 0.0
    for a, b in zip(path.waypoints, path.waypoints[1:]):
        step = math.dist(a[:2], b[:2])
        if done + step >= length and step > 0:
            f = (length - done) / step
            poses.append((a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, math.atan2(b[1] - a[1], b[0] - a[0])))
            break
        poses.append(b)
        done += step
    total = sum(math.dist(a[:2], b[:2]) for a, b in zip(poses, poses[1:]))
    turning = sum(abs(wrap_angle(b[2] - a[2])) for a, b in zip(poses, poses[1:]))
    return Path(tuple(poses), total, turning)


def plan_path(grid: FloorGrid, start: Pose2D, goal: Pose2D, body: float = ROBOT_RADIUS) -> Path | None:
    """Back away, drive a free path, turn to the goal heading, approach; None if no path. `body`
    is the base's radius (m)."""
    if (math.dist(start[:2], goal[:2]) < GOAL_TOLERANCE
            and abs(wrap_angle(goal[2] - start[2])) < GOAL_YAW_TOLERANCE):
        return Path((start, goal), 0.0, 0.0)
    radius = body + CLEARANCE
    away, before = leaving_point(grid, start, radius), backed_off(grid, goal, radius)
    middle = grid.astar(away[:2], before[:2], radius - 1e-9)
    if middle is None:
        return None
    poses = [start, away]
    heading = start[2]
    for a, b in zip(middle, middle[1:]):
        if math.dist(a, b) > 1e-9:
            heading = math.atan2(b[1] - a[1], b[0] - a[0])
            poses.append((a[0], a[1], heading))
            poses.append((b[0], b[1], heading))
    poses += [before, goal]
    length = sum(math.dist(a[:2], b[:2]) for a, b in zip(poses, poses[1:]))
    turning = sum(abs(wrap_angle(b[2] - a[2])) for a, b in zip(poses, poses[1:]))
    return Path(tuple(poses), length, turning)


def find_path(world: "World", goal: Pose2D) -> Path | None:
    """The base path from the robot's belief to `goal`; a wider region is tried once when the
    trip's own region holds none."""
    start, body = world.beliefs.robot, world.robot.description.radius
    path = plan_path(world.floor_map.grid_for([start[:2], goal[:2]]), start, goal, body)
    if path is None and world.fast:
        path = plan_path(world.floor_map.grid_for([start[:2], goal[:2]], 3 * REGION_MARGIN), start, goal, body)
    return path


def sample_path(path: Path, spacing: float = PATH_CHECK_SPACING) -> list[tuple[float, Pose2D, bool]]:
    """Poses along a path every `spacing` m (or 0.2 rad when turning): (time, pose, is_waypoint)."""
    out, t = [], 0.0
    for a, b in zip(path.waypoints, path.waypoints[1:]):
        dist, turn = math.dist(a[:2], b[:2]), abs(wrap_angle(b[2] - a[2]))
        seg_time = dist / LINEAR_SPEED + turn / ANGULAR_SPEED
        n = max(1, int(math.ceil(max(dist / spacing, turn / 0.2))))
        for k in range(1, n + 1):
            f = k / n
            pose = (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f,
                    wrap_angle(a[2] + wrap_angle(b[2] - a[2]) * f))
            out.append((t + seg_time * f, pose, k == n))
        t += seg_time
    return out


def teleport(world: "World", pose: Pose2D) -> None:
    """Move the kinematic base (arms and held objects with it) to a true pose."""
    carried = {arm: np.linalg.inv(tcp_transform(world, arm)) @ object_transform(world, h.name)
               for arm, h in world.held.items()}
    scene.place_robot(world.client, world.robot, pose)
    for arm, h in world.held.items():
        t = tcp_transform(world, arm) @ carried[arm]
        scene.set_frame_pose(world.client, world.objects[h.name], tuple(t[:3, 3]),
                             quat_from_matrix(t[:3, :3]))


def localization_error(world: "World") -> Pose2D:
    """A sample of the arrival error (forward, left, yaw) from Σ_rob."""
    std = np.array(world.noise.loc_std)
    if not std.any():
        return (0.0, 0.0, 0.0)
    e = world.localization_rng.normal(0.0, 1.0, 3) * std
    return (float(e[0]), float(e[1]), float(e[2]))


def goal_problem(world: "World", goal: Pose2D) -> str:
    """Why `goal` cannot be driven to at all ("" if it can be tried): inside a table or wall,
    off the map, or not a finite pose."""
    if not all(math.isfinite(v) for v in goal):
        return "not-a-pose"
    clearance = min(t.distance(goal[0], goal[1]) for t in world.spec.obstacles())
    if clearance < 0:
        return "goal-in-obstacle"
    if clearance > MAP_REACH:
        return "off-map"
    return ""


def navigate(world: "World", goal: Pose2D, stop_before: float = 0.0) -> Outcome:
    """Drive to `goal` (x, y, yaw); the belief becomes the goal, the truth carries Σ_rob error.

    With `stop_before` the base stops that many metres of path before the goal (facing the way
    it drove), if the path is longer: to look at the scene on the way. A goal inside a table or
    wall, or off the map, fails at once; one that leaves the base overlapping a table is driven
    to, and the collision is what fails.
    """
    goal = (float(goal[0]), float(goal[1]), float(goal[2]))
    problem = goal_problem(world, goal)
    goal = (goal[0], goal[1], wrap_angle(goal[2])) if not problem else goal
    op = Operation(world, "navigate", goal)
    path = None if problem else find_path(world, goal)
    if path is None:
        world.clock.advance(FAILED_SEARCH_TIME)
        return op.fail(problem or "no-path")
    if stop_before > 0 and path.length > stop_before:
        path = truncated(path, path.length - stop_before)
        goal = path.waypoints[-1]
    collisions = motion.CollisionLog(world)
    stow_arms(world, collisions)
    offset = _belief_to_truth(world)
    t0 = world.clock.now()
    for t, pose, is_waypoint in sample_path(path):
        true_pose = compose(pose, offset) if t < path.duration - SETTLE_TIME else pose
        teleport(world, true_pose)
        world.clock.advance_to(t0 + t)
        collisions.add(motion.kinematic_collisions(world))
        if is_waypoint:
            world.log.record_robot_pose(true_pose, world.beliefs.robot)
    arrival = compose(goal, localization_error(world))
    teleport(world, arrival)
    world.beliefs.arrive(goal, tuple(tuple(float(v) for v in row) for row in world.noise.localization_cov))
    world.clock.advance_to(t0 + path.duration - SETTLE_STEPPED)
    _settle(world, collisions)
    world.log.record_robot_pose(world.robot_pose(), world.beliefs.robot)
    _check_held(world)
    details = {"length": path.length, "turning": path.turning, "true_pose": world.robot_pose()}
    if collisions.add(motion.kinematic_collisions(world)):
        return op.fail("collision", **details)
    return op.succeed(**details)


def _belief_to_truth(world: "World") -> Pose2D:
    """The offset of the true pose in the believed frame at departure."""
    return relative(world.beliefs.robot, world.robot_pose())


def _settle(world: "World", collisions: motion.CollisionLog) -> None:
    """Let a held object come to rest in the hand after the drive (SETTLE_STEPPED of physics);
    with empty hands nothing can move, so only the clock advances."""
    if world.fast and not world.held:
        world.clock.advance(SETTLE_STEPPED)
        return
    steps, every = round(SETTLE_STEPPED / world.time_step), motion.check_every(world)
    for k in range(steps):
        world.step()
        if k % every == 0:
            collisions.add(motion.robot_collisions(world, motion.Allowance()))


def _check_held(world: "World") -> None:
    """Record held objects that are no longer between the fingers as dropped."""
    for arm, held in list(world.held.items()):
        if not motion.fingers_touch(world, arm, held.name):
            world.release(arm)
            world.log.record("object-dropped", object=held.name, arm=arm)
