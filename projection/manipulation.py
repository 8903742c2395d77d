"""Pick-up and put-down process modules: plan on beliefs, execute in the physics.

Pick-up: side grasp of the handle (pre-grasp, approach, close, lift 15 cm, hold); it succeeds
iff the object's bottom is more than 10 cm above the table top at the end. A failed pick-up
opens the hand, backs the arm out along the way it came, and costs a reposition.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from projection import grasping, kinematics as kin, motion, scene
from projection.geometry import Pose2D, invert, planar_transform
from projection.motion import object_transform, tcp_transform
from projection.planning import Held
from projection.outcome import Outcome

if TYPE_CHECKING:
    from projection.world import World

LIFTED_HEIGHT = 0.10     # success: object bottom this far above the table top
ARM_PLANNING_TIME = 0.5  # simulated seconds charged for planning an arm motion
REPOSITION_TIME = 5.0    # simulated seconds charged after a failed grasp (the paper's cost)
CLOSE_TIME = 0.25
HOLD_TIME = 0.25
PLACE_CLEARANCE = 0.015  # object bottom above the table top when released
PRE_PLACE_HEIGHT = 0.10
RETREAT = 0.08


def _check_args(world: "World", name: str, arm: str) -> None:
    if arm not in scene.ARMS:
        raise ValueError(f"unknown arm {arm!r} (arms: {', '.join(scene.ARMS)})")
    if name not in world.objects:
        raise ValueError(f"unknown object {name!r} (objects: {', '.join(world.objects)})")


def _finish(world: "World", op: tuple[str, tuple], start: float, success: bool, reason: str = "",
            **details: object) -> Outcome:
    """Log the end of operation `op` (name, args) and build its Outcome."""
    world.record_moved_objects()
    world.record("operation", name=op[0], status="succeeded" if success else "failed",
                 reason=reason, args=op[1])
    return Outcome(success, reason, world.time - start, details=details)


def _sync_planning(world: "World", overrides: dict[str, Pose2D]) -> None:
    """Put the robot's beliefs into the planning scene."""
    beliefs: dict[str, tuple[float, float, float, float] | None] = {}
    for name in world.objects:
        pose = overrides.get(name) or (world.beliefs[name].mean if name in world.beliefs else None)
        if pose is not None:
            table = world.table_under(pose[0], pose[1])
            z = table.height if table else world.table_height(world.spec.object(name).table)
            beliefs[name] = (pose[0], pose[1], z, pose[2])
    configs = {arm: scene.arm_config(world.client, world.robot.arms[arm]) for arm in scene.ARMS}
    world.planning.sync(world.robot_belief, configs, beliefs, dict(world.held))


def _believed_table_height(world: "World", name: str, pose: Pose2D) -> float:
    table = world.table_under(pose[0], pose[1])
    return table.height if table else world.table_height(world.spec.object(name).table)


def pick_up(world: "World", name: str, arm: str, believed_pose: Pose2D | None = None,
            grasp: str = "side") -> Outcome:
    """Grasp object `name` by its handle with `arm` and lift it; plans on the believed pose."""
    _check_args(world, name, arm)
    if grasp not in grasping.GRASPS:
        raise ValueError(f"unknown grasp {grasp!r} (grasps: {', '.join(grasping.GRASPS)})")
    start = world.time
    op = ("pick-up", (name, arm))
    world.record("operation", name=op[0], status="started", reason="", args=op[1])
    if believed_pose is None and name in world.beliefs:
        believed_pose = world.beliefs[name].mean
    if believed_pose is None:
        return _finish(world, op, start, False, "unknown-pose")
    if arm in world.held:
        return _finish(world, op, start, False, "hand-occupied")
    collisions = motion.CollisionLog(world)
    if collisions.add(motion.base_collisions(world)):
        world.advance(REPOSITION_TIME)
        return _finish(world, op, start, False, "collision")
    _sync_planning(world, {name: believed_pose})
    plan = grasping.plan_pick(world.planning, arm, scene.mount_transform(world.robot_belief, arm),
                              world.commanded[arm], name, believed_pose,
                              _believed_table_height(world, name, believed_pose))
    world.advance(ARM_PLANNING_TIME)
    if not plan.ok:
        world.advance(REPOSITION_TIME)
        return _finish(world, op, start, False, plan.reason)
    return _execute_pick(world, op, name, arm, plan, collisions, start)


