"""Checks of on-line inputs: one-line ValueErrors that name the bad value."""

from __future__ import annotations

import numpy as np


def vector(value: object, size: int, name: str) -> np.ndarray:
    """A finite float vector of `size` entries."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} numbers, got {value!r}") from None
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def covariance(value: object, size: int, name: str) -> np.ndarray:
    """A finite, symmetric, positive semi-definite size x size matrix (None is zero)."""
    if value is None:
        return np.zeros((size, size))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a {size}x{size} matrix, got {value!r}") from None
    if arr.shape != (size, size):
        raise ValueError(f"{name} must have shape ({size}, {size}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    scale = max(float(np.abs(arr).max()), 1e-300)
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-9 * scale):
        raise ValueError(f"{name} must be symmetric, got {arr.tolist()}")
    arr = 0.5 * (arr + arr.T)
    low = float(np.linalg.eigvalsh(arr)[0])
    if low < -1e-9 * scale:
        raise ValueError(f"{name} must be positive semi-definite (smallest eigenvalue {low:.3g}), "
                         f"got {arr.tolist()}")
    return arr


def count(value: object, name: str, minimum: int = 1) -> int:
    """An integer of at least `minimum`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def positive(value: object, name: str) -> float:
    """A finite number > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return v


def pose(value: object, name: str) -> tuple[float, float, float]:
    """A finite planar pose (x, y, yaw); (x, y) alone gets yaw 0."""
    try:
        arr = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (x, y[, yaw]), got {value!r}") from None
    if arr.shape not in ((2,), (3,)) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (x, y[, yaw]), got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]) if len(arr) == 3 else 0.0)
