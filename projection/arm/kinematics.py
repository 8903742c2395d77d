"""Panda arm kinematics in numpy: forward kinematics, Jacobians, and a joint-limit-respecting IK.

pybullet's own `calculateInverseKinematics` ignores joint limits (clipping afterwards leaves
errors of many centimetres), so IK here is damped least squares with clamping to the limits,
run from many starts at once (batched), and every answer is checked by forward kinematics.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np


READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
"""The Panda's ready pose."""


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(elem: ET.Element | None) -> np.ndarray:
    t = np.eye(4)
    if elem is None:
        return t
    xyz = [float(v) for v in elem.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in elem.get("rpy", "0 0 0").split()]
    t[:3, :3] = _rpy_matrix(*rpy)
    t[:3, 3] = xyz
    return t


@dataclass(frozen=True)
class ArmKinematics:
    """The serial chain of one Panda from link0 to the TCP, read from the URDF."""

    origins: tuple[np.ndarray, ...]   # fixed transform before each revolute joint (7)
    tip: np.ndarray                   # fixed transform from link7 to the TCP
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray              # joint speed limits (rad/s)


def panda() -> ArmKinematics:
    """The kinematics of the default robot's first arm (a Panda) from its description."""
    from projection.robotfile import shipped_robot

    arm = shipped_robot().arms[0]
    return chain_kinematics(arm.urdf, arm.chain[0], arm.tool_frame)


@functools.lru_cache(maxsize=4)
def chain_kinematics(path: str, base_link: str, tool_link: str) -> ArmKinematics:
    """Parse the chain of the URDF at `path` from `base_link` to `tool_link` into an
    ArmKinematics (revolute joints about z, as a Panda's)."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain, link = [], tool_link
    while link != base_link:
        chain.append(by_child[link])
        link = chain[-1].find("parent").get("link")
    pending = np.eye(4)
    origins, lower, upper, velocity = [], [], [], []
    for joint in reversed(chain):
        pending = pending @ _origin(joint.find("origin"))
        if joint.get("type") == "revolute":
            axis = [float(v) for v in joint.find("axis").get("xyz").split()]
            if axis != [0.0, 0.0, 1.0]:
                raise ValueError(f"unexpected joint axis {axis} in {path}")
            origins.append(pending)
            limit = joint.find("limit")
            lower.append(float(limit.get("lower")))
            upper.append(float(limit.get("upper")))
            velocity.append(float(limit.get("velocity")))
            pending = np.eye(4)
    return ArmKinematics(tuple(origins), pending, np.array(lower), np.array(upper), np.array(velocity))


def _rz_batch(q: np.ndarray) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    r = np.zeros(q.shape + (4, 4))
    r[..., 0, 0], r[..., 0, 1], r[..., 1, 0], r[..., 1, 1] = c, -s, s, c
    r[..., 2, 2] = r[..., 3, 3] = 1.0
    return r


def fk_frames(model: ArmKinematics, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint frames (K, 7, 4, 4) and TCP transforms (K, 4, 4) in link0 for configs q (K, 7)."""
    q = np.atleast_2d(q)
    rz = _rz_batch(q)
    frames = np.empty((q.shape[0], 7, 4, 4))
    t = np.broadcast_to(np.eye(4), (q.shape[0], 4, 4))
    for i in range(7):
        t = (t @ model.origins[i])
        frames[:, i] = t
        t = t @ rz[:, i]
    return frames, t @ model.tip


def fk(model: ArmKinematics, q: np.ndarray) -> np.ndarray:
    """TCP transforms (K, 4, 4) in the arm's link0 frame for configs q (K, 7)."""
    return fk_frames(model, q)[1]


def _errors(tcp: np.ndarray, target: np.ndarray, rot_weight: float) -> np.ndarray:
    ep = target[:3, 3] - tcp[:, :3, 3]
    rc, rt = tcp[:, :3, :3], target[:3, :3]
    er = 0.5 * (_cross(rc[:, :, 0], rt[:, 0]) + _cross(rc[:, :, 1], rt[:, 1])
                + _cross(rc[:, :, 2], rt[:, 2]))
    return np.concatenate([ep, rot_weight * er], axis=1)


