"""The floor as navigation sees it: clearance to the tables and walls on a grid, and A* over it.

Which goals the base can drive to is decided here too (`reachable`): a goal is approached by
backing off from it along its heading until the driving clearance is reached (`backed_off`), and
that point must lie in the start's connected component of the inflated free space; the start is
left the same way, or, where a wall behind stops that, towards the nearest free point (`leaving_point`).

A grid covers only the region a trip needs: the start and the goal with a margin, grown to
take in every obstacle that reaches into it (so a path around them fits). Its size is bounded
(MAX_CELLS): a region too large for 5 cm cells gets coarser ones. Clearances come from one
numpy pass per obstacle; exact point queries use the obstacles' own signed distance.
"""

from __future__ import annotations

import heapq
import math
from functools import lru_cache
from typing import TYPE_CHECKING, Iterable, Sequence

import numpy as np

from projection.geometry import Pose2D, compose
from projection.specs import TableSpec

if TYPE_CHECKING:
    from projection.specs import WorldSpec

CELL = 0.05
"""Grid resolution (m) for regions of up to MAX_CELLS cells."""

MAX_CELLS = 500_000
"""Most cells one grid may have (2 MB of clearances, 6 MB of search state); larger regions
get coarser cells."""

REGION_MARGIN = 2.0
"""Free floor (m) kept around the start, the goal and the obstacles of a trip's region."""

CLEARANCE = 0.15
"""Extra free space (m) kept around the base while driving: paths keep the robot's radius + CLEARANCE."""

BACK_OFF_LIMIT = 1.0
"""The farthest (m) a base backs away from a pose to reach the driving clearance."""

SPHERE_STEPS = 3
"""Rounds of jumping along the back-off rays (by the clearance still missing) before the rays
still short are checked at every step."""

Box = tuple[float, float, float, float]
"""An axis-aligned box (x0, y0, x1, y1) on the floor."""


def footprint_box(table: TableSpec) -> Box:
    """The axis-aligned bounding box of an obstacle's footprint."""
    xs, ys = [], []
    for cx, cy, sx, sy in table.rects():
        for u in (cx - sx / 2, cx + sx / 2):
            for v in (cy - sy / 2, cy + sy / 2):
                x, y, _ = compose(table.pose, (u, v, 0.0))
                xs.append(x)
                ys.append(y)
    return (min(xs), min(ys), max(xs), max(ys))


def _grow(box: Box, by: float) -> Box:
    return (box[0] - by, box[1] - by, box[2] + by, box[3] + by)


def _overlap(a: Box, b: Box) -> bool:
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]


def _union(a: Box, b: Box) -> Box:
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def contains(outer: Box, inner: Box) -> bool:
    """Whether box `inner` lies inside box `outer`."""
    return outer[0] <= inner[0] and outer[1] <= inner[1] and inner[2] <= outer[2] and inner[3] <= outer[3]


def trip_region(obstacles: Sequence[TableSpec], points: Iterable[tuple[float, float]],
                margin: float = REGION_MARGIN) -> Box:
    """The floor region for a trip between `points`: their box plus `margin`, grown until every
    obstacle reaching into it lies inside it with `margin` to spare."""
    pts = list(points)
    box = _grow((min(p[0] for p in pts), min(p[1] for p in pts),
                 max(p[0] for p in pts), max(p[1] for p in pts)), margin)
    pending = {t.name: footprint_box(t) for t in obstacles}
    grown = True
    while grown:
        grown = False
        for name, fb in list(pending.items()):
            if _overlap(box, fb):
                box = _union(box, _grow(fb, margin))
                del pending[name]
                grown = True
    return box


def clearance(obstacles: Sequence[TableSpec], x: np.ndarray, y: np.ndarray,
              cap: float = math.inf) -> np.ndarray:
    """Distance (m) from each point to the nearest obstacle footprint, at most `cap`; negative
    inside one (the sign is exact, the depth inside is a lower bound)."""
    best = np.full(np.broadcast(x, y).shape, cap, dtype=float)
    for t in obstacles:
        c, s = math.cos(t.yaw), math.sin(t.yaw)
        dx0, dy0 = x - t.x, y - t.y
        px, py = c * dx0 + s * dy0, -s * dx0 + c * dy0
        for cx, cy, sx, sy in t.rects():
            dx, dy = np.abs(px - cx) - sx / 2.0, np.abs(py - cy) - sy / 2.0
            outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
            d = np.where((dx <= 0) & (dy <= 0), np.maximum(dx, dy), outside)
            np.minimum(best, d, out=best)
    return best


