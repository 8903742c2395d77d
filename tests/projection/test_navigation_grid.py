"""The floor grid of navigation: free points near the inflated boundary stay reachable, and a
world's floor map keeps a grid while it covers the trips."""

import math

from projection.floor_grid import CELL, FloorGrid, FloorMap, contains, trip_region
from projection.geometry import compose
from projection.specs import TableSpec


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
