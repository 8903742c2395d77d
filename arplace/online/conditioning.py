"""Conditioning an ARPlace on the robot's position uncertainty (section 4.2, equation 11).

If the robot is sent to the cell centre f̂ and ends up at f ~ N(f̂, Σ_rob), its chance of success
is Σ_f P(success | f)·P(f | f̂, Σ_rob): a correlation of the probability map with the Gaussian
over the cells. The kernel holds the exact probability mass of each cell offset (the map is
piecewise constant over its cells), not samples of the density, so a σ below the cell size is
still right; it is truncated at 4σ and renormalised. A diagonal Σ_rob uses two 1-D kernels from
differences of the normal CDF; a correlated one a 2-D kernel integrated by 7 x 7 sub-samples per
cell (a singular correlated one is widened by (cell/10)² to have a density). Cells outside the
map count as probability 0 (the map's margin is sized so that this loses nothing). The
correlations are numpy's sliding windows times the kernel, what `scipy.ndimage.correlate` (and
`correlate1d`) with mode "constant" computes for these odd-sized kernels: importing
`scipy.ndimage` would cost every `rpl project` 0.15 s, a sixth of its run.
"""

from __future__ import annotations

import math

import numpy as np

TRUNCATE = 4.0
"""The kernel reaches this many standard deviations."""


def kernel_radius(cov: np.ndarray, cell: float) -> tuple[int, int]:
    """Half-widths (cells along x, along y) of the kernel of a 2x2 covariance."""
    return tuple(int(math.ceil(TRUNCATE * math.sqrt(max(cov[i, i], 0.0)) / cell)) for i in (0, 1))


def condition_on_robot(prob: np.ndarray, cell: float, cov: np.ndarray) -> np.ndarray:
    """The map (nx, ny) conditioned on a robot position covariance (2x2, edge frame)."""
    if not np.any(cov):
        return prob
    if cov[0, 1] == 0.0:
        out = prob
        for axis in (0, 1):
            kernel = _kernel_1d(math.sqrt(cov[axis, axis]), cell)
            if len(kernel) > 1:
                out = correlate(out, kernel[:, None] if axis == 0 else kernel[None, :])
        return np.clip(out, 0.0, 1.0)
    return np.clip(correlate(prob, _kernel_2d(cov, cell)), 0.0, 1.0)


def correlate(image: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """The correlation of a 2-D image with an odd-sized kernel centred on each cell, cells
    outside the image counting as 0 (scipy.ndimage.correlate, mode "constant")."""
    rx, ry = kernel.shape[0] // 2, kernel.shape[1] // 2
    padded = np.pad(image, ((rx, rx), (ry, ry)))
    windows = np.lib.stride_tricks.sliding_window_view(padded, kernel.shape)
    return np.einsum("ijkl,kl->ij", windows, kernel)


def _kernel_1d(sigma: float, cell: float) -> np.ndarray:
    """Probability mass of N(0, σ²) in each cell offset -r..r."""
    r = int(math.ceil(TRUNCATE * sigma / cell))
    if r == 0:
        return np.ones(1)
    edges = (np.arange(-r, r + 2) - 0.5) * cell / (sigma * math.sqrt(2.0))
    cdf = np.array([math.erf(e) for e in edges])
    mass = np.diff(cdf)
    return mass / mass.sum()


def _kernel_2d(cov: np.ndarray, cell: float, sub: int = 7) -> np.ndarray:
    """Probability mass of N(0, Σ) in each cell offset, by sub x sub samples per cell."""
    det = cov[0, 0] * cov[1, 1] - cov[0, 1] ** 2
    if det <= 1e-12 * max(cov[0, 0] * cov[1, 1], 1e-300):
        cov = cov + np.eye(2) * (cell / 10.0) ** 2
    rx, ry = kernel_radius(cov, cell)
    offs = (np.arange(sub) + 0.5) / sub - 0.5
    px = (np.arange(-rx, rx + 1)[:, None] + offs[None, :]).ravel() * cell
    py = (np.arange(-ry, ry + 1)[:, None] + offs[None, :]).ravel() * cell
    gx, gy = np.meshgrid(px, py, indexing="ij")
    inv = np.linalg.inv(cov)
    dens = np.exp(-0.5 * (inv[0, 0] * gx ** 2 + 2 * inv[0, 1] * gx * gy + inv[1, 1] * gy ** 2))
    mass = dens.reshape(2 * rx + 1, sub, 2 * ry + 1, sub).sum(axis=(1, 3))
    return mass / mass.sum()