def _execute_pick(world: "World", op: tuple[str, tuple], name: str, arm: str, plan: grasping.ArmPlan,
                  collisions: motion.CollisionLog, start: float) -> Outcome:
    fingers_only = motion.Allowance(arm, name)
    whole_hand = motion.Allowance(arm, name, whole_arm=True)
    executed: list[np.ndarray] = [world.commanded[arm].copy()]
    in_hand = False
    ok = motion.move_arm(world, arm, plan.transit, motion.TRANSIT_SPEED, fingers_only, collisions)
    executed += plan.transit
    if ok:
        ok = motion.move_arm(world, arm, plan.main, motion.CARTESIAN_SPEED, fingers_only, collisions)
        executed += plan.main
    if ok:
        world.command_gripper(arm, closed=True)
        ok = motion.wait(world, CLOSE_TIME, whole_hand, collisions)
        in_hand = motion.fingers_touch(world, arm, name)
        if in_hand:
            world.record("object-in-hand", object=name, arm=arm)
    if ok:
        ok = motion.move_arm(world, arm, plan.post, motion.CARTESIAN_SPEED, whole_hand, collisions)
        ok = ok and motion.wait(world, HOLD_TIME, whole_hand, collisions)
    height = world.object_height_above_table(name)
    if height > LIFTED_HEIGHT and motion.fingers_touch(world, arm, name):
        held = Held(name, invert(tcp_transform(world, arm)) @ object_transform(world, name))
        world.held[arm] = held
        world.record("object-lifted", object=name, arm=arm, height=round(height, 4))
        return _finish(world, op, start, True, height=height)
    reason = "collision" if collisions.any else ("slipped" if in_hand else "missed")
    _back_out(world, arm, executed, collisions, dropped=name if in_hand else None)
    world.advance(REPOSITION_TIME)
    return _finish(world, op, start, False, reason, height=height)


def _back_out(world: "World", arm: str, executed: list[np.ndarray],
              collisions: motion.CollisionLog, dropped: str | None) -> None:
    """Open the hand and retrace the executed configurations back to the arm's idle pose."""
    world.command_gripper(arm, closed=False)
    allow = motion.Allowance(arm, dropped or "", whole_arm=True)
    motion.wait(world, CLOSE_TIME, allow, collisions)
    if dropped is not None:
        world.record("object-dropped", object=dropped, arm=arm)
    current = scene.arm_config(world.client, world.robot.arms[arm])
    world.commanded[arm] = current
    path = [q for q in reversed(executed[:-1])] + [np.array(scene.IDLE_POSES[arm])]
    motion.move_arm(world, arm, path, motion.TRANSIT_SPEED, allow, collisions,
                    stop_on_collision=False)


def put_down(world: "World", name: str, arm: str, target: Pose2D) -> Outcome:
    """Place the object held in `arm` upright at `target` (x, y, yaw) on a table, then retreat."""
    _check_args(world, name, arm)
    start = world.time
    op = ("put-down", (name, arm, *target))
    world.record("operation", name=op[0], status="started", reason="", args=op[1])
    held = world.held.get(arm)
    if held is None or held.name != name:
        return _finish(world, op, start, False, "not-holding")
    table = world.table_under(target[0], target[1])
    if table is None:
        return _finish(world, op, start, False, "not-on-table")
    _sync_planning(world, {})
    plan = _plan_place(world, arm, held, target, table.height)
    world.advance(ARM_PLANNING_TIME)
    if not plan.ok:
        return _finish(world, op, start, False, plan.reason)
    return _execute_place(world, op, name, arm, plan, target, table.height, start)


