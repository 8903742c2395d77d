"""Side grasp of a mug's handle: TCP targets, and planning the whole pick-up motion on beliefs.

The hand approaches horizontally along minus the handle direction with its x axis vertical, so
the fingers close across the handle's thickness (along the mug's x axis). A plan is a chain of
joint configurations: transit to the pre-grasp, Cartesian approach, (close), Cartesian lift;
every configuration and every segment between them is collision-checked in the planning scene.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from projection import kinematics as kin
from projection.geometry import invert, planar_transform, rot_y, rot_z, transform
from projection.planning import PlanningScene

GRASPS = ("side",)
"""Grasp names run_trial and pick_up accept."""

GRASP_DEPTH = 0.070       # TCP along the mug's +y (the handle's outer bar is at 0.073-0.081)
GRASP_HEIGHT = 0.065      # TCP above the mug's bottom
PRE_GRASP_OFFSET = 0.06   # pre-grasp stand-off back along the handle
APPROACH_WAYPOINTS = 5
LIFT_HEIGHT = 0.15
LIFT_WAYPOINTS = 5
MAX_WAYPOINT_JUMP = 0.5   # rad: larger joint changes between Cartesian waypoints mean a flip
MAX_GRASP_CANDIDATES = 30


def hand_rotations() -> tuple[np.ndarray, np.ndarray]:
    """The two hand orientations in the mug frame (the second rolled 180° about the approach)."""
    a = rot_z(-math.pi / 2) @ rot_y(math.pi / 2)
    return a, a @ rot_z(math.pi)


def grasp_frames(mug_pose: tuple[float, float, float], table_height: float,
                 rotation: np.ndarray) -> dict[str, list[np.ndarray]]:
    """World TCP targets (4x4) for one hand orientation: approach (pre-grasp first) and lift."""
    mug = planar_transform(mug_pose, table_height)
    approach = []
    for k in range(APPROACH_WAYPOINTS + 1):
        depth = GRASP_DEPTH + PRE_GRASP_OFFSET * (1 - k / APPROACH_WAYPOINTS)
        approach.append(mug @ transform(rotation, (0.0, depth, GRASP_HEIGHT)))
    grasp = approach[-1]
    lift = []
    for k in range(1, LIFT_WAYPOINTS + 1):
        t = grasp.copy()
        t[2, 3] += LIFT_HEIGHT * k / LIFT_WAYPOINTS
        lift.append(t)
    return {"approach": approach, "lift": lift}


@functools.lru_cache(maxsize=1)
def _random_starts() -> np.ndarray:
    model = kin.panda_model()
    rng = np.random.default_rng(20240607)
    return rng.uniform(model.lower, model.upper, (12, 7))


def ik_starts(target_in_arm: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Starts for a grasp IK: the current config, ready poses turned toward the target, randoms."""
    model = kin.panda_model()
    yaw = math.atan2(target_in_arm[1, 3], target_in_arm[0, 3])
    structured = []
    for j1 in (yaw, yaw - 0.6, yaw + 0.6):
        for j7 in (-2.0, 0.785, 2.3):
            q = kin.READY.copy()
            q[0], q[6] = j1, j7
            structured.append(q)
    starts = np.vstack([current[None, :], np.array(structured), _random_starts()])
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


@dataclass(frozen=True)
class CartesianTask:
    """World TCP frames of one way of doing a manipulation (one hand orientation)."""

    main: list[np.ndarray]      # first is the pre-pose, last the key pose
    post: list[np.ndarray]
    ignore_main: frozenset[str] = frozenset()
    ignore_post: frozenset[str] = frozenset()


def _chain(model: kin.ArmModel, frames: list[np.ndarray], start: np.ndarray,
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
                   after_post: Callable[[], None] | None = None) -> ArmPlan:
    """Plan one of the tasks: transit, Cartesian main chain, post chain, optional way to `rest`.

    `mount` is the arm's link0 in the believed world (4x4), `current` the arm's configuration.
    `before_post`/`after_post` let the caller change the planning scene around the post chain
    (e.g. release the placed object).
    """
    model = kin.panda_model()
    to_arm = invert(mount)
    n_ik, blocked = 0, False
    for task in tasks:
        main = [to_arm @ f for f in task.main]
        post = [to_arm @ f for f in task.post]
        key = main[-1]
        if not kin.within_reach(key):
            continue
        solutions = kin.unique_configs(kin.solve_ik(model, key, ik_starts(key, current),
                                                    kin.IKSettings(iterations=30, enough=8)))
        n_ik += len(solutions)
        order = np.argsort(np.abs(solutions - current).max(axis=1)) if len(solutions) else []
        for idx in order[:MAX_GRASP_CANDIDATES]:
            q_key = solutions[idx]
            if scene.collides(arm, q_key, task.ignore_main):
                blocked = True
                continue
            plan = _plan_from_key(model, scene, arm, current, q_key, main, post, task, rest,
                                  before_post, after_post)
            if plan is not None:
                plan.ik_solutions = n_ik
                return plan
            blocked = True
    return ArmPlan(False, "blocked" if blocked else "unreachable", ik_solutions=n_ik)


def _plan_from_key(model: kin.ArmModel, scene: PlanningScene, arm: str, current: np.ndarray,
                   q_key: np.ndarray, main: list[np.ndarray], post: list[np.ndarray],
                   task: CartesianTask, rest: np.ndarray | None,
                   before_post: Callable[[], None] | None,
                   after_post: Callable[[], None] | None) -> ArmPlan | None:
    back = _chain(model, main[-2::-1], q_key, scene, arm, task.ignore_main)
    if back is None:
        return None
    chain = back[::-1] + [q_key]
    if scene.path_collides(arm, current, chain[0], ignore=task.ignore_main):
        return None
    if before_post is not None:
        before_post()
    try:
        forward = _chain(model, post, q_key, scene, arm, task.ignore_post)
        if forward is None:
            return None
        out: list[np.ndarray] = []
        if rest is not None:
            end = forward[-1] if forward else q_key
            if scene.collides(arm, rest, task.ignore_post) or scene.path_collides(
                    arm, end, rest, ignore=task.ignore_post):
                return None
            out = [rest]
    finally:
        if after_post is not None:
            after_post()
    return ArmPlan(True, transit=[chain[0]], main=chain[1:], post=forward, out=out)


def pick_tasks(object_name: str, mug_pose: tuple[float, float, float],
               table_height: float) -> list[CartesianTask]:
    """Side-grasp tasks (both hand rolls) for a mug believed at `mug_pose`."""
    tasks = []
    for rotation in hand_rotations():
        frames = grasp_frames(mug_pose, table_height, rotation)
        tasks.append(CartesianTask(frames["approach"], frames["lift"],
                                   ignore_post=frozenset({object_name})))
    return tasks


def plan_pick(scene: PlanningScene, arm: str, mount: np.ndarray, current: np.ndarray,
              object_name: str, mug_pose: tuple[float, float, float],
              table_height: float) -> ArmPlan:
    """Plan transit, approach and lift for a side grasp of the mug believed at `mug_pose`."""
    return plan_cartesian(scene, arm, mount, current, pick_tasks(object_name, mug_pose, table_height))
