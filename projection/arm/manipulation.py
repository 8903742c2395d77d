"""Pick-up and put-down process modules: plan on beliefs, execute in the physics.

Pick-up: side grasp of the handle (pre-grasp, approach, close, lift 15 cm, hold); it succeeds
iff the object's bottom is more than LIFTED_HEIGHT above the table top at the end. A failed
pick-up opens the hand, backs the arm out along the way it came, and costs a reposition.
Put-down: lower the held object to PLACE_CLEARANCE above the table at the target (planned), then
on until it stands on the table (a guarded set-down), open, retreat, return to the idle pose; it
succeeds iff the object stands upright on the table within PLACE_TOLERANCE of the target.
Transits between the Cartesian parts are straight joint paths, or planned paths where those
collide (`projection.arm.joint_paths`), seeded from the world's planning stream.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from projection import scene
from projection.arm import grasping, joint_paths, kinematics as kin, motion
from projection.arm.joint_paths import Connect
from projection.arm.motion import object_transform, tcp_transform
from projection.arm.planning_scene import Held
from projection.belief import Belief
from projection.geometry import Pose2D, invert, planar_transform
from projection.operation import Operation
from projection.outcome import Outcome

if TYPE_CHECKING:
    from projection.world import World

LIFTED_HEIGHT = 0.10     # success: object bottom this far above the table top
ARM_PLANNING_TIME = 0.5  # simulated seconds charged for planning an arm motion
REPOSITION_TIME = 5.0    # simulated seconds charged after a failed grasp (the paper's cost)
CLOSE_TIME = 0.25        # s for the fingers to close (or open)
HOLD_TIME = 0.25         # s the lifted object is held before the grasp is judged
PLACE_CLEARANCE = 0.015  # object bottom above the table top at the end of the planned descent
SET_DOWN_STEP = 0.0025   # m: the guarded set-down lowers the hand in steps this long
SET_DOWN_SPEED = 0.05    # m/s of the guarded set-down
SET_DOWN_DEPTH = 0.01    # m: how far below the planned release the set-down may go
PRE_PLACE_HEIGHT = 0.10  # the placing descent starts this far above the release pose
RETREAT = 0.08           # the hand backs off this far along its approach after releasing
PLACE_TOLERANCE = 0.05   # m: a placed object farther than this from the target is misplaced
ON_TABLE_TOLERANCE = 0.01  # m: a placed object's bottom within this of the table top is on it
UPRIGHT_TOLERANCE = 0.3  # rad: a placed object tilted more than this has fallen
UNCHANGED_CONFIG = 0.02  # rad: an arm this close to its stow target is not moved
PLACE_YAWS = (0.0, 0.3, -0.3, 0.6, -0.6, 1.0, -1.0)
"""Turns (rad) of the placed object about the vertical from the target's yaw, in the order they
are tried, as a place planner's set of placements would: a put-down is judged by where the
object stands, not by its yaw, and where the arm cannot set it down at the target's yaw without
the held object meeting its own arm, another turn often can."""


def planner(world: "World", arm: str) -> Connect:
    """The world's way to join two configurations of `arm` when a straight path collides:
    RRT-Connect in the planning scene, seeded from the world's planning stream."""
    def connect(q0: np.ndarray, q1: np.ndarray, ignore: frozenset) -> list[np.ndarray] | None:
        seed = int(world.planning_rng.integers(1, 2**31 - 1))
        return joint_paths.plan(world.planning_scene, arm, q0, q1, seed, ignore)
    return connect


def _check_args(world: "World", name: str, arm: str) -> None:
    arms = world.robot.description.arm_names
    if arm not in arms:
        raise ValueError(f"unknown arm {arm!r} (arms: {', '.join(arms)})")
    if name not in world.objects:
        raise ValueError(f"unknown object {name!r} (objects: {', '.join(world.objects)})")


def restore_scene(world: "World") -> None:
    """Put the robot's beliefs back into the planning scene after a check."""
    _sync_planning(world, {})


def _sync_planning(world: "World", overrides: dict[str, Pose2D]) -> None:
    """Put the robot's beliefs into the planning scene, the object poses in `overrides` replaced."""
    configs = {arm: scene.arm_config(world.client, world.robot, arm) for arm in world.robot.description.arm_names}
    world.planning_scene.sync(world.beliefs.robot, configs, _believed_poses(world, overrides), dict(world.held))


