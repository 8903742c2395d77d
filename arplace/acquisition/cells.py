"""One cell of an acquisition (arm, object pose, base position) and its evaluation in a worker.

The conditions say which action the trials are of: pick-ups (`projection.pickup_trials`), or
put-downs of a held mug at the cell's target pose, the other hand free or holding a mug
(`projection.putdown_trials`). A worker (a local process or a dask worker thread) builds its
World once, on its first cell, and reuses it for every later cell: the trials reset the world
between trials, and every worker builds the same world, so a cell's outcome does not depend on the
worker or on the order of the cells.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

from arplace.online.conditions import LearnedConditions
from arplace.online.model import check_action
from projection.geometry import Pose2D
from projection.locations import Edge, base_pose_from_features, nearest_edge, object_pose_from_features
from projection.robotfile import shipped_robot
from projection.robots import DEFAULT_ROBOT
from projection.specs import NoiseSpec, WorldSpec
from projection.world import SOLVER_ITERATIONS, World
from projection.worlds import put_down_trials, single_mug
from rpl.sexp import InputError

if TYPE_CHECKING:
    import numpy as np

    from projection.robots import Robot

    from projection.pickup_trials import TrialOutcome
    from projection.putdown_trials import CarryState


@dataclass(frozen=True)
class TrialConditions:
    """What decides a trial's outcome besides its cell: the world, the grasp, the solver, the
    action ("pick-up", or "put-down" with the other hand `other_hand`) and the robot (its name,
    named in the model files learned from the trials: a shipped description's, or that of
    `description`, a robot file's)."""

    grasp: str = "side"
    solver_iterations: int = SOLVER_ITERATIONS
    action: str = "pick-up"
    other_hand: str = "free"
    robot: str = DEFAULT_ROBOT
    description: "Robot | None" = None

    def __post_init__(self) -> None:
        check_action(self.action, self.other_hand)
        if self.other_hand == "holding" and len(self.arms) < 2:
            raise InputError(f"robot {self.robot} has one arm: no put-down trials with the other "
                             "hand holding a mug")

    @property
    def described(self) -> "Robot":
        """The robot's description."""
        return self.description if self.description is not None else shipped_robot(self.robot)

    @property
    def arms(self) -> tuple[str, ...]:
        """The robot's arms, rightmost mount first."""
        return self.described.arms_by_side

    def on_left(self, arm: str) -> bool:
        """Whether `arm` is mounted on the base's left (y > 0), where the trial grid of base
        positions is mirrored: the object lies on that arm's side."""
        return self.described.arm(arm).mount[1] > 0

    def spec(self, dx_obj: float = 0.15, dpsi_obj: float = 0.0) -> WorldSpec:
        """The trial world (one long table, its near edge on x = 0) with the mug at a pose (of a
        put-down: the target, and a shelf far behind with the other hand's mug), and the robot."""
        spec = put_down_trials(dx_obj, dpsi_obj) if self.action == "put-down" else single_mug(dx_obj, dpsi_obj)
        if self.robot == spec.robot.model and self.description is None:
            return spec
        return dataclasses.replace(spec, robot=dataclasses.replace(spec.robot, model=self.robot,
                                                                   description=self.description))

    def carry(self, arm: str) -> "CarryState":
        """What a put-down trial of `arm` holds (`projection.putdown_trials.carry_state`)."""
        from projection.putdown_trials import carry_state

        return carry_state(self.spec(), arm, self.other_hand, self.solver_iterations)

    def held(self, arm: str) -> "np.ndarray | None":
        """The pose (4x4) in `arm`'s hand of the mug a put-down trial puts down; None for pick-ups."""
        return None if self.action == "pick-up" else self.carry(arm).held[arm].tcp_to_object

    @property
    def name(self) -> str:
        """How reports name the trials' action: "pick-up", "put-down, other hand free", ..."""
        return self.action if self.action == "pick-up" else f"put-down, other hand {self.other_hand}"

    def edge(self) -> Edge:
        """The table edge all features refer to (its frame is the world frame here)."""
        spec = self.spec()
        return nearest_edge(spec.tables[0], 0.0, 0.0)

    def learned(self) -> LearnedConditions:
        """What a model learned from these trials knows: the robot, the trials' noise, the
        table heights."""
        spec = self.spec()
        noise = {"profile": "noiseless" if spec.noise == NoiseSpec.noiseless() else "custom",
                 **{k: list(v) if isinstance(v, tuple) else v for k, v in vars(spec.noise).items()}}
        return LearnedConditions(self.robot, noise, tuple(sorted({t.height for t in spec.tables})))

    def describe(self) -> dict[str, object]:
        """Plain data for the configuration hash."""
        spec = self.spec()
        t = spec.tables[0]
        out = {"world": spec.name, "table": [t.x, t.y, t.yaw, list(t.size), t.height],
               "object": {"type": spec.objects[0].type, "mass": spec.objects[0].mass},
               "grasp": self.grasp, "solver_iterations": self.solver_iterations}
        if self.action != "pick-up":  # a pick-up's description is as before actions existed
            out.update(action=self.action, other_hand=self.other_hand)
        if self.robot != DEFAULT_ROBOT:  # and the default robot's as before robots were data
            out.update(robot=self.robot)
        if self.description is not None:
            out.update(robot_description=self.description.data())
        return out


@dataclass(frozen=True)
class Cell:
    """One trial of the grid: the arm, the object pose (Δx_obj, Δψ_obj), the base (Δx_rob, Δy_rob).

    `pose_index` and `base_index` give its place in the grid (object poses, base positions).
    """

    arm: str
    pose_index: int
    base_index: int
    obj: tuple[float, float]
    base: tuple[float, float]

    @property
    def key(self) -> tuple[str, float, float, float, float]:
        """The store key within one configuration: arm, object pose, base position."""
        return (self.arm, *self.obj, *self.base)

    def poses(self, conditions: TrialConditions) -> tuple[Pose2D, Pose2D]:
        """World poses (object, base) of the cell."""
        edge = conditions.edge()
        return (object_pose_from_features(edge, *self.obj),
                base_pose_from_features(edge, *self.base))


@dataclass(frozen=True)
class CellResult:
    """What evaluating a cell gave: outcome, whether a pre-filter decided it, its costs.

    `wall` and `cpu` (s, the worker thread's CPU time) include the pre-filter check and, on a
    worker's first cell, building its world. `details` holds what was hit, the lifted height,
    and (when the trial was forced on a pre-filtered cell) the pre-filter's verdict.
    """

    cell: Cell
    success: bool
    reason: str
    prefiltered: bool
    sim_duration: float
    wall: float
    cpu: float
    worker: str
    details: dict[str, object] = field(default_factory=dict)


_local = threading.local()


def worker_world(conditions: TrialConditions) -> tuple[World, float]:
    """This thread's World for the conditions, built on first use; (world, seconds to build)."""
    worlds = getattr(_local, "worlds", None)
    if worlds is None:
        worlds = _local.worlds = {}
    if conditions in worlds:
        return worlds[conditions], 0.0
    start = time.perf_counter()
    world = World(conditions.spec(), seed=0, solver_iterations=conditions.solver_iterations)
    world.planning_scene  # noqa: B018 (the planning scene too, so that later cells cost the same)
    worlds[conditions] = world
    return world, time.perf_counter() - start


def _worker_name() -> str:
    name = f"{socket.gethostname()}:{os.getpid()}"
    thread = threading.current_thread()
    return name if thread is threading.main_thread() else f"{name}:{thread.name}"


def evaluate_cell(cell: Cell, conditions: TrialConditions, force_trial: bool = False) -> CellResult:
    """Pre-filter the cell and, unless a pre-filter rules it out, run its physics trial.

    With `force_trial` the trial runs anyway and `details["prefilter"]` holds the verdict.
    """
    from arplace.acquisition.prefilter import prefilter_reason

    start, cpu0 = time.perf_counter(), time.thread_time()
    spec = conditions.spec()
    object_pose, base_pose = cell.poses(conditions)
    verdict = prefilter_reason(spec, cell.arm, object_pose, base_pose, conditions.held(cell.arm))
    details: dict[str, object] = {}
    if verdict and not force_trial:
        return CellResult(cell, False, verdict, True, 0.0, time.perf_counter() - start,
                          time.thread_time() - cpu0, _worker_name(), details)
    world, build = worker_world(conditions)
    outcome = run_cell_trial(world, conditions, cell.arm, object_pose, base_pose)
    details = {"collisions": [list(c) for c in outcome.collisions],
               "object_height": round(outcome.object_height, 4)}
    if conditions.action == "put-down":
        details["placed"] = [round(v, 4) for v in outcome.object_pose]
    if build:
        details["world_build"] = round(build, 4)
    if force_trial:
        details["prefilter"] = verdict
    return CellResult(cell, outcome.success, outcome.reason, False, outcome.duration,
                      time.perf_counter() - start, time.thread_time() - cpu0, _worker_name(), details)


def run_cell_trial(world: World, conditions: TrialConditions, arm: str, object_pose: Pose2D,
                   base_pose: Pose2D) -> "TrialOutcome":
    """The physics trial of the conditions' action: a pick-up of the object at `object_pose`,
    or a put-down of the held mug at the target `object_pose`."""
    if conditions.action == "pick-up":
        from projection.pickup_trials import run_trial

        return run_trial(world, base_pose, object_pose, arm, conditions.grasp)
    from projection.putdown_trials import run_put_down_trial

    return run_put_down_trial(world, base_pose, object_pose, arm, conditions.other_hand,
                              carry=conditions.carry(arm))


def evaluate_cells(cells: Sequence[Cell], conditions: TrialConditions,
                   force_trial: bool = False) -> list[CellResult]:
    """Evaluate cells one after another: one task of an executor."""
    return [evaluate_cell(c, conditions, force_trial) for c in cells]
