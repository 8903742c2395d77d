"""Poses and beliefs as the plan language sees them: plain types and angle arithmetic, no numpy.

The simulation's own types (`projection.geometry.Pose2D`, `projection.belief.Belief`) fit these;
the language core names these so that it loads without the simulator.
"""

from __future__ import annotations

import math
from typing import Protocol

Pose2D = tuple[float, float, float]
"""A planar pose (x, y, yaw) in metres and radians, world frame."""


class Belief(Protocol):
    """What the robot believes about an object, as an object designator carries it."""

    @property
    def name(self) -> str:
        """The object's name."""

    @property
    def mean(self) -> Pose2D:
        """Its most likely planar pose."""


def wrap_angle(angle: float) -> float:
    """An angle mapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
