"""Landmarks in correspondence on the boundaries of all object poses (the paper's appendix B).

Each boundary is resampled densely and uniformly by arc length, starting where the ray from its
centroid towards the table (+x) leaves it and running counter-clockwise; a landmark is an index
into that resampling. The m landmarks start equally spaced. Then, as written in appendix B, the
cost (2 - e)·l² is minimised greedily, one landmark at a time: e is the energy in the first d
modes of the PDM of the current landmarks, l the mean distance between the landmarks and their
reconstruction from those d modes. For landmark i of boundary k, every admissible position along
boundary k is tried and the cheapest kept (the current one on ties); sweeps over all (i, k) repeat
until a sweep lowers the cost by less than `tol` (relative). This is done for d = 1, and d is
incremented, continuing from the landmarks found, until the energy after the search is at least
`energy` (95 %).

The appendix does not bound the moves. Unbounded, the search lowers l by crowding landmarks where
the boundaries agree, and the polygon through them stops describing the boundary; so the arc
length between consecutive landmarks is kept within [min_gap, max_gap] times the uniform spacing.
Landmarks keep their order; the whole set may rotate along a boundary.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from arplace.learning.boundary import centroid, signed_area


@dataclass(frozen=True)
class LandmarkParams:
    """Settings of the landmark search: m, the energy target and the move bounds."""

    landmarks: int = 20
    energy: float = 0.95
    resolution: int = 16
    min_gap: float = 0.5
    max_gap: float = 1.5
    tol: float = 1e-6
    max_sweeps: int = 30


@dataclass(frozen=True)
class LandmarkSearch:
    """The landmarks (n, m, 2) found, the d reached, and how the search went."""

    landmarks: np.ndarray
    d: int
    energy: float
    mean_distance: float
    cost: float
    sweeps: list[int] = field(default_factory=list)
    history: list[tuple[int, float, float, float]] = field(default_factory=list)
    initial_cost: float = 0.0
    area_ratio: float = 1.0


def resample(contour: np.ndarray, samples: int) -> np.ndarray:
    """`samples` points evenly spaced by arc length on a closed contour, from its start point."""
    contour = np.asarray(contour, dtype=float)
    if signed_area(contour) < 0:
        contour = contour[::-1]
    cy = centroid(contour)[1]
    contour = np.roll(contour, -_start_vertex(contour), axis=0)
    start = _ray_exit(contour, cy)
    ring = np.vstack([start, contour, start])
    seg = np.hypot(*np.diff(ring, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] <= 0:
        raise ValueError("a boundary has zero length")
    at = np.arange(samples) * arc[-1] / samples
    return np.column_stack([np.interp(at, arc, ring[:, 0]), np.interp(at, arc, ring[:, 1])])


def _start_vertex(contour: np.ndarray) -> int:
    """Index of the vertex just after the point where the centroid's +x ray leaves the contour."""
    cy = centroid(contour)[1]
    a, b = contour, np.roll(contour, -1, axis=0)
    crosses = (a[:, 1] <= cy) != (b[:, 1] <= cy)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (cy - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    x = np.where(crosses, x, -np.inf)
    if not np.isfinite(x).any():
        return 0
    return (int(np.argmax(x)) + 1) % len(contour)


def _ray_exit(contour: np.ndarray, cy: float) -> np.ndarray:
    """The point on the segment ending at contour[0] where the line y = cy crosses it."""
    a, b = contour[-1], contour[0]
    if (a[1] <= cy) == (b[1] <= cy) or a[1] == b[1]:
        return b
    t = (cy - a[1]) / (b[1] - a[1])
    return a + t * (b - a)


def pdm_cost(stack: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cost (2 - e)·l², energy e and mean distance l of landmark sets (C, n, m, 2) with d modes."""
    c, n, m, _ = stack.shape
    x = stack.reshape(c, n, 2 * m)
    x = x - x.mean(axis=1, keepdims=True)
    gram = x @ x.transpose(0, 2, 1)                 # (C, n, n): the covariance's spectrum
    vals, vecs = np.linalg.eigh(gram)
    vals, vecs = np.clip(vals[:, ::-1], 0.0, None), vecs[:, :, ::-1]
    total = vals.sum(axis=1)
    energy = np.divide(vals[:, :d].sum(axis=1), total, out=np.ones(c), where=total > 0)
    v = vecs[:, :, :d]
    residual = x - v @ (v.transpose(0, 2, 1) @ x)          # sample-space projection = P_d P_dᵀ x
    dist = np.sqrt((residual.reshape(c, n, m, 2) ** 2).sum(axis=3)).mean(axis=(1, 2))
    return (2.0 - energy) * dist ** 2, energy, dist


def place_landmarks(contours: list[np.ndarray],
                    params: LandmarkParams = LandmarkParams()) -> LandmarkSearch:
    """Landmarks in correspondence on the closed contours (one per object pose), appendix B."""
    n, m = len(contours), params.landmarks
    if n < 2:
        raise ValueError(f"landmark search needs at least 2 boundaries, got {n}")
    if m < 3:
        raise ValueError(f"need at least 3 landmarks, got {m}")
    res = m * params.resolution
    dense = np.stack([resample(c, res) for c in contours])            # (n, R, 2)
    pos = np.tile(np.arange(m) * params.resolution, (n, 1))           # unwrapped, increasing
    gmin = max(1, int(np.ceil(params.min_gap * params.resolution)))
    gmax = max(gmin, int(np.floor(params.max_gap * params.resolution)))
    rows = np.arange(n)[:, None]

    def points(p: np.ndarray) -> np.ndarray:
        return dense[rows, p % res]

    def cost_of(p: np.ndarray, d: int) -> tuple[float, float, float]:
        cost, energy, dist = pdm_cost(points(p)[None], d)
        return float(cost[0]), float(energy[0]), float(dist[0])

    d_max = min(n - 1, 2 * m)
    d, sweeps, history = 1, [], []
    initial = cost_of(pos, 1)[0]
    while True:
        current = cost_of(pos, d)[0]
        done = 0
        for _ in range(params.max_sweeps):
            before = current
            for i in range(m):
                for k in range(n):
                    current = _move(dense, pos, k, i, d, gmin, gmax, res, current)
            done += 1
            if before - current <= params.tol * max(before, 1e-300):
                break
        sweeps.append(done)
        cost, energy, dist = cost_of(pos, d)
        history.append((d, cost, energy, dist))
        if energy >= params.energy or d >= d_max:
            break
        d += 1
    lm = points(pos)
    ratio = min(signed_area(lm[k]) / max(signed_area(dense[k]), 1e-300) for k in range(n))
    return LandmarkSearch(lm, d, energy, dist, cost, sweeps, history, initial, float(ratio))


def _move(dense: np.ndarray, pos: np.ndarray, k: int, i: int, d: int, gmin: int, gmax: int,
          res: int, current: float) -> float:
    """Put landmark i of boundary k at its cheapest admissible position; return the new cost."""
    m = pos.shape[1]
    prev = pos[k, i - 1] - (res if i == 0 else 0)
    nxt = pos[k, (i + 1) % m] + (res if i == m - 1 else 0)
    lo, hi = max(prev + gmin, nxt - gmax), min(nxt - gmin, prev + gmax)
    if hi <= lo:
        return current
    cands = np.arange(lo, hi + 1)
    stack = np.repeat(dense[np.arange(dense.shape[0])[:, None], pos % res][None], len(cands), 0)
    stack[:, k, i] = dense[k, cands % res]
    costs = pdm_cost(stack, d)[0]
    best = int(np.argmin(costs))
    if costs[best] < current - 1e-15 * max(current, 1.0) and cands[best] != pos[k, i]:
        pos[k, i] = cands[best]
        return float(costs[best])
    return current