def _plan_place(world: "World", arm: str, held: Held, target: Pose2D,
                height: float) -> grasping.ArmPlan:
    obj = planar_transform(target, height + PLACE_CLEARANCE)
    key = obj @ invert(held.tcp_to_object)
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
    planning = world.planning
    task = grasping.CartesianTask(main, post, ignore_post=frozenset({held.name}))

    def release() -> None:
        planning.held.pop(arm, None)

    def regrasp() -> None:
        planning.held[arm] = held

    return grasping.plan_cartesian(planning, arm, scene.mount_transform(world.robot_belief, arm),
                                   world.commanded[arm], [task],
                                   rest=np.array(scene.IDLE_POSES[arm]),
                                   before_post=release, after_post=regrasp)


def _execute_place(world: "World", op: tuple[str, tuple], name: str, arm: str,
                   plan: grasping.ArmPlan, target: Pose2D,
                   height: float, start: float) -> Outcome:
    collisions = motion.CollisionLog(world)
    holding = motion.Allowance(arm, name, whole_arm=True)
    ok = motion.move_arm(world, arm, plan.transit, motion.TRANSIT_SPEED, holding, collisions)
    ok = ok and motion.move_arm(world, arm, plan.main, motion.CARTESIAN_SPEED, holding, collisions)
    world.command_gripper(arm, closed=False)
    motion.wait(world, CLOSE_TIME, holding, collisions)
    world.held.pop(arm, None)
    world.record("object-released", object=name, arm=arm)
    ok = motion.move_arm(world, arm, plan.post, motion.CARTESIAN_SPEED, holding, collisions) and ok
    ok = motion.move_arm(world, arm, plan.out, motion.TRANSIT_SPEED, holding, collisions) and ok
    x, y, z, yaw = world.object_pose(name)
    error = math.hypot(x - target[0], y - target[1])
    upright = scene.is_upright(world.client, world.objects[name])
    on_table = abs(z - height) < 0.01
    if upright and on_table and error < 0.05 and ok:
        return _finish(world, op, start, True, error=error)
    reason = "collision" if collisions.any else ("fell" if not upright else "misplaced")
    return _finish(world, op, start, False, reason, error=error)


def _carry_config(world: "World", arm: str) -> np.ndarray | None:
    """A collision-free configuration holding the hand (same orientation) at CARRY_TCP."""
    model = kin.panda_model()
    current = world.commanded[arm]
    target = kin.fk(model, current)[0]
    mx, my, mz = scene.ARM_MOUNTS[arm]
    cx, cy, cz = scene.CARRY_TCP[arm]
    target[:3, 3] = (cx - mx, cy - my, cz - mz)
    solutions = kin.unique_configs(kin.solve_ik(model, target, grasping.ik_starts(target, current)))
    for q in sorted(solutions, key=lambda s: float(np.abs(s - current).max())):
        if not world.planning.collides(arm, q) and not world.planning.path_collides(arm, current, q):
            return q
    return None


def stow_arms(world: "World", collisions: motion.CollisionLog) -> None:
    """Before driving: tuck free arms, pull arms that hold something back to the carry pose."""
    _sync_planning(world, {})
    for arm in scene.ARMS:
        current = world.commanded[arm]
        if arm in world.held:
            target = _carry_config(world, arm)
            allow = motion.Allowance(arm, world.held[arm].name, whole_arm=True)
        else:
            target = np.array(scene.IDLE_POSES[arm])
            allow = motion.Allowance()
            if np.abs(target - current).max() < 0.02 or world.planning.path_collides(arm, current, target):
                target = None
        if target is None or np.abs(target - current).max() < 0.02:
            continue
        motion.move_arm(world, arm, [target], motion.TRANSIT_SPEED, allow, collisions,
                        stop_on_collision=False)
        world.planning.set_config(arm, target)
