"""The timestamped record of what happened in a projection, for trace fluents and events.

A World's `Log` keeps them in time order, stamped by the world's clock. Record kinds and the
keys of their `data` (all values are str, int, float, bool or tuples of them):

- `robot-pose`: `pose` (x, y, yaw) true pose, `belief` (x, y, yaw) the robot's own estimate.
- `object-pose`: `object`, `pose` (x, y, z, yaw) of the object's frame (z of its bottom).
- `object-in-hand`: `object`, `arm`.
- `object-released`: `object`, `arm`, `height` (m of the object's bottom above the table top when
  the hand opens).
- `object-lifted`: `object`, `arm`, `height` (m of the object's bottom above the table top).
- `object-dropped`: `object`, `arm` (was in hand and is no longer held).
- `collision`: `a` ("robot"), `b` (table or object name, or "left-arm"/"right-arm" for the
  arms touching each other), `link` (robot link name), `depth` (m, positive = penetration).
- `object-perceived`: `object`, `mean` (x, y, yaw), `cov` (3x3 as nested tuples), `distance` (m).
- `operation`: `name` (navigate, perceive, pick-up, put-down), `status` (started, succeeded,
  failed), `reason` ("" unless failed), `args` (tuple of plain values).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, overload

from projection.clock import Clock

if TYPE_CHECKING:
    from projection.geometry import Pose2D

RECORD_KINDS = ("robot-pose", "object-pose", "object-in-hand", "object-released", "object-lifted",
                "object-dropped", "collision", "object-perceived", "operation")
"""Every kind a LogRecord can have."""


@dataclass(frozen=True)
class LogRecord:
    """One timestamped observation of the simulation: a fluent change or an event."""

    time: float
    kind: str
    data: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in RECORD_KINDS:
            raise ValueError(f"unknown log record kind {self.kind!r}")


def plain(value: object) -> object:
    """Convert numpy scalars and arrays (nested) to floats and tuples for a LogRecord."""
    if isinstance(value, (str, bool)) or value is None:
        return value
    if isinstance(value, int) and not hasattr(value, "dtype"):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if hasattr(value, "tolist"):
        return plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(plain(v) for v in value)
    return float(value)  # type: ignore[arg-type]


ObjectPose = tuple[float, float, float, float]
"""An object frame's (x, y, z, yaw), z of its bottom."""


class Log(Sequence[LogRecord]):
    """The records of one projection in time order (a read-only sequence), each stamped with
    the time of the world's clock when it was recorded."""

    def __init__(self, clock: Clock) -> None:
        self._clock = clock
        self._records: list[LogRecord] = []
        self._object_poses: dict[str, ObjectPose] = {}  # as last logged, by object name

    @overload
    def __getitem__(self, index: int) -> LogRecord: ...
    @overload
    def __getitem__(self, index: slice) -> list[LogRecord]: ...

    def __getitem__(self, index):
        return self._records[index]

    def __len__(self) -> int:
        return len(self._records)

    def __iter__(self) -> Iterator[LogRecord]:
        return iter(self._records)

    def record(self, kind: str, **data: object) -> None:
        """Append a record of `kind` at the clock's current time."""
        self._records.append(LogRecord(round(self._clock.now(), 6), kind,
                                       {k: plain(v) for k, v in data.items()}))

    def record_robot_pose(self, pose: Pose2D, belief: Pose2D) -> None:
        """Log the robot's true base pose together with where it believes it is."""
        self.record("robot-pose", pose=pose, belief=belief)

    def record_moved_objects(self, poses: Mapping[str, ObjectPose], threshold: float = 0.005) -> None:
        """Log the objects whose pose changed by more than `threshold` (m, or 10x rad) since
        they were last logged (every object the first time)."""
        for name, pose in poses.items():
            last = self._object_poses.get(name)
            if last is None or (math.dist(pose[:3], last[:3]) > threshold
                                or abs(math.remainder(pose[3] - last[3], 2 * math.pi)) > 10 * threshold):
                self._object_poses[name] = pose
                self.record("object-pose", object=name, pose=pose)

    def clear(self) -> None:
        """Forget every record and every logged pose (a new projection begins)."""
        self._records.clear()
        self._object_poses.clear()
