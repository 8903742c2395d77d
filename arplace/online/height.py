"""The table's height: a factored term that carries a model to tables it was not learned at.

The Generalized Success Model is learned at one table height (the trial table's, 0.75 m). A
`HeightTerm` is the probability that an action succeeds at a table `h` m high from a stand where
it succeeds at the learned height, for an object at (Δx_obj, Δψ_obj):

    P(success at h | cell) = P_GSM(cell) · q(h | Δx_obj, Δψ_obj)

q is a logistic regression whose features are piecewise-linear ("hat") functions of h on
`knots`, each also multiplied by Δx_obj, cos Δψ_obj and sin Δψ_obj, learned from height trials:
the same stand as at the learned height, the table raised or lowered
(`arplace.acquisition.heights`, `arplace.learning.height`). The term treats the place's shape as
the same at every height: it scales the map (a high table makes every stand less likely to
work), it does not move it. Outside `knots`' span the model knows nothing, and q is 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

FACTORS = 4
"""What each hat function of h is multiplied by: 1, Δx_obj, cos Δψ_obj, sin Δψ_obj."""

SPAN_TOLERANCE = 1e-6
"""How far (m) a height may lie outside the knots' span and still count as inside it."""


def hats(height: np.ndarray | float, knots: np.ndarray) -> np.ndarray:
    """The piecewise-linear basis (n, K) of heights (n,) on K knots: each row sums to 1."""
    h = np.clip(np.atleast_1d(np.asarray(height, dtype=float)), knots[0], knots[-1])
    eye = np.eye(len(knots))
    return np.column_stack([np.interp(h, knots, eye[k]) for k in range(len(knots))])


def features(height: np.ndarray | float, dx_obj: np.ndarray | float, dpsi_obj: np.ndarray | float,
             knots: np.ndarray) -> np.ndarray:
    """Features (n, 4K) of trials at heights (n,) for objects at (Δx_obj, Δψ_obj) (n, or one)."""
    b = hats(height, knots)
    n = len(b)
    x = np.broadcast_to(np.asarray(dx_obj, dtype=float), (n,))
    psi = np.broadcast_to(np.asarray(dpsi_obj, dtype=float), (n,))
    return np.hstack([b, b * x[:, None], b * np.cos(psi)[:, None], b * np.sin(psi)[:, None]])


@dataclass(frozen=True, eq=False)
class HeightTerm:
    """q(h | Δx_obj, Δψ_obj) of one action: success at a table h m high, given success from
    the same stand at `learned` m.

    `knots` (K,) are the heights (m) of the hat functions, spanning the heights the trials drew;
    the features are standardized by `offset` and `scale` before `weights` apply; `report` holds
    the learning figures.
    """

    action: str
    learned: float
    knots: np.ndarray
    intercept: float
    weights: np.ndarray
    offset: np.ndarray
    scale: np.ndarray
    report: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        knots = np.asarray(self.knots, dtype=float)
        if knots.ndim != 1 or len(knots) < 2 or not np.all(np.diff(knots) > 0) \
                or not np.all(np.isfinite(knots)):
            raise ValueError(f"height term knots must be 2 or more increasing heights, got {knots}")
        object.__setattr__(self, "knots", knots)
        n = (FACTORS * len(knots),)
        for name in ("weights", "offset", "scale"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != n or not np.all(np.isfinite(a)):
                raise ValueError(f"height term {name} must be {n[0]} finite numbers, got {a.shape}")
            object.__setattr__(self, name, a)
        if not math.isfinite(self.intercept) or np.any(self.scale <= 0):
            raise ValueError("height term intercept must be finite and its scales positive")
        if not knots[0] <= self.learned <= knots[-1]:
            raise ValueError(f"the learned height {self.learned} m lies outside the knots "
                             f"{knots[0]:.3f}..{knots[-1]:.3f} m")

    @property
    def span(self) -> tuple[float, float]:
        """The lowest and highest table (m) the term knows."""
        return float(self.knots[0]), float(self.knots[-1])

    def covers(self, height: float) -> bool:
        """Whether a table `height` m high lies within the heights the trials drew."""
        lo, hi = self.span
        return lo - SPAN_TOLERANCE <= height <= hi + SPAN_TOLERANCE

    def success(self, height: np.ndarray | float, dx_obj: np.ndarray | float,
                dpsi_obj: np.ndarray | float) -> np.ndarray:
        """q (n,) at heights (n,) for objects at (Δx_obj, Δψ_obj); 0 outside the span."""
        z = (features(height, dx_obj, dpsi_obj, self.knots) - self.offset) / self.scale
        q = 1.0 / (1.0 + np.exp(-np.clip(z @ self.weights + self.intercept, -50.0, 50.0)))
        h = np.atleast_1d(np.asarray(height, dtype=float))
        inside = (h >= self.knots[0] - SPAN_TOLERANCE) & (h <= self.knots[-1] + SPAN_TOLERANCE)
        return np.where(inside, q, 0.0)

    def factor(self, height: float, dx_obj: float, dpsi_obj: float) -> float:
        """What a place's probabilities are multiplied by at a table `height` m high: q(h)
        relative to q at the learned height (so that the learned height keeps the GSM's P),
        at most 1."""
        if abs(height - self.learned) <= SPAN_TOLERANCE:
            return 1.0
        q = self.success(np.array([height, self.learned]), dx_obj, dpsi_obj)
        return float(min(1.0, q[0] / q[1])) if q[1] > 0 else 0.0
