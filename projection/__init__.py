"""Projection: a pybullet kitchen with a described mobile robot, noisy perception and localization.

Public API (imported lazily, so `import projection` does not load pybullet or numpy):

- World description (`projection.specs`, re-exported by `projection.world`):
  `TableSpec`, `ObjectSpec`, `RobotSpec`, `NoiseSpec`, `WorldSpec` (`.validate()` raises
  ValueError), `ROBOT_RADIUS`.
- Robots (`projection.robots`, read by `projection.robotfile`): `Robot` descriptions (base,
  arms as URDF chains, grippers, camera); the shipped ones in `projection/data/robots/`.
- Simulation (`projection.world`): `World(spec, seed, fast=True)`: the physics and the scene,
  `.reset(seed)` (a reset world projects as a fresh one), `.robot_pose()`, `.object_pose(name)`,
  `.head` (camera pan, tilt), `.held` (by arm), `.close()`; its `.clock` (`projection.clock`:
  `.now()` in simulated s), `.log` (`projection.log.Log`, a sequence of `LogRecord`) and
  `.beliefs` (the robot's `BeliefStore`: object name -> `Belief`, `.robot` its believed base
  pose). `fast=False` is the slower reference implementation. Seeds are integers in
  0..`MAX_SEED` (`projection.seeds`).
- Operations, functions of a World returning `Outcome` (`projection.outcome`; a failure's
  `reason` is one of `projection.operation.REASONS`): `navigate(world, goal)`
  (`projection.navigation`), `perceive(world, name)` (`projection.perception`),
  `pick_up(world, name, arm, believed_pose=None)` and `put_down(world, name, arm, target)`
  (`projection.arm.manipulation`); `can_pick_from(world, name, arm, base_pose, believed_pose)`
  and `can_put_down_from(world, name, arm, base_pose, target)` ask, moving nothing, whether the
  arm could grasp or set down from another base pose; `can_see_from(world, name, base_pose,
  believed_pose)` (`projection.perception`) whether a look from there would see the object.
- Beliefs (`projection.belief`): `Belief(name, mean, cov)`, `ZERO_COV`, `BeliefStore`.
- Sensing (`projection.camera`): the head camera's field of view, range and occlusion.
- Arms (`projection.arm`): kinematics, the planning scene, grasps, joint paths (`straight`,
  `plan`, `rrt_connect` with OMPL in `projection.arm.joint_paths`), executed motions.
- Records (`projection.log`): `LogRecord(time, kind, data)`, `RECORD_KINDS`.
- Locations (`projection.locations`): `Edge`, `nearest_edge`, `object_features`,
  `object_pose_from_features`, `base_features`, `base_pose_from_features`, `fixed_base_pose`.
- Learning trials (`projection.pickup_trials`): `run_trial(world, base_pose, object_pose, arm,
  grasp)` -> `TrialOutcome`; put-downs (`projection.putdown_trials`):
  `run_put_down_trial(world, base_pose, target, arm, other_hand)` -> `TrialOutcome`.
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
    "run_trial": "projection.pickup_trials", "TrialOutcome": "projection.pickup_trials",
    "run_put_down_trial": "projection.putdown_trials",
    "navigate": "projection.navigation", "perceive": "projection.perception",
    "can_see_from": "projection.perception", "carried_configs": "projection.arm.manipulation",
    "pick_up": "projection.arm.manipulation", "put_down": "projection.arm.manipulation",
    "can_pick_from": "projection.arm.manipulation", "can_put_down_from": "projection.arm.manipulation",
    "BeliefStore": "projection.belief", "MAX_SEED": "projection.seeds",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'projection' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value
