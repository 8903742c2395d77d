"""The Monte Carlo computation of an ARPlace from object pose samples (sections 4.1 and 4.2).

Each sample (Δx_obj, y, Δψ_obj) of the object's belief gives a boundary, from the regression and
the PDM, shifted by y along the edge; the boundaries are rasterised onto a grid of cells, the
(weighted) count divided by the total weight is the success probability of each cell given the
object's uncertainty, and the map is then conditioned on the robot's position uncertainty.
Samples whose (Δx_obj, Δψ_obj) lie outside the learned range are held at its edge (a quadratic
extrapolated beyond its data is not a boundary model); their number is recorded.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from arplace.conditioning import condition_on_robot, kernel_radius
from arplace.place import ARPlace
from arplace.raster import centres, lattice, rasterise

if TYPE_CHECKING:
    from arplace.model import ArmModel


def gaussian_samples(mean: np.ndarray, cov: np.ndarray, n: int,
                     rng: np.random.Generator) -> np.ndarray:
    """n samples (n, k) of N(mean, cov); cov may be singular."""
    vals, vecs = np.linalg.eigh(cov)
    factor = vecs * np.sqrt(np.clip(vals, 0.0, None))
    return mean + rng.standard_normal((n, len(mean))) @ factor.T


def place_from_objects(arm_model: ArmModel, objects: np.ndarray,
                       weights: np.ndarray | None, rob_cov: np.ndarray, cell: float,
                       frame: tuple[float, float, float] | None,
                       mean: tuple[float, float, float]) -> ARPlace:
    """The ARPlace of object samples (S, 3) = (Δx_obj, y, Δψ_obj), optionally weighted (S,)."""
    feats = np.column_stack([objects[:, 0], np.mod(objects[:, 2] + np.pi, 2 * np.pi) - np.pi])
    (xlo, xhi), (plo, phi) = arm_model.object_range
    held = np.column_stack([np.clip(feats[:, 0], xlo, xhi), np.clip(feats[:, 1], plo, phi)])
    clamped = int(np.count_nonzero(np.any(held != feats, axis=1)))
    polys = arm_model.boundaries(held)
    polys[:, :, 1] += objects[:, 1:2]
    rx, ry = kernel_radius(rob_cov, cell)
    lo, hi = polys.reshape(-1, 2).min(axis=0), polys.reshape(-1, 2).max(axis=0)
    x0, x1 = lattice(lo[0] - (rx + 1) * cell, hi[0] + (rx + 1) * cell, cell)
    y0, y1 = lattice(lo[1] - (ry + 1) * cell, hi[1] + (ry + 1) * cell, cell)
    xs, ys = centres(x0, x1 - x0, cell), centres(y0, y1 - y0, cell)
    total = len(objects) if weights is None else float(weights.sum())
    prob = condition_on_robot(rasterise(polys, xs, ys, weights) / total, cell, rob_cov)
    return ARPlace(prob, xs, ys, arm_model.arm, cell, frame, None, len(objects), clamped,
                   (tuple(float(v) for v in mean),))
