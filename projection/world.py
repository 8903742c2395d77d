"""The simulated kitchen: one pybullet DIRECT client per World, a simulated clock, and a log.

`World(spec, seed)` builds floor, solid tables, mugs and the two-armed robot with its head
camera, and offers the process-module operations (navigate, perceive, pick_up, put_down). The
robot decides on its beliefs (its believed base pose, perceived object poses); outcomes come
from the physics.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from projection.belief import Belief
from projection.bullet import REFERENCE_TIME_STEP, TIME_STEP
from projection.geometry import Pose2D
from projection.log import LogRecord, plain
from projection.outcome import Outcome
from projection.seeds import check_seed
from projection.specs import NoiseSpec, TableSpec, WorldSpec

if TYPE_CHECKING:
    from projection.perception import View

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
    """A pybullet simulation of a WorldSpec with its own client, clock, beliefs and log.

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
        self.robot = scene.build_robot(self.client, spec.robot.pose, visual=not fast)
        self.commanded = {arm: np.array(scene.IDLE_POSES[arm]) for arm in scene.ARMS}
        self.gripper_closed = {arm: False for arm in scene.ARMS}
        for arm in scene.ARMS:
            self.command_arm(arm, self.commanded[arm])
            self.command_gripper(arm, closed=False)
        self._body_names = {**{b: n for n, b in self.static_bodies().items()},
                            **{b: n for n, b in self.objects.items()}, self.floor: "floor"}
        self.time = 0.0
        self.log: list[LogRecord] = []
        self.robot_belief: Pose2D = spec.robot.pose
        self.beliefs: dict[str, Belief] = {}
        self.views: dict[str, "View"] = {}  # perception's estimate of each object at its stand
        self.stand = 0
        self.head = HEAD_REST
        self.held: dict[str, object] = {}
        self.profile: dict[str, float] = {"steps": 0.0}
        self._rngs: list[np.random.Generator] = []
        self._planning = None
        self.floor_grid = None  # navigation's FloorGrid (static obstacles only), kept across resets
        self._logged_object_poses: dict[str, tuple[float, float, float, float]] = {}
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
        self.time = 0.0
        self.log.clear()
        self.held.clear()
        self.beliefs.clear()
        self.views.clear()
        self.stand = 0
        self.head = HEAD_REST
        self.robot_belief = self.spec.robot.pose
        self._logged_object_poses.clear()
        self._rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(self.seed).spawn(3)]
        for arm in scene.ARMS:
            self.command_arm(arm, np.array(scene.IDLE_POSES[arm]))
            self.command_gripper(arm, closed=False)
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

    def object_height_above_table(self, name: str) -> float:
        """Height of an object's bottom above the top of the table it started on (m)."""
        return self.object_pose(name)[2] - self.table_height(self.spec.object(name).table)

    def body_name(self, body: int) -> str:
        """Name of a non-robot body (table, object, floor)."""
        return self._body_names.get(body, f"body-{body}")

    def is_robot_body(self, body: int) -> bool:
        """Whether a body id belongs to the robot."""
        return body == self.robot.base or body in self.robot.arms.values()

    # -- control and stepping ----------------------------------------------------------------

    def command_arm(self, arm: str, q: np.ndarray, force: float = 240.0) -> None:
        """Set position-control targets for an arm's seven joints."""
        from projection.scene import ARM_JOINTS

        p = self._p
        self.commanded[arm] = np.asarray(q, dtype=float)
        p.setJointMotorControlArray(self.robot.arms[arm], ARM_JOINTS, p.POSITION_CONTROL,
                                    targetPositions=[float(v) for v in q],
                                    forces=[force] * 7, physicsClientId=self.client)

    def command_gripper(self, arm: str, closed: bool, force: float = 40.0) -> None:
        """Close (force-limited) or open an arm's two fingers."""
        from projection.scene import FINGER_JOINTS, FINGER_OPEN

        p = self._p
        self.gripper_closed[arm] = closed
        target = 0.0 if closed else FINGER_OPEN
        p.setJointMotorControlArray(self.robot.arms[arm], FINGER_JOINTS, p.POSITION_CONTROL,
                                    targetPositions=[target, target], forces=[force, force],
                                    physicsClientId=self.client)

    def step(self, n: int = 1) -> None:
        """Advance the physics n steps and the clock with it."""
        for _ in range(n):
            self._p.stepSimulation(physicsClientId=self.client)
        self.time += n * self.time_step
        self.profile["steps"] += n

    def advance(self, seconds: float) -> None:
        """Advance the clock without stepping physics (kinematic motions, waiting)."""
        self.time += seconds

    # -- logging -----------------------------------------------------------------------------

    def record(self, kind: str, **data: object) -> None:
        """Append a LogRecord at the current simulated time."""
        self.log.append(LogRecord(round(self.time, 6), kind, {k: plain(v) for k, v in data.items()}))

    def record_robot_pose(self, pose: Pose2D | None = None) -> None:
        """Log the robot's true pose (default: current) together with its belief."""
        self.record("robot-pose", pose=pose if pose is not None else self.robot_pose(),
                    belief=self.robot_belief)

    def record_moved_objects(self, threshold: float = 0.005) -> None:
        """Log objects whose pose changed by more than `threshold` (m, or 10x rad) since last logged."""
        for name in self.objects:
            pose = self.object_pose(name)
            last = self._logged_object_poses.get(name)
            if last is None or (math.dist(pose[:3], last[:3]) > threshold
                                or abs(math.remainder(pose[3] - last[3], 2 * math.pi)) > 10 * threshold):
                self._logged_object_poses[name] = pose
                self.record("object-pose", object=name, pose=pose)

    def _record_initial(self) -> None:
        self.record_robot_pose()
        self.record_moved_objects()

    # -- planning scene ----------------------------------------------------------------------

    @property
    def planning(self):  # -> projection.arm.planning_scene.PlanningScene
        """The robot's planning scene (its belief of the world), created on first use."""
        if self._planning is None:
            from projection.arm.planning_scene import PlanningScene

            self._planning = PlanningScene(self.spec)
        return self._planning

    # -- process modules ---------------------------------------------------------------------

    def navigate(self, goal: Pose2D, stop_before: float = 0.0) -> Outcome:
        """Drive the base to a goal pose (x, y, yaw) around the tables, or stop `stop_before`
        metres of path before it; see projection.navigation."""
        from projection.navigation import navigate

        return navigate(self, goal, stop_before)

    def perceive(self, name: str) -> Outcome:
        """Estimate an object's pose; the belief is in the outcome; see projection.perception."""
        from projection.perception import perceive

        return perceive(self, name)

    def pick_up(self, name: str, arm: str, believed_pose: Pose2D | None = None,
                grasp: str = "side") -> Outcome:
        """Grasp an object by its handle and lift it 15 cm; see projection.arm.manipulation."""
        from projection.arm.manipulation import pick_up

        return pick_up(self, name, arm, believed_pose, grasp)

    def put_down(self, name: str, arm: str, target: Pose2D) -> Outcome:
        """Place a held object upright at a target pose on a table; see projection.arm.manipulation."""
        from projection.arm.manipulation import put_down

        return put_down(self, name, arm, target)
