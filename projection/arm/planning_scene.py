"""The robot's planning scene: a kinematic copy of the world as the robot believes it to be.

Motion planning must use the robot's beliefs, not the simulator's truth: the robot stands where
it thinks it stands and the objects are where it perceived them. The planning scene is a second
pybullet DIRECT client owned by the World (never stepped), holding the map's tables, the robot,
and static copies of the objects at their believed poses, used only for collision queries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from projection.bullet import connect_direct, pybullet as p

from projection import scene
from projection.geometry import Pose2D, quat_from_matrix
from projection.specs import WorldSpec

FAR_AWAY = (50.0, 50.0, -10.0)
"""Where objects the robot has no belief about are parked in the planning scene."""


@dataclass(frozen=True)
class Held:
    """An object in a hand: its name and its pose in the TCP frame (4x4)."""

    name: str
    tcp_to_object: np.ndarray


class PlanningScene:
    """Collision queries for arm configurations against the robot's belief of the world."""

    def __init__(self, spec: WorldSpec, margin: float = 0.005) -> None:
        self.margin = margin
        self.client = connect_direct()
        self.static = {t.name: scene.build_table(self.client, t, visual=False) for t in spec.obstacles()}
        self.objects = {o.name: scene.build_mug(self.client, o, FAR_AWAY[2], static=True)
                        for o in spec.objects}
        self.robot = scene.build_robot(self.client, spec.robot.pose, visual=False, base_height=0.49,
                                       robot=spec.robot_description)
        self.held: dict[str, Held] = {}
        self._aabb_cache: dict[int, scene.Box] = {}  # static bodies and objects, until the next sync
        self._arm_boxes: dict[int, scene.Box] = {}   # arms, until they move
        self.stats = {"straight": 0, "planned": 0, "no-path": 0, "guard": 0, "planner_checks": 0}

    def close(self) -> None:
        """Disconnect the planning client."""
        if self.client >= 0:
            p.disconnect(self.client)
            self.client = -1

    def sync(self, base_belief: Pose2D, configs: dict[str, np.ndarray],
             object_beliefs: dict[str, tuple[float, float, float, float] | None],
             held: dict[str, Held]) -> None:
        """Set the believed robot pose, the arm configurations and the believed object poses."""
        scene.place_robot(self.client, self.robot, base_belief)
        for arm, q in configs.items():
            fingers = 0.0 if arm in held else self.robot.description.arm(arm).gripper.open
            scene.set_arm_config(self.client, self.robot, arm, q, fingers)
        self.held = dict(held)
        held_names = {h.name for h in held.values()}
        for name, body in self.objects.items():
            pose = object_beliefs.get(name)
            if pose is None or name in held_names:
                scene.set_frame_pose(self.client, body, FAR_AWAY, (0, 0, 0, 1))
            else:
                x, y, z, yaw = pose
                scene.set_frame_pose(self.client, body, (x, y, z), (0, 0, np.sin(yaw / 2), np.cos(yaw / 2)))
        self._aabb_cache.clear()
        self._arm_boxes.clear()
        for arm in held:
            self._move_held(arm)

    def set_config(self, arm: str, q: np.ndarray) -> None:
        """Put one arm (and what it holds) into configuration q."""
        body = self.robot.arms[arm]
        p.resetJointStatesMultiDof(body, list(self.robot.indices[arm].joints), [[float(v)] for v in q],
                                   physicsClientId=self.client)
        self._arm_boxes.pop(body, None)
        if arm in self.held:
            self._move_held(arm)

    def _move_held(self, arm: str) -> None:
        held = self.held[arm]
        tcp = self.tcp_transform(arm)
        t = tcp @ held.tcp_to_object
        scene.set_frame_pose(self.client, self.objects[held.name], tuple(t[:3, 3]),
                             quat_from_matrix(t[:3, :3]))

    def tcp_transform(self, arm: str) -> np.ndarray:
        """World transform (4x4) of an arm's TCP in its current planning configuration."""
        return scene.tcp_transform(self.client, self.robot, arm)

    def _aabb(self, body: int) -> scene.Box:
        if body not in self._aabb_cache:
            self._aabb_cache[body] = scene.body_box(self.client, body)
        return self._aabb_cache[body]

    def _arm_aabb(self, body: int) -> scene.Box:
        """The box around an arm's links (not link0, which stands on the base)."""
        if body not in self._arm_boxes:
            self._arm_boxes[body] = scene.body_box(self.client, body, first_link=1)
        return self._arm_boxes[body]

    def collides(self, arm: str, q: np.ndarray, ignore: frozenset[str] = frozenset()) -> bool:
        """Whether arm at q (or what it holds) comes within the margin of anything but the
        objects in `ignore` (a held object may touch its own hand, not the rest of its arm)."""
        self.set_config(arm, q)
        body = self.robot.arms[arm]
        box = self._arm_aabb(body)
        movers = [body]
        if arm in self.held:
            held_body = self.objects[self.held[arm].name]
            movers.append(held_body)
            box = scene.union_box((box, p.getAABB(held_body, -1, physicsClientId=self.client)))
            ignore = ignore | {self.held[arm].name}
            if scene.arm_link_points(self.client, held_body, body, self.robot.indices[arm].links, self.margin):
                return True
        arms = self.robot.arms.values()
        for other in self._obstacles(arm, ignore):
            other_box = self._arm_aabb(other) if other in arms else self._aabb(other)
            if not scene.boxes_overlap(box, other_box, self.margin):
                continue
            for mover in movers:
                if p.getClosestPoints(mover, other, self.margin, physicsClientId=self.client):
                    return True
        return False

    def clearance(self, arm: str, q: np.ndarray, limit: float = 0.3) -> float:
        """The distance (m, at most `limit`) between arm at q with what it holds and the other
        arm with what that holds."""
        self.set_config(arm, q)
        mine, theirs = [], []
        for a, body in self.robot.arms.items():
            side = mine if a == arm else theirs
            side.append(body)
            if a in self.held:
                side.append(self.objects[self.held[a].name])
        return min([limit] + [cp[8] for m in mine for t in theirs
                              for cp in p.getClosestPoints(m, t, limit, physicsClientId=self.client)])

    def _obstacles(self, arm: str, ignore: frozenset[str]) -> list[int]:
        others = list(self.static.values())
        others += [b for n, b in self.objects.items() if n not in ignore]
        others += [b for a, b in self.robot.arms.items() if a != arm]
        others.append(self.robot.base)
        return others

    def path_collides(self, arm: str, q0: np.ndarray, q1: np.ndarray, step: float = 0.04,
                      ignore: frozenset[str] = frozenset()) -> bool:
        """Whether the straight joint-space segment q0 → q1 collides, checked every `step` rad.

        The end point q1 is checked; q0 is assumed checked already. Samples are visited in
        bisection order so that a collision is usually found after few checks.
        """
        n = max(1, int(np.ceil(np.abs(q1 - q0).max() / step)))
        for k in _bisection_order(n):
            if self.collides(arm, q0 + (q1 - q0) * (k / n), ignore):
                return True
        return False


def _bisection_order(n: int) -> list[int]:
    """1..n with n first, then midpoints of ever finer halvings."""
    order, seen = [n], {0, n}
    intervals = [(0, n)]
    while intervals:
        nxt = []
        for a, b in intervals:
            if b - a < 2:
                continue
            m = (a + b) // 2
            if m not in seen:
                seen.add(m)
                order.append(m)
            nxt += [(a, m), (m, b)]
        intervals = nxt
    return order
