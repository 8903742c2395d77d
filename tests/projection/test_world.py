"""Process modules on a World: perception noise, navigation, pick-up and put-down, the log."""

import math

import numpy as np
import pytest

from projection.arm.manipulation import pick_up, put_down
from projection.locations import fixed_base_pose
from projection.log import RECORD_KINDS
from projection.navigation import LINEAR_SPEED, navigate
from projection.perception import perceive
from projection.specs import NoiseSpec
from projection.world import World
from projection.worlds import TWO_CUPS_BASE, two_cups


def test_perception_noise_depends_on_seed_and_distance():
    spec = two_cups()
    with World(spec, seed=1) as a, World(spec, seed=2) as b:
        far_a, far_b = perceive(a, "cup-1"), perceive(b, "cup-1")
        assert far_a.success and far_a.belief.mean != far_b.belief.mean
        far_cov = far_a.belief.cov_matrix
        assert far_cov[2, 2] > far_cov[0, 0]                     # worst in yaw
        navigate(a, fixed_base_pose(spec, far_a.belief.mean, "left", "table-1"))
        near = perceive(a, "cup-1")
        assert np.linalg.det(near.belief.cov_matrix) < np.linalg.det(far_cov)
        assert any(r.kind == "object-perceived" for r in a.log)


def test_perception_out_of_range_fails_cleanly():
    spec = two_cups(noise=NoiseSpec(max_range=1.0))
    with World(spec, seed=0) as w:
        out = perceive(w, "cup-1")
        assert not out.success and out.reason == "out-of-range" and out.belief is None
        assert "cup-1" not in w.beliefs


def test_navigation_goes_around_tables_and_takes_time():
    spec = two_cups()
    with World(spec, seed=4) as w:
        start = w.robot_pose()
        out = navigate(w, TWO_CUPS_BASE)
        assert out.success, out
        straight = math.dist(start[:2], TWO_CUPS_BASE[:2])
        assert out.details["length"] > straight                  # table-2 is in the way
        assert out.duration >= out.details["length"] / LINEAR_SPEED
        assert w.beliefs.robot == pytest.approx(TWO_CUPS_BASE)
        true = w.robot_pose()
        assert 0 < math.dist(true[:2], TWO_CUPS_BASE[:2]) < 0.1  # localization error
        assert not any(r.kind == "collision" for r in w.log)


def test_both_cups_from_one_base_then_put_one_down():
    spec = two_cups(noise=NoiseSpec.noiseless())
    with World(spec, seed=0) as w:
        assert navigate(w, TWO_CUPS_BASE).success
        for cup, arm in (("cup-1", "left"), ("cup-2", "right")):
            assert perceive(w, cup).success
            out = pick_up(w, cup, arm)
            assert out.success, (cup, out)
        assert w.object_height_above_table("cup-1") > 0.10       # still held
        target = (0.85, 0.35, math.pi / 2)
        placed = put_down(w, "cup-1", "left", target)
        assert placed.success, placed
        x, y, _, _ = w.object_pose("cup-1")
        assert math.dist((x, y), target[:2]) < 0.05
        kinds = {r.kind for r in w.log}
        assert {"object-in-hand", "object-lifted", "object-released", "robot-pose",
                "object-pose", "operation"} <= kinds <= set(RECORD_KINDS)
        times = [r.time for r in w.log]
        assert times == sorted(times)


def test_navigation_around_an_l_shaped_counter():
    from projection.specs import ObjectSpec, RobotSpec, TableSpec, WorldSpec

    counter = TableSpec.l_shaped("counter", 0.0, 0.0, 0.0, 2.0, 1.6, 0.7)
    spec = WorldSpec("l", (counter,), (ObjectSpec("cup-1", "counter", 0.35, 1.3, 0.0),),
                     RobotSpec(2.0, -1.0, math.pi / 2))
    with World(spec, seed=5) as w:
        goal = fixed_base_pose(spec, (0.35, 1.3, 0.0), "right", "counter")
        assert goal[2] == pytest.approx(-math.pi / 2)            # faces the short edge at y=1.6
        out = navigate(w, goal)
        assert out.success and not any(r.kind == "collision" for r in w.log)
        poses = [r.data["pose"] for r in w.log if r.kind == "robot-pose"]
        assert all(counter.distance(x, y) > 0.3 for x, y, _ in poses)


def test_navigation_to_a_goal_inside_a_table_fails_without_moving():
    spec = two_cups()
    with World(spec, seed=0) as w:
        start = w.robot_pose()
        out = navigate(w, (1.6, 0.0, 0.0))                        # deep inside table-1
        assert not out.success and out.reason == "no-path"
        assert out.duration > 0
        assert w.robot_pose() == pytest.approx(start, abs=1e-6)
