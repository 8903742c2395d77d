"""What the robot believes: where it stands, and a planar pose with its covariance per object.

Where it stands is known exactly at the start of a projection (the world's robot pose) and to
within the localization error Σ_rob after each arrival (`BeliefStore.robot_cov`): a look
expresses what it sees through that believed pose, so an object's belief carries as much of
Σ_rob as the robot's pose has. Perception produces beliefs, the robot's belief store (`BeliefStore`, a World's `beliefs`)
keeps one per object name together with the estimate relative to the robot it came from, the
plan's object designators carry them, and ARPlace turns them into places to stand.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

    from projection.geometry import Pose2D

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


@dataclass(frozen=True)
class View:
    """An object's estimate relative to the robot at one stand: the stand's number, the mean
    (x, y, yaw) in the robot's frame and its 3x3 measurement covariance."""

    stand: int
    mean: Pose2D
    cov: "np.ndarray"


class BeliefStore(Mapping[str, Belief]):
    """The robot's beliefs: a read-only mapping of object names to their latest Belief, where
    the robot believes it stands (`robot`), how uncertain that is (`robot_cov`), and which
    stand that is (`stand`)."""

    def __init__(self, robot: Pose2D) -> None:
        self._robot = robot
        self._robot_cov = ZERO_COV
        self._stand = 0
        self._objects: dict[str, Belief] = {}
        self._views: dict[str, View] = {}

    def __getitem__(self, name: str) -> Belief:
        return self._objects[name]

    def __contains__(self, name: object) -> bool:
        return name in self._objects

    def __iter__(self) -> Iterator[str]:
        return iter(self._objects)

    def __len__(self) -> int:
        return len(self._objects)

    def __repr__(self) -> str:
        return f"BeliefStore(robot={self._robot}, stand={self._stand}, objects={self._objects})"

    @property
    def robot(self) -> Pose2D:
        """Where the robot believes its base stands (x, y, yaw)."""
        return self._robot

    @property
    def robot_cov(self) -> Covariance:
        """The covariance (x, y, yaw, robot frame) of the true base pose about the believed one:
        zero at the start (the pose is known), the arrival's error after a drive."""
        return self._robot_cov

    @property
    def stand(self) -> int:
        """How many times the robot has arrived somewhere; looks from one stand share one
        localization error."""
        return self._stand

    def view(self, name: str) -> View | None:
        """The estimate relative to the robot that the object's belief came from, if it came
        from perception."""
        return self._views.get(name)

    def arrive(self, pose: Pose2D, cov: Covariance = ZERO_COV) -> None:
        """The robot believes it stands at `pose`, a new stand, with its true pose off by an
        error of covariance `cov` (robot frame; zero: placed exactly, as in a trial)."""
        self._robot = pose
        self._robot_cov = cov
        self._stand += 1

    def update(self, name: str, belief: Belief, view: View | None = None) -> None:
        """Believe `belief` of object `name`; `view` is the estimate it came from (None when it
        did not come from a look, so the next look starts afresh)."""
        self._objects[name] = belief
        if view is None:
            self._views.pop(name, None)
        else:
            self._views[name] = view

    def clear(self, robot: Pose2D) -> None:
        """Believe nothing but that the robot stands at `robot` (a new projection begins)."""
        self._robot = robot
        self._robot_cov = ZERO_COV
        self._stand = 0
        self._objects.clear()
        self._views.clear()
