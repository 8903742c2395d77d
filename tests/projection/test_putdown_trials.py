"""Put-down trials in the physics: the carry state, success and failure, determinism, reset."""

import math

import pytest

from projection.arm.manipulation import PLACE_TOLERANCE
from projection.locations import base_pose_from_features, nearest_edge, object_pose_from_features
from projection.putdown_trials import CARRIED, PICKED, carry_state, run_put_down_trial
from projection.world import World
from projection.worlds import put_down_trials

SPEC = put_down_trials()
EDGE = nearest_edge(SPEC.tables[0], 0.0, 0.0)


@pytest.fixture(scope="module")
def world():
    with World(SPEC, seed=0) as w:
        yield w


def _trial(world, dx, dpsi, bx, by, arm="right", other="free"):
    return run_put_down_trial(world, base_pose_from_features(EDGE, bx, by),
                              object_pose_from_features(EDGE, dx, dpsi), arm, other)


def test_the_carry_state_holds_the_mugs_real_pick_ups_left():
    free = carry_state(SPEC, "right")
    assert {a: h.name for a, h in free.held.items()} == {"right": PICKED}
    holding = carry_state(SPEC, "left", "holding")
    assert {a: h.name for a, h in holding.held.items()} == {"left": PICKED, "right": CARRIED}
    assert carry_state(SPEC, "left", "holding") is holding        # computed once
    with pytest.raises(ValueError, match="unknown other_hand"):
        carry_state(SPEC, "left", "full")


@pytest.mark.parametrize("arm, other", [("right", "free"), ("left", "holding")])
def test_a_reachable_target_is_put_down_there(world, arm, other):
    by = 0.3 if arm == "right" else -0.3
    out = _trial(world, 0.3, 0.5, -0.5, by, arm, other)
    assert out.success, out
    target = object_pose_from_features(EDGE, 0.3, 0.5)
    x, y, z, _ = out.object_pose
    assert math.hypot(x - target[0], y - target[1]) < PLACE_TOLERANCE
    assert abs(z - SPEC.tables[0].height) < 0.01
    assert world.held.get(arm) is None
    if other == "holding":
        assert world.held["right"].name == CARRIED


def test_a_target_out_of_reach_fails_and_keeps_the_mug(world):
    out = _trial(world, 0.6, 1.5, -1.1, 0.0)
    assert not out.success and out.reason == "unreachable"
    assert world.held["right"].name == PICKED


def test_a_base_inside_the_table_is_a_collision(world):
    out = _trial(world, 0.3, 0.0, -0.25, 0.3)
    assert not out.success and out.reason == "collision" and ("base", "table-1") in out.collisions
    assert out.duration == 0.0


def test_trials_are_deterministic_and_independent_of_the_previous_one(world):
    cases = [(0.3, 0.5, -0.5, 0.3, "right", "holding"), (0.15, 0.0, -0.45, 0.45, "right", "free"),
             (0.6, 1.5, -1.1, 0.0, "right", "free")]
    forward = [_trial(world, *c) for c in cases]
    backward = [_trial(world, *c) for c in reversed(cases)][::-1]
    with World(SPEC, seed=0) as fresh:
        again = [_trial(fresh, *c) for c in cases]
    assert forward == backward == again


def test_a_carried_mug_inside_a_high_table_is_a_collision_not_an_error():
    import dataclasses

    high = dataclasses.replace(SPEC.tables[0], height=1.05)  # above the carried mug's bottom
    spec = dataclasses.replace(SPEC, tables=(high, *SPEC.tables[1:]))
    with World(spec, seed=0) as w:
        out = run_put_down_trial(w, base_pose_from_features(EDGE, -0.33, 0.42),
                                 object_pose_from_features(EDGE, 0.36, -2.6), "right",
                                 carry=carry_state(SPEC, "right"))
    assert not out.success and out.reason == "collision" and ("cup-1", "table-1") in out.collisions
