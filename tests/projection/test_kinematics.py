"""Panda kinematics: numpy FK agrees with pybullet; IK stays within joint limits."""

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from projection.arm import kinematics as kin


@pytest.fixture(scope="module")
def panda():
    client = p.connect(p.DIRECT)
    body = p.loadURDF(pybullet_data.getDataPath() + "/franka_panda/panda.urdf",
                      useFixedBase=True, physicsClientId=client)
    yield client, body
    p.disconnect(client)


def test_fk_matches_pybullet(panda):
    client, body = panda
    model = kin.panda()
    q = np.random.default_rng(1).uniform(model.lower, model.upper, (5, 7))
    tcp = kin.fk(model, q)
    for k in range(5):
        for j in range(7):
            p.resetJointState(body, j, q[k, j], physicsClientId=client)
        state = p.getLinkState(body, 11, computeForwardKinematics=1, physicsClientId=client)
        assert np.allclose(state[4], tcp[k, :3, 3], atol=1e-6)
        assert np.allclose(np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3),
                           tcp[k, :3, :3], atol=1e-6)


def test_ik_reaches_targets_within_limits():
    model = kin.panda()
    rng = np.random.default_rng(2)
    goal = rng.uniform(model.lower * 0.8, model.upper * 0.8, 7)
    target = kin.fk(model, goal[None, :])[0]
    starts = np.vstack([kin.READY, rng.uniform(model.lower, model.upper, (23, 7))])
    sols = kin.solve_ik(model, target, starts, kin.IKSettings(iterations=80))
    assert len(sols) > 0
    assert np.all(sols >= model.lower - 1e-12) and np.all(sols <= model.upper + 1e-12)
    pos, rot = kin.pose_error(model, sols, target)
    assert pos.max() < 0.002 and rot.max() < 0.02


def test_unreachable_target_gives_no_solution():
    model = kin.panda()
    target = np.eye(4)
    target[:3, 3] = (1.5, 0.0, 0.3)
    assert not kin.within_reach(target)
    starts = np.random.default_rng(3).uniform(model.lower, model.upper, (10, 7))
    assert len(kin.solve_ik(model, target, starts)) == 0
