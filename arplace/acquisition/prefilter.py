"""The pre-filters of the paper's data acquisition (section 3.1.1): failures known without physics.

A base position is labelled a failure without running its trial when the round base would be
closer to a table than the robot's radius ("too-close"), or when the capability map says that
no configuration of the arm puts the hand at the grasp pose ("unreachable"): inverse kinematics
of the grasp frames of `projection.arm.grasping`, without collisions, joint paths or physics.
For a put-down the hand's pose is the one that releases the held mug (as the trial holds it,
`projection.putdown_trials.carry_state`) at the target, turned by any of `put_down`'s yaws.

The capability check must never rule out a base from which the trial succeeds, so it is more
generous than the trial's own planner: it starts from the planner's IK starts plus more random
ones, iterates longer and accepts looser tolerances.
`arplace.acquisition.acquire.check_prefilter` counts its false negatives against physics trials.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from projection.arm import kinematics as kin
from projection.geometry import Pose2D, invert, planar_transform
from projection.specs import ROBOT_RADIUS, WorldSpec

if TYPE_CHECKING:
    from projection.robots import Arm

CAPABILITY_IK = kin.IKSettings(iterations=60, enough=1, pos_tol=0.01, rot_tol=0.1)
"""IK of the capability check: twice the planner's iterations, 5x its tolerances."""

CAPABILITY_EXTRA_STARTS = 40
"""Random starts added to the planner's own IK starts."""

CAPABILITY_SEED = 20240611

CLEARANCE_EPS = 1e-9
"""Slack on the radius test, so that a base at exactly the radius from a table is not filtered."""

TOO_CLOSE = "too-close"
UNREACHABLE = "unreachable"


def describe() -> dict[str, object]:
    """The pre-filter settings, for the configuration hash of an acquisition."""
    s = CAPABILITY_IK
    return {"robot_radius": ROBOT_RADIUS, "ik_iterations": s.iterations, "ik_pos_tol": s.pos_tol,
            "ik_rot_tol": s.rot_tol, "extra_starts": CAPABILITY_EXTRA_STARTS,
            "seed": CAPABILITY_SEED}


def too_close(spec: WorldSpec, base_pose: Pose2D) -> bool:
    """Whether the base centre is closer to a table or wall than the robot's radius."""
    clearance = min(t.distance(base_pose[0], base_pose[1]) for t in spec.obstacles())
    return clearance < spec.robot_radius - CLEARANCE_EPS


def _extra_starts(model: kin.ArmKinematics) -> np.ndarray:
    rng = np.random.default_rng(CAPABILITY_SEED)
    return rng.uniform(model.lower, model.upper, (CAPABILITY_EXTRA_STARTS, model.dof))


def reachable(spec: WorldSpec, arm: str, object_pose: Pose2D, base_pose: Pose2D,
              object_name: str | None = None) -> bool:
    """The capability map: whether some arm configuration reaches a grasp pose of the object."""
    from projection import scene
    from projection.arm import grasping

    obj = spec.object(object_name) if object_name else spec.objects[0]
    height = spec.table(obj.table).height
    robot = spec.robot_description
    to_arm = invert(scene.mount_transform(base_pose, arm, robot))
    return any(_solvable(robot.arm(arm), to_arm @ task.main[-1])
               for task in grasping.pick_tasks(obj.name, object_pose, height))


def place_reachable(spec: WorldSpec, arm: str, target: Pose2D, base_pose: Pose2D,
                    tcp_to_object: np.ndarray) -> bool:
    """The capability map of a put-down: whether some arm configuration holds the mug (at
    `tcp_to_object` in the hand, 4x4) at the release pose over `target` (x, y, yaw), turned by
    any of `put_down`'s place yaws."""
    from projection import scene
    from projection.arm.manipulation import PLACE_CLEARANCE, PLACE_YAWS

    to_object = invert(tcp_to_object)
    height = spec.tables[0].height  # the trials' table
    robot = spec.robot_description
    to_arm = invert(scene.mount_transform(base_pose, arm, robot))
    return any(_solvable(robot.arm(arm), to_arm @ planar_transform((target[0], target[1], target[2] + turn),
                                                                   height + PLACE_CLEARANCE) @ to_object)
               for turn in PLACE_YAWS)


def _solvable(arm: "Arm", key: np.ndarray) -> bool:
    """Whether the arm (its description) reaches the hand pose `key` (4x4, arm frame) from
    some IK start."""
    from projection.arm import grasping

    model = kin.arm_kinematics(arm)
    if not kin.within_reach(model, key):
        return False
    starts = np.vstack([grasping.ik_starts(arm, key, np.array(arm.idle)), _extra_starts(model)])
    return bool(len(kin.solve_ik(model, key, starts, CAPABILITY_IK)))


def prefilter_reason(spec: WorldSpec, arm: str, object_pose: Pose2D, base_pose: Pose2D,
                     held: np.ndarray | None = None) -> str:
    """Why a trial is a known failure without physics ("too-close", "unreachable"), or "".

    Without `held` the trial picks up the object at `object_pose`; with it (the held mug's
    pose in the hand, 4x4) it puts the mug down at the target `object_pose`."""
    if too_close(spec, base_pose):
        return TOO_CLOSE
    if held is not None:
        return "" if place_reachable(spec, arm, object_pose, base_pose, held) else UNREACHABLE
    if not reachable(spec, arm, object_pose, base_pose):
        return UNREACHABLE
    return ""
