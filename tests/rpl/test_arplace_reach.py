"""ARPlace keeps only the places the base can drive to: none beyond a wall, none whose approach
lacks the driving clearance."""

from __future__ import annotations

import math

from arplace.online.modelfile import shared_model
from projection.belief import Belief
from projection.specs import TableSpec, WallSpec, WorldSpec
from rpl.arplace_locations import PickUp, search_place

COV = ((0.01 ** 2, 0.0, 0.0), (0.0, 0.01 ** 2, 0.0), (0.0, 0.0, 0.05 ** 2))
START = (-2.0, 0.0, 0.0)


def room(tables: tuple[TableSpec, ...], x0: float, x1: float) -> WorldSpec:
    """A walled room from x0 to x1 (the walls' centre lines), 6 m wide."""
    y0, y1 = -3.0, 3.0
    walls = (WallSpec("wall-n", x0, y1, x1, y1), WallSpec("wall-s", x0, y0, x1, y0),
             WallSpec("wall-e", x1, y0, x1, y1), WallSpec("wall-w", x0, y0, x0, y1))
    return WorldSpec("room", tables, walls=walls)


def mug(x: float, y: float, yaw: float) -> list[PickUp]:
    return [PickUp("mug", Belief("mug", (x, y, yaw), COV), "left")]


def test_no_place_lies_behind_the_wall_a_counter_stands_against():
    counter = TableSpec("counter", 0.45, 0.0, 0.0, (0.9, 2.4), 0.85)
    kitchen = room((counter,), -4.0, 0.95)
    # Near the back edge and the north end: from behind the wall the grasp is surest.
    grasp = mug(0.6, 0.95, -1.5)
    found = search_place(shared_model(), kitchen, grasp, seed=0, start=START)
    place, edge = found.best
    (x, y, _), p = place.best_pose()
    assert found.unavailable == () and edge.frame[2] == -math.pi / 2 and x < 0.95 and y > 1.2 and p > 0.5
    # 5 cm from the back edge half way along, its handle to the wall: only the back edge serves
    # it, every cell there is masked, and the resolver says so.
    behind = search_place(shared_model(), kitchen, mug(0.85, 0.0, 3.14), seed=0, start=START)
    assert behind.best[0].probabilities.max() == 0.0 and behind.unavailable == (("mug", "no-free-cell"),)


def test_a_place_whose_approach_is_too_close_to_a_wall_is_masked():
    # The table's west edge is 0.9 m from the west wall, narrower than twice the driving
    # clearance: the base fits there, but navigation cannot approach it. With 1.6 m it can.
    table = TableSpec("table", 0.5, 0.0, 0.0, (1.0, 2.4), 0.75)
    grasp = mug(0.15, 0.2, 1.0708)
    start = (2.0, -2.0, 0.0)
    narrow = search_place(shared_model(), room((table,), -0.9, 4.0), grasp, seed=0, start=start)
    assert narrow.unavailable == (("mug", "no-free-cell"),)
    wide = search_place(shared_model(), room((table,), -1.6, 4.0), grasp, seed=0, start=start)
    assert wide.unavailable == () and wide.best[0].best_pose()[1] > 0.9
    # Without a start only the approach's clearance counts: the cells near the edge are masked
    # all the same (those whose metre of backing off ends behind the wall are not: no path).
    place = search_place(shared_model(), room((table,), -0.9, 4.0), grasp, seed=0).best[0]
    kept = place.xs[(place.probabilities > 0).any(axis=1)]
    assert place.frame[0] == 0.0 and place.frame[2] == 0.0 and len(kept) and kept.max() < -0.4


def test_a_belief_reaching_off_its_table_is_conditioned_on_the_object_standing_on_it():
    from rpl.arplace_locations import on_its_table

    table = TableSpec("table", 0.5, 0.0, 0.0, (1.0, 2.4), 0.75)
    spec = WorldSpec("w", (table,))
    inside = Belief("mug", (0.5, 0.0, 1.0), COV)
    assert on_its_table(inside, spec, seed=0) is inside            # wholly on the table: as it is
    wide = ((0.1 ** 2, 0.0, 0.0), (0.0, 0.01 ** 2, 0.0), (0.0, 0.0, 0.05 ** 2))
    near_edge = Belief("mug", (0.02, 0.0, 1.0), wide)              # 2 cm in, 10 cm sd across the edge
    conditioned = on_its_table(near_edge, spec, seed=0)
    assert conditioned.mean[0] > 0.07 and conditioned.cov[0][0] < 0.1 ** 2
    assert abs(conditioned.mean[1]) < 0.01 and abs(conditioned.mean[2] - 1.0) < 0.02
    assert on_its_table(near_edge, spec, seed=0) == conditioned    # seeded
    off = Belief("mug", (-1.0, 0.0, 1.0), COV)                     # wholly off it: as it is
    assert on_its_table(off, spec, seed=0) is off
    # A mug believed 3 cm off the edge is still weighed from that edge, as one on the table.
    blurred = Belief("mug", (-0.03, 0.2, 1.5), ((0.05 ** 2, 0.0, 0.0), (0.0, 0.01 ** 2, 0.0), (0.0, 0.0, 0.05 ** 2)))
    found = search_place(shared_model(), spec, [PickUp("mug", blurred, "left")], seed=0)
    assert found.unavailable == () and found.actions[0].belief.mean[0] > 0.0
