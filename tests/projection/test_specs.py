"""World specs: validation errors and table geometry (no physics)."""

import math

import pytest

from projection.specs import ObjectSpec, RobotSpec, TableSpec, WorldSpec


def _world(objects=(), robot=RobotSpec(-1.0, 0.0, 0.0), tables=None):
    tables = tables or (TableSpec("table-1", 0.5, 0.0, 0.0, (1.0, 2.0), 0.75),)
    return WorldSpec("w", tables, tuple(objects), robot)


def test_valid_world_passes():
    _world([ObjectSpec("cup-1", "table-1", 0.2, 0.0, 0.0)]).validate()


@pytest.mark.parametrize("obj, message", [
    (ObjectSpec("cup-1", "table-2", 0.2, 0.0), "unknown table"),
    (ObjectSpec("cup-1", "table-1", 1.5, 0.0), "not fully on table"),
    (ObjectSpec("cup-1", "table-1", 0.02, 0.0), "not fully on table"),
    (ObjectSpec("cup-1", "table-1", 0.2, 0.0, type="plate"), "unknown type"),
])
def test_bad_objects_are_rejected(obj, message):
    with pytest.raises(ValueError, match=message):
        _world([obj]).validate()


def test_robot_inside_or_too_close_to_a_table_is_rejected():
    with pytest.raises(ValueError, match="inside table"):
        _world(robot=RobotSpec(0.5, 0.0, 0.0)).validate()
    with pytest.raises(ValueError, match="too close"):
        _world(robot=RobotSpec(-0.2, 0.0, 0.0)).validate()


def test_duplicate_names_and_overlapping_objects_are_rejected():
    with pytest.raises(ValueError, match="duplicate"):
        _world([ObjectSpec("table-1", "table-1", 0.2, 0.0)]).validate()
    with pytest.raises(ValueError, match="overlap"):
        _world([ObjectSpec("a", "table-1", 0.2, 0.0), ObjectSpec("b", "table-1", 0.25, 0.0)]).validate()


def test_l_shaped_table_is_a_union_of_rectangles():
    t = TableSpec.l_shaped("l", 0.0, 0.0, 0.0, length_x=2.0, length_y=1.6, depth=0.7)
    assert t.contains(1.8, 0.3) and t.contains(0.3, 1.5)
    assert not t.contains(1.5, 1.2)            # the inner corner is free floor
    assert t.distance(1.5, 1.2) == pytest.approx(0.5)
    assert t.distance(1.0, 1.0) == pytest.approx(0.3)
    # the outer boundary of an L has six sides; pieces covered by the other arm are dropped
    length = sum(math.hypot(s[2] - s[0], s[3] - s[1]) for s in t.boundary_segments())
    assert length == pytest.approx(2 * (2.0 + 1.6))


def test_object_on_l_table_inner_corner_floor_is_rejected():
    t = TableSpec.l_shaped("l", 0.0, 0.0, 0.0)
    spec = WorldSpec("w", (t,), (ObjectSpec("cup-1", "l", 1.5, 1.2),), RobotSpec(3.0, 3.0, 0.0))
    with pytest.raises(ValueError, match="not fully on table"):
        spec.validate()


def test_gaps_are_the_outside_part_of_the_signed_distance_for_many_points_at_once():
    import numpy as np

    table = TableSpec("t", 1.0, 0.5, 0.7, (1.0, 2.0), 0.75, ((0.6, 0.8, 0.4, 0.5),))
    rng = np.random.default_rng(0)
    xs, ys = rng.uniform(-2, 4, 500), rng.uniform(-2, 3, 500)
    expected = [max(table.distance(x, y), 0.0) for x, y in zip(xs, ys)]
    assert np.allclose(table.gaps(xs, ys), expected)
    assert (table.gaps(xs, ys) == 0).any() and (table.gaps(xs, ys) > 0).any()
