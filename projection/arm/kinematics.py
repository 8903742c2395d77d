"""Arm kinematics in numpy: forward kinematics, Jacobians, and a joint-limit-respecting IK.

An arm is the serial chain of revolute joints that its URDF gives between the chain's base
link and the tool frame (`arm_kinematics`), each joint about its own axis, of any number.

pybullet's own `calculateInverseKinematics` ignores joint limits (clipping afterwards leaves
errors of many centimetres), so IK here is damped least squares with clamping to the limits,
run from many starts at once (batched), and every answer is checked by forward kinematics.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np


REACH_SAMPLES = 20000
REACH_SEED = 20240612
REACH_MARGIN = 1.03
"""The reach of a chain is the largest shoulder-to-wrist distance over REACH_SAMPLES seeded
configurations, times REACH_MARGIN (for a Panda 0.807 m sampled, 0.83 m)."""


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


@dataclass(frozen=True, eq=False)
class ArmKinematics:
    """The serial chain of one arm from its base link to the TCP, read from the URDF."""

    origins: tuple[np.ndarray, ...]   # fixed transform before each revolute joint
    axes: np.ndarray                  # (n, 3) unit axis of each joint, in its own frame
    tip: np.ndarray                   # fixed transform from the last joint to the TCP
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray              # joint speed limits (rad/s)
    reach: float = math.inf           # bound on the shoulder-to-wrist distance (m)

    @property
    def dof(self) -> int:
        """The number of joints."""
        return len(self.origins)

    @property
    def shoulder(self) -> np.ndarray:
        """The first joint's position in the base link's frame (no joint moves it)."""
        return self.origins[0][:3, 3]

    @property
    def wrist(self) -> np.ndarray:
        """The last joint's position in the TCP frame (no joint moves it relative to the TCP)."""
        back = np.linalg.inv(self.tip)
        return back[:3, 3]

    @functools.cached_property
    def about_z(self) -> bool:
        """Whether every joint turns about its frame's z axis (a Panda's do)."""
        return bool(np.all(self.axes == (0.0, 0.0, 1.0)))


def arm_kinematics(arm) -> ArmKinematics:
    """The kinematics of an arm of a robot description (`projection.robots.Arm`)."""
    return chain_kinematics(arm.urdf, arm.chain[0], arm.tool_frame)


def default_arm() -> ArmKinematics:
    """The kinematics of the default robot's first arm."""
    from projection.robotfile import shipped_robot

    return arm_kinematics(shipped_robot().arms[0])


