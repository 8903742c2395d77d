"""Holding and placing: a held object is part of its arm's geometry, and a put-down sets it down."""

import math

import numpy as np
from projection.bullet import pybullet as p

from projection import scene
from projection.arm import manipulation, motion
from projection.arm.manipulation import pick_up, put_down
from projection.arm.planning_scene import Held
from projection.belief import Belief
from projection.geometry import invert
from projection.navigation import navigate
from projection.perception import perceive
from projection.specs import NoiseSpec
from projection.world import World
from projection.worlds import TWO_CUPS_BASE, two_cups

def _into_forearm(w, client, robot, arm):
    """A hand-to-object transform that puts the object's frame on the arm's link 4."""
    link4 = np.eye(4)
    pos = p.getLinkState(robot.arms[arm], 4, computeForwardKinematics=1, physicsClientId=client)[4]
    link4[:3, 3] = pos
    link4[2, 3] -= 0.05
    return invert(scene.tcp_transform(client, robot, arm)) @ link4


def test_the_planning_scene_counts_a_held_object_inside_its_own_arm_as_a_collision(holding_left):
    w = holding_left
    ps = w.planning_scene
    q = w.commanded["left"]
    assert not ps.collides("left", q)
    real = ps.held["left"]
    try:
        ps.held["left"] = Held(real.name, _into_forearm(w, ps.client, ps.robot, "left"))
        assert ps.collides("left", q)
    finally:
        ps.held["left"] = real
        ps.set_config("left", q)
    assert not ps.collides("left", q)


def test_a_kinematic_motion_reports_the_held_object_touching_its_own_arm(holding_left):
    w = holding_left
    assert motion.held_touching_arm(w, "left") == []
    pose = scene.get_frame_pose(w.client, w.objects["cup-1"])
    t = scene.tcp_transform(w.client, w.robot, "left") @ _into_forearm(w, w.client, w.robot, "left")
    try:
        scene.set_frame_pose(w.client, w.objects["cup-1"], tuple(t[:3, 3]), pose[1])
        touching = motion.held_touching_arm(w, "left")
        assert touching and all(other == "cup-1" and link.startswith("left_panda_link")
                                for link, other, _ in touching)
        assert any(other == "cup-1" for _, other, _ in motion.arm_overlaps(w, "left", motion.Allowance()))
    finally:
        scene.set_frame_pose(w.client, w.objects["cup-1"], *pose)


TARGET = (0.85, 0.35, math.pi / 2)   # on table-2


def _fetch_cup_1(w: World) -> None:
    assert navigate(w, TWO_CUPS_BASE).success
    assert perceive(w, "cup-1").success and pick_up(w, "cup-1", "left").success


def test_a_put_down_sets_the_object_on_the_table_before_the_hand_opens():
    with World(two_cups(noise=NoiseSpec.noiseless()), seed=0) as w:
        _fetch_cup_1(w)
        target = TARGET
        assert put_down(w, "cup-1", "left", target).success
        released = [r.data for r in w.log if r.kind == "object-released"]
        assert len(released) == 1
        assert released[0]["height"] < 0.005 < manipulation.PLACE_CLEARANCE   # touching (tilted a little)


def test_a_put_down_turns_the_object_when_its_yaw_at_the_target_is_blocked():
    with World(two_cups(noise=NoiseSpec.noiseless()), seed=0) as w:
        _fetch_cup_1(w)
        target = TARGET
        handle = target[2] + math.pi / 2            # the mug's handle (+y) points this way
        # the robot believes a mug stands where the hand would be at the target's yaw
        w.beliefs.update("cup-2", Belief("cup-2", (target[0] + 0.20 * math.cos(handle),
                                                   target[1] + 0.20 * math.sin(handle), 0.0)))
        placed = put_down(w, "cup-1", "left", target)
        assert placed.success, placed
        turn = w.beliefs["cup-1"].mean[2] - target[2]
        assert turn != 0.0 and any(math.isclose(turn, t) for t in manipulation.PLACE_YAWS)