class FloorGrid:
    """Free space of the floor for the base centre within a box: clearances on a grid."""

    def __init__(self, obstacles: Sequence[TableSpec], box: Box, vectorized: bool = True) -> None:
        width, depth = box[2] - box[0], box[3] - box[1]
        self.step = max(CELL, math.sqrt(width * depth / MAX_CELLS))
        while (math.ceil(width / self.step) + 1) * (math.ceil(depth / self.step) + 1) > MAX_CELLS:
            self.step *= 1.01
        self.box = box
        self.x0, self.y0 = box[0], box[1]
        self.nx = int(math.ceil(width / self.step)) + 1
        self.ny = int(math.ceil(depth / self.step)) + 1
        reach = _grow(box, 1.0)
        self.tables = tuple(t for t in obstacles if _overlap(reach, footprint_box(t)))
        gx = self.x0 + self.step * np.arange(self.nx)
        gy = self.y0 + self.step * np.arange(self.ny)
        if vectorized:
            self.clearance = clearance(self.tables, gx[:, None], gy[None, :], cap=10.0).astype(np.float32)
        else:  # the reference implementation: one exact query per cell
            self.clearance = np.array([[min((t.distance(x, y) for t in self.tables), default=10.0)
                                        for y in gy] for x in gx])
        self._labels: dict[float, np.ndarray] = {}

    @property
    def cells(self) -> int:
        """Number of cells."""
        return self.nx * self.ny

    def covers(self, x: float, y: float) -> bool:
        """Whether a point lies inside the grid's box."""
        return self.box[0] <= x <= self.box[2] and self.box[1] <= y <= self.box[3]

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """Grid index nearest to a point (clamped)."""
        i = min(self.nx - 1, max(0, round((x - self.x0) / self.step)))
        j = min(self.ny - 1, max(0, round((y - self.y0) / self.step)))
        return i, j

    def point(self, cell: tuple[int, int]) -> tuple[float, float]:
        """Centre of a grid cell."""
        return (self.x0 + self.step * cell[0], self.y0 + self.step * cell[1])

    def free(self, cell: tuple[int, int], radius: float) -> bool:
        """Whether the base centred on the cell keeps `radius` from every obstacle."""
        return bool(self.clearance[cell] >= radius)

    def clearance_at(self, x: float, y: float) -> float:
        """Exact clearance of a point to the nearest obstacle (10 m if none is near)."""
        return min((t.distance(x, y) for t in self.tables), default=10.0)

    def line_free(self, a: tuple[float, float], b: tuple[float, float], radius: float) -> bool:
        """Whether the straight segment a-b keeps `radius` from every obstacle (sampled every
        half cell) and stays in the grid's box."""
        if not (self.covers(*a) and self.covers(*b)):
            return False
        n = max(1, int(math.hypot(b[0] - a[0], b[1] - a[1]) / (CELL / 2)))
        f = np.linspace(0.0, 1.0, n + 1)
        xs, ys = a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f
        return bool(np.all(clearance(self.tables, xs, ys, cap=radius + 1.0) >= radius))

    def nearest_free(self, point: tuple[float, float], radius: float, limit: float,
                     path_radius: float) -> tuple[float, float] | None:
        """The centre of the cell with `radius` clearance nearest to `point` within `limit` m
        that a straight line from `point` keeping `path_radius` reaches; None if none does."""
        if not self.covers(*point):
            return None
        i0, j0 = self.cell(*point)
        k = int(math.ceil(limit / self.step))
        i1, j1 = max(0, i0 - k), max(0, j0 - k)
        window = self.clearance[i1:i0 + k + 1, j1:j0 + k + 1] >= radius
        ii, jj = np.nonzero(window)
        xs, ys = self.x0 + self.step * (ii + i1), self.y0 + self.step * (jj + j1)
        dist = np.hypot(xs - point[0], ys - point[1])
        for n in np.argsort(dist, kind="stable")[:64]:
            if dist[n] > limit:
                break
            target = (float(xs[n]), float(ys[n]))
            if self.line_free(point, target, path_radius):
                return target
        return None

    def astar(self, start: tuple[float, float], goal: tuple[float, float],
              radius: float) -> list[tuple[float, float]] | None:
        """Shortest 8-connected grid path between two free points, shortcut; None if none."""
        if self.line_free(start, goal, radius):
            return [start, goal]
        s, g = self.free_cell_near(start, radius), self.free_cell_near(goal, radius)
        if s is None or g is None:
            return None
        came = self._search(s, g, radius)
        if came is None:
            return None
        cells, c = [g], g[0] * self.ny + g[1]
        while c != s[0] * self.ny + s[1]:
            c = int(came[c])
            cells.append(divmod(c, self.ny))
        points = [start] + [self.point(c) for c in reversed(cells[1:-1])] + [goal]
        return self._shortcut(points, radius)

    def _search(self, s: tuple[int, int], g: tuple[int, int], radius: float) -> np.ndarray | None:
        """A* from cell s to cell g over free cells; the predecessor (flat index) of every
        reached cell, or None if g is not reached. Search state is arrays of the grid's size."""
        ny = self.ny
        free = self.clearance >= radius
        cost = np.full(self.nx * ny, np.inf)
        came = np.full(self.nx * ny, -1, dtype=np.int64)
        start, target = s[0] * ny + s[1], g[0] * ny + g[1]
        cost[start], came[start] = 0.0, start
        frontier = [(0.0, start)]
        moves = [(dx, dy, math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
        while frontier:
            _, c = heapq.heappop(frontier)
            if c == target:
                return came
            ci, cj = divmod(c, ny)
            for dx, dy, w in moves:
                i, j = ci + dx, cj + dy
                if not (0 <= i < self.nx and 0 <= j < ny) or not free[i, j]:
                    continue
                n = i * ny + j
                new = cost[c] + w
                if new < cost[n]:
                    cost[n], came[n] = new, c
                    heapq.heappush(frontier, (new + math.hypot(g[0] - i, g[1] - j), n))
        return None

    def free_cell_near(self, point: tuple[float, float], radius: float) -> tuple[int, int] | None:
        """The free cell nearest to a free point (its own cell's centre may lie closer to an
        obstacle). None if the point itself is not free or no free cell within two cells
        reaches it in a straight free line."""
        if not self.covers(*point) or self.clearance_at(*point) < radius:
            return None
        i, j = self.cell(*point)
        near = sorted(((i + di, j + dj) for di in range(-2, 3) for dj in range(-2, 3)
                       if 0 <= i + di < self.nx and 0 <= j + dj < self.ny),
                      key=lambda c: math.dist(self.point(c), point))
        return next((c for c in near
                     if self.free(c, radius) and self.line_free(point, self.point(c), radius)), None)

    def components(self, radius: float) -> np.ndarray:
        """Labels (nx, ny) of the 8-connected components of the free cells (0: not free), the
        regions between which A* finds no path; computed once per radius."""
        labels = self._labels.get(radius)
        if labels is None:
            from scipy import ndimage

            labels, _ = ndimage.label(self.clearance >= radius, structure=np.ones((3, 3), bool))
            self._labels[radius] = labels
        return labels

    def component_near(self, points: np.ndarray, radius: float) -> np.ndarray:
        """The component label (see `components`) of the free cell nearest to each point (n, 2)
        within two cells, as `free_cell_near` picks it (without its line check); 0 where none."""
        labels = self.components(radius)
        pts = np.asarray(points, float).reshape(-1, 2)
        i = np.clip(np.rint((pts[:, 0] - self.x0) / self.step), 0, self.nx - 1).astype(int)
        j = np.clip(np.rint((pts[:, 1] - self.y0) / self.step), 0, self.ny - 1).astype(int)
        out = labels[i, j]                          # the nearest cell, where it is free
        far = np.flatnonzero(out == 0)
        if far.size:
            d = np.arange(-2, 3)
            ci = np.clip(i[far, None] + np.repeat(d, 5)[None, :], 0, self.nx - 1)
            cj = np.clip(j[far, None] + np.tile(d, 5)[None, :], 0, self.ny - 1)
            label = labels[ci, cj]
            dist = np.hypot(self.x0 + self.step * ci - pts[far, :1], self.y0 + self.step * cj - pts[far, 1:])
            k = np.argmin(np.where(label > 0, dist, np.inf), axis=1)
            out[far] = label[np.arange(far.size), k]
        covered = ((self.box[0] <= pts[:, 0]) & (pts[:, 0] <= self.box[2])
                   & (self.box[1] <= pts[:, 1]) & (pts[:, 1] <= self.box[3]))
        return np.where(covered, out, 0)

    def _shortcut(self, points: list[tuple[float, float]], radius: float) -> list[tuple[float, float]]:
        """The path through the farthest point in sight at each step (found by doubling, then
        halving the step, so a long path costs few line checks)."""
        out, i, last = [points[0]], 0, len(points) - 1
        while i < last:
            if self.line_free(points[i], points[last], radius):
                j = last
            else:
                step, j = 1, i + 1
                while j + step <= last and self.line_free(points[i], points[j + step], radius):
                    j += step
                    step *= 2
                while step > 1:
                    step //= 2
                    if j + step <= last and self.line_free(points[i], points[j + step], radius):
                        j += step
            out.append(points[j])
            i = j
        return out


def backed_off(grid: FloorGrid, pose: Pose2D, radius: float, limit: float = BACK_OFF_LIMIT) -> Pose2D:
    """The pose moved straight backwards until it has `radius` clearance (at most `limit` m)."""
    d = 0.0
    while d < limit and grid.clearance_at(*compose(pose, (-d, 0.0, 0.0))[:2]) < radius:
        d += CELL / 2
    return compose(pose, (-d, 0.0, 0.0))


LEAVING_MARGIN = 0.01
"""Clearance (m) beyond the driving clearance of the free point a start slides to, so that the
grid's rounding never leaves it just short."""


def leaving_point(grid: FloorGrid, start: Pose2D, radius: float, limit: float = BACK_OFF_LIMIT) -> Pose2D:
    """Where the base (of radius `radius` - CLEARANCE) goes first from `start` to have `radius`
    clearance: straight backwards
    (`backed_off`), or, where backing off does not get there or would pass through a wall, the nearest
    point with that clearance within `limit` m that it can slide to in a straight line."""
    body = radius - CLEARANCE
    back = backed_off(grid, start, radius, limit)
    if grid.clearance_at(*back[:2]) >= radius and grid.line_free(start[:2], back[:2], body - 1e-6):
        return back
    near = grid.nearest_free(start[:2], radius + LEAVING_MARGIN, limit, body)
    return back if near is None else (near[0], near[1], start[2])


def approach_points(grid: FloorGrid, poses: np.ndarray, radius: float,
                    limit: float = BACK_OFF_LIMIT) -> tuple[np.ndarray, np.ndarray]:
    """Where `backed_off` takes each pose (n, 3) on the grid's floor: the points (n, 2) and
    whether they have the `radius` clearance (n,)."""
    poses = np.asarray(poses, float).reshape(-1, 3)
    tried = [0.0]
    while tried[-1] < limit:             # the distances backed_off tries, summed as it sums them
        tried.append(tried[-1] + CELL / 2)
    steps, last = np.array(tried), len(tried) - 1
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    k = np.zeros(len(poses), dtype=int)
    active = np.arange(len(poses))
    for _ in range(SPHERE_STEPS):
        d = steps[k[active]]
        gap = clearance(grid.tables, poses[active, 0] - c[active] * d, poses[active, 1] - s[active] * d,
                        cap=radius + 1.0)
        # The clearance grows at most as fast as the base backs away: the steps jumped over
        # cannot have it, so the first step found is the one backed_off stops at.
        short = gap < radius
        jump = np.ceil((radius - gap[short]) / (CELL / 2) - 1e-9).astype(int)
        active = active[short]
        k[active] = np.minimum(k[active] + np.maximum(1, jump), last)
        active = active[k[active] < last]
        if not active.size:
            break
    if active.size:                      # the few still short: every step left at once
        d = steps[None, :last]
        gap = clearance(grid.tables, poses[active, :1] - c[active, None] * d,
                        poses[active, 1:2] - s[active, None] * d, cap=radius + 1.0)
        ok = (gap >= radius) & (np.arange(last)[None, :] >= k[active, None])
        k[active] = np.where(ok.any(axis=1), np.argmax(ok, axis=1), last)
    d = steps[k]
    points = np.stack([poses[:, 0] - c * d, poses[:, 1] - s * d], axis=1)
    return points, clearance(grid.tables, points[:, 0], points[:, 1], cap=radius + 1.0) >= radius - 1e-9


def reachable(spec: "WorldSpec", start: Pose2D | None, poses: np.ndarray) -> np.ndarray:
    """Which goal poses (n, 3) navigation can drive to from `start` (the believed pose): the
    backed-off approach of each has the driving clearance and lies in the start's component of
    the inflated free space of the tables and walls. Without a start, or from one that no path
    leaves, only the approach's clearance is checked."""
    radius = spec.robot_radius + CLEARANCE
    obstacles = spec.obstacles()
    poses = np.asarray(poses, float).reshape(-1, 3)
    if not len(poses):
        return np.zeros(0, bool)
    corners = poses[:, :2] if start is None else np.vstack([poses[:, :2], [start[:2]]])
    grid = _map_grid(obstacles, _map_box(obstacles, corners))
    points, ok = approach_points(grid, poses, radius)
    if start is None or not ok.any():
        return ok
    here = grid.free_cell_near(leaving_point(grid, start, radius)[:2], radius - 1e-9)
    if here is None:
        return ok
    own = grid.components(radius - 1e-9)[here]
    ok[ok] = grid.component_near(points[ok], radius - 1e-9) == own
    return ok


def _map_box(obstacles: Sequence[TableSpec], points: np.ndarray) -> Box:
    """Every obstacle with REGION_MARGIN around, grown by whole margins until it holds `points`
    (n, 2), so that the questions about one map share a box, and its grid."""
    x0, y0, x1, y1 = _obstacles_box(tuple(obstacles))
    lo, hi = points.min(axis=0), points.max(axis=0)
    out = [math.ceil(max(0.0, float(v)) / REGION_MARGIN) * REGION_MARGIN + REGION_MARGIN
           for v in (x0 - lo[0], y0 - lo[1], hi[0] - x1, hi[1] - y1)]
    return (x0 - out[0], y0 - out[1], x1 + out[2], y1 + out[3])


@lru_cache(maxsize=8)
def _obstacles_box(obstacles: tuple[TableSpec, ...]) -> Box:
    """The box of every obstacle's footprint (a point at the origin if there are none)."""
    boxes = [footprint_box(t) for t in obstacles] or [(0.0, 0.0, 0.0, 0.0)]
    return (min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes))


@lru_cache(maxsize=8)
def _map_grid(obstacles: tuple[TableSpec, ...], box: Box) -> FloorGrid:
    """The floor grid of a map's box, kept for the next question about the same map."""
    return FloorGrid(obstacles, box)


class FloorMap:
    """The floor grids of one map's tables and walls, kept from trip to trip (and across resets).

    The grid of the last trip is reused when it covers the next trip's region, else replaced by
    one covering both (or the new region alone when both would exceed MAX_CELLS at CELL
    resolution). The `reference` map keeps one grid of the whole map instead, built with one
    exact query per cell.
    """

    def __init__(self, obstacles: Sequence[TableSpec], reference: bool = False) -> None:
        self.obstacles = tuple(obstacles)
        self.reference = reference
        self.grid: FloorGrid | None = None

    def grid_for(self, points: Sequence[tuple[float, float]], margin: float = REGION_MARGIN) -> FloorGrid:
        """A grid covering a trip through `points` (start and goal) with `margin` around them."""
        if self.reference:
            return self._whole_map(points, margin)
        region = trip_region(self.obstacles, points, margin)
        grid = self.grid
        if grid is not None and contains(grid.box, region):
            return grid
        if grid is not None:
            union = _union(grid.box, region)
            if (union[2] - union[0]) * (union[3] - union[1]) <= MAX_CELLS * CELL * CELL:
                region = union
        self.grid = FloorGrid(self.obstacles, region)
        return self.grid

    def _whole_map(self, points: Sequence[tuple[float, float]], margin: float) -> FloorGrid:
        grid = self.grid
        if grid is None or not all(grid.covers(*p) for p in points):
            boxes = [footprint_box(t) for t in self.obstacles] + [(x, y, x, y) for x, y in points]
            box = (min(b[0] for b in boxes) - margin, min(b[1] for b in boxes) - margin,
                   max(b[2] for b in boxes) + margin, max(b[3] for b in boxes) + margin)
            grid = self.grid = FloorGrid(self.obstacles, box, vectorized=False)
        return grid
