"""Arm kinematics: numpy FK agrees with pybullet for a Panda and for a chain of mixed joint
axes; IK stays within joint limits; the reach bound holds."""

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from projection.arm import kinematics as kin
from projection.robotfile import shipped_robot

READY = np.array(shipped_robot().arms[0].ready_pose)


@pytest.fixture(scope="module")
def panda():
    client = p.connect(p.DIRECT)
    body = p.loadURDF(pybullet_data.getDataPath() + "/franka_panda/panda.urdf",
                      useFixedBase=True, physicsClientId=client)
    yield client, body
    p.disconnect(client)


def _link(name: str, parent: str, xyz: str, rpy: str, axis: str, kind: str = "revolute") -> str:
    box = ('<visual><geometry><box size="0.04 0.04 0.04"/></geometry></visual>'
           '<inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
           '</inertial>')
    limit = '<limit lower="-2.5" upper="2.0" velocity="1.5" effort="10"/>' if kind == "revolute" else ""
    return (f'<link name="{name}">{box}</link><joint name="j_{name}" type="{kind}">'
            f'<parent link="{parent}"/><child link="{name}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<axis xyz="{axis}"/>{limit}</joint>')


@pytest.fixture(scope="module")
def skewed(tmp_path_factory):
    """A six-joint arm whose joints turn about x, y, -z and a slanted axis, one continuous."""
    parts = [_link("l1", "base", "0 0 0.1", "0 0 0", "0 0 1"),
             _link("l2", "l1", "0 0 0.12", "0.3 0 0", "0 1 0"),
             _link("l3", "l2", "0.25 0 0", "0 0 0", "0 1 0"),
             _link("l4", "l3", "0.22 0.02 0", "0 0.2 0", "1 0 0"),
             _link("l5", "l4", "0.05 0 0", "0 0 0", "0 0.6 0.8"),
             _link("l6", "l5", "0.06 0 0", "0 0 0", "0 0 -1", kind="continuous"),
             _link("tcp", "l6", "0.08 0 0.01", "0 1.2 0", "1 0 0", kind="fixed")]
    urdf = tmp_path_factory.mktemp("urdf") / "skewed.urdf"
    urdf.write_text('<robot name="skewed"><link name="base"/>' + "".join(parts) + "</robot>")
    return str(urdf)


def _pybullet_tcp(client, body, q, tool):
    for j, v in enumerate(q):
        p.resetJointState(body, j, v, physicsClientId=client)
    state = p.getLinkState(body, tool, computeForwardKinematics=1, physicsClientId=client)
    return np.array(state[4]), np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)


def test_fk_matches_pybullet(panda):
    client, body = panda
    model = kin.default_arm()
    q = np.random.default_rng(1).uniform(model.lower, model.upper, (5, 7))
    tcp = kin.fk(model, q)
    for k in range(5):
        position, rotation = _pybullet_tcp(client, body, q[k], 11)
        assert np.allclose(position, tcp[k, :3, 3], atol=1e-6)
        assert np.allclose(rotation, tcp[k, :3, :3], atol=1e-6)


def test_the_panda_reach_bounds_its_sampled_reach():
    model = kin.default_arm()
    assert model.dof == 7 and model.about_z
    assert np.allclose(model.shoulder, (0.0, 0.0, 0.333)) and np.allclose(model.wrist, (0.0, 0.0, -0.212))
    assert 0.81 < model.reach < 0.85


def test_a_chain_of_mixed_axes_matches_pybullet(skewed):
    model = kin.chain_kinematics(skewed, "base", "tcp")
    assert model.dof == 6 and not model.about_z
    assert model.lower[5] == -np.pi and model.upper[5] == np.pi     # the continuous joint
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(skewed, useFixedBase=True, physicsClientId=client)
        q = np.random.default_rng(4).uniform(model.lower, model.upper, (6, 6))
        frames, tcp = kin.fk_frames(model, q)
        for k in range(6):
            position, rotation = _pybullet_tcp(client, body, q[k], 6)
            assert np.allclose(position, tcp[k, :3, 3], atol=1e-6)
            assert np.allclose(rotation, tcp[k, :3, :3], atol=1e-6)
            wrist = tcp[k, :3, :3] @ model.wrist + tcp[k, :3, 3]
            assert np.allclose(wrist, frames[k, -1, :3, 3], atol=1e-9)
            assert kin.within_reach(model, tcp[k])
    finally:
        p.disconnect(client)


def test_ik_solves_a_chain_of_mixed_axes(skewed):
    model = kin.chain_kinematics(skewed, "base", "tcp")
    rng = np.random.default_rng(5)
    goal = rng.uniform(model.lower * 0.7, model.upper * 0.7, 6)
    target = kin.fk(model, goal[None, :])[0]
    sols = kin.solve_ik(model, target, rng.uniform(model.lower, model.upper, (40, 6)),
                        kin.IKSettings(iterations=150))
    assert len(sols) > 0
    pos, rot = kin.pose_error(model, sols, target)
    assert pos.max() < 0.002 and rot.max() < 0.02
    assert np.all(sols >= model.lower - 1e-12) and np.all(sols <= model.upper + 1e-12)
    with pytest.raises(ValueError, match=r"shape \(K, 6\)"):
        kin.solve_ik(model, target, np.zeros((3, 7)))


def test_a_chain_with_a_sliding_joint_is_refused(tmp_path):
    urdf = tmp_path / "slide.urdf"
    urdf.write_text('<robot name="s"><link name="base"/>' + _link("l1", "base", "0 0 0", "0 0 0", "0 0 1")
                    + _link("l2", "l1", "0 0 0.1", "0 0 0", "0 0 1", kind="prismatic") + "</robot>")
    with pytest.raises(ValueError, match="revolute joints only"):
        kin.chain_kinematics(str(urdf), "base", "l2")


def test_ik_reaches_targets_within_limits():
    model = kin.default_arm()
    rng = np.random.default_rng(2)
    goal = rng.uniform(model.lower * 0.8, model.upper * 0.8, 7)
    target = kin.fk(model, goal[None, :])[0]
    starts = np.vstack([READY, rng.uniform(model.lower, model.upper, (23, 7))])
    sols = kin.solve_ik(model, target, starts, kin.IKSettings(iterations=80))
    assert len(sols) > 0
    assert np.all(sols >= model.lower - 1e-12) and np.all(sols <= model.upper + 1e-12)
    pos, rot = kin.pose_error(model, sols, target)
    assert pos.max() < 0.002 and rot.max() < 0.02


def test_unreachable_target_gives_no_solution():
    model = kin.default_arm()
    target = np.eye(4)
    target[:3, 3] = (1.5, 0.0, 0.3)
    assert not kin.within_reach(model, target)
    starts = np.random.default_rng(3).uniform(model.lower, model.upper, (10, 7))
    assert len(kin.solve_ik(model, target, starts)) == 0