def _believed_poses(world: "World", overrides: dict[str, Pose2D]) -> dict[str, tuple[float, float, float, float] | None]:
    """Every believed object pose (x, y, z, yaw), those in `overrides` replaced."""
    beliefs: dict[str, tuple[float, float, float, float] | None] = {}
    for name in world.objects:
        pose = overrides.get(name) or (world.beliefs[name].mean if name in world.beliefs else None)
        if pose is not None:
            beliefs[name] = (pose[0], pose[1], world.standing_height(name, pose[0], pose[1]), pose[2])
    return beliefs


def pick_up(world: "World", name: str, arm: str, believed_pose: Pose2D | None = None,
            grasp: str = "side") -> Outcome:
    """Grasp object `name` by its handle with `arm` and lift it; plans on the believed pose."""
    _check_args(world, name, arm)
    if grasp not in grasping.GRASPS:
        raise ValueError(f"unknown grasp {grasp!r} (grasps: {', '.join(grasping.GRASPS)})")
    op = Operation(world, "pick-up", (name, arm))
    if believed_pose is None and name in world.beliefs:
        believed_pose = world.beliefs[name].mean
    if believed_pose is None:
        return op.fail("unknown-pose")
    if arm in world.held:
        return op.fail("hand-occupied")
    collisions = motion.CollisionLog(world)
    if collisions.add(motion.base_collisions(world)):
        world.clock.advance(REPOSITION_TIME)
        return op.fail("collision")
    _sync_planning(world, {name: believed_pose})
    plan = grasping.plan_pick(world.planning_scene, arm,
                              scene.mount_transform(world.beliefs.robot, arm, world.robot.description),
                              world.commanded[arm], name, believed_pose,
                              world.standing_height(name, *believed_pose[:2]),
                              planned=planner(world, arm))
    world.clock.advance(ARM_PLANNING_TIME)
    if not plan.ok:
        world.clock.advance(REPOSITION_TIME)
        return op.fail(plan.reason)
    return _execute_pick(world, op, name, arm, plan, collisions)


def can_pick_from(world: "World", name: str, arm: str, base_pose: Pose2D,
                  believed_pose: Pose2D | None = None) -> bool:
    """Whether, standing at `base_pose`, the arm could grasp object `name` believed at
    `believed_pose` (default: its belief): some grasp's key configuration and its Cartesian
    approach and lift are free of the believed world (tables, walls, the objects not held) and
    the motion planner joins the arm's idle configuration to it, as `pick_up` would plan it;
    the other arms stand idle (their carry poses are not checked). Nothing moves, no time
    passes, and the world's random streams are left alone."""
    _check_args(world, name, arm)
    if believed_pose is None and name in world.beliefs:
        believed_pose = world.beliefs[name].mean
    if believed_pose is None or arm in world.held:
        return False
    robot = world.robot.description
    idle = check_scene(world, base_pose, {name: believed_pose})
    try:
        plan = grasping.plan_pick(world.planning_scene, arm, scene.mount_transform(base_pose, arm, robot),
                                  idle[arm], name, believed_pose,
                                  world.standing_height(name, *believed_pose[:2]),
                                  planned=_check_planner(world, arm))
    finally:
        restore_scene(world)
    return plan.ok


