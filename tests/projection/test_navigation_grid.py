"""The floor grid of navigation: free points near the inflated boundary stay reachable, a
world's floor map keeps a grid while it covers the trips, and the goals that navigation can
drive to are told apart from those it cannot."""

import dataclasses
import math

import numpy as np

from projection.floor_grid import (CELL, CLEARANCE, FloorGrid, FloorMap, approach_points, backed_off, contains,
                                   leaving_point, reachable, trip_region)
from projection.geometry import compose
from projection.navigation import plan_path
from projection.specs import ROBOT_RADIUS, TableSpec, WallSpec, WorldSpec


def test_goal_at_the_clearance_boundary_of_a_rotated_table_is_reachable():
    table = TableSpec("t", 1.0, 1.0, math.pi / 4, (1.0, 2.4), 0.75)
    radius = 0.33
    grid = FloorGrid((table,), trip_region((table,), [(-1.0, -1.0)]))
    # points exactly `radius` in front of the rotated edge, between grid cells
    goals = [compose(table.pose, (-0.5 - radius - 0.001, y, 0.0))[:2] for y in (-0.9, -0.31, 0.27, 0.83)]
    unfree_cells = [g for g in goals if not grid.free(grid.cell(*g), radius)]
    assert unfree_cells, "the test needs a goal whose own cell centre is too close to the table"
    for goal in goals:
        path = grid.astar((-1.0, -1.0), goal, radius)
        assert path is not None and path[-1] == goal
        assert all(grid.clearance_at(x, y) >= radius - CELL for x, y in path)


def test_a_point_inside_the_inflated_table_has_no_path():
    table = TableSpec("t", 0.0, 0.0, 0.0, (1.0, 1.0), 0.75)
    grid = FloorGrid((table,), trip_region((table,), [(-2.0, 0.0)]))
    assert grid.astar((-2.0, 0.0), (-0.6, 0.0), 0.33) is None


def test_a_grid_covers_only_the_trip_and_stays_bounded():
    from projection.floor_grid import MAX_CELLS, footprint_box

    near = TableSpec("near", 1.1, 0.0, 0.0, (1.0, 2.4), 0.75)
    other = TableSpec("other", -0.9, -0.9, 0.0, (0.6, 1.4), 0.75)
    far = TableSpec("far", 900.0, 0.0, 0.0, (1.0, 1.0), 0.75)
    tables = (near, other, far)
    box = trip_region(tables, [(-1.8, -0.9), (0.15, 0.3)])
    assert box[2] < 10.0                                  # the far table is not part of the trip
    x0, y0, x1, y1 = footprint_box(other)
    assert box[0] < x0 and box[1] < y1 and box[2] > x1    # an obstacle reaching into it is
    grid = FloorGrid(tables, box)
    assert grid.step == CELL and grid.cells < 40_000
    long_trip = FloorGrid(tables, trip_region(tables, [(-1.8, -0.9), (898.0, 0.0)]))
    assert long_trip.cells <= MAX_CELLS and long_trip.step > CELL
    assert long_trip.astar((-1.5, 1.0), (898.0, 1.5), 0.45) is not None


def test_a_floor_map_reuses_a_grid_that_covers_the_trip_and_grows_one_that_does_not():
    tables = (TableSpec("a", 1.1, 0.0, 0.0, (1.0, 2.4), 0.75),
              TableSpec("b", 8.0, 0.0, 0.0, (1.0, 1.0), 0.75))
    floor = FloorMap(tables)
    first = floor.grid_for([(-1.0, 0.0), (0.0, 0.5)])
    assert floor.grid_for([(-0.5, 0.0), (0.0, 0.0)]) is first             # inside: the same grid
    second = floor.grid_for([(0.0, 0.0), (6.5, 0.0)])                      # beyond it: both regions
    assert second is not first and contains(second.box, first.box)
    reference = FloorMap(tables, reference=True).grid_for([(0.0, 0.0)])    # the whole map at once
    assert reference.covers(8.0, 0.0) and reference.covers(-1.5, 0.0)


