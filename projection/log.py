"""The timestamped record of what happened in a projection, for trace fluents and events.

Record kinds and the keys of their `data` (all values are str, int, float, bool or tuples of them):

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

from dataclasses import dataclass, field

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
