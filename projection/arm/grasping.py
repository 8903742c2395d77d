"""Side grasp of a mug's handle: TCP targets, and planning the whole pick-up motion on beliefs.

The hand approaches horizontally along minus the handle direction with its x axis vertical, so
the fingers close across the handle's thickness (along the mug's x axis); the approach may turn
by GRASP_YAWS about the vertical through the grasp point, as a grasp planner's set of grasps
would. A plan is a chain of joint configurations: transit to the pre-grasp, Cartesian
approach, (close), Cartesian lift; every configuration and every segment between them is
collision-checked in the planning scene. Transits are straight joint paths where those are
free; otherwise the motion planner (`projection.arm.joint_paths`) plans them, for the
MAX_PLANNED_CANDIDATES nearest key configurations whose Cartesian chains are free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from projection.arm import joint_paths, kinematics as kin
from projection.arm.joint_paths import Connect
from projection.arm.planning_scene import PlanningScene
from projection.geometry import invert, planar_transform, rot_y, rot_z, transform

if TYPE_CHECKING:
    from projection.robots import Arm

GRASPS = ("side",)
"""Grasp names run_trial and pick_up accept."""

GRASP_DEPTH = 0.060
"""TCP along the mug's +y (m): 1.3 cm inside the handle's outer bar (0.073-0.081), at the deep end
of the clean grasps, so that the grasp holds for belief errors along the handle from -3 to +3 cm
(slips from +3.5, misses from +4). At 0.070 it slipped from +2 cm, and 5-7 of 40 noisy Plan-A
runs missed a grasp on that side."""
GRASP_HEIGHT = 0.065      # TCP above the mug's bottom
GRASP_HEIGHTS = (GRASP_HEIGHT, GRASP_HEIGHT - 0.01, GRASP_HEIGHT + 0.01)
"""Heights of the grasp (TCP above the mug's bottom, m) in the order they are tried: the grasp
holds from 4 to 7.5 cm, and where the arm cannot reach the nominal height exactly (near its
joint limits) a centimetre up or down often can, as a grasp planner's set of grasps would."""
PRE_GRASP_OFFSET = 0.06   # pre-grasp stand-off back along the handle
APPROACH_WAYPOINTS = 5
LIFT_HEIGHT = 0.15
LIFT_WAYPOINTS = 5
MAX_WAYPOINT_JUMP = 0.5   # rad: larger joint changes between Cartesian waypoints mean a flip
MAX_GRASP_CANDIDATES = 30
MAX_PLANNED_CANDIDATES = 3
"""Key configurations per manipulation whose transit the motion planner may try to plan."""

GRASP_YAWS = (0.0, 0.1, -0.1, 0.2, -0.2)
"""Approach directions (rad about the vertical through the grasp point, 0 along the handle
axis) in the order they are tried. The measured grasp still holds with the approach 0.2 rad off
the handle axis; the Panda reaches the 0 direction nowhere on the line where that axis passes
through its shoulder (its joint limits), so the set of grasps, not the one, decides reach."""


def hand_rotations() -> tuple[np.ndarray, np.ndarray]:
    """The two hand orientations in the mug frame (the second rolled 180° about the approach)."""
    a = rot_z(-math.pi / 2) @ rot_y(math.pi / 2)
    return a, a @ rot_z(math.pi)


def grasp_frames(mug_pose: tuple[float, float, float], table_height: float,
                 rotation: np.ndarray, yaw: float = 0.0,
                 height: float = GRASP_HEIGHT) -> dict[str, list[np.ndarray]]:
    """World TCP targets (4x4) for one hand orientation, approach direction `yaw` (about the
    vertical through the grasp point) and grasp height: approach (pre-grasp first) and lift."""
    mug = planar_transform(mug_pose, table_height)
    turn = rot_z(yaw)
    grasp_point = np.array([0.0, GRASP_DEPTH, height])
    approach = []
    for k in range(APPROACH_WAYPOINTS + 1):
        back = PRE_GRASP_OFFSET * (1 - k / APPROACH_WAYPOINTS)
        approach.append(mug @ transform(turn @ rotation, grasp_point + turn @ np.array([0.0, back, 0.0])))
    grasp = approach[-1]
    lift = []
    for k in range(1, LIFT_WAYPOINTS + 1):
        t = grasp.copy()
        t[2, 3] += LIFT_HEIGHT * k / LIFT_WAYPOINTS
        lift.append(t)
    return {"approach": approach, "lift": lift}


LAST_JOINT_STARTS = (-2.0, 0.785, 2.3)
"""The values of the last joint (the wrist's roll) that the structured IK starts try."""

RANDOM_STARTS = 12
RANDOM_STARTS_SEED = 20240607


def ik_starts(arm: "Arm", target_in_arm: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Starts for a grasp IK of an arm (its description): the current config, its ready pose
    with the first joint turned toward the target, seeded randoms."""
    model = kin.arm_kinematics(arm)
    yaw = math.atan2(target_in_arm[1, 3], target_in_arm[0, 3])
    structured = []
    for first in (yaw, yaw - 0.6, yaw + 0.6):
        for last in LAST_JOINT_STARTS:
            q = np.array(arm.ready_pose, dtype=float)
            q[0], q[-1] = first, last
            structured.append(q)
    randoms = np.random.default_rng(RANDOM_STARTS_SEED).uniform(model.lower, model.upper,
                                                                (RANDOM_STARTS, model.dof))
    starts = np.vstack([current[None, :], np.array(structured), randoms])
    return np.clip(starts, model.lower, model.upper)


@dataclass
class ArmPlan:
    """Joint configurations of a planned manipulation, or the reason it could not be planned.

    `transit` leads from the current configuration to the first Cartesian waypoint, `main`
    through the Cartesian waypoints to the key pose (grasp or place), `post` on from there
    (lift or retreat), `out` back to a rest configuration (empty if not requested).
    """

    ok: bool
    reason: str = ""
    transit: list[np.ndarray] = field(default_factory=list)
    main: list[np.ndarray] = field(default_factory=list)
    post: list[np.ndarray] = field(default_factory=list)
    out: list[np.ndarray] = field(default_factory=list)
    ik_solutions: int = 0
    task: "CartesianTask | None" = None   # the way of doing it that was planned


@dataclass(frozen=True)
class CartesianTask:
    """World TCP frames of one way of doing a manipulation (one hand orientation)."""

    main: list[np.ndarray]      # first is the pre-pose, last the key pose
    post: list[np.ndarray]
    ignore_main: frozenset[str] = frozenset()
    ignore_post: frozenset[str] = frozenset()


def _chain(model: kin.ArmKinematics, frames: list[np.ndarray], start: np.ndarray,
           scene: PlanningScene, arm: str, ignore: frozenset[str]) -> list[np.ndarray] | None:
    """IK for each frame in turn, seeded by the previous solution, checked with its segment."""
    out, prev = [], start
    for frame in frames:
        sol = kin.solve_ik(model, frame, prev[None, :], kin.IKSettings(iterations=25))
        if len(sol) == 0 or np.abs(sol[0] - prev).max() > MAX_WAYPOINT_JUMP:
            return None
        q = sol[0]
        if scene.collides(arm, q, ignore) or scene.path_collides(arm, prev, q, ignore=ignore):
            return None
        out.append(q)
        prev = q
    return out


def plan_cartesian(scene: PlanningScene, arm: str, mount: np.ndarray, current: np.ndarray,
                   tasks: list[CartesianTask], rest: np.ndarray | None = None,
                   before_post: Callable[[], None] | None = None,
                   after_post: Callable[[], None] | None = None,
                   planned: Connect | None = None) -> ArmPlan:
    """Plan one of the tasks: transit, Cartesian main chain, post chain, optional way to `rest`.

    `mount` is the arm's link0 in the believed world (4x4), `current` the arm's configuration.
    `before_post`/`after_post` let the caller change the planning scene around the post chain
    (e.g. release the placed object). Transits and the way to `rest` are straight joint paths;
    where those collide, `planned` (if given) joins the configurations instead, for the
    MAX_PLANNED_CANDIDATES nearest key configurations.
    """
    described = scene.robot.description.arm(arm)
    model = kin.arm_kinematics(described)
    to_arm = invert(mount)
    n_ik, blocked = 0, False
    deferred: list[tuple[CartesianTask, list[np.ndarray], list[np.ndarray], np.ndarray]] = []
    for task in tasks:
        main = [to_arm @ f for f in task.main]
        post = [to_arm @ f for f in task.post]
        key = main[-1]
        if not kin.within_reach(model, key):
            continue
        solutions = kin.unique_configs(kin.solve_ik(model, key, ik_starts(described, key, current),
                                                    kin.IKSettings(iterations=30, enough=8)))
        n_ik += len(solutions)
        order = np.argsort(np.abs(solutions - current).max(axis=1)) if len(solutions) else []
        for idx in order[:MAX_GRASP_CANDIDATES]:
            q_key = solutions[idx]
            if scene.collides(arm, q_key, task.ignore_main):
                blocked = True
                continue
            connect = _Straight(scene, arm)
            plan = _plan_from_key(model, scene, arm, current, q_key, main, post, task, rest,
                                  before_post, after_post, connect)
            if plan is not None:
                plan.ik_solutions = n_ik
                return plan
            blocked = True
            if connect.collided:
                deferred.append((task, main, post, q_key))
    if planned is not None:
        deferred.sort(key=lambda d: float(np.abs(d[3] - current).max()))
        for task, main, post, q_key in deferred[:MAX_PLANNED_CANDIDATES]:
            plan = _plan_from_key(model, scene, arm, current, q_key, main, post, task, rest,
                                  before_post, after_post, planned)
            if plan is not None:
                plan.ik_solutions = n_ik
                return plan
    return ArmPlan(False, "blocked" if blocked else "unreachable", ik_solutions=n_ik)


class _Straight:
    """Joins configurations by straight joint paths, noting whether one collided."""

    def __init__(self, scene: PlanningScene, arm: str) -> None:
        self.scene, self.arm, self.collided = scene, arm, False

    def __call__(self, q0: np.ndarray, q1: np.ndarray, ignore: frozenset) -> list[np.ndarray] | None:
        path = joint_paths.straight(self.scene, self.arm, q0, q1, ignore)
        self.collided = self.collided or path is None
        return path


def _plan_from_key(model: kin.ArmKinematics, scene: PlanningScene, arm: str, current: np.ndarray,
                   q_key: np.ndarray, main: list[np.ndarray], post: list[np.ndarray],
                   task: CartesianTask, rest: np.ndarray | None,
                   before_post: Callable[[], None] | None,
                   after_post: Callable[[], None] | None, connect: Connect) -> ArmPlan | None:
    back = _chain(model, main[-2::-1], q_key, scene, arm, task.ignore_main)
    if back is None:
        return None
    chain = back[::-1] + [q_key]
    if before_post is not None:
        before_post()
    try:
        forward = _chain(model, post, q_key, scene, arm, task.ignore_post)
        if forward is None:
            return None
        out: list[np.ndarray] = []
        if rest is not None:
            way = connect(forward[-1] if forward else q_key, rest, task.ignore_post)
            if way is None:
                return None
            out = way
    finally:
        if after_post is not None:
            after_post()
    transit = connect(current, chain[0], task.ignore_main)
    if transit is None:
        return None
    return ArmPlan(True, transit=transit, main=chain[1:], post=forward, out=out, task=task)


def pick_tasks(object_name: str, mug_pose: tuple[float, float, float],
               table_height: float) -> list[CartesianTask]:
    """Side-grasp tasks (every height of GRASP_HEIGHTS, approach yaw of GRASP_YAWS and hand roll)
    for a mug believed at `mug_pose`, in the order they are tried."""
    tasks = []
    for height in GRASP_HEIGHTS:
        for yaw in GRASP_YAWS:
            for rotation in hand_rotations():
                frames = grasp_frames(mug_pose, table_height, rotation, yaw, height)
                tasks.append(CartesianTask(frames["approach"], frames["lift"],
                                           ignore_post=frozenset({object_name})))
    return tasks


def plan_pick(scene: PlanningScene, arm: str, mount: np.ndarray, current: np.ndarray,
              object_name: str, mug_pose: tuple[float, float, float],
              table_height: float, planned: Connect | None = None) -> ArmPlan:
    """Plan transit, approach and lift for a side grasp of the mug believed at `mug_pose`."""
    return plan_cartesian(scene, arm, mount, current, pick_tasks(object_name, mug_pose, table_height),
                          planned=planned)
