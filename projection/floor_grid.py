"""The floor as navigation sees it: clearance to the tables and walls on a grid, and A* over it.

A grid covers only the region a trip needs: the start and the goal with a margin, grown to
take in every obstacle that reaches into it (so a path around them fits). Its size is bounded
(MAX_CELLS): a region too large for 5 cm cells gets coarser ones. Clearances come from one
numpy pass per obstacle; exact point queries use the obstacles' own signed distance.
"""

from __future__ import annotations

import heapq
import math
from typing import Iterable, Sequence

import numpy as np

from projection.geometry import compose
from projection.specs import TableSpec

CELL = 0.05
"""Grid resolution (m) for regions of up to MAX_CELLS cells."""

MAX_CELLS = 500_000
"""Most cells one grid may have (2 MB of clearances, 6 MB of search state); larger regions
get coarser cells."""

REGION_MARGIN = 2.0
"""Free floor (m) kept around the start, the goal and the obstacles of a trip's region."""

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
