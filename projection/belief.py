"""What the robot believes about an object: a planar pose with its covariance, by object name.

Perception produces beliefs, the robot's belief store keeps one per object name, the plan's
object designators carry them, and ARPlace turns them into places to stand.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from projection.geometry import Pose2D

if TYPE_CHECKING:
    import numpy as np

Covariance = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
"""A 3x3 covariance over (x, y, yaw) as nested tuples (plain data, printable in a trace)."""

ZERO_COV: Covariance = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
"""The covariance of a pose known exactly."""


@dataclass(frozen=True)
class Belief:
    """A perceived object: its name, mean planar pose (x, y, yaw, world frame) and covariance."""

    name: str
    mean: Pose2D
    cov: Covariance = ZERO_COV

    @property
    def cov_matrix(self) -> "np.ndarray":
        """The covariance as a 3x3 numpy array."""
        import numpy as np

        return np.array(self.cov)
