"""Ready-made world specs used by the benchmark, the tests and the example plan."""

from __future__ import annotations

import math

from projection.specs import NoiseSpec, ObjectSpec, RobotSpec, TableSpec, WorldSpec

TWO_CUPS_BASE = (0.1, 0.0, 0.0)
"""A base pose from which both mugs of `two_cups()` can be picked (left arm, then right arm)."""


def two_cups(separation: float = 0.4, handle_turn: float = 0.5,
             noise: NoiseSpec | None = None) -> WorldSpec:
    """A kitchen with two mugs `separation` m apart along the near edge of table-1.

    The near edge is at x = 0.6 (the table extends to +x); the mugs stand 15 cm from it,
    cup-1 at +y (for the left arm), cup-2 at -y (for the right arm), with their handles turned
    `handle_turn` rad away from each other (Δψ = -turn for cup-1, +turn for cup-2). A second
    table stands between the robot's start and the mugs, so navigation has to go around it.
    """
    edge_x, dx = 0.6, 0.15
    tables = (TableSpec("table-1", edge_x + 0.5, 0.0, 0.0, (1.0, 2.4), 0.75),
              TableSpec("table-2", -0.9, -0.9, 0.0, (0.6, 1.4), 0.75))
    cups = (ObjectSpec("cup-1", "table-1", edge_x + dx, separation / 2, math.pi / 2 - handle_turn),
            ObjectSpec("cup-2", "table-1", edge_x + dx, -separation / 2, math.pi / 2 + handle_turn))
    return WorldSpec("two-cups", tables, cups, RobotSpec(-1.8, -0.9, 0.0),
                     noise if noise is not None else NoiseSpec())


def single_mug(dx_obj: float = 0.15, dpsi_obj: float = 0.0,
               noise: NoiseSpec | None = None) -> WorldSpec:
    """One long table with its near edge on x = 0 and one mug at (Δx_obj, Δψ_obj), for trials;
    1.5 m deep, so that a mug up to 0.75 m in is still nearest to the near edge."""
    table = TableSpec("table-1", 0.75, 0.0, 0.0, (1.5, 3.0), 0.75)
    cup = ObjectSpec("cup-1", "table-1", dx_obj, 0.0, math.pi / 2 + dpsi_obj)
    return WorldSpec("single-mug", (table,), (cup,), RobotSpec(-1.5, 0.0, 0.0),
                     noise if noise is not None else NoiseSpec.noiseless())


PUT_DOWN_SHELF = "shelf"
"""The table of `put_down_trials` where the mugs wait that are not on table-1."""


def put_down_trials(dx_obj: float = 0.15, dpsi_obj: float = 0.0,
                    noise: NoiseSpec | None = None) -> WorldSpec:
    """The world of put-down trials: `single_mug`'s table with cup-1 at (Δx_obj, Δψ_obj) (where
    it is put down, for checking the target), and a shelf 2.5 m behind the robot's start where
    cup-2 waits (it goes into the other hand when that hand holds a mug)."""
    base = single_mug(dx_obj, dpsi_obj, noise)
    shelf = TableSpec(PUT_DOWN_SHELF, -4.0, 0.0, 0.0, (0.6, 1.0), 0.75)
    cup = ObjectSpec("cup-2", PUT_DOWN_SHELF, -4.0, 0.0, math.pi / 2)
    return WorldSpec("put-down-trials", (*base.tables, shelf), (*base.objects, cup),
                     base.robot, base.noise)
