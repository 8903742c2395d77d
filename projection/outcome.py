"""The result of a process-module operation in the projection (navigate, perceive, pick-up,
put-down): success, the failure reason, the simulated time it took, what was perceived."""

from __future__ import annotations

from dataclasses import dataclass, field

from projection.belief import Belief


@dataclass(frozen=True)
class Outcome:
    """Result of one operation (plain data); `reason` is "" on success."""

    success: bool
    reason: str = ""
    duration: float = 0.0
    belief: Belief | None = None
    details: dict[str, object] = field(default_factory=dict)
