"""Projection: a pybullet kitchen with a two-armed mobile robot, noisy perception and localization.

Public API (imported lazily, so `import projection` does not load pybullet or numpy):

- World description (`projection.specs`, re-exported by `projection.world`):
  `TableSpec`, `ObjectSpec`, `RobotSpec`, `NoiseSpec`, `WorldSpec` (`.validate()` raises
  ValueError), `ROBOT_RADIUS`.
- Simulation (`projection.world`): `World(spec, seed, fast=True)` with `.navigate(goal)`,
  `.perceive(name)`, `.pick_up(name, arm, believed_pose=None)`, `.put_down(name, arm, target)`
  returning `Outcome` (`projection.outcome`; a failure's `reason` is one of
  `projection.operation.REASONS`); `.reset(seed)` (a reset world projects as a fresh one);
  `.time` (simulated s), `.log` (list of `LogRecord`), `.beliefs` (the belief store: name ->
  `Belief`), `.robot_belief`, `.head` (camera pan, tilt), `.robot_pose()`,
  `.object_pose(name)`, `.close()`. `fast=False` is the slower reference implementation.
- Beliefs (`projection.belief`): `Belief(name, mean, cov)`, `ZERO_COV`.
- Sensing (`projection.camera`): the head camera's field of view, range and occlusion.
- Arm motion planning (`projection.arm.joint_paths`): `straight`, `plan`, `rrt_connect` (OMPL).
- Records (`projection.log`): `LogRecord(time, kind, data)`, `RECORD_KINDS`.
- Locations (`projection.locations`): `Edge`, `nearest_edge`, `object_features`,
  `object_pose_from_features`, `base_features`, `base_pose_from_features`, `fixed_base_pose`.
- Learning trials (`projection.pickup_trials`): `run_trial(world, base_pose, object_pose, arm, grasp)`
  -> `TrialOutcome`, `reset_world`.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "TableSpec": "projection.specs", "ObjectSpec": "projection.specs",
    "RobotSpec": "projection.specs", "NoiseSpec": "projection.specs",
    "WorldSpec": "projection.specs", "ROBOT_RADIUS": "projection.specs",
    "World": "projection.world", "Outcome": "projection.outcome", "Belief": "projection.belief",
    "ZERO_COV": "projection.belief", "REASONS": "projection.operation",
    "LogRecord": "projection.log", "RECORD_KINDS": "projection.log",
    "Edge": "projection.locations", "nearest_edge": "projection.locations",
    "object_features": "projection.locations",
    "object_pose_from_features": "projection.locations",
    "base_features": "projection.locations", "base_pose_from_features": "projection.locations",
    "fixed_base_pose": "projection.locations",
    "run_trial": "projection.pickup_trials", "reset_world": "projection.pickup_trials",
    "TrialOutcome": "projection.pickup_trials",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'projection' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value
