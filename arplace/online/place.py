"""ARPlaces: probability maps over base positions, and how they combine (section 4.4).

An `ARPlace` is a grid of success probabilities over base positions (Δx_rob, Δy_rob) in the frame
of a table edge (`projection.locations`: x from the edge into the table, y along it), the base
facing the edge. `probabilities[i, j]` belongs to the cell centred at (xs[i], ys[j]). Cells lie on
one lattice per cell size (centres at (k + 0.5)·cell), so places of one frame line up exactly.

- `merge(*places)`: the place for doing all their actions from one base position, the
  element-wise product (section 4.4.1) over the union of their extents (0 outside a place).
- `union(*places)`: the places of several edges of a table (each in its own edge frame) drawn
  into one grid of a common frame, the best edge per cell (section 4.4.2); each cell records the
  base yaw that faces its edge.
- `with_cost(place, robot_pose)`: the expected-time cost u = (1 - P)·5 + d/0.3 (section 4.4.5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from arplace.online import validate
from arplace.online.raster import centres, lattice
from projection.geometry import Pose2D, compose, wrap_angle


TIE = 0.01
"""Probabilities closer than this to the maximum count as equally best: among them the cell
farthest inside is kept (the grasp-time term slopes a plateau towards the object, since a closer
look errs less; standing in the middle of it instead costs at most this much P and keeps the
base away from the region's edge and the camera's view clear of the held object)."""
DEPTH_CHUNK = 4096
"""Cells of a region whose distances to its border are computed at once (bounds the memory)."""


def depth_inside(region: np.ndarray) -> np.ndarray:
    """For each cell of a boolean region, the Euclidean distance (in cells) to the nearest cell
    outside it; 0 outside (scipy.ndimage.distance_transform_edt, whose import would cost every
    `rpl project` 0.15 s). The nearest outside cell always touches the region (a step from it
    towards the inside cell comes closer), so only those are measured against."""
    h, w = region.shape
    padded = np.pad(region, 1)
    grown = np.zeros_like(region)
    for di in (0, 1, 2):
        for dj in (0, 1, 2):
            grown |= padded[di:di + h, dj:dj + w]
    inside, border = np.argwhere(region), np.argwhere(grown & ~region)
    depth = np.zeros(region.shape)
    if len(inside) and not len(border):
        raise ValueError("a region that fills its grid has no cells outside it to measure to")
    for k in range(0, len(inside), DEPTH_CHUNK):
        cells = inside[k:k + DEPTH_CHUNK]
        d2 = ((cells[:, None, :] - border[None, :, :]) ** 2).sum(axis=2).min(axis=1)
        depth[tuple(cells.T)] = np.sqrt(d2)
    return depth


@dataclass(frozen=True, eq=False)
class ARPlace:
    """Success probabilities (nx, ny) at cell centres xs (nx,), ys (ny,) for `arm`.

    `frame` is the world pose of the grid's frame (an edge frame), None if not anchored; `yaw`
    (nx, ny) is the base yaw per cell in that frame, None meaning 0 (facing the edge: the grid
    is an edge frame; a place from `union` has a yaw map); `samples` is the Monte Carlo sample
    count, `outside` how many samples lay outside the learned range of object poses or where no
    base is known to work (counted as failures), `empty` how many of those were the latter (inside
    the range, nearest a training pose without a success region); `objects` the object beliefs'
    means (Δx, y, Δψ) in the grid frame (the handle points along π + Δψ), for drawing.
    """

    probabilities: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    arm: str
    cell: float
    frame: Pose2D | None = None
    yaw: np.ndarray | None = None
    samples: int = 0
    outside: int = 0
    objects: tuple[tuple[float, float, float], ...] = field(default_factory=tuple)
    empty: int = 0

    def __post_init__(self) -> None:
        p = self.probabilities
        if p.ndim != 2 or p.shape != (len(self.xs), len(self.ys)):
            raise ValueError(f"probabilities have shape {p.shape}, expected "
                             f"({len(self.xs)}, {len(self.ys)})")
        if self.yaw is not None and self.yaw.shape != p.shape:
            raise ValueError(f"yaw map has shape {self.yaw.shape}, expected {p.shape}")
        for name, c in (("xs", self.xs), ("ys", self.ys)):
            k = c[0] / self.cell - 0.5
            if abs(k - round(k)) > 1e-6 or (len(c) > 1 and not np.allclose(np.diff(c), self.cell)):
                raise ValueError(f"{name} are not centres of the lattice of {self.cell} m cells")

    @property
    def origin(self) -> tuple[int, int]:
        """Lattice indices of the first cell along x and along y."""
        return (int(round(self.xs[0] / self.cell - 0.5)), int(round(self.ys[0] / self.cell - 0.5)))

    @property
    def shape(self) -> tuple[int, int]:
        """Cells along x and along y."""
        return self.probabilities.shape

    def best_cell(self) -> tuple[int, int]:
        """Indices of the most probable cell; among equally probable cells (a plateau of P = 1
        when there is no uncertainty), the one farthest inside the plateau (nearest the middle
        of the deepest cells). Cells count as equally probable within TIE of the best, or
        within half the best where that is smaller (a place that promises little)."""
        p = self.probabilities
        top = p >= p.max() - min(TIE, p.max() / 2)
        if top.sum() == 1:
            i, j = np.unravel_index(int(np.argmax(p)), self.shape)
            return int(i), int(j)
        depth = depth_inside(np.pad(top, 1))[1:-1, 1:-1]
        deepest = np.argwhere(depth >= depth.max() - TIE)
        centre = deepest.mean(axis=0)
        i, j = deepest[int(np.argmin(np.hypot(*(deepest - centre).T)))]
        return int(i), int(j)

    def best(self) -> tuple[float, float, float]:
        """(x, y, p) of the best cell (see `best_cell`)."""
        i, j = self.best_cell()
        return (float(self.xs[i]), float(self.ys[j]), float(self.probabilities[i, j]))

    def best_pose(self) -> tuple[Pose2D, float]:
        """The world base pose of the best cell (facing its edge) and its probability."""
        if self.frame is None:
            raise ValueError("this ARPlace has no world frame (pass frame= when computing it)")
        i, j = self.best_cell()
        return compose(self.frame, (float(self.xs[i]), float(self.ys[j]), self._yaw(i, j))), \
            float(self.probabilities[i, j])

    def at(self, x: float, y: float) -> float:
        """The probability of the cell containing (x, y) of the grid frame (0 outside)."""
        i = int(math.floor(x / self.cell)) - self.origin[0]
        j = int(math.floor(y / self.cell)) - self.origin[1]
        if 0 <= i < self.shape[0] and 0 <= j < self.shape[1]:
            return float(self.probabilities[i, j])
        return 0.0

    def _yaw(self, i: int, j: int) -> float:
        return 0.0 if self.yaw is None else float(self.yaw[i, j])


@dataclass(frozen=True, eq=False)
class CostMap:
    """Expected-time costs (nx, ny) of an ARPlace seen from a robot pose; lower is better."""

    costs: np.ndarray
    probabilities: np.ndarray
    distances: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    arm: str
    cell: float
    frame: Pose2D | None = None

    def best(self) -> tuple[float, float, float]:
        """(x, y, u) of the cheapest cell (the first such cell in x-major order on ties)."""
        i, j = np.unravel_index(int(np.argmin(self.costs)), self.costs.shape)
        return (float(self.xs[i]), float(self.ys[j]), float(self.costs[i, j]))


def merge(*places: ARPlace) -> ARPlace:
    """The element-wise product of places of one frame over the union of their extents."""
    if not places:
        raise ValueError("merge needs at least one ARPlace")
    first = places[0]
    for p in places[1:]:
        if not math.isclose(p.cell, first.cell, rel_tol=1e-9):
            raise ValueError(f"cannot merge places of {first.cell} m and {p.cell} m cells")
        if (p.frame is None) != (first.frame is None) or (
                p.frame is not None and not np.allclose(p.frame, first.frame, atol=1e-9)):
            raise ValueError(f"cannot merge places in different frames ({first.frame} and "
                             f"{p.frame}); draw them into one frame with union() first")
    cell = first.cell
    (x0, y0), (x1, y1) = _extent(places)
    prob = np.ones((x1 - x0, y1 - y0))
    for p in places:
        prob *= _embed(p.probabilities, p.origin, (x0, y0), prob.shape, 0.0)
    yaw = None
    if any(p.yaw is not None for p in places):
        # A place without a yaw map faces its edge (yaw 0). One base pose cannot face two
        # edges: cells where the places' yaws disagree fail.
        maps = [_embed(np.zeros(p.shape) if p.yaw is None else p.yaw, p.origin, (x0, y0),
                       prob.shape, np.nan) for p in places]
        yaw = np.zeros(prob.shape)
        for m in maps[::-1]:
            yaw = np.where(np.isnan(m), yaw, m)
        for m in maps:
            prob[~np.isnan(m) & (np.abs(_wrap(m - yaw)) > 1e-9)] = 0.0
    return ARPlace(prob, centres(x0, x1 - x0, cell), centres(y0, y1 - y0, cell),
                   "+".join(p.arm for p in places), cell, first.frame, yaw,
                   min(p.samples for p in places), sum(p.outside for p in places),
                   tuple(o for p in places for o in p.objects), sum(p.empty for p in places))


def union(*places: ARPlace, frame: Pose2D = (0.0, 0.0, 0.0), cell: float | None = None) -> ARPlace:
    """Places of several edge frames drawn into one grid of `frame` (the world by default).

    Each cell takes the best of the places (bilinear look-up, 0 outside a place), and its yaw
    map holds the base yaw, in `frame`, that faces the edge of the place it took.
    """
    if not places:
        raise ValueError("union needs at least one ARPlace")
    for p in places:
        if p.frame is None:
            raise ValueError(f"the {p.arm} place has no world frame (pass frame= to compute it)")
    frame = validate.pose(frame, "frame")
    cell = validate.positive(min(p.cell for p in places) if cell is None else cell, "cell")
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for p in places:
        corners = np.array([(x, y) for x in (p.xs[0] - p.cell / 2, p.xs[-1] + p.cell / 2)
                            for y in (p.ys[0] - p.cell / 2, p.ys[-1] + p.cell / 2)])
        local = _to_frame(frame, _from_frame(p.frame, corners))
        lo, hi = np.minimum(lo, local.min(axis=0)), np.maximum(hi, local.max(axis=0))
    (x0, x1), (y0, y1) = lattice(lo[0], hi[0], cell), lattice(lo[1], hi[1], cell)
    xs, ys = centres(x0, x1 - x0, cell), centres(y0, y1 - y0, cell)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    world = _from_frame(frame, np.column_stack([gx.ravel(), gy.ravel()]))
    from scipy import ndimage

    layers, yaws = [], []
    for p in places:
        local = _to_frame(p.frame, world)
        fi, fj = (local[:, 0] - p.xs[0]) / p.cell, (local[:, 1] - p.ys[0]) / p.cell
        layers.append(ndimage.map_coordinates(p.probabilities, [fi, fj], order=1,
                                              mode="constant", cval=0.0).reshape(gx.shape))
        yaw = np.full(gx.shape, wrap_angle(p.frame[2] - frame[2]))
        if p.yaw is not None:
            ni = np.clip(np.rint(fi).astype(int), 0, p.shape[0] - 1)
            nj = np.clip(np.rint(fj).astype(int), 0, p.shape[1] - 1)
            yaw = _wrap(yaw + p.yaw[ni, nj].reshape(gx.shape))
        yaws.append(yaw)
    layers, yaws = np.stack(layers), np.stack(yaws)
    source = np.argmax(layers, axis=0)
    pick = lambda a: np.take_along_axis(a, source[None], axis=0)[0]  # noqa: E731
    arms = list(dict.fromkeys(p.arm for p in places))
    objects = []
    for p in places:                      # object means, and handle directions, in `frame`
        for dx, y, dpsi in p.objects:
            ox, oy = _to_frame(frame, _from_frame(p.frame, np.array([[dx, y]])))[0]
            o = (float(ox), float(oy), float(wrap_angle(dpsi + p.frame[2] - frame[2])))
            if not any(np.allclose(o, q, atol=1e-9) for q in objects):   # one object, two edges
                objects.append(o)
    return ARPlace(np.clip(pick(layers), 0.0, 1.0), xs, ys, "|".join(arms), cell, frame,
                   pick(yaws), min(p.samples for p in places), sum(p.outside for p in places),
                   tuple(objects), sum(p.empty for p in places))


def with_cost(place: ARPlace, robot_pose: tuple[float, ...], failure_cost: float = 5.0,
              speed: float = 0.3) -> CostMap:
    """The cost u = (1 - P)·failure_cost + d/speed of each cell, d the straight-line distance
    from the robot (x, y[, yaw] in the place's grid frame); the paper's 5 s and 0.3 m/s."""
    x, y, _ = validate.pose(robot_pose, "robot_pose")
    failure_cost = validate.positive(failure_cost, "failure_cost")
    speed = validate.positive(speed, "speed")
    gx, gy = np.meshgrid(place.xs, place.ys, indexing="ij")
    dist = np.hypot(gx - x, gy - y)
    costs = (1.0 - place.probabilities) * failure_cost + dist / speed
    return CostMap(costs, place.probabilities, dist, place.xs, place.ys, place.arm, place.cell,
                   place.frame)


def _extent(places: tuple[ARPlace, ...]) -> tuple[tuple[int, int], tuple[int, int]]:
    """Union of the places' lattice index ranges: ((x0, y0), (x1, y1)), ends exclusive."""
    lo = np.min([p.origin for p in places], axis=0)
    hi = np.max([np.add(p.origin, p.shape) for p in places], axis=0)
    return (int(lo[0]), int(lo[1])), (int(hi[0]), int(hi[1]))


def _embed(a: np.ndarray, origin: tuple[int, int], at: tuple[int, int], shape: tuple[int, int],
           fill: float) -> np.ndarray:
    out = np.full(shape, fill)
    i, j = origin[0] - at[0], origin[1] - at[1]
    out[i:i + a.shape[0], j:j + a.shape[1]] = a
    return out


def _wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _from_frame(frame: Pose2D, pts: np.ndarray) -> np.ndarray:
    """Points (n, 2) of `frame` in its parent frame."""
    c, s = math.cos(frame[2]), math.sin(frame[2])
    return np.column_stack([frame[0] + c * pts[:, 0] - s * pts[:, 1],
                            frame[1] + s * pts[:, 0] + c * pts[:, 1]])


def _to_frame(frame: Pose2D, pts: np.ndarray) -> np.ndarray:
    """Points (n, 2) of the parent frame expressed in `frame`."""
    c, s = math.cos(frame[2]), math.sin(frame[2])
    dx, dy = pts[:, 0] - frame[0], pts[:, 1] - frame[1]
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy])
