"""Perception process module: noisy object pose estimates with covariance.

An object is measured relative to the robot's *true* pose (the camera sees what is there) with
Gaussian noise growing with distance, worst in yaw (the handle is hard to see), and expressed
in the world through the robot's *believed* pose, so localization error propagates into object
beliefs as on a real robot. The reported covariance is the measurement noise plus the robot's
own localization uncertainty Σ_rob propagated through the pose composition.

Repeated perception fuses: the new estimate is combined with the stored belief by an
information (Kalman) update, treating the two as independent; if they disagree beyond the
99.9 % gate (the object moved) the new estimate replaces the old one.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from projection.geometry import Pose2D, compose, compose_jacobians, relative, wrap_angle
from projection.belief import Belief
from projection.outcome import Outcome

if TYPE_CHECKING:
    from projection.world import World

PERCEIVE_TIME = 1.0     # simulated seconds per perception
GATE = 16.27            # chi-square, 3 degrees of freedom, 99.9 %


def measurement_std(world: "World", distance: float) -> np.ndarray:
    """Standard deviations (x, y, yaw) of one measurement at a distance."""
    n = world.noise
    pos = n.pos_std + n.pos_std_per_m * distance
    return np.array([pos, pos, n.yaw_std + n.yaw_std_per_m * distance])


def _estimate(world: "World", name: str, distance: float, rel: Pose2D) -> Belief:
    std = measurement_std(world, distance)
    noise = world.perception_rng.normal(0.0, 1.0, 3) * std
    z = (rel[0] + noise[0], rel[1] + noise[1], wrap_angle(rel[2] + noise[2]))
    belief = world.robot_belief
    mean = compose(belief, z)
    ja, jb = compose_jacobians(belief, z)
    rot = np.eye(3)
    rot[:2, :2] = [[math.cos(belief[2]), -math.sin(belief[2])], [math.sin(belief[2]), math.cos(belief[2])]]
    cov_rob = rot @ world.noise.localization_cov @ rot.T
    cov = ja @ cov_rob @ ja.T + jb @ np.diag(std ** 2) @ jb.T
    return Belief(name, mean, _as_tuple(cov))


def _as_tuple(cov: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(v) for v in row) for row in cov)


def fuse(prior: Belief, new: Belief) -> Belief:
    """Information-weighted fusion of two estimates; the new one alone if they disagree."""
    p1, p2 = prior.cov_matrix, new.cov_matrix
    e = np.array(new.mean) - np.array(prior.mean)
    e[2] = wrap_angle(e[2])
    s = p1 + p2
    if np.linalg.det(s) <= 1e-18:
        return new
    if float(e @ np.linalg.solve(s, e)) > GATE:
        return new
    k = p1 @ np.linalg.inv(s)
    mean = np.array(prior.mean) + k @ e
    cov = (np.eye(3) - k) @ p1
    cov = (cov + cov.T) / 2
    return Belief(new.name, (float(mean[0]), float(mean[1]), wrap_angle(float(mean[2]))), _as_tuple(cov))


def perceive(world: "World", name: str) -> Outcome:
    """Measure an object's pose; fails with 'out-of-range' beyond the sensing range."""
    if name not in world.objects:
        raise ValueError(f"unknown object {name!r} (objects: {', '.join(world.objects)})")
    start = world.time
    world.record("operation", name="perceive", status="started", reason="", args=(name,))
    x, y, _, yaw = world.object_pose(name)
    rel = relative(world.robot_pose(), (x, y, yaw))
    distance = math.hypot(rel[0], rel[1])
    world.advance(PERCEIVE_TIME)
    if distance > world.noise.max_range:
        world.record("operation", name="perceive", status="failed", reason="out-of-range", args=(name,))
        return Outcome(False, "out-of-range", world.time - start, details={"distance": distance})
    estimate = _estimate(world, name, distance, rel)
    belief = fuse(world.beliefs[name], estimate) if name in world.beliefs else estimate
    world.beliefs[name] = belief
    world.record("object-perceived", object=name, mean=belief.mean, cov=belief.cov,
                 distance=round(distance, 4))
    world.record("operation", name="perceive", status="succeeded", reason="", args=(name,))
    return Outcome(True, "", world.time - start, belief=belief, details={"distance": distance})
