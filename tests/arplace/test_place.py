"""Merging, union over the edges of a table, and cost maps."""

import math
import warnings

import numpy as np
import pytest
from tests.arplace.conftest import PAPER_OBJ_COV, PAPER_ROB_COV
from hypothesis import given, settings
from hypothesis import strategies as st

from arplace.online.place import ARPlace, depth_inside, merge, union, with_cost
from arplace.online.raster import centres
from projection.locations import Edge, object_features
from projection.specs import TableSpec


def grid_place(values, origin=(0, 0), cell=0.025, arm="right", frame=None, yaw=None):
    values = np.asarray(values, dtype=float)
    return ARPlace(values, centres(origin[0], values.shape[0], cell),
                   centres(origin[1], values.shape[1], cell), arm, cell, frame, yaw)


def embed(place, merged):
    out = np.zeros(merged.shape)
    i, j = place.origin[0] - merged.origin[0], place.origin[1] - merged.origin[1]
    out[i:i + place.shape[0], j:j + place.shape[1]] = place.probabilities
    return out


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2 ** 31 - 1), st.integers(1, 4))
def test_a_merge_is_never_above_its_inputs(seed, n):
    rng = np.random.default_rng(seed)
    places = [grid_place(rng.random(tuple(rng.integers(1, 12, 2))), tuple(rng.integers(-8, 8, 2)))
              for _ in range(n)]
    merged = merge(*places)
    for p in places:
        e = embed(p, merged)
        assert np.all(merged.probabilities <= e + 1e-15)
    # The extent is the union of the inputs' extents, and outside a place its factor is 0.
    assert merged.origin == tuple(np.min([p.origin for p in places], axis=0))
    assert np.allclose(merged.probabilities, np.prod([embed(p, merged) for p in places], axis=0))