def pose_error(model: ArmKinematics, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (m) and rotation error (rad) of configs q (K, 7) against a 4x4 target."""
    tcp = fk(model, q)
    pos = np.linalg.norm(target[:3, 3] - tcp[:, :3, 3], axis=1)
    cos = (np.einsum("kij,ij->k", tcp[:, :3, :3], target[:3, :3]) - 1.0) / 2.0
    return pos, np.arccos(np.clip(cos, -1.0, 1.0))


@dataclass(frozen=True)
class IKSettings:
    """Tuning of the batched damped-least-squares IK."""

    iterations: int = 30
    enough: int = 0           # stop once this many starts have converged (0: run all)
    damping: float = 0.05
    max_step: float = 0.4
    rot_weight: float = 0.3
    pos_tol: float = 0.002
    rot_tol: float = 0.02


def solve_ik(model: ArmKinematics, target: np.ndarray, starts: np.ndarray,
             settings: IKSettings = IKSettings()) -> np.ndarray:
    """Configs (N, 7) within joint limits reaching the 4x4 target (link0 frame), from starts (K, 7).

    Damped least squares from every start at once, clamped to the joint limits at every step;
    the survivors pass a forward-kinematics check against the tolerances. Rows keep the order
    of the starts that produced them.
    """
    q = np.clip(np.array(starts, dtype=float), model.lower, model.upper)
    lam2 = settings.damping ** 2
    eye6 = np.eye(6)
    active = np.ones(len(q), dtype=bool)
    for _ in range(settings.iterations):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        frames, tcp = fk_frames(model, q[idx])
        err = _errors(tcp, target, settings.rot_weight)
        pos_ok = np.linalg.norm(err[:, :3], axis=1) < settings.pos_tol * 0.25
        rot_ok = np.linalg.norm(err[:, 3:], axis=1) < settings.rot_tol * 0.25 * settings.rot_weight
        active[idx[pos_ok & rot_ok]] = False
        if settings.enough and np.count_nonzero(~active) >= settings.enough:
            break
        z = frames[:, :, :3, 2]
        p = frames[:, :, :3, 3]
        jv = _cross(z, tcp[:, None, :3, 3] - p)
        jac = np.concatenate([jv, settings.rot_weight * z], axis=2).transpose(0, 2, 1)  # (K,6,7)
        jjt = jac @ jac.transpose(0, 2, 1) + lam2 * eye6
        dq = (jac.transpose(0, 2, 1) @ np.linalg.solve(jjt, err[:, :, None]))[:, :, 0]
        scale = np.maximum(1.0, np.abs(dq).max(axis=1) / settings.max_step)
        q[idx] = np.clip(q[idx] + dq / scale[:, None], model.lower, model.upper)
    pos, rot = pose_error(model, q, target)
    return q[(pos < settings.pos_tol) & (rot < settings.rot_tol)]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products along the last axis (np.cross's arithmetic without its axis handling,
    which costs more than the products for these small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def unique_configs(q: np.ndarray, tol: float = 0.05) -> np.ndarray:
    """Rows of q with near-duplicates (max joint difference < tol) removed, order kept."""
    kept: list[np.ndarray] = []
    for row in q:
        if all(np.abs(row - k).max() >= tol for k in kept):
            kept.append(row)
    return np.array(kept).reshape(-1, 7)


WRIST_OFFSET = 0.212   # joint-7 origin lies this far behind the TCP along the TCP's z axis
SHOULDER = np.array([0.0, 0.0, 0.333])
MAX_WRIST_REACH = 0.83  # sampled maximum shoulder-to-wrist distance is 0.807 m


def within_reach(target: np.ndarray) -> bool:
    """Cheap necessary condition for IK: the target's wrist point is within the arm's reach."""
    wrist = target[:3, 3] - WRIST_OFFSET * target[:3, 2]
    return float(np.linalg.norm(wrist - SHOULDER)) <= MAX_WRIST_REACH
