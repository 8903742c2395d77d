"""Plain descriptions of a kitchen world (tables, objects, robot, noise) and their validation.

These dataclasses need no physics; `projection.world.World` builds a simulation from them and
`projection.worldfile` fills them from s-expression world files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from projection.geometry import Pose2D, compose, relative
from projection.robots import DEFAULT_ROBOT

if TYPE_CHECKING:
    from projection.robots import Robot

Rect = tuple[float, float, float, float]
"""An axis-aligned rectangle (centre x, centre y, size x, size y) in a table's own frame."""

ROBOT_RADIUS = 0.3
"""Radius of the default robot's round base (m); its description says the same (a test checks).
The world's own robot's is `WorldSpec.robot_radius`."""

MUG_RADIUS = 0.041
MUG_HANDLE_REACH = 0.081
MUG_HEIGHT = 0.10

OBJECT_TYPES = ("cup", "mug")
"""Object types the world can build (both are the handled mug)."""

WORLD_LIMIT = 1000.0
"""Every coordinate of a world (table corners, wall ends, objects, the robot) lies within
±WORLD_LIMIT m of the origin."""

YAW_LIMIT = 100.0
"""Every yaw lies within ±YAW_LIMIT rad (larger values have lost their precision)."""

TABLE_SIDES = (0.1, 100.0)
"""Smallest and largest side of a table's rectangle (m)."""

TABLE_HEIGHTS = (0.3, 1.2)
"""Lowest and highest table top (m)."""

WALL_THICKNESSES = (0.01, 5.0)
WALL_HEIGHTS = (0.1, 10.0)
MIN_WALL_LENGTH = 0.05
"""Bounds of a wall's thickness and height (m) and its shortest length."""

NOISE_LIMITS = {"loc-std": (0.5, 0.5, math.pi), "pos-std": 0.5, "pos-std-per-m": 0.5,
                "yaw-std": math.pi, "yaw-std-per-m": math.pi, "max-range": 100.0}
"""Largest value of each noise setting (m, rad, per metre; world-file names); all are >= 0,
max-range > 0."""

OVERLAP_TOLERANCE = 1e-6
"""Tables may touch; overlapping by more than this (m) is an error."""


class SpecError(ValueError):
    """An impossible world: the message, and the name of the part it is about (its subject:
    a table, wall or object name, `robot` or `noise`; None for the world as a whole)."""

    def __init__(self, message: str, subject: str | None = None):
        super().__init__(message)
        self.subject = subject


