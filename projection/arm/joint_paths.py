"""Collision-free joint paths for one arm in the planning scene: straight, else OMPL's RRT-Connect.

The straight joint path is tried first. When it collides, RRT-Connect plans in the arm's
joint space within its joint limits (`projection.arm.kinematics`), every state checked in the planning
scene (the robot's beliefs, a held object attached to its hand), every motion at
RESOLUTION; the path found is shortened by rope shortcutting.

Determinism: OMPL draws from one global seed generator, re-seeded before every query with a
seed the caller draws from the world's seeded planning stream, and a query ends after a
budget of validity checks (PLANNING_BUDGET, about 0.2 s on one core here), not after a wall
time. A wall-time guard (PLANNING_WALL_LIMIT) still ends a query that a heavily loaded machine
makes slow; when it fires the result may differ between runs, and a warning says so.
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING, Callable

import numpy as np

from projection.arm import kinematics as kin

if TYPE_CHECKING:
    from projection.arm.planning_scene import PlanningScene

log = logging.getLogger(__name__)

RESOLUTION = 0.04
"""Joint-space distance (rad) between the states checked along a motion."""

PLANNING_BUDGET = 1500
"""Validity checks one RRT-Connect query may use before it gives up (about 0.2 s here)."""

PLANNING_WALL_LIMIT = 1.0
"""Wall seconds after which a query is cut short whatever its budget (a guard)."""

Connect = Callable[[np.ndarray, np.ndarray, frozenset], "list[np.ndarray] | None"]
"""A way to join two configurations: the waypoints after the first up to the second, or None."""


def straight(scene: "PlanningScene", arm: str, q0: np.ndarray, q1: np.ndarray,
             ignore: frozenset[str] = frozenset()) -> list[np.ndarray] | None:
    """[q1] if the straight joint path q0 -> q1 is free, else None."""
    scene.stats["straight"] += 1
    if scene.path_collides(arm, q0, q1, ignore=ignore):
        return None
    return [np.asarray(q1, dtype=float)]


def plan(scene: "PlanningScene", arm: str, q0: np.ndarray, q1: np.ndarray, seed: int,
         ignore: frozenset[str] = frozenset(), budget: int = PLANNING_BUDGET) -> list[np.ndarray] | None:
    """The straight path if it is free, else an RRT-Connect path q0 -> q1 (waypoints after q0,
    ending at q1), or None if none was found within the budget."""
    path = straight(scene, arm, q0, q1, ignore)
    if path is not None:
        return path
    return rrt_connect(scene, arm, q0, q1, seed, ignore, budget)


def rrt_connect(scene: "PlanningScene", arm: str, q0: np.ndarray, q1: np.ndarray, seed: int,
                ignore: frozenset[str] = frozenset(),
                budget: int = PLANNING_BUDGET) -> list[np.ndarray] | None:
    """An RRT-Connect path q0 -> q1 in the planning scene, rope-shortcut; None if none within
    `budget` validity checks, or if q0 or q1 collides."""
    try:
        from ompl import base as ob, geometric as og
    except ImportError:
        raise RuntimeError("arm motion planning needs OMPL's Python bindings (the `ompl` package, "
                           "2.x); install it into this environment") from None

    if scene.collides(arm, q1, ignore) or scene.collides(arm, q0, ignore):
        scene.stats["no-path"] += 1
        return None
    model = kin.arm_kinematics(scene.robot.description.arm(arm))
    n = model.dof
    _seed(seed)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(model.lower[i]))
        bounds.setHigh(i, float(model.upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    checks = [0]

    def valid(state) -> bool:
        checks[0] += 1
        return not scene.collides(arm, np.array([state[i] for i in range(n)]), ignore)

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(RESOLUTION / space.getMaximumExtent())
    setup.setPlanner(og.RRTConnect(info))
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(np.clip(q0[i], model.lower[i], model.upper[i]))
        goal[i] = float(q1[i])
    setup.setStartAndGoalStates(start, goal)
    deadline = time.perf_counter() + PLANNING_WALL_LIMIT
    guard = [False]

    def done() -> bool:
        if time.perf_counter() > deadline:
            guard[0] = True
        return checks[0] >= budget or guard[0]

    setup.solve(ob.PlannerTerminationCondition(done))
    if guard[0]:
        scene.stats["guard"] += 1
        log.warning("arm motion planning stopped by its wall-time guard after %d checks: "
                    "this run may not repeat exactly", checks[0])
    found = setup.haveExactSolutionPath()
    path = []
    if found:
        solution = setup.getSolutionPath()
        setup.getPathSimplifier().ropeShortcutPath(solution)
        path = [np.array([solution.getState(k)[i] for i in range(n)])
                for k in range(1, solution.getStateCount())]
        path[-1] = np.asarray(q1, dtype=float)
    scene.stats["planned" if found else "no-path"] += 1
    scene.stats["planner_checks"] += checks[0]
    return path if found else None


def _seed(seed: int) -> None:
    """Re-seed OMPL's generator of RNG seeds, without its warning that seeding late is not
    deterministic (it is, for everything made after this call)."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