def check_scene(world: "World", base: Pose2D, overrides: dict[str, Pose2D],
                holding: tuple[str, ...] = (), configs: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Set the planning scene of a check: the base at `base`, every arm idle and empty but those
    `holding` (as they are, or in `configs`, with their objects), the objects not carried where
    they are believed (those in `overrides` there instead). The arms' configurations set; a
    check restores the scene with `restore_scene`."""
    robot = world.robot.description
    given = configs or {}
    configs = {a: np.array(robot.arm(a).idle, float) for a in robot.arm_names}
    held = {a: world.held[a] for a in holding if a in world.held}
    for a in holding:
        configs[a] = given.get(a, world.commanded[a])
    carried = {h.name for h in world.held.values()}
    beliefs = {n: b for n, b in _believed_poses(world, overrides).items() if n not in carried}
    world.planning_scene.sync(tuple(base), configs, beliefs, held)  # type: ignore[arg-type]
    return configs


CHECK_SEED = 1
"""Seeds the motion planner of `can_pick_from` and `can_put_down_from`, which leave the world's
planning stream alone."""


def _check_planner(world: "World", arm: str) -> Connect:
    """The motion planner of a check: `planner`'s, seeded by CHECK_SEED."""
    def connect(q0: np.ndarray, q1: np.ndarray, ignore: frozenset) -> list[np.ndarray] | None:
        return joint_paths.plan(world.planning_scene, arm, q0, q1, CHECK_SEED, ignore)
    return connect


def _execute_pick(world: "World", op: Operation, name: str, arm: str, plan: grasping.ArmPlan,
                  collisions: motion.CollisionLog) -> Outcome:
    fingers_only = motion.Allowance(arm, name)
    whole_hand = motion.Allowance(arm, name, whole_arm=True)
    executed: list[np.ndarray] = [world.commanded[arm].copy()]
    in_hand = False
    ok = motion.transit(world, arm, plan.transit, fingers_only, collisions)
    executed += plan.transit
    if ok:
        ok = motion.move_arm(world, arm, plan.main, motion.CARTESIAN_SPEED, fingers_only, collisions)
        executed += plan.main
    if ok:
        world.command_gripper(arm, closed=True)
        ok = motion.wait(world, CLOSE_TIME, whole_hand, collisions)
        in_hand = motion.fingers_touch(world, arm, name)
        if in_hand:
            world.log.record("object-in-hand", object=name, arm=arm)
    if ok:
        ok = motion.move_arm(world, arm, plan.post, motion.CARTESIAN_SPEED, whole_hand, collisions)
        ok = ok and motion.wait(world, HOLD_TIME, whole_hand, collisions)
    height = world.object_height_above_table(name)
    if height > LIFTED_HEIGHT and motion.fingers_touch(world, arm, name):
        held = Held(name, invert(tcp_transform(world, arm)) @ object_transform(world, name))
        world.hold(arm, held)
        world.log.record("object-lifted", object=name, arm=arm, height=round(height, 4))
        return op.succeed(height=height)
    reason = "collision" if collisions.any else ("slipped" if in_hand else "missed")
    _back_out(world, arm, executed, collisions, dropped=name if in_hand else None)
    world.clock.advance(REPOSITION_TIME)
    return op.fail(reason, height=height)


def _back_out(world: "World", arm: str, executed: list[np.ndarray],
              collisions: motion.CollisionLog, dropped: str | None) -> None:
    """Open the hand and retrace the executed configurations back to the arm's idle pose."""
    world.command_gripper(arm, closed=False)
    allow = motion.Allowance(arm, dropped or "", whole_arm=True)
    motion.wait(world, CLOSE_TIME, allow, collisions)
    if dropped is not None:
        world.log.record("object-dropped", object=dropped, arm=arm)
    current = scene.arm_config(world.client, world.robot, arm)
    world.command_arm(arm, current)  # where it is: the motion back starts from there
    path = [q for q in reversed(executed[:-1])] + [np.array(world.robot.description.arm(arm).idle)]
    motion.transit(world, arm, path, allow, collisions, stop_on_collision=False, physical=True)


def put_down(world: "World", name: str, arm: str, target: Pose2D) -> Outcome:
    """Place the object held in `arm` upright at `target` (x, y, yaw) on a table, then retreat."""
    _check_args(world, name, arm)
    op = Operation(world, "put-down", (name, arm, *target))
    held = world.held.get(arm)
    if held is None or held.name != name:
        return op.fail("not-holding")
    table = world.table_under(target[0], target[1])
    if table is None:
        return op.fail("not-on-table")
    _sync_planning(world, {})
    placements = _placements(target)
    tasks = [_place_task(held, placed, table.height) for placed in placements]
    plan = _plan_place(world, arm, held, tasks)
    world.clock.advance(ARM_PLANNING_TIME)
    if not plan.ok:
        return op.fail(plan.reason)
    placed = next(p for p, task in zip(placements, tasks) if task is plan.task)
    return _execute_place(world, op, name, arm, plan, placed, table.name)


def _placements(target: Pose2D) -> list[Pose2D]:
    """The object poses a put-down at `target` tries, in order (PLACE_YAWS)."""
    return [(target[0], target[1], target[2] + turn) for turn in PLACE_YAWS]


def can_put_down_from(world: "World", name: str, arm: str, base_pose: Pose2D, target: Pose2D) -> bool:
    """Whether, standing at `base_pose`, the arm holding object `name` could set it down at
    `target` (x, y, yaw) on a table: some placement's descent, release and retreat are free of
    the believed world and the motion planner joins the arm's configuration to it and back to
    idle, as `put_down` would plan it; the other arms stand idle, holding nothing. Nothing
    moves, no time passes, and the world's random streams are left alone."""
    _check_args(world, name, arm)
    held = world.held.get(arm)
    table = world.table_under(target[0], target[1])
    if held is None or held.name != name or table is None:
        return False
    configs = check_scene(world, base_pose, {}, holding=(arm,))
    try:
        tasks = [_place_task(held, placed, table.height) for placed in _placements(target)]
        plan = _plan_place(world, arm, held, tasks, base_pose, configs[arm], _check_planner(world, arm))
    finally:
        restore_scene(world)
    return plan.ok


def _place_task(held: Held, placed: Pose2D, height: float) -> grasping.CartesianTask:
    """The TCP frames that set the held object down at `placed` (x, y, yaw) on a table top at
    `height`: a descent of PRE_PLACE_HEIGHT to PLACE_CLEARANCE above it, then the retreat."""
    key = planar_transform(placed, height + PLACE_CLEARANCE) @ invert(held.tcp_to_object)
    main = []
    for k in range(grasping.APPROACH_WAYPOINTS + 1):
        t = key.copy()
        t[2, 3] += PRE_PLACE_HEIGHT * (1 - k / grasping.APPROACH_WAYPOINTS)
        main.append(t)
    post = []
    for k in range(1, 5):
        t = key.copy()
        t[:3, 3] -= key[:3, 2] * RETREAT * k / 4
        post.append(t)
    return grasping.CartesianTask(main, post, ignore_post=frozenset({held.name}))


def _plan_place(world: "World", arm: str, held: Held, tasks: list[grasping.CartesianTask],
                base: Pose2D | None = None, start: np.ndarray | None = None,
                connect: Connect | None = None) -> grasping.ArmPlan:
    """Plan one of the placing tasks from the believed base pose (or `base`), the arm's
    configuration (or `start`), with the world's motion planner (or `connect`)."""
    planning = world.planning_scene

    def release() -> None:
        planning.held.pop(arm, None)

    def regrasp() -> None:
        planning.held[arm] = held

    mount = scene.mount_transform(world.beliefs.robot if base is None else base, arm, world.robot.description)
    return grasping.plan_cartesian(planning, arm, mount, world.commanded[arm] if start is None else start, tasks,
                                   rest=np.array(world.robot.description.arm(arm).idle),
                                   before_post=release, after_post=regrasp,
                                   planned=planner(world, arm) if connect is None else connect)


def _execute_place(world: "World", op: Operation, name: str, arm: str, plan: grasping.ArmPlan,
                   target: Pose2D, table: str) -> Outcome:
    collisions = motion.CollisionLog(world)
    holding = motion.Allowance(arm, name, whole_arm=True)
    height = world.table_height(table)
    ok = motion.transit(world, arm, plan.transit, holding, collisions)
    ok = ok and motion.move_arm(world, arm, plan.main, motion.CARTESIAN_SPEED, holding, collisions)
    ok = ok and _set_down(world, arm, name, table, holding, collisions)
    released_at = world.object_pose(name)[2] - height
    world.command_gripper(arm, closed=False)
    motion.wait(world, CLOSE_TIME, holding, collisions)
    world.release(arm)
    world.log.record("object-released", object=name, arm=arm, height=round(released_at, 4))
    ok = motion.move_arm(world, arm, plan.post, motion.CARTESIAN_SPEED, holding, collisions) and ok
    ok = motion.transit(world, arm, plan.out, holding, collisions) and ok
    _believe_placed(world, name, target)
    x, y, z, yaw = world.object_pose(name)
    error = math.hypot(x - target[0], y - target[1])
    upright = scene.is_upright(world.client, world.objects[name], UPRIGHT_TOLERANCE)
    on_table = abs(z - height) < ON_TABLE_TOLERANCE
    if upright and on_table and error < PLACE_TOLERANCE and ok:
        return op.succeed(error=error)
    reason = "collision" if collisions.any else ("fell" if not upright else "misplaced")
    return op.fail(reason, error=error)


def _set_down(world: "World", arm: str, name: str, table: str, allow: motion.Allowance,
              collisions: motion.CollisionLog) -> bool:
    """Lower the held object from the end of the planned descent until it stands on the table
    (a guarded move, as a robot sets an object down by feel), at most SET_DOWN_DEPTH below the
    planned release; False on a collision."""
    model = kin.arm_kinematics(world.robot.description.arm(arm))
    q = world.commanded[arm]
    start = kin.fk(model, q[None])[0]
    table_body = world.static_bodies()[table]
    for k in range(1, round((PLACE_CLEARANCE + SET_DOWN_DEPTH) / SET_DOWN_STEP) + 1):
        if world.touching(name, table_body):
            break
        target = start.copy()
        target[2, 3] -= SET_DOWN_STEP * k
        solutions = kin.solve_ik(model, target, q[None])
        if not len(solutions):
            break
        speed = float(np.abs(solutions[0] - q).max()) * SET_DOWN_SPEED / SET_DOWN_STEP
        q = solutions[0]
        if not motion.move_arm(world, arm, [q], max(speed, 1e-3), allow, collisions):
            return False
    return True


def _believe_placed(world: "World", name: str, target: Pose2D) -> None:
    """After letting go, the robot believes the object is where it put it (in its own frame,
    so with the uncertainty of its believed pose); no perception from this stand has seen it
    there."""
    c, s = math.cos(world.beliefs.robot[2]), math.sin(world.beliefs.robot[2])
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    cov = rot @ np.array(world.beliefs.robot_cov) @ rot.T
    cov = tuple(tuple(float(v) for v in row) for row in cov)
    world.beliefs.update(name, Belief(name, tuple(target), cov))  # type: ignore[arg-type]


def _carry_config(world: "World", arm: str) -> tuple[np.ndarray, list[np.ndarray]] | None:
    """A collision-free configuration holding the hand (same orientation) at the arm's carry
    position and the way there, or None (`_carry_candidates` in order, straight paths first)."""
    current = world.commanded[arm]
    free = _carry_candidates(world, arm)
    for q in free:
        path = joint_paths.straight(world.planning_scene, arm, current, q)
        if path is not None:
            return q, path
    connect = planner(world, arm)
    for q in free[:grasping.MAX_PLANNED_CANDIDATES]:
        path = connect(current, q, frozenset())
        if path is not None:
            return q, path
    return None


def _carry_candidates(world: "World", arm: str) -> list[np.ndarray]:
    """The collision-free configurations holding the hand (same orientation) at the arm's carry
    position, in the planning scene as it is: those that keep the most room (to the centimetre)
    between the arm with what it holds and the other arm first, so that the other arm can still
    work; the nearest of them first."""
    described = world.robot.description.arm(arm)
    model = kin.arm_kinematics(described)
    current = world.commanded[arm]
    target = kin.fk(model, current)[0]
    mx, my, mz = described.mount
    cx, cy, cz = described.carry
    target[:3, 3] = (cx - mx, cy - my, cz - mz)
    solutions = kin.unique_configs(kin.solve_ik(model, target, grasping.ik_starts(described, target, current)))
    free = [q for q in solutions if not world.planning_scene.collides(arm, q)]
    room = [round(world.planning_scene.clearance(arm, q), 2) for q in free]
    order = sorted(range(len(free)), key=lambda i: (-room[i], float(np.abs(free[i] - current).max())))
    return [free[i] for i in order]


def carried_configs(world: "World") -> dict[str, np.ndarray]:
    """The configurations the arms that hold something would drive in (`stow_arms`' carry
    configurations, where a straight path leads there; else as they are), nothing moved."""
    if not world.held:
        return {}
    _sync_planning(world, {})
    out = {}
    for arm in world.held:
        current = world.commanded[arm]
        out[arm] = next((q for q in _carry_candidates(world, arm)
                         if joint_paths.straight(world.planning_scene, arm, current, q) is not None), current)
    return out


def stow_arms(world: "World", collisions: motion.CollisionLog) -> None:
    """Before driving: tuck free arms, pull arms that hold something back to the carry pose."""
    _sync_planning(world, {})
    for arm in world.robot.description.arm_names:
        current = world.commanded[arm]
        if arm in world.held:
            found = _carry_config(world, arm)
            allow = motion.Allowance(arm, world.held[arm].name, whole_arm=True)
        else:
            target = np.array(world.robot.description.arm(arm).idle)
            allow = motion.Allowance()
            found = None
            if np.abs(target - current).max() >= UNCHANGED_CONFIG:
                path = planner(world, arm)(current, target, frozenset())
                found = (target, path) if path is not None else None
        if found is not None and np.abs(found[0] - current).max() >= UNCHANGED_CONFIG:
            motion.transit(world, arm, found[1], allow, collisions, stop_on_collision=False)
        world.planning_scene.set_config(arm, world.commanded[arm])  # not a configuration tried
