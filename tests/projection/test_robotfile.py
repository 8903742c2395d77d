"""Robot files: the shipped description, and one clear error per malformed clause."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from projection import scene
from projection.robotfile import load_robot, shipped_robot
from projection.robots import ROBOTS_DIR, check_robot, shipped_names
from rpl.sexp import InputError

SHIPPED = (Path(ROBOTS_DIR) / "two-panda.rpl").read_text()


def test_two_panda_is_shipped_and_fits_its_urdf():
    robot = load_robot(Path(ROBOTS_DIR) / "two-panda.rpl")
    assert "two-panda" in shipped_names() and robot == shipped_robot("two-panda")
    assert robot.arm_names == ("left", "right") and robot.base.height == 0.5
    assert robot.arm("right").mount == (0.12, -0.2, 0.5) and robot.camera.fov == (58.0, 45.0)


def test_two_panda_resolves_to_the_indices_the_projection_always_used():
    indices = check_robot(shipped_robot())
    for arm in ("left", "right"):
        assert indices[arm].joints == tuple(range(7))
        assert indices[arm].links == (-1, *range(7))
        assert indices[arm].fingers == (9, 10) and indices[arm].tool == 11


def test_the_worlds_robot_radius_is_the_descriptions():
    from projection.specs import ROBOT_RADIUS

    assert shipped_robot().radius == ROBOT_RADIUS


def _robot_file(tmp_path: Path, old: str, new: str) -> Path:
    assert old in SHIPPED
    f = tmp_path / "robot.rpl"
    f.write_text(SHIPPED.replace(old, new, 1))
    return f


def _error(tmp_path: Path, old: str, new: str) -> str:
    with pytest.raises(InputError) as e:
        load_robot(_robot_file(tmp_path, old, new))
    text = str(e.value)
    assert "\n" not in text and text.startswith(str(tmp_path / "robot.rpl") + ":")
    return text


def test_an_unknown_link_names_the_chain(tmp_path):
    text = _error(tmp_path, ":chain (panda_link0 panda_link7)", ":chain (panda_link0 panda_link77)")
    assert ":13:21: arm left :chain: unknown link panda_link77 in panda.urdf" in text


def test_a_chain_that_is_not_connected(tmp_path):
    text = _error(tmp_path, ":chain (panda_link0 panda_link7)", ":chain (panda_leftfinger panda_link7)")
    assert ":13:21: arm left :chain: panda_link7 is not below panda_leftfinger: the chain is not connected" in text


def test_a_missing_gripper_joint(tmp_path):
    text = _error(tmp_path, "(panda_finger_joint1 panda_finger_joint2)", "(panda_finger_joint1 finger3)")
    assert ":14:23: arm left :gripper: no movable joint finger3 in panda.urdf" in text


def test_an_unknown_tool_frame(tmp_path):
    text = _error(tmp_path, ":tool-frame panda_grasptarget", ":tool-frame tcp")
    assert ":15:26: arm left :tool-frame: unknown link tcp" in text


def test_an_idle_pose_of_the_wrong_length(tmp_path):
    text = _error(tmp_path, ":idle (0.0 -1.76 0.0 -3.0 0.0 1.4 0.785)", ":idle (0.0 -1.76)")
    assert "arm left :idle has 2 values for the chain's 7 joints" in text


def test_a_ready_pose_of_the_wrong_length(tmp_path):
    text = _error(tmp_path, ":ready (0.0 -0.785 0.0 -2.356 0.0 1.571 0.785)", ":ready (0.0)")
    assert "arm left :ready has 1 values for the chain's 7 joints" in text


def test_a_chain_through_a_sliding_joint(tmp_path):
    text = _error(tmp_path, ":chain (panda_link0 panda_link7)", ":chain (panda_link0 panda_leftfinger)")
    assert (":13:21: arm left :chain: joint panda_finger_joint1 is not revolute (an arm's chain "
            "moves revolute joints only)") in text


def test_a_tool_frame_that_the_chain_moves_after_its_tip(tmp_path):
    text = _error(tmp_path, ":chain (panda_link0 panda_link7)", ":chain (panda_link0 panda_link5)")
    assert "arm left :tool-frame: panda_grasptarget is not fixed below the chain's tip panda_link5" in text


def test_the_ready_pose_defaults_to_the_idle_one(tmp_path):
    robot = load_robot(_robot_file(tmp_path, ":ready (0.0 -0.785 0.0 -2.356 0.0 1.571 0.785)", ""))
    assert robot.arm("left").ready_pose == robot.arm("left").idle
    assert shipped_robot().arm("left").ready_pose == (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)


def test_an_opening_past_the_finger_limit(tmp_path):
    text = _error(tmp_path, ":open 0.04", ":open 0.08")
    assert "arm left :gripper: :open 0.08 is past joint panda_finger_joint1's limit 0.04" in text


def test_a_missing_urdf_file(tmp_path):
    text = _error(tmp_path, '(pybullet-data "franka_panda/panda.urdf")', '"no-such.urdf"')
    assert ":11:20: arm left :urdf: no file" in text


@pytest.mark.parametrize("old, new, message", [
    (":chain (panda_link0 panda_link7)", ":chain (panda_link0)",
     "arm left: :chain must be a list of two link names (BASE-LINK TIP-LINK), not (panda_link0)"),
    (":radius 0.3", ":radius big", "robot two-panda: :radius must be a finite number, not big"),
    (":radius 0.3", ":colour 0.3", "unknown key :colour for robot two-panda"),
    (":radius 0.3", "", "robot two-panda needs :radius"),
    (":tool-frame panda_grasptarget", "", "arm left needs :tool-frame"),
    (":open 0.04", ":open", "gripper of arm left: every :key needs a value"),
    (":drive holonomic", ":drive legs", "base: :drive must be one of holonomic, not legs"),
    (":fov (58 45)", ":fov 58", "camera: :fov must be a list of 2 finite numbers, not 58"),
    ("(right :urdf", "(left :urdf", "arm left is given twice"),
    ("(def-robot two-panda", "(def-robot (two-panda)", "def-robot needs a name"),
    ("1.05))\n  :arm (right", "1.05)\n  :arm (right", "unbalanced '('"),
])
def test_malformed_descriptions(tmp_path, old, new, message):
    assert message in _error(tmp_path, old, new)


def test_rpl_check_reports_a_bad_robot_in_one_line(tmp_path):
    f = _robot_file(tmp_path, ":chain (panda_link0 panda_link7)", ":chain (panda_link0 nowhere)")
    proc = subprocess.run([sys.executable, "-m", "rpl", "check", str(f)], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = (proc.stdout + proc.stderr).strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{f}:13:21: arm left :chain: unknown link nowhere")


def test_a_urdf_pybullet_cannot_load_is_one_line_without_bullets_warnings(tmp_path):
    (tmp_path / "bad.urdf").write_text('<robot name="bad"><link name="a"/><joint name="j" type="revolute">'
                                       '<parent link="a"/><child link="b"/></joint></robot>')
    f = _robot_file(tmp_path, '(pybullet-data "franka_panda/panda.urdf")', '"bad.urdf"')
    proc = subprocess.run([sys.executable, "-m", "rpl", "check", str(f)], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [f"{f}:11:20: arm left :urdf: pybullet cannot load "
                                                f"{tmp_path / 'bad.urdf'} (Cannot load URDF file.)"]


def test_the_scene_builds_the_arms_a_description_has():
    from dataclasses import replace

    import numpy as np

    from projection import scene
    from projection.bullet import connect_direct, pybullet as p

    two = shipped_robot()
    one = replace(two, name="one-panda", arms=two.arms[1:])
    client = connect_direct()
    try:
        bodies = scene.build_robot(client, (0.0, 0.0, 0.0), visual=False, robot=one)
        assert list(bodies.arms) == ["right"] and bodies.description is one
        assert np.allclose(scene.arm_config(client, bodies, "right"), one.arm("right").idle)
        assert bodies.link_names[(bodies.arms["right"], -1)] == "right_panda_link0"
    finally:
        p.disconnect(client)


CAMERA = ":camera (:position (0.0 0.0 1.4) :fov (58 45) :pan (-2.9 2.9) :tilt (-1.2 0.8) :speed 2.0)"
ON_LINK = ":camera (:link (right panda_link0) :position (-0.12 0.2 0.9) :fov (58 45))"
"""The default head, put on the right arm's root link: the same place in the base frame."""


