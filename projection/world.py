"""The simulated kitchen: one pybullet DIRECT client per World, with its clock, log and the
robot's beliefs.

`World(spec, seed)` builds floor, solid tables, mugs and the two-armed robot with its head
camera; it steps the physics and commands the robot's joints. The operations that run in it
are functions of the world: `projection.navigation.navigate`, `projection.perception.perceive`,
`projection.arm.manipulation.pick_up` and `put_down`. The robot decides on its beliefs
(`beliefs`: its believed base pose, perceived object poses); outcomes come from the physics.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from projection.belief import BeliefStore
from projection.bullet import REFERENCE_TIME_STEP, TIME_STEP
from projection.clock import Clock
from projection.floor_grid import FloorMap
from projection.geometry import Pose2D
from projection.log import Log, ObjectPose
from projection.seeds import check_seed
from projection.specs import NoiseSpec, TableSpec, WorldSpec

if TYPE_CHECKING:
    from projection.arm.planning_scene import Held, PlanningScene

SOLVER_ITERATIONS = 50
"""Constraint solver iterations per step (Bullet's default). 20 steps 1.5x faster and gave the
same 11 x 17 success maps (Δψ 0 and 1) and belief-error tolerances, but turned one marginal
grasp of eight noisy Plan-A pick-ups from held into slipped; pass solver_iterations=20 to World
for fast learning sweeps."""

SETTLE_STEPS = 48
"""Steps run after building a world so that the mugs come to rest (not on the clock)."""

HEAD_REST = (0.0, -0.6)
"""The head camera's (pan, tilt) in the robot frame before it first looks somewhere (rad)."""


class World:
    """A pybullet simulation of a WorldSpec with its own client, clock (`clock`), log (`log`)
    and the robot's belief store (`beliefs`).

    `fast=False` runs the slower reference implementation of the same projection (the robot's
    visual meshes loaded, the floor grid of the whole map rebuilt cell by cell, free-space arm
    motions and every navigation settle stepped in the physics, at Bullet's default step of
    1/240 s): the baseline of benchmarks/projection.py.
    """

    def __init__(self, spec: WorldSpec, seed: int = 0, *,
                 solver_iterations: int = SOLVER_ITERATIONS, fast: bool = True) -> None:
        from projection.bullet import connect_direct, pybullet as p

        from projection import scene

        spec.validate()
        check_seed(seed)
        self.spec = spec
        self.seed = seed
        self.fast = fast
        self._p = p
        self.client = connect_direct()
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        self.time_step = TIME_STEP if fast else REFERENCE_TIME_STEP
        p.setTimeStep(self.time_step, physicsClientId=self.client)
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, numSolverIterations=solver_iterations,
                                    physicsClientId=self.client)
        self.floor = scene.build_floor(self.client)
        self.tables = {t.name: scene.build_table(self.client, t) for t in spec.tables}
        self.walls = {w.name: scene.build_table(self.client, w.box(), color=scene.WALL_COLOR)
                      for w in spec.walls}
        self.objects = {o.name: scene.build_mug(self.client, o, self.table_height(o.table))
                        for o in spec.objects}
        self.robot = scene.build_robot(self.client, spec.robot.pose, visual=not fast,
                                       robot=spec.robot_description)
        self._commanded = {a.name: np.array(a.idle) for a in self.robot.description.arms}
        for arm in self._commanded:
            self.command_arm(arm, self._commanded[arm])
            self.command_gripper(arm, closed=False)
        self._body_names = {**{b: n for n, b in self.static_bodies().items()},
                            **{b: n for n, b in self.objects.items()}, self.floor: "floor"}
        self.clock = Clock()
        self.log = Log(self.clock)
        self.beliefs = BeliefStore(spec.robot.pose)
        self._head = HEAD_REST
        self._held: dict[str, Held] = {}
        self._rngs: list[np.random.Generator] = []
        self._planning: PlanningScene | None = None
        self.floor_map = FloorMap(spec.obstacles(), reference=not fast)  # kept across resets
        for _ in range(SETTLE_STEPS):
            p.stepSimulation(physicsClientId=self.client)
        self._initial_state = p.saveState(physicsClientId=self.client)
        self.reset(seed)

    # -- lifecycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnect the physics and planning clients."""
        if self._planning is not None:
            self._planning.close()
            self._planning = None
        if self.client >= 0:
            self._p.disconnect(self.client)
            self.client = -1

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may already be gone
            pass

    def reset(self, seed: int | None = None) -> None:
        """Return to the state right after construction, noise streams restarted from `seed`
        (default: the world's seed): physics, clock, log, beliefs, hands, head.

        A reset world and a fresh one of the same seed give the same projection. restoreState
        keeps Bullet's cached contacts, which made outcomes depend on the previous run; moving
        the movable bodies far away and running collision detection once first clears them
        (construction ends with the same reset, so a fresh world starts alike).
        """
        from projection import scene

        if seed is not None:
            check_seed(seed)
            self.seed = seed
        p = self._p
        for i, body in enumerate(list(self.objects.values()) + list(self.robot.arms.values())):
            scene.set_frame_pose(self.client, body, (100.0 + 3.0 * i, 100.0, 100.0), (0, 0, 0, 1))
        p.performCollisionDetection(physicsClientId=self.client)
        p.restoreState(self._initial_state, physicsClientId=self.client)
        self.clock.reset()
        self.log.clear()
        self._held.clear()
        self.beliefs.clear(self.spec.robot.pose)
        self._head = HEAD_REST
        self._rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(self.seed).spawn(3)]
        for a in self.robot.description.arms:
            self.command_arm(a.name, np.array(a.idle))
            self.command_gripper(a.name, closed=False)
        self._record_initial()

    # -- randomness --------------------------------------------------------------------------

    @property
    def localization_rng(self) -> np.random.Generator:
        """The seeded stream for localization errors."""
        return self._rngs[0]

    @property
    def perception_rng(self) -> np.random.Generator:
        """The seeded stream for perception errors."""
        return self._rngs[1]

    @property
    def planning_rng(self) -> np.random.Generator:
        """The seeded stream the arm motion planner's seeds are drawn from."""
        return self._rngs[2]

    # -- state -------------------------------------------------------------------------------

    @property
    def noise(self) -> NoiseSpec:
        """The world's noise model."""
        return self.spec.noise

    def static_bodies(self) -> dict[str, int]:
        """The bodies that never move, tables and walls, by name."""
        return {**self.tables, **self.walls}

    def touching(self, name: str, body: int, within: float = 1e-3) -> bool:
        """Whether an object is in contact with a body (closer than `within`, m)."""
        return any(cp[8] < within for cp in
                   self._p.getContactPoints(self.objects[name], body, physicsClientId=self.client))

    def table_height(self, table: str) -> float:
        """Height of a table's top (m)."""
        return self.spec.table(table).height

    def table_under(self, x: float, y: float) -> TableSpec | None:
        """The table whose top contains the point, if any."""
        for t in self.spec.tables:
            if t.contains(x, y):
                return t
        return None

    def standing_height(self, name: str, x: float, y: float) -> float:
        """The height an object believed at (x, y) stands at: the table under that point, else
        the object's own table."""
        table = self.table_under(x, y)
        return table.height if table is not None else self.table_height(self.spec.object(name).table)

    def robot_pose(self) -> Pose2D:
        """The robot's true base pose."""
        from projection.scene import planar_frame_pose

        x, y, _, yaw = planar_frame_pose(self.client, self.robot.base)
        return (x, y, yaw)

    def object_pose(self, name: str) -> tuple[float, float, float, float]:
        """The true (x, y, z, yaw) of an object's frame (z of its bottom)."""
        from projection.scene import planar_frame_pose

        if name not in self.objects:
            raise ValueError(f"unknown object {name!r} (objects: {', '.join(self.objects)})")
        return planar_frame_pose(self.client, self.objects[name])

    def object_poses(self) -> dict[str, ObjectPose]:
        """The true (x, y, z, yaw) of every object's frame, by name."""
        return {name: self.object_pose(name) for name in self.objects}

    def object_height_above_table(self, name: str) -> float:
        """Height of an object's bottom above the top of the table it started on (m)."""
        return self.object_pose(name)[2] - self.table_height(self.spec.object(name).table)

    def body_name(self, body: int) -> str:
        """Name of a non-robot body (table, object, floor)."""
        return self._body_names.get(body, f"body-{body}")

    def is_robot_body(self, body: int) -> bool:
        """Whether a body id belongs to the robot."""
        return body == self.robot.base or body in self.robot.arms.values()

    # -- the robot's joints and hands --------------------------------------------------------

    @property
    def commanded(self) -> Mapping[str, np.ndarray]:
        """Each arm's commanded configuration (its joints' position targets), by arm."""
        return MappingProxyType(self._commanded)

    @property
    def head(self) -> tuple[float, float]:
        """The head camera's (pan, tilt) in the robot frame (rad)."""
        return self._head

    @property
    def held(self) -> Mapping[str, Held]:
        """What each hand holds (the object and its pose in the hand), by arm."""
        return MappingProxyType(self._held)

    def command_arm(self, arm: str, q: np.ndarray, force: float = 240.0) -> None:
        """Set position-control targets for the joints of an arm's chain."""
        p = self._p
        joints = self.robot.indices[arm].joints
        self._commanded[arm] = np.asarray(q, dtype=float)
        p.setJointMotorControlArray(self.robot.arms[arm], joints, p.POSITION_CONTROL,
                                    targetPositions=[float(v) for v in q],
                                    forces=[force] * len(joints), physicsClientId=self.client)

    def command_gripper(self, arm: str, closed: bool, force: float = 40.0) -> None:
        """Close (force-limited) or open an arm's two fingers."""
        p = self._p
        fingers = self.robot.indices[arm].fingers
        target = 0.0 if closed else self.robot.description.arm(arm).gripper.open
        p.setJointMotorControlArray(self.robot.arms[arm], fingers, p.POSITION_CONTROL,
                                    targetPositions=[target] * len(fingers), forces=[force] * len(fingers),
                                    physicsClientId=self.client)

    def turn_head(self, head: tuple[float, float]) -> None:
        """Point the head camera at (pan, tilt) in the robot frame (rad)."""
        self._head = head

    def hold(self, arm: str, held: Held) -> None:
        """Carry an object in a hand from now on: it moves with the arm and the base."""
        self._held[arm] = held

    def release(self, arm: str) -> Held | None:
        """Stop carrying what a hand holds; what it held, if anything."""
        return self._held.pop(arm, None)

    def step(self, n: int = 1) -> None:
        """Advance the physics n steps and the clock with it."""
        for _ in range(n):
            self._p.stepSimulation(physicsClientId=self.client)
        self.clock.advance(n * self.time_step)

    def _record_initial(self) -> None:
        self.log.record_robot_pose(self.robot_pose(), self.beliefs.robot)
        self.log.record_moved_objects(self.object_poses())

    # -- planning scene ----------------------------------------------------------------------

    @property
    def planning_scene(self) -> PlanningScene:
        """The robot's planning scene (its belief of the world), created on first use."""
        if self._planning is None:
            from projection.arm.planning_scene import PlanningScene

            self._planning = PlanningScene(self.spec)
        return self._planning
