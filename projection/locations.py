"""Base locations relative to table edges: the paper's relative feature space and FIXED strategy.

Edge frame (the paper's F_GSM, appendix C): origin where the normal from the object to its
nearest table edge meets the edge; x axis along the inward normal (into the table), y axis along
the edge (x rotated by +90°). In it:
- the object is at (Δx_obj, 0): Δx_obj > 0 is its distance from the edge;
- Δψ_obj is the handle direction relative to the outward normal (0: handle pointing at a robot
  standing in front of the edge; positive: turned towards the robot's right);
- the robot base is at (Δx_rob, Δy_rob), Δx_rob < 0 in front of the table, always facing it
  (base yaw = the frame's yaw).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from projection.geometry import Pose2D, compose, relative, wrap_angle
from projection.specs import ROBOT_RADIUS, TableSpec, WorldSpec
from projection.specs import _closest_on_segment  # noqa: PLC2701 (shared geometry helper)

if TYPE_CHECKING:
    from projection.robots import Arm

REACH_FRACTION = 0.5
OUTWARD_BEARING = 0.65
"""FIXED puts the object's foot on the edge REACH_FRACTION of the arm's reach from its
shoulder, turned OUTWARD_BEARING rad (from straight ahead) towards the arm's side of the base;
for two-panda's arms that is (-0.45, ±0.45) m, inside the success region measured for them at
Δψ=0."""

FIXED_GRID = 0.01
"""FIXED's offset is rounded to this grid (m)."""

EDGE_MARGIN = 0.03
"""FIXED keeps the base this far (m) from every table beyond its radius."""

MIN_EDGE_CLEARANCE = ROBOT_RADIUS + EDGE_MARGIN
"""FIXED never puts the default robot's base centre closer than this to a table (its radius
plus EDGE_MARGIN; another robot's radius plus EDGE_MARGIN)."""


@dataclass(frozen=True)
class Edge:
    """The nearest table edge to a point: the segment, the foot of the normal, the inward yaw."""

    table: str
    start: tuple[float, float]
    end: tuple[float, float]
    foot: tuple[float, float]
    inward_yaw: float
    distance: float

    @property
    def frame(self) -> Pose2D:
        """The edge frame: origin at the foot point, x into the table."""
        return (self.foot[0], self.foot[1], self.inward_yaw)


def nearest_edge(table: TableSpec, x: float, y: float) -> Edge:
    """The outer-boundary segment of `table` nearest to the world point (x, y)."""
    return edges_near(table, x, y)[0]


def edges_near(table: TableSpec, x: float, y: float, reach: float = math.inf) -> list[Edge]:
    """The outer-boundary segments of `table` within `reach` of the world point (x, y), each as
    the Edge the point sees (foot of its normal), nearest first (at least the nearest one)."""
    px, py, _ = relative(table.pose, (x, y, 0.0))
    found = []
    for seg in table.boundary_segments():
        qx, qy = _closest_on_segment(px, py, seg)
        found.append((math.hypot(px - qx, py - qy), seg, (qx, qy)))
    found.sort(key=lambda f: f[0])
    to_world = lambda u, v: compose(table.pose, (u, v, 0.0))[:2]  # noqa: E731
    edges = []
    for d, seg, (qx, qy) in found:
        if edges and d > reach:
            break
        # Segments run counter-clockwise, so the table is on their left: inward = direction + 90°.
        inward = math.atan2(seg[3] - seg[1], seg[2] - seg[0]) + math.pi / 2
        edges.append(Edge(table.name, to_world(seg[0], seg[1]), to_world(seg[2], seg[3]), to_world(qx, qy),
                          wrap_angle(inward + table.yaw), d))
    return edges


def object_features(edge: Edge, object_pose: Pose2D) -> tuple[float, float]:
    """(Δx_obj, Δψ_obj) of an object pose in an edge frame."""
    rel = relative(edge.frame, object_pose)
    handle = rel[2] + math.pi / 2          # the mug's handle points along its +y
    return (rel[0], wrap_angle(handle - math.pi))


def object_pose_from_features(edge: Edge, dx_obj: float, dpsi_obj: float,
                              along: float = 0.0) -> Pose2D:
    """World pose of an object at (Δx_obj, Δψ_obj), `along` metres along the edge from the foot."""
    yaw = math.pi + dpsi_obj - math.pi / 2
    return compose(edge.frame, (dx_obj, along, yaw))


def base_features(edge: Edge, base_pose: Pose2D) -> tuple[float, float]:
    """(Δx_rob, Δy_rob) of a base pose in an edge frame."""
    rel = relative(edge.frame, base_pose)
    return (rel[0], rel[1])


def base_pose_from_features(edge: Edge, dx_rob: float, dy_rob: float) -> Pose2D:
    """The world base pose at (Δx_rob, Δy_rob), facing the edge."""
    return compose(edge.frame, (dx_rob, dy_rob, 0.0))


def fixed_offset(arm: "Arm") -> tuple[float, float]:
    """The FIXED offset (Δx_rob, Δy_rob) of the base from the object's foot on its edge, for an
    arm (its description): from the arm's mount and reach. An arm on the base's right (mount
    y < 0) has the object out to its right, so the base stands at +Δy (mirrored for the left);
    an arm on the centre line has it straight ahead."""
    from projection.arm.kinematics import arm_kinematics

    model = arm_kinematics(arm)
    side = 0.0 if abs(arm.mount[1]) < 1e-9 else math.copysign(1.0, arm.mount[1])
    bearing = side * OUTWARD_BEARING
    reach = REACH_FRACTION * model.reach
    x = arm.mount[0] + model.shoulder[0] + reach * math.cos(bearing)
    y = arm.mount[1] + model.shoulder[1] + reach * math.sin(bearing)
    return (_on_grid(-x), _on_grid(-y))


def _on_grid(v: float) -> float:
    return round(round(v / FIXED_GRID) * FIXED_GRID, 6) + 0.0


def fixed_base_pose(spec: WorldSpec, object_pose: Pose2D, arm: str, table: str | None = None,
                    offset: tuple[float, float] | None = None) -> Pose2D:
    """The FIXED strategy: a fixed offset from the (perceived) object, facing its nearest edge.

    The base is pushed back along the normal until it keeps its radius plus EDGE_MARGIN from
    every table.
    """

    robot = spec.robot_description
    if arm not in robot.arm_names:
        raise ValueError(f"unknown arm {arm!r} (arms: {', '.join(robot.arm_names)})")
    tables = spec.tables if table is None else (spec.table(table),)
    edge = min((nearest_edge(t, object_pose[0], object_pose[1]) for t in tables),
               key=lambda e: e.distance)
    dx, dy = offset or fixed_offset(robot.arm(arm))
    clearance = robot.radius + EDGE_MARGIN
    dx = min(dx, -clearance)
    pose = base_pose_from_features(edge, dx, dy)
    for _ in range(100):
        if min(t.distance(pose[0], pose[1]) for t in spec.obstacles()) >= clearance:
            return pose
        dx -= 0.02
        pose = base_pose_from_features(edge, dx, dy)
    raise ValueError(f"no FIXED base pose clear of the tables for object at {object_pose[:2]}")
