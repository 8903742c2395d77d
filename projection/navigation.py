"""Navigation process module: a base that backs away from the edge, turns, drives, turns, approaches.

The path is planned on the map (the tables) with A* over a floor grid, inflated by the robot's
radius plus a clearance, from the robot's believed pose. The base is kinematic: it is moved along
the path, every sample is checked for overlaps with tables and objects, and the clock advances by
path length / speed + turning / angular speed + a settle time. At arrival the true pose is the
goal plus a seeded Gaussian localization error Σ_rob (robot frame); the belief is the goal.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from projection import motion, scene
from projection.bullet import TIME_STEP
from projection.geometry import Pose2D, compose, quat_from_matrix, relative, wrap_angle
from projection.manipulation import stow_arms
from projection.motion import object_transform, tcp_transform
from projection.specs import ROBOT_RADIUS, TableSpec
from projection.outcome import Outcome

if TYPE_CHECKING:
    from projection.world import World

LINEAR_SPEED = 0.3       # m/s
ANGULAR_SPEED = 0.8      # rad/s
SETTLE_TIME = 1.0        # s at arrival (physics is stepped for SETTLE_STEPPED of it)
SETTLE_STEPPED = 0.25
CLEARANCE = 0.15         # extra free space kept around the base while driving
CELL = 0.05              # grid resolution (m)
PATH_CHECK_SPACING = 0.1
GOAL_TOLERANCE = 0.01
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


class FloorGrid:
    """Free space of the floor for the base centre: clearance to the tables and walls on a grid."""

    def __init__(self, tables: tuple[TableSpec, ...], extra_points: list[tuple[float, float]],
                 margin: float = 2.0) -> None:
        xs, ys = [], []
        for t in tables:
            for seg in t.boundary_segments():
                for px, py in ((seg[0], seg[1]), (seg[2], seg[3])):
                    wx, wy, _ = compose(t.pose, (px, py, 0.0))
                    xs.append(wx)
                    ys.append(wy)
        xs += [p[0] for p in extra_points]
        ys += [p[1] for p in extra_points]
        self.x0, self.y0 = min(xs) - margin, min(ys) - margin
        self.nx = int(math.ceil((max(xs) + margin - self.x0) / CELL)) + 1
        self.ny = int(math.ceil((max(ys) + margin - self.y0) / CELL)) + 1
        self.tables = tables
        gx = self.x0 + CELL * np.arange(self.nx)
        gy = self.y0 + CELL * np.arange(self.ny)
        self.clearance = np.array([[min(t.distance(x, y) for t in tables) for y in gy] for x in gx])

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """Grid index nearest to a point (clamped)."""
        i = min(self.nx - 1, max(0, round((x - self.x0) / CELL)))
        j = min(self.ny - 1, max(0, round((y - self.y0) / CELL)))
        return i, j

    def point(self, cell: tuple[int, int]) -> tuple[float, float]:
        """Centre of a grid cell."""
        return (self.x0 + CELL * cell[0], self.y0 + CELL * cell[1])

    def free(self, cell: tuple[int, int], radius: float) -> bool:
        """Whether the base centred on the cell keeps `radius` from every table."""
        return bool(self.clearance[cell] >= radius)

    def clearance_at(self, x: float, y: float) -> float:
        """Exact clearance of a point to the nearest table."""
        return min(t.distance(x, y) for t in self.tables)

    def line_free(self, a: tuple[float, float], b: tuple[float, float], radius: float) -> bool:
        """Whether the straight segment a-b keeps `radius` from every table."""
        n = max(1, int(math.hypot(b[0] - a[0], b[1] - a[1]) / (CELL / 2)))
        return all(self.clearance_at(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n)
                   >= radius for k in range(n + 1))

    def astar(self, start: tuple[float, float], goal: tuple[float, float],
              radius: float) -> list[tuple[float, float]] | None:
        """Shortest 8-connected grid path between two free points, shortcut; None if none."""
        s, g = self.free_cell_near(start, radius), self.free_cell_near(goal, radius)
        if s is None or g is None:
            return None
        came, cost = {s: s}, {s: 0.0}
        frontier = [(0.0, s)]
        moves = [(dx, dy, math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
        while frontier:
            _, c = heapq.heappop(frontier)
            if c == g:
                break
            for dx, dy, w in moves:
                n = (c[0] + dx, c[1] + dy)
                if not (0 <= n[0] < self.nx and 0 <= n[1] < self.ny) or not self.free(n, radius):
                    continue
                new = cost[c] + w
                if new < cost.get(n, math.inf):
                    cost[n], came[n] = new, c
                    heapq.heappush(frontier, (new + math.hypot(g[0] - n[0], g[1] - n[1]), n))
        if g not in came:
            return None
        cells = [g]
        while cells[-1] != s:
            cells.append(came[cells[-1]])
        points = [start] + [self.point(c) for c in reversed(cells[1:-1])] + [goal]
        return self._shortcut(points, radius)

    def free_cell_near(self, point: tuple[float, float], radius: float) -> tuple[int, int] | None:
        """The free cell nearest to a free point (its own cell's centre may lie closer to a table).

        None if the point itself is not free or no free cell within two cells reaches it in a
        straight free line.
        """
        if self.clearance_at(*point) < radius:
            return None
        i, j = self.cell(*point)
        near = sorted(((i + di, j + dj) for di in range(-2, 3) for dj in range(-2, 3)
                       if 0 <= i + di < self.nx and 0 <= j + dj < self.ny),
                      key=lambda c: math.dist(self.point(c), point))
        return next((c for c in near if self.free(c, radius) and self.line_free(point, self.point(c), radius)),
                    None)

    def _shortcut(self, points: list[tuple[float, float]], radius: float) -> list[tuple[float, float]]:
        out, i = [points[0]], 0
        while i < len(points) - 1:
            j = len(points) - 1
            while j > i + 1 and not self.line_free(points[i], points[j], radius):
                j -= 1
            out.append(points[j])
            i = j
        return out


def backed_off(grid: FloorGrid, pose: Pose2D, radius: float, limit: float = 1.0) -> Pose2D:
    """The pose moved straight backwards until it has `radius` clearance (at most `limit` m)."""
    d = 0.0
    while d < limit and grid.clearance_at(*compose(pose, (-d, 0.0, 0.0))[:2]) < radius:
        d += CELL / 2
    return compose(pose, (-d, 0.0, 0.0))


def plan_path(grid: FloorGrid, start: Pose2D, goal: Pose2D) -> Path | None:
    """Back away, drive a free path, turn to the goal heading, approach; None if no path."""
    if math.dist(start[:2], goal[:2]) < GOAL_TOLERANCE and abs(wrap_angle(goal[2] - start[2])) < 0.02:
        return Path((start, goal), 0.0, 0.0)
    radius = ROBOT_RADIUS + CLEARANCE
    away, before = backed_off(grid, start, radius), backed_off(grid, goal, radius)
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


def _grid(world: "World", goal: Pose2D) -> FloorGrid:
    grid = world.floor_grid
    points = [world.robot_belief[:2], goal[:2]]
    if grid is None or any(not (grid.x0 <= x <= grid.x0 + CELL * (grid.nx - 1) and
                                grid.y0 <= y <= grid.y0 + CELL * (grid.ny - 1)) for x, y in points):
        grid = FloorGrid(world.spec.obstacles(), points)
        world.floor_grid = grid
    return grid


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


def navigate(world: "World", goal: Pose2D) -> Outcome:
    """Drive to `goal` (x, y, yaw); the belief becomes the goal, the truth carries Σ_rob error.

    A goal inside a table or wall, or off the map, fails at once; one that leaves the base
    overlapping a table is driven to, and the collision is what fails.
    """
    goal = (float(goal[0]), float(goal[1]), float(goal[2]))
    start_time = world.time
    problem = goal_problem(world, goal)
    goal = (goal[0], goal[1], wrap_angle(goal[2])) if not problem else goal
    world.record("operation", name="navigate", status="started", reason="", args=goal)
    path = None if problem else plan_path(_grid(world, goal), world.robot_belief, goal)
    if path is None:
        world.advance(FAILED_SEARCH_TIME)
        reason = problem or "no-path"
        world.record("operation", name="navigate", status="failed", reason=reason, args=goal)
        return Outcome(False, reason, world.time - start_time)
    collisions = motion.CollisionLog(world)
    stow_arms(world, collisions)
    offset = _belief_to_truth(world)
    t0 = world.time
    for t, pose, is_waypoint in sample_path(path):
        true_pose = compose(pose, offset) if t < path.duration - SETTLE_TIME else pose
        teleport(world, true_pose)
        world.time = t0 + t
        collisions.add(motion.kinematic_collisions(world))
        if is_waypoint:
            world.record_robot_pose(true_pose)
    arrival = compose(goal, localization_error(world))
    teleport(world, arrival)
    world.robot_belief = goal
    world.time = t0 + path.duration - SETTLE_STEPPED
    _settle(world, collisions)
    world.record_robot_pose()
    _check_held(world)
    world.record_moved_objects()
    arrived = collisions.add(motion.kinematic_collisions(world))
    reason = "collision" if arrived else ""
    world.record("operation", name="navigate", status="failed" if arrived else "succeeded",
                 reason=reason, args=goal)
    return Outcome(not arrived, reason, world.time - start_time,
                   details={"length": path.length, "turning": path.turning,
                            "true_pose": world.robot_pose()})


def _belief_to_truth(world: "World") -> Pose2D:
    """The offset of the true pose in the believed frame at departure."""
    return relative(world.robot_belief, world.robot_pose())


def _settle(world: "World", collisions: motion.CollisionLog) -> None:
    steps = round(SETTLE_STEPPED / TIME_STEP)
    for k in range(steps):
        world.step()
        if k % motion.CHECK_EVERY == 0:
            collisions.add(motion.robot_collisions(world, motion.Allowance()))


def _check_held(world: "World") -> None:
    """Record held objects that are no longer between the fingers as dropped."""
    for arm, held in list(world.held.items()):
        if not motion.fingers_touch(world, arm, held.name):
            world.held.pop(arm)
            world.record("object-dropped", object=held.name, arm=arm)
