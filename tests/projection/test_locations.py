"""Edge frames, relative features and the FIXED strategy (no physics)."""

import math

import pytest

from projection.locations import (MIN_EDGE_CLEARANCE, base_features, base_pose_from_features,
                                  fixed_base_pose, nearest_edge, object_features,
                                  object_pose_from_features)
from projection.specs import TableSpec
from projection.worlds import two_cups


def test_nearest_edge_of_a_rotated_table():
    t = TableSpec("t", 2.0, 1.0, math.pi / 2, (1.2, 0.8))   # long side along world y
    e = nearest_edge(t, 1.55, 1.2)                           # just inside the -x side
    assert e.distance == pytest.approx(0.05)
    assert e.foot == pytest.approx((1.6, 1.2))
    assert math.cos(e.inward_yaw) == pytest.approx(1.0)      # inward normal points to +x


def test_features_round_trip():
    t = TableSpec("t", 0.5, 0.0, 0.0, (1.0, 3.0))
    e = nearest_edge(t, 0.15, 0.3)
    obj = object_pose_from_features(e, 0.15, 0.7)
    assert obj[:2] == pytest.approx((0.15, 0.3))
    assert object_features(e, obj) == pytest.approx((0.15, 0.7))
    base = base_pose_from_features(e, -0.5, 0.4)
    assert base == pytest.approx((-0.5, 0.7, 0.0))
    assert base_features(e, base) == pytest.approx((-0.5, 0.4))


def test_handle_facing_the_robot_is_dpsi_zero():
    t = TableSpec("t", 0.5, 0.0, 0.0, (1.0, 3.0))
    e = nearest_edge(t, 0.15, 0.0)
    # mug yaw pi/2: handle (+y of the mug) points to -x, towards a robot in front of the edge
    assert object_features(e, (0.15, 0.0, math.pi / 2))[1] == pytest.approx(0.0)


def test_fixed_pose_faces_the_edge_and_keeps_clear():
    spec = two_cups()
    cup = spec.object("cup-1").pose
    pose = fixed_base_pose(spec, cup, "left", "table-1")
    assert pose[2] == pytest.approx(0.0)
    assert min(t.distance(pose[0], pose[1]) for t in spec.tables) >= MIN_EDGE_CLEARANCE - 1e-9
    near = fixed_base_pose(spec, cup, "left", "table-1", offset=(-0.1, -0.4))
    assert spec.table("table-1").distance(near[0], near[1]) >= MIN_EDGE_CLEARANCE - 1e-9
