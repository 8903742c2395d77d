"""The classification boundary of one object pose as a closed contour (section 3.2, figure 6).

The classifier's decision function is evaluated on a fine grid over the acquisition rectangle
and the region where it is positive is traced with contourpy (matplotlib's contouring engine),
whose filled polygons are closed along the rectangle too. A PDM needs one simple closed curve per
pose, so: of several lobes the largest (by area) is kept and the others are reported as dropped;
holes inside it are filled (reported); a region that reaches the rectangle is closed along it and
reported as clipped (the acquisition grid did not bound it with failures).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from arplace.errors import EmptyRegionError
from arplace.online.model import Rect


@dataclass(frozen=True)
class Boundary:
    """A success region's outer contour (n, 2), counter-clockwise, not repeating its first point.

    `area` is the area inside the contour (holes filled); `lobes` the number of separate regions
    found, `dropped_area` the area of those not kept, `holes` the holes filled, `clipped` whether
    the contour runs along the rectangle.
    """

    contour: np.ndarray
    area: float
    lobes: int = 1
    dropped_area: float = 0.0
    holes: int = 0
    clipped: bool = False


def signed_area(polygon: np.ndarray) -> float:
    """Shoelace area of a polygon (n, 2): positive when counter-clockwise."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def centroid(polygon: np.ndarray) -> np.ndarray:
    """The area centroid (2,) of a polygon (n, 2); the vertex mean if its area is zero."""
    x, y = polygon[:, 0], polygon[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = cross.sum() / 2.0
    if abs(a) < 1e-15:
        return polygon.mean(axis=0)
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * a)


def success_boundary(decision: Callable[[np.ndarray], np.ndarray], rect: Rect,
                     step: float = 0.005) -> Boundary:
    """The contour of {decision > 0} inside `rect`, traced on a grid of about `step` metres."""
    import contourpy

    x0, x1, y0, y1 = rect
    gx = np.linspace(x0, x1, max(int(np.ceil((x1 - x0) / step)) + 1, 3))
    gy = np.linspace(y0, y1, max(int(np.ceil((y1 - y0) / step)) + 1, 3))
    mx, my = np.meshgrid(gx, gy)
    z = np.asarray(decision(np.column_stack([mx.ravel(), my.ravel()]))).reshape(mx.shape)
    gen = contourpy.contour_generator(gx, gy, z, fill_type=contourpy.FillType.OuterOffset)
    points, offsets = gen.filled(0.0, np.inf)
    regions = []
    for pts, offs in zip(points, offsets):
        rings = [_open_ring(pts[a:b]) for a, b in zip(offs[:-1], offs[1:])]
        outer = abs(signed_area(rings[0]))
        regions.append((outer - sum(abs(signed_area(r)) for r in rings[1:]), rings))
    regions = [r for r in regions if r[0] > 0.0 and len(r[1][0]) >= 3]
    if not regions:
        raise EmptyRegionError("no success region: the classifier predicts failure everywhere")
    regions.sort(key=lambda r: -r[0])
    area, rings = regions[0]
    outer = rings[0] if signed_area(rings[0]) > 0 else rings[0][::-1]
    tol = 0.5 * max(gx[1] - gx[0], gy[1] - gy[0])
    clipped = bool(np.any(outer[:, 0] <= x0 + tol) or np.any(outer[:, 0] >= x1 - tol)
                   or np.any(outer[:, 1] <= y0 + tol) or np.any(outer[:, 1] >= y1 - tol))
    return Boundary(np.ascontiguousarray(outer), abs(signed_area(outer)), len(regions),
                    float(sum(r[0] for r in regions[1:])), len(rings) - 1, clipped)


def _open_ring(ring: np.ndarray) -> np.ndarray:
    """A ring without its closing duplicate point."""
    if len(ring) > 1 and np.allclose(ring[0], ring[-1]):
        return ring[:-1]
    return ring
