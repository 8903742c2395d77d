"""Scan-line rasterisation of many polygons onto one grid of cells: the histogram of section 4.1.

A cell counts for a polygon when its centre is inside it by the even-odd rule (the rule of
`matplotlib.path.Path.contains_points`, to which it is equal cell for cell). Scan lines run
through the cell centres of each x column. Every polygon edge crosses a contiguous run of scan
lines, found from its end points' column indices; all crossings of all polygons are generated
at once, sorted by (line, polygon, y), and consecutive pairs bound the inside runs, each of which
adds its weight to a difference array that one cumulative sum turns into counts.
"""

from __future__ import annotations

import numpy as np


def lattice(lo: float, hi: float, cell: float) -> tuple[int, int]:
    """Index range [i0, i1) of the lattice cells (centres (i + 0.5)·cell) that cover [lo, hi]."""
    i0 = int(np.floor(lo / cell))
    return i0, max(int(np.floor(hi / cell)) + 1, i0 + 1)


def centres(i0: int, n: int, cell: float) -> np.ndarray:
    """Centres of the lattice cells i0 .. i0 + n - 1."""
    return (np.arange(i0, i0 + n) + 0.5) * cell


def rasterise(polygons: np.ndarray, xs: np.ndarray, ys: np.ndarray,
              weights: np.ndarray | None = None) -> np.ndarray:
    """Summed weights (len(xs), len(ys)) of the polygons (S, m, 2) that contain each cell centre.

    `xs` and `ys` are evenly spaced increasing cell centres; `weights` (S,) defaults to ones, so
    that the result counts polygons. A polygon is closed implicitly (last vertex to the first).
    """
    polygons = np.asarray(polygons, dtype=float)
    n_poly, m = polygons.shape[:2]
    nx, ny = len(xs), len(ys)
    if n_poly == 0 or nx == 0 or ny == 0:
        return np.zeros((nx, ny))
    sx = xs[1] - xs[0] if nx > 1 else 1.0
    sy = ys[1] - ys[0] if ny > 1 else 1.0
    ax, ay = polygons[:, :, 0].ravel(), polygons[:, :, 1].ravel()
    nxt = np.roll(np.arange(n_poly * m).reshape(n_poly, m), -1, axis=1).ravel()
    # Column index of the first scan line at or right of each vertex. An edge crosses the lines
    # [min, max) of its ends' indices: the half-open rule in integers, so every polygon crosses
    # every line an even number of times, whatever the rounding.
    col = np.clip(np.ceil((ax - xs[0]) / sx), 0, nx).astype(np.intp)
    first_line, count = np.minimum(col, col[nxt]), np.abs(col[nxt] - col)
    edge = np.repeat(np.arange(n_poly * m), count)
    line = first_line[edge] + np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
    bx, by = ax[nxt][edge], ay[nxt][edge]
    eax, eay = ax[edge], ay[edge]
    y = eay + (np.asarray(xs)[line] - eax) * (by - eay) / (bx - eax)
    poly = edge // m
    # Sort by (line, polygon, y) with one float key: group number times a span wider than all
    # y, plus y (exact to ~1e-11 m for any grid of this package; np.lexsort is 6x slower).
    low = y.min() if len(y) else 0.0
    span = (y.max() - low if len(y) else 0.0) + 1.0
    order = np.argsort((line * n_poly + poly) * span + (y - low))
    y, line, poly = y[order], line[order], poly[order]
    row = line[0::2] * (ny + 1)
    start = np.clip(np.ceil((y[0::2] - ys[0]) / sy), 0, ny).astype(np.intp)
    end = np.clip(np.ceil((y[1::2] - ys[0]) / sy), 0, ny).astype(np.intp)
    w = None if weights is None else np.asarray(weights, dtype=float)[poly[0::2]]
    size = nx * (ny + 1)
    diff = np.bincount(row + start, weights=w, minlength=size)
    diff -= np.bincount(row + end, weights=w, minlength=size)
    return np.cumsum(diff.reshape(nx, ny + 1), axis=1)[:, :ny]
