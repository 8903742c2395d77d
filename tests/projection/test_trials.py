"""Learning trials in the physics: success, collision, reach, beliefs, determinism."""

import pytest

from projection.pickup_trials import run_trial
from projection.world import World
from projection.worlds import single_mug


@pytest.fixture(scope="module")
def world():
    with World(single_mug(0.15, 0.0), seed=0) as w:
        yield w


def _mug(world):
    return world.spec.objects[0].pose


def test_grasp_inside_the_reachable_region_lifts_the_mug(world):
    out = run_trial(world, (-0.57, 0.45, 0.0), _mug(world), "right")
    assert out.success, out
    assert out.object_height > 0.10
    assert out.collisions == ()


@pytest.mark.parametrize("base", [(-0.65, -0.3, 0.0), (-0.65, 0.575, 0.0), (-0.81, 0.45, 0.0),
                                  (-0.41, 0.7, 0.0), (-0.89, -0.175, 0.0)])
def test_grasps_succeed_across_the_reachable_region(world, base):
    out = run_trial(world, base, _mug(world), "right")
    assert out.success and out.object_height > 0.10 and out.collisions == ()


def test_base_too_close_to_the_table_collides_and_fails(world):
    out = run_trial(world, (-0.25, 0.45, 0.0), _mug(world), "right")
    assert not out.success
    assert out.reason == "collision"
    assert ("base", "table-1") in out.collisions
    assert any(r.kind == "collision" and r.data["b"] == "table-1" for r in world.log)


def test_base_out_of_reach_fails(world):
    out = run_trial(world, (-1.05, 0.45, 0.0), _mug(world), "right")
    assert not out.success and out.reason == "unreachable"
    assert out.object_height < 0.01


def test_a_wrong_belief_makes_the_physical_grasp_fail(world):
    mug = _mug(world)
    wrong = (mug[0], mug[1] - 0.06, mug[2])           # believed 6 cm beside the truth
    out = run_trial(world, (-0.57, 0.45, 0.0), mug, "right", believed_object_pose=wrong)
    assert not out.success and out.reason == "missed"
    assert out.object_height < 0.01


def test_trials_are_deterministic_and_independent_of_order(world):
    cells = [(-0.57, 0.45, 0.0), (-0.49, 0.7, 0.0)]
    first = [run_trial(world, c, _mug(world), "right") for c in cells]
    second = [run_trial(world, c, _mug(world), "right") for c in reversed(cells)][::-1]
    assert first == second
