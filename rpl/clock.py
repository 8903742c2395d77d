"""Where task times come from: wall time on a robot, simulated seconds in the simulator."""

from __future__ import annotations

from typing import Protocol


class Clock(Protocol):
    """A source of the current time in seconds."""

    def now(self) -> float:
        """The current time in seconds."""


class SimClock:
    """A simulated clock that only moves when told to."""

    def __init__(self, start: float = 0.0):
        self.time = float(start)

    def now(self) -> float:
        """The current simulated time."""
        return self.time

    def advance(self, seconds: float) -> None:
        """Let `seconds` of simulated time pass."""
        if seconds < 0:
            raise ValueError(f"time cannot go backwards ({seconds} s)")
        self.time += seconds


class WorldClock:
    """The simulated clock of a projection world (its `time`), to the microsecond as its log
    records are."""

    def __init__(self, world: object):
        self.world = world

    def now(self) -> float:
        """The world's simulated time in seconds."""
        return round(self.world.clock.now(), 6)  # type: ignore[attr-defined]