def test_a_camera_on_a_link_stands_where_the_link_holds_it(tmp_path):
    import dataclasses

    from projection import camera, perception
    from projection.specs import NoiseSpec, ObjectSpec, RobotSpec, TableSpec, WorldSpec
    from projection.world import World

    robot = load_robot(_robot_file(tmp_path, CAMERA, ON_LINK))
    assert robot.camera.link == ("right", "panda_link0") and robot.summary()["camera"]["link"] == ["right", "panda_link0"]
    spec = WorldSpec("w", (TableSpec("t", 1.0, 0.0, 0.0, (0.8, 1.2), 0.75),), (ObjectSpec("mug", "t", 0.75, 0.0, 1.57),),
                     RobotSpec(0.0, 0.0, 0.3, model="my", description=dataclasses.replace(robot, name="my")),
                     NoiseSpec.noiseless())
    world = World(spec, seed=0)
    try:
        at = camera.mount_offset(world.client, world.robot, robot.camera)
        assert np.allclose(at, (0.0, 0.0, 1.4), atol=1e-6)
        assert perception.perceive(world, "mug").success
        on_hand = dataclasses.replace(robot.camera, link=("right", "panda_hand"), position=(0.0, 0.0, 0.0))
        before = camera.mount_offset(world.client, world.robot, on_hand)
        scene.set_arm_config(world.client, world.robot, "right", robot.arm("right").ready_pose, 0.04)
        after = camera.mount_offset(world.client, world.robot, on_hand)
        assert np.linalg.norm(np.subtract(after, before)) > 0.1      # it moves with the arm
    finally:
        world.close()


@pytest.mark.parametrize("camera_clause, message", [
    (":camera (:link (middle panda_link0) :fov (58 45))", "camera :link: no arm middle (arms: left, right)"),
    (":camera (:link (right panda_link9) :fov (58 45))", "camera :link: unknown link panda_link9 of arm right"),
    (":camera (:fov (58 45))", "camera needs :position (in the base frame) or :link (ARM LINK)"),
    (":camera (:link right :fov (58 45))", "camera: :link must be a list of an arm's name and a link of its URDF"),
])
def test_a_camera_clause_that_does_not_fit(tmp_path, camera_clause, message):
    assert message in _error(tmp_path, CAMERA, camera_clause)