@dataclass(frozen=True)
class TableSpec:
    """A table (a solid counter, floor to top): rectangular, or a union of rectangles (L-shaped)."""

    name: str
    x: float
    y: float
    yaw: float = 0.0
    size: tuple[float, float] = (1.2, 0.8)
    height: float = 0.75
    extra_rects: tuple[Rect, ...] = ()

    @classmethod
    def l_shaped(cls, name: str, x: float, y: float, yaw: float = 0.0, length_x: float = 2.0,
                 length_y: float = 1.6, depth: float = 0.7, height: float = 0.75) -> "TableSpec":
        """An L of two arms of `depth` width; (x, y) is the outer corner, arms along +x and +y."""
        arm_x = (length_x / 2.0, depth / 2.0, length_x, depth)
        arm_y = (depth / 2.0, depth + (length_y - depth) / 2.0, depth, length_y - depth)
        return cls(name, x, y, yaw, (arm_x[2], arm_x[3]), height, (arm_y,)).shifted(arm_x[:2])

    def shifted(self, centre: tuple[float, float]) -> "TableSpec":
        """The same table with its first rectangle centred at `centre` of the current frame."""
        extra = tuple((r[0] - centre[0], r[1] - centre[1], r[2], r[3]) for r in self.extra_rects)
        cx, cy, _ = compose((self.x, self.y, self.yaw), (centre[0], centre[1], 0.0))
        return TableSpec(self.name, cx, cy, self.yaw, self.size, self.height, extra)

    @property
    def pose(self) -> Pose2D:
        """Pose of the table frame in the world."""
        return (self.x, self.y, self.yaw)

    def rects(self) -> tuple[Rect, ...]:
        """All rectangles of the table top in the table frame."""
        return ((0.0, 0.0, self.size[0], self.size[1]),) + tuple(self.extra_rects)

    def distance(self, x: float, y: float) -> float:
        """Signed distance (m) from a world point to the table's footprint (negative inside)."""
        px, py, _ = relative(self.pose, (x, y, 0.0))
        best_out, best_in, inside = math.inf, 0.0, False
        for cx, cy, sx, sy in self.rects():
            dx, dy = abs(px - cx) - sx / 2.0, abs(py - cy) - sy / 2.0
            if dx <= 0 and dy <= 0:
                inside = True
                best_in = min(best_in, max(dx, dy))
            else:
                best_out = min(best_out, math.hypot(max(dx, 0.0), max(dy, 0.0)))
        if not inside:
            return best_out
        return self._inside_depth(px, py)

    def gaps(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Distance (m) from each world point to the table's footprint, 0 on or inside it: the
        vectorised non-negative part of `distance`."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx0, dy0 = np.asarray(xs, float) - self.x, np.asarray(ys, float) - self.y
        px, py = c * dx0 + s * dy0, -s * dx0 + c * dy0
        gap = np.full(px.shape, np.inf)
        for cx, cy, sx, sy in self.rects():
            dx = np.maximum(np.abs(px - cx) - sx / 2.0, 0.0)
            dy = np.maximum(np.abs(py - cy) - sy / 2.0, 0.0)
            gap = np.minimum(gap, np.hypot(dx, dy))
        return gap

    def _inside_depth(self, px: float, py: float) -> float:
        return -min(math.hypot(px - qx, py - qy) for qx, qy in
                    (_closest_on_segment(px, py, s) for s in self.boundary_segments()))

    def boundary_segments(self) -> list[tuple[float, float, float, float]]:
        """Outer boundary of the union of rectangles as segments (x0, y0, x1, y1), table frame.

        Each segment runs so that the table lies on its left (counter-clockwise boundary).
        """
        segments = []
        rects = self.rects()
        for i, (cx, cy, sx, sy) in enumerate(rects):
            x0, x1, y0, y1 = cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2
            for seg in ((x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)):
                others = [r for j, r in enumerate(rects) if j != i]
                segments.extend(_exterior_parts(seg, others))
        return segments

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether a world point lies on the table top at least `margin` inside its boundary."""
        return self.distance(x, y) <= -margin


def _closest_on_segment(px: float, py: float, seg: tuple[float, float, float, float]) -> tuple[float, float]:
    x0, y0, x1, y1 = seg
    dx, dy = x1 - x0, y1 - y0
    t = max(0.0, min(1.0, ((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)))
    return x0 + t * dx, y0 + t * dy


def _exterior_parts(seg: tuple[float, float, float, float], others: list[Rect],
                    eps: float = 1e-9) -> list[tuple[float, float, float, float]]:
    """Pieces of an axis-aligned segment not covered by (inside or on the edge of) other rects."""
    x0, y0, x1, y1 = seg
    horizontal = abs(y1 - y0) < eps
    a, b = (x0, x1) if horizontal else (y0, y1)
    lo, hi = min(a, b), max(a, b)
    cuts = []
    for cx, cy, sx, sy in others:
        fixed, flo, fhi = (y0, cy - sy / 2, cy + sy / 2) if horizontal else (x0, cx - sx / 2, cx + sx / 2)
        if flo - eps <= fixed <= fhi + eps:
            clo, chi = (cx - sx / 2, cx + sx / 2) if horizontal else (cy - sy / 2, cy + sy / 2)
            cuts.append((max(lo, clo), min(hi, chi)))
    pieces, start = [], lo
    for clo, chi in sorted(c for c in cuts if c[1] > c[0] + eps):
        if clo > start + eps:
            pieces.append((start, clo))
        start = max(start, chi)
    if hi > start + eps:
        pieces.append((start, hi))
    out = []
    for plo, phi in pieces:
        if b < a:
            plo, phi = phi, plo
        out.append((plo, y0, phi, y1) if horizontal else (x0, plo, x1, phi))
    return out


@dataclass(frozen=True)
class WallSpec:
    """A wall: a solid straight slab from (x0, y0) to (x1, y1), `thickness` wide, floor to `height`."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    thickness: float = 0.1
    height: float = 2.0

    @property
    def length(self) -> float:
        """Length of the wall's centre line (m)."""
        return math.hypot(self.x1 - self.x0, self.y1 - self.y0)

    def box(self) -> TableSpec:
        """The wall's solid box, in the shape the physics and the floor map share with tables."""
        yaw = math.atan2(self.y1 - self.y0, self.x1 - self.x0)
        return TableSpec(self.name, (self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2, yaw,
                         (self.length, self.thickness), self.height)


@dataclass(frozen=True)
class ObjectSpec:
    """An object standing upright on a named table; pose (x, y, yaw) in the world frame."""

    name: str
    table: str
    x: float
    y: float
    yaw: float = 0.0
    type: str = "cup"
    mass: float = 0.25

    @property
    def pose(self) -> Pose2D:
        """Planar pose of the object in the world."""
        return (self.x, self.y, self.yaw)


@dataclass(frozen=True)
class RobotSpec:
    """The robot's start pose (x, y, yaw) in the world, and which robot it is: a shipped one
    (`projection/data/robots/MODEL.rpl`), or the `description` a world file defines."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    model: str = DEFAULT_ROBOT
    description: "Robot | None" = None

    @property
    def pose(self) -> Pose2D:
        """Planar start pose."""
        return (self.x, self.y, self.yaw)


@dataclass(frozen=True)
class NoiseSpec:
    """Localization and perception noise (standard deviations; m and rad).

    Localization: Σ_rob = diag(loc_std)² in the robot's frame (forward, left, yaw) at arrival.
    Perception: position std = pos_std + pos_std_per_m · distance (each axis, sensor frame),
    yaw std = yaw_std + yaw_std_per_m · distance; objects farther than max_range are not seen.
    """

    loc_std: tuple[float, float, float] = (0.01, 0.01, 0.01)
    pos_std: float = 0.005
    pos_std_per_m: float = 0.005
    yaw_std: float = 0.03
    yaw_std_per_m: float = 0.05
    max_range: float = 3.0

    @property
    def localization_cov(self) -> np.ndarray:
        """Σ_rob as a 3x3 covariance in the robot frame."""
        return np.diag(np.square(self.loc_std))

    @classmethod
    def noiseless(cls) -> "NoiseSpec":
        """No localization or perception error (for learning trials with exact poses)."""
        return cls((0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0.0, 100.0)


@dataclass(frozen=True)
class WorldSpec:
    """A complete world: tables, objects on them, the robot, and the noise model."""

    name: str
    tables: tuple[TableSpec, ...]
    objects: tuple[ObjectSpec, ...] = ()
    robot: RobotSpec = field(default_factory=RobotSpec)
    noise: NoiseSpec = field(default_factory=NoiseSpec)
    walls: tuple[WallSpec, ...] = ()

    @property
    def robot_description(self) -> "Robot":
        """The description of the world's robot: the world file's, else the shipped one."""
        if self.robot.description is not None:
            return self.robot.description
        from projection.robotfile import shipped_robot

        return shipped_robot(self.robot.model)

    @property
    def robot_radius(self) -> float:
        """The radius (m) of the robot's footprint, from its description."""
        return self.robot_description.radius

    def obstacles(self) -> tuple[TableSpec, ...]:
        """Every solid body on the floor, tables and walls (walls as their boxes)."""
        return self.tables + tuple(w.box() for w in self.walls)

    def table(self, name: str) -> TableSpec:
        """The table called `name`."""
        for t in self.tables:
            if t.name == name:
                return t
        raise ValueError(f"world {self.name}: unknown table {name!r}")

    def object(self, name: str) -> ObjectSpec:
        """The object called `name`."""
        for o in self.objects:
            if o.name == name:
                return o
        raise ValueError(f"world {self.name}: unknown object {name!r}")

    def validate(self) -> None:
        """Raise SpecError naming the first impossible part of the spec."""
        names = ([t.name for t in self.tables] + [w.name for w in self.walls]
                 + [o.name for o in self.objects])
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise SpecError(f"world {self.name}: duplicate names {sorted(dup)}", sorted(dup)[0])
        if "robot" in names:
            raise SpecError(f"world {self.name}: 'robot' is reserved for the robot", "robot")
        if not self.tables:
            raise SpecError(f"world {self.name}: no tables")
        _validate_extent(self)
        for t in self.tables:
            _validate_table(self.name, t)
        _validate_table_overlaps(self)
        for w in self.walls:
            _validate_wall(self.name, w)
        for o in self.objects:
            _validate_object(self, o)
        _validate_object_spacing(self)
        _validate_robot(self)
        _validate_noise(self.name, self.noise)


def _validate_extent(spec: WorldSpec) -> None:
    """Every coordinate within ±WORLD_LIMIT m, every yaw within ±YAW_LIMIT rad."""
    parts: list[tuple[str, str, list[tuple[str, float]], float]] = []
    for t in spec.tables:
        coords = [("x", t.x), ("y", t.y)]
        if abs(t.x) <= WORLD_LIMIT and abs(t.y) <= WORLD_LIMIT and abs(t.yaw) <= YAW_LIMIT:
            corners = np.concatenate([_rect_corners(t, r) for r in t.rects()])
            coords.append(("a corner", float(corners.flat[np.argmax(np.abs(corners))])))
        parts.append(("table", t.name, coords, t.yaw))
    for w in spec.walls:
        ends = [("from x", w.x0), ("from y", w.y0), ("to x", w.x1), ("to y", w.y1)]
        parts.append(("wall", w.name, ends, 0.0))
    for o in spec.objects:
        parts.append(("object", o.name, [("x", o.x), ("y", o.y)], o.yaw))
    parts.append(("robot", "robot", [("x", spec.robot.x), ("y", spec.robot.y)], spec.robot.yaw))
    for kind, name, coords, yaw in parts:
        label = kind if kind == name else f"{kind} {name}"
        for key, v in coords:
            if not abs(v) <= WORLD_LIMIT:
                what = f"reaches {v:g} m" if key == "a corner" else f"{key} = {v:g} m is"
                raise SpecError(f"world {spec.name}: {label} {what} outside ±{WORLD_LIMIT:g} m "
                                "(world coordinates are bounded)", name)
        if not abs(yaw) <= YAW_LIMIT:
            raise SpecError(f"world {spec.name}: {label} yaw {yaw:g} rad is outside "
                            f"±{YAW_LIMIT:g} rad", name)


def _validate_table(world: str, t: TableSpec) -> None:
    lo, hi = TABLE_SIDES
    for cx, cy, sx, sy in t.rects():
        if not (lo <= sx <= hi and lo <= sy <= hi):
            raise SpecError(f"world {world}: table {t.name} size {sx:g} x {sy:g} m is outside "
                            f"{lo:g}-{hi:g} m per side", t.name)
    if not TABLE_HEIGHTS[0] <= t.height <= TABLE_HEIGHTS[1]:
        raise SpecError(f"world {world}: table {t.name} height {t.height:g} m is outside "
                        f"{TABLE_HEIGHTS[0]:g}-{TABLE_HEIGHTS[1]:g} m", t.name)


def _rect_corners(t: TableSpec, rect: Rect) -> np.ndarray:
    cx, cy, sx, sy = rect
    local = [(cx - sx / 2, cy - sy / 2), (cx + sx / 2, cy - sy / 2), (cx + sx / 2, cy + sy / 2),
             (cx - sx / 2, cy + sy / 2)]
    return np.array([compose(t.pose, (u, v, 0.0))[:2] for u, v in local])


def _overlap_depth(a: np.ndarray, b: np.ndarray) -> float:
    """How deep two convex polygons (corners in order) overlap: 0 if a separating axis exists."""
    depth = math.inf
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            pa, pb = a @ axis, b @ axis
            depth = min(depth, min(pa.max(), pb.max()) - max(pa.min(), pb.min()))
            if depth <= 0:
                return 0.0
    return depth


def _validate_table_overlaps(spec: WorldSpec) -> None:
    for i, a in enumerate(spec.tables):
        for b in spec.tables[i + 1:]:
            for ra in a.rects():
                for rb in b.rects():
                    if _overlap_depth(_rect_corners(a, ra), _rect_corners(b, rb)) > OVERLAP_TOLERANCE:
                        raise SpecError(f"world {spec.name}: tables {a.name} and {b.name} overlap "
                                        "(tables may touch, not overlap)", b.name)


def _validate_wall(world: str, w: WallSpec) -> None:
    if not w.length >= MIN_WALL_LENGTH:
        raise SpecError(f"world {world}: wall {w.name} is {w.length:g} m long, shorter than "
                        f"{MIN_WALL_LENGTH:g} m", w.name)
    for what, v, (lo, hi) in (("thickness", w.thickness, WALL_THICKNESSES),
                              ("height", w.height, WALL_HEIGHTS)):
        if not lo <= v <= hi:
            raise SpecError(f"world {world}: wall {w.name} {what} {v:g} m is outside {lo:g}-{hi:g} m", w.name)


def _validate_object(spec: WorldSpec, o: ObjectSpec) -> None:
    if o.type not in OBJECT_TYPES:
        raise SpecError(f"world {spec.name}: object {o.name} has unknown type {o.type!r} "
                        f"(known: {', '.join(OBJECT_TYPES)})", o.name)
    if not 0.05 <= o.mass <= 2.0:
        raise SpecError(f"world {spec.name}: object {o.name} mass {o.mass} kg is outside 0.05-2 kg", o.name)
    names = [t.name for t in spec.tables]
    if o.table not in names:
        raise SpecError(f"world {spec.name}: object {o.name} is on unknown table {o.table!r} "
                        f"(tables: {', '.join(names)})", o.name)
    table = spec.table(o.table)
    for px, py in footprint_points(o.pose):
        if not table.contains(px, py):
            raise SpecError(f"world {spec.name}: object {o.name} at ({o.x:.3f}, {o.y:.3f}) is not "
                            f"fully on table {table.name}", o.name)
    for w in spec.walls:
        if any(w.box().contains(px, py) for px, py in footprint_points(o.pose)):
            raise SpecError(f"world {spec.name}: object {o.name} at ({o.x:.3f}, {o.y:.3f}) is inside "
                            f"wall {w.name}", o.name)


def footprint_points(pose: Pose2D) -> list[tuple[float, float]]:
    """Points on the outline of a mug (body circle and handle tip) at a planar pose."""
    pts = [compose(pose, (MUG_RADIUS * math.cos(a), MUG_RADIUS * math.sin(a), 0.0))[:2]
           for a in np.linspace(0.0, 2 * math.pi, 12, endpoint=False)]
    pts.append(compose(pose, (0.0, MUG_HANDLE_REACH, 0.0))[:2])
    return pts


def _validate_object_spacing(spec: WorldSpec) -> None:
    objs = spec.objects
    for i, a in enumerate(objs):
        for b in objs[i + 1:]:
            if math.hypot(a.x - b.x, a.y - b.y) < 2 * MUG_RADIUS + 0.005:
                raise SpecError(f"world {spec.name}: objects {a.name} and {b.name} overlap", a.name)


def _validate_robot(spec: WorldSpec) -> None:
    r, radius = spec.robot, spec.robot_radius
    walls = {w.name for w in spec.walls}
    for t in spec.obstacles():
        d = t.distance(r.x, r.y)
        if d < radius:
            kind = "wall" if t.name in walls else "table"
            raise SpecError(f"world {spec.name}: robot at ({r.x:.3f}, {r.y:.3f}) is "
                            f"{'inside' if d < 0 else 'too close to'} {kind} {t.name} "
                            f"(clearance {d:.3f} m < radius {radius:g} m)", "robot")


def _validate_noise(world: str, n: NoiseSpec) -> None:
    if len(n.loc_std) != 3:
        raise SpecError(f"world {world}: noise :loc-std needs 3 values (forward, left, yaw)", "noise")
    values = [("loc-std", v, limit, "m" if k < 2 else "rad")
              for k, (v, limit) in enumerate(zip(n.loc_std, NOISE_LIMITS["loc-std"]))]
    values += [("pos-std", n.pos_std, NOISE_LIMITS["pos-std"], "m"),
               ("pos-std-per-m", n.pos_std_per_m, NOISE_LIMITS["pos-std-per-m"], "m per m"),
               ("yaw-std", n.yaw_std, NOISE_LIMITS["yaw-std"], "rad"),
               ("yaw-std-per-m", n.yaw_std_per_m, NOISE_LIMITS["yaw-std-per-m"], "rad per m")]
    for key, v, limit, unit in values:
        if not 0 <= v <= limit:
            raise SpecError(f"world {world}: noise :{key} {v:g} is outside 0-{limit:.4g} {unit}", "noise")
    if not 0 < n.max_range <= NOISE_LIMITS["max-range"]:
        raise SpecError(f"world {world}: noise :max-range {n.max_range:g} is outside "
                        f"0-{NOISE_LIMITS['max-range']:g} m (and must be positive)", "noise")