def test_merging_two_cups_for_two_arms(model):
    left = model.arplace((0.2, 0.25, 0.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=0, arm="left")
    right = model.arplace((0.2, -0.25, 0.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=1, arm="right")
    both = merge(left, right)
    assert both.arm == "left+right" and len(both.objects) == 2
    x, y, p = both.best()
    assert p > 0.5 and p <= min(left.at(x, y), right.at(x, y)) + 1e-12
    assert -0.25 < y < 0.25                                  # between the two cups


def test_merge_refuses_other_cells_and_frames():
    a = grid_place(np.ones((2, 2)))
    with pytest.raises(ValueError, match="0.025 m and 0.05 m cells"):
        merge(a, grid_place(np.ones((2, 2)), cell=0.05))
    with pytest.raises(ValueError, match="different frames"):
        merge(grid_place(np.ones((2, 2)), frame=(0, 0, 0)),
              grid_place(np.ones((2, 2)), frame=(1, 0, 0)))
    with pytest.raises(ValueError, match="at least one"):
        merge()


def test_a_place_must_lie_on_its_lattice():
    with pytest.raises(ValueError, match="lattice"):
        ARPlace(np.ones((2, 2)), np.array([0.01, 0.035]), np.array([0.0125, 0.0375]), "r", 0.025)
    with pytest.raises(ValueError, match="shape"):
        ARPlace(np.ones((2, 3)), centres(0, 2, 0.025), centres(0, 2, 0.025), "r", 0.025)


def test_merge_of_places_facing_different_edges_fails_there():
    a = grid_place(np.ones((3, 3)), yaw=np.zeros((3, 3)))
    yaw = np.zeros((3, 3))
    yaw[0, 0] = math.pi / 2
    b = grid_place(np.ones((3, 3)), yaw=yaw)
    m = merge(a, b)
    assert m.probabilities[0, 0] == 0.0 and m.probabilities[1:, 1:].min() == 1.0


def test_union_draws_edge_places_into_the_world_frame():
    blob = np.zeros((20, 20))
    blob[8:12, 8:12] = 0.9
    a = grid_place(blob, origin=(-10, -10), frame=(0.0, 0.0, 0.0), arm="right")
    b = grid_place(blob * 0.5 / 0.9, origin=(-10, -10), frame=(2.0, 1.0, math.pi / 2), arm="right")
    w = union(a, b)
    assert w.frame == (0.0, 0.0, 0.0) and w.arm == "right"
    assert w.at(0.0, 0.0) == pytest.approx(0.9)
    assert w.at(2.0, 1.0) == pytest.approx(0.5)
    (x, y, yaw), p = w.best_pose()
    assert abs(x) < 0.05 and abs(y) < 0.05 and p == pytest.approx(0.9) and yaw == pytest.approx(0.0)
    i = int(np.argmin(np.abs(w.xs - 2.0125)))
    j = int(np.argmin(np.abs(w.ys - 1.0125)))
    assert w.yaw[i, j] == pytest.approx(math.pi / 2)
    with pytest.raises(ValueError, match="no world frame"):
        union(grid_place(blob))


def test_union_over_two_edges_of_a_table_faces_the_better_edge(model):
    table = TableSpec("t", 0.0, 0.0, 0.0, (1.2, 0.8))
    cup = (-0.35, -0.25, 2.4)           # near the front-left corner, handle in range for both
    front = Edge("t", (-0.6, -0.4), (0.6, -0.4), (cup[0], -0.4), math.pi / 2, 0.15)
    side = Edge("t", (-0.6, 0.4), (-0.6, -0.4), (-0.6, cup[1]), 0.0, 0.25)
    places = []
    with warnings.catch_warnings():
        warnings.simplefilter("error")                      # both poses inside the learned range
        for e in (front, side):
            dx, dpsi = object_features(e, cup)
            places.append(model.arplace((dx, 0.0, dpsi), PAPER_OBJ_COV, PAPER_ROB_COV, seed=0,
                                        frame=e.frame))
    w = union(*places)
    (x, y, yaw), p = w.best_pose()
    best_edge = int(np.argmax([q.best()[2] for q in places]))
    assert p == pytest.approx(max(q.best()[2] for q in places), abs=0.05)
    assert yaw == pytest.approx((front, side)[best_edge].inward_yaw)
    assert table.distance(x, y) > 0.25                      # the base stays off the table
    for q in places:                                         # each edge's place is in the union
        (qx, qy, _), qp = q.best_pose()
        assert w.at(qx, qy) >= qp - 0.05
    (ox, oy, odpsi), = w.objects                              # one cup, seen from both edges
    assert (ox, oy) == pytest.approx(cup[:2])
    assert math.cos(math.pi + odpsi - (cup[2] + math.pi / 2)) == pytest.approx(1.0)


def test_the_cost_map_prefers_the_nearer_cup(model):
    near = model.arplace((0.25, 2.0, 0.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=0)
    far = model.arplace((0.25, 0.0, 0.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=0)
    assert near.best()[2] == pytest.approx(far.best()[2], abs=0.02)
    robot = (-0.8, 2.8)
    cn, cf = with_cost(near, robot), with_cost(far, robot)
    assert cn.best()[2] < cf.best()[2] - 1.0
    # u = (1 - P)·5 + d/0.3 at every cell.
    i, j = 5, 7
    d = math.hypot(near.xs[i] - robot[0], near.ys[j] - robot[1])
    assert cn.costs[i, j] == pytest.approx((1 - near.probabilities[i, j]) * 5 + d / 0.3)
    with pytest.raises(ValueError, match="robot_pose"):
        with_cost(near, (np.nan, 0.0))
    with pytest.raises(ValueError, match="speed"):
        with_cost(near, robot, speed=0.0)


def test_the_best_of_a_plateau_is_its_most_central_cell():
    p = grid_place(np.ones((3, 4)))
    assert p.best() == (p.xs[1], p.ys[1], 1.0)
    q = np.zeros((7, 7))
    q[1:6, 1:4] = 1.0
    q[0, 0] = 1.0
    assert grid_place(q).best_cell() == (3, 2)
    with pytest.raises(ValueError, match="no world frame"):
        p.best_pose()
    assert p.at(10.0, 10.0) == 0.0


@given(st.integers(0, 2**32 - 1), st.integers(1, 30), st.integers(1, 30), st.floats(0.05, 0.95))
@settings(max_examples=60, deadline=None)
def test_the_depth_inside_a_region_is_scipys_distance_transform(seed, h, w, fill):
    from scipy.ndimage import distance_transform_edt

    region = np.pad(np.random.default_rng(seed).random((h, w)) < fill, 1)
    assert np.allclose(depth_inside(region), distance_transform_edt(region))


def test_a_region_filling_its_grid_has_no_depth_and_an_empty_one_is_flat():
    with pytest.raises(ValueError, match="fills its grid"):
        depth_inside(np.ones((3, 3), dtype=bool))
    assert not depth_inside(np.zeros((3, 4), dtype=bool)).any()
