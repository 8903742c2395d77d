"""Arm motion planning: a straight joint path first, RRT-Connect when it collides, deterministic."""

import numpy as np
import pytest

from projection import scene
from projection.arm import grasping, joint_paths, manipulation


def _plan(w, planned):
    pose = w.spec.object("cup-2").pose
    return grasping.plan_pick(w.planning_scene, "right", scene.mount_transform(w.beliefs.robot, "right"),
                              w.commanded["right"], "cup-2", pose, 0.75, planned=planned)


@pytest.fixture(scope="module")
def planned_pick(holding_left):
    """The right arm's pick-up of cup-2 planned around the held cup-1 (planning once, it is slow)."""
    return _plan(holding_left, manipulation.planner(holding_left, "right"))


def test_a_transit_blocked_for_straight_paths_is_planned_around_the_held_mug(holding_left, planned_pick):
    w = holding_left
    assert _plan(w, None).reason == "blocked"
    plan = planned_pick
    assert plan.ok and len(plan.transit) >= 2
    path = [w.commanded["right"], *plan.transit]
    ps = w.planning_scene
    ignore = frozenset({"cup-2"})
    assert not any(ps.path_collides("right", a, b, ignore=ignore) for a, b in zip(path, path[1:]))
    model = grasping.kin.default_arm()
    assert all(np.all(q >= model.lower - 1e-9) and np.all(q <= model.upper + 1e-9) for q in plan.transit)


def test_the_planner_is_deterministic_in_its_seed(holding_left, planned_pick):
    w = holding_left
    target = planned_pick.transit[-1]
    start = w.commanded["right"]
    ignore = frozenset({"cup-2"})
    first = joint_paths.rrt_connect(w.planning_scene, "right", start, target, seed=11, ignore=ignore)
    again = joint_paths.rrt_connect(w.planning_scene, "right", start, target, seed=11, ignore=ignore)
    assert first is not None and len(first) == len(again)
    assert all(np.array_equal(a, b) for a, b in zip(first, again))


def test_a_free_straight_path_is_used_without_planning(holding_left):
    w = holding_left
    q0 = w.commanded["right"]
    q1 = q0 + 0.05
    planned = w.planning_scene.stats["planned"]
    assert joint_paths.plan(w.planning_scene, "right", q0, q1, seed=3) == [pytest.approx(q1)]
    assert w.planning_scene.stats["planned"] == planned


def test_no_path_within_the_budget_or_to_a_colliding_goal_is_none(holding_left, planned_pick):
    w = holding_left
    start = w.commanded["right"]
    ignore = frozenset({"cup-2"})
    target = planned_pick.transit[-1]
    assert joint_paths.straight(w.planning_scene, "right", start, target, ignore) is None
    guards, checks = w.planning_scene.stats["guard"], w.planning_scene.stats["planner_checks"]
    joint_paths.rrt_connect(w.planning_scene, "right", start, target, seed=1, ignore=ignore, budget=20)
    # the budget is looked at between iterations; one iteration checks at most one long motion
    assert w.planning_scene.stats["planner_checks"] - checks < 20 + 400
    inside_table = np.array([0.0, 1.2, 0.0, -0.5, 0.0, 1.0, 0.785])   # reaching down into table-1
    assert w.planning_scene.collides("right", inside_table)
    assert joint_paths.rrt_connect(w.planning_scene, "right", start, inside_table, seed=1) is None
    assert w.planning_scene.stats["guard"] == guards                          # ended by budget, not clock
