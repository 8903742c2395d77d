"""The Point Distribution Model over the boundaries of all object poses (section 3.3).

The n boundaries of m landmarks are the columns of H (2m x n), each the concatenation of the
landmarks' Δx_rob and then their Δy_rob coordinates. The PDM is the mean column H̄ and the
eigenvectors P of the covariance of H (the principal modes of variation); a boundary is
h = H̄ + P·b, b its deformation weights. The first d modes holding at least the requested share
of the energy (the sum of the eigenvalues) are the ones the model uses on-line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PointDistributionModel:
    """Mean (2m,), modes (2m, r) by falling eigenvalue, eigenvalues (r,), and the d kept."""

    mean: np.ndarray
    modes: np.ndarray
    eigenvalues: np.ndarray
    d: int

    @classmethod
    def fit(cls, landmarks: np.ndarray, energy: float = 0.95, d: int | None = None
            ) -> "PointDistributionModel":
        """The PDM of landmark sets (n, m, 2); d, unless given, the fewest modes with `energy`."""
        h = to_columns(landmarks)
        n = h.shape[1]
        if n < 2:
            raise ValueError(f"a PDM needs at least 2 boundaries, got {n}")
        mean = h.mean(axis=1)
        u, s, _ = np.linalg.svd(h - mean[:, None], full_matrices=False)
        vals = s ** 2 / (n - 1)
        keep = vals > vals[0] * 1e-12 if vals[0] > 0 else np.zeros(len(vals), bool)
        u, vals = u[:, keep], vals[keep]
        # A deterministic sign: the largest component of each mode is positive.
        big = np.argmax(np.abs(u), axis=0)
        u = u * np.sign(u[big, np.arange(u.shape[1])])
        if d is None:
            cum = np.cumsum(vals) / vals.sum() if len(vals) else np.ones(0)
            d = int(np.searchsorted(cum, energy - 1e-12) + 1) if len(vals) else 0
        if not 0 <= d <= len(vals):
            raise ValueError(f"d = {d} modes requested, the PDM has {len(vals)}")
        return cls(mean, u, vals, d)

    @property
    def landmarks(self) -> int:
        """Number of landmarks per boundary."""
        return len(self.mean) // 2

    @property
    def energy(self) -> np.ndarray:
        """Share of the energy in each mode (r,)."""
        total = self.eigenvalues.sum()
        return self.eigenvalues / total if total > 0 else np.zeros_like(self.eigenvalues)

    def weights(self, landmarks: np.ndarray, modes: int | None = None) -> np.ndarray:
        """Deformation weights (n, modes) of landmark sets (n, m, 2); all modes by default."""
        r = self.modes.shape[1] if modes is None else modes
        return (to_columns(landmarks) - self.mean[:, None]).T @ self.modes[:, :r]

    def reconstruct(self, weights: np.ndarray) -> np.ndarray:
        """Landmark sets (S, m, 2) from weights (S, k) of the first k modes."""
        weights = np.atleast_2d(np.asarray(weights, dtype=float))
        h = self.mean[None, :] + weights @ self.modes[:, :weights.shape[1]].T
        return from_rows(h)


def to_columns(landmarks: np.ndarray) -> np.ndarray:
    """H (2m, n) from landmark sets (n, m, 2): x coordinates, then y coordinates."""
    landmarks = np.asarray(landmarks, dtype=float)
    return np.concatenate([landmarks[:, :, 0], landmarks[:, :, 1]], axis=1).T


def from_rows(h: np.ndarray) -> np.ndarray:
    """Landmark sets (S, m, 2) from boundary rows (S, 2m)."""
    s, two_m = h.shape
    return h.reshape(s, 2, two_m // 2).transpose(0, 2, 1)