@functools.lru_cache(maxsize=8)
def chain_kinematics(path: str, base_link: str, tool_link: str) -> ArmKinematics:
    """Parse the chain of the URDF at `path` from `base_link` to `tool_link` into an
    ArmKinematics: its revolute joints, each about its own axis, and its reach."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain, link = [], tool_link
    while link != base_link:
        chain.append(by_child[link])
        link = chain[-1].find("parent").get("link")
    pending = np.eye(4)
    origins, axes, lower, upper, velocity = [], [], [], [], []
    for joint in reversed(chain):
        pending = pending @ _origin(joint.find("origin"))
        if joint.get("type") in ("revolute", "continuous"):
            axis = joint.find("axis")
            xyz = np.array([float(v) for v in (axis.get("xyz") if axis is not None else "1 0 0").split()])
            if xyz.shape != (3,) or not np.linalg.norm(xyz) > 0:
                raise ValueError(f"joint {joint.get('name')} of {path} has no usable axis")
            axes.append(xyz / np.linalg.norm(xyz))
            origins.append(pending)
            limit = joint.find("limit")
            bounded = joint.get("type") == "revolute" and limit is not None
            lower.append(float(limit.get("lower", -math.pi)) if bounded else -math.pi)
            upper.append(float(limit.get("upper", math.pi)) if bounded else math.pi)
            velocity.append(float(limit.get("velocity", 1.0)) if limit is not None else 1.0)
            pending = np.eye(4)
        elif joint.get("type") != "fixed":
            raise ValueError(f"joint {joint.get('name')} of {path} is {joint.get('type')}: an arm's "
                             "chain has revolute joints only")
    if not origins:
        raise ValueError(f"the chain {base_link}-{tool_link} of {path} has no revolute joint")
    model = ArmKinematics(tuple(origins), np.array(axes), pending, np.array(lower), np.array(upper),
                          np.array(velocity))
    return dataclasses.replace(model, reach=_sampled_reach(model))


def _sampled_reach(model: ArmKinematics) -> float:
    q = np.random.default_rng(REACH_SEED).uniform(model.lower, model.upper, (REACH_SAMPLES, model.dof))
    frames, _ = fk_frames(model, q)
    last = frames[:, -1, :3, 3]
    return float(np.linalg.norm(last - model.shoulder, axis=1).max()) * REACH_MARGIN


def _rz_batch(q: np.ndarray) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    r = np.zeros(q.shape + (4, 4))
    r[..., 0, 0], r[..., 0, 1], r[..., 1, 0], r[..., 1, 1] = c, -s, s, c
    r[..., 2, 2] = r[..., 3, 3] = 1.0
    return r


def _rotations(model: ArmKinematics, q: np.ndarray) -> np.ndarray:
    """The joint rotations (K, n, 4, 4) of configs q (K, n), each about its joint's axis."""
    if model.about_z:
        return _rz_batch(q)
    k = model.axes                                  # (n, 3)
    c, s = np.cos(q)[..., None, None], np.sin(q)[..., None, None]
    cross = np.zeros((len(k), 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    cross = cross - cross.transpose(0, 2, 1)
    outer = k[:, :, None] * k[:, None, :]
    r = np.zeros(q.shape + (4, 4))
    r[..., :3, :3] = c * np.eye(3) + s * cross + (1.0 - c) * outer
    r[..., 3, 3] = 1.0
    return r


def fk_frames(model: ArmKinematics, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint frames (K, n, 4, 4) and TCP transforms (K, 4, 4) in the chain's base link for
    configs q (K, n)."""
    q = np.atleast_2d(q)
    rot = _rotations(model, q)
    frames = np.empty((q.shape[0], model.dof, 4, 4))
    t = np.broadcast_to(np.eye(4), (q.shape[0], 4, 4))
    for i in range(model.dof):
        t = (t @ model.origins[i])
        frames[:, i] = t
        t = t @ rot[:, i]
    return frames, t @ model.tip


def fk(model: ArmKinematics, q: np.ndarray) -> np.ndarray:
    """TCP transforms (K, 4, 4) in the chain's base link for configs q (K, n)."""
    return fk_frames(model, q)[1]


def _joint_axes(model: ArmKinematics, frames: np.ndarray) -> np.ndarray:
    """Each joint's axis (K, n, 3) in the base link for joint frames (K, n, 4, 4)."""
    if model.about_z:
        return frames[:, :, :3, 2]
    return np.einsum("knij,nj->kni", frames[:, :, :3, :3], model.axes)


def _errors(tcp: np.ndarray, target: np.ndarray, rot_weight: float) -> np.ndarray:
    ep = target[:3, 3] - tcp[:, :3, 3]
    rc, rt = tcp[:, :3, :3], target[:3, :3]
    er = 0.5 * (_cross(rc[:, :, 0], rt[:, 0]) + _cross(rc[:, :, 1], rt[:, 1])
                + _cross(rc[:, :, 2], rt[:, 2]))
    return np.concatenate([ep, rot_weight * er], axis=1)


def pose_error(model: ArmKinematics, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (m) and rotation error (rad) of configs q (K, n) against a 4x4 target."""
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
    """Configs (N, n) within joint limits reaching the 4x4 target (base link frame), from
    starts (K, n).

    Damped least squares from every start at once, clamped to the joint limits at every step;
    the survivors pass a forward-kinematics check against the tolerances. Rows keep the order
    of the starts that produced them.
    """
    q = np.array(starts, dtype=float)
    if q.ndim != 2 or q.shape[1] != model.dof:
        raise ValueError(f"IK starts must have shape (K, {model.dof}), got {q.shape}")
    q = np.clip(q, model.lower, model.upper)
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
        z = _joint_axes(model, frames)
        p = frames[:, :, :3, 3]
        jv = _cross(z, tcp[:, None, :3, 3] - p)
        jac = np.concatenate([jv, settings.rot_weight * z], axis=2).transpose(0, 2, 1)  # (K,6,n)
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
    return np.array(kept).reshape(-1, q.shape[-1])


def within_reach(model: ArmKinematics, target: np.ndarray) -> bool:
    """Cheap necessary condition for IK: the target's wrist point is within the arm's reach."""
    wrist = target[:3, :3] @ model.wrist + target[:3, 3]
    return float(np.linalg.norm(wrist - model.shoulder)) <= model.reach