def walled_kitchen(west: float = -4.0) -> WorldSpec:
    """A counter with its back to the east wall of a room, and a second table in the room."""
    counter = TableSpec("counter", 0.45, 0.0, 0.0, (0.9, 2.4), 0.85)
    other = TableSpec("other", -2.0, 1.0, 0.3, (0.6, 1.4), 0.75)
    x0, y0, x1, y1 = west, -3.0, 0.95, 3.0
    walls = (WallSpec("wall-n", x0, y1, x1, y1), WallSpec("wall-s", x0, y0, x1, y0),
             WallSpec("wall-e", x1, y0, x1, y1), WallSpec("wall-w", x0, y0, x0, y1))
    return WorldSpec("kitchen", (counter, other), walls=walls)


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(-4.5, 2.5, n), rng.uniform(-3.3, 3.3, n),
                     rng.uniform(-math.pi, math.pi, n)], axis=1)


def test_the_approach_stops_where_navigation_backs_off_to():
    spec = walled_kitchen()
    grid = FloorGrid(spec.obstacles(), trip_region(spec.obstacles(), [(0.0, 0.0)]))
    poses = random_poses(300)
    points, ok = approach_points(grid, poses, ROBOT_RADIUS + CLEARANCE)
    expected = np.array([backed_off(grid, tuple(p), ROBOT_RADIUS + CLEARANCE)[:2] for p in poses])
    assert np.allclose(points, expected, atol=1e-12)
    assert np.array_equal(ok, [grid.clearance_at(*p) >= ROBOT_RADIUS + CLEARANCE - 1e-9 for p in expected])


def test_reachable_agrees_with_the_path_planner():
    spec = walled_kitchen()
    start = (-3.0, -2.0, 0.5)
    poses = random_poses(150, seed=1)
    floor = FloorMap(spec.obstacles())
    planned = [plan_path(floor.grid_for([start[:2], tuple(p[:2])]), start, tuple(p)) is not None for p in poses]
    found = reachable(spec, start, poses)
    assert found.tolist() == planned
    assert 0 < found.sum() < len(poses)
    # Behind the east wall the approach has its clearance, but no path leads there.
    behind = np.array([[1.5, 0.0, math.pi]])
    assert reachable(spec, None, behind).tolist() == [True]
    assert reachable(spec, start, behind).tolist() == [False]


def test_a_pose_whose_approach_is_too_close_to_a_wall_is_not_reachable():
    # 0.35 m in front of the counter's west edge (clear of it by the robot's radius); the west
    # wall stands 0.9 m from the edge, narrower than twice the driving clearance, or 1.6 m.
    pose = np.array([[-0.35, 0.0, 0.0]])
    for west, expected in ((-0.9, False), (-1.6, True)):
        kitchen = walled_kitchen(west)
        spec = dataclasses.replace(kitchen, tables=kitchen.tables[:1])
        assert reachable(spec, None, pose).tolist() == [expected]
        assert reachable(spec, (-0.5, -2.0, 0.0), pose).tolist() == [expected]


def test_a_start_with_a_wall_behind_leaves_towards_the_nearest_free_point():
    # 0.4 m from the north wall, facing into the room: inside the driving clearance, and
    # backing off (along -heading, towards the wall) only gets out of it through the wall.
    spec = walled_kitchen()
    start = (-3.0, 3.0 - 0.4, -math.pi / 2)
    grid = FloorMap(spec.obstacles()).grid_for([start[:2], (-3.0, 0.0)])
    radius = ROBOT_RADIUS + CLEARANCE
    assert backed_off(grid, start, radius)[1] > 3.0
    away = leaving_point(grid, start, radius)
    assert grid.clearance_at(*away[:2]) >= radius and math.dist(away[:2], start[:2]) < 0.2
    goal = (-3.0, 0.0, 0.0)
    assert plan_path(grid, start, goal) is not None
    assert reachable(spec, start, np.array([goal])).tolist() == [True]
    behind = np.array([[1.5, 0.0, math.pi]])                   # still: no path behind the east wall
    assert reachable(spec, start, behind).tolist() == [False]
