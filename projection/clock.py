"""The simulated clock of a World: seconds of projected time since it was built or reset.

Physics steps, kinematic motions (driving, transits) and waiting move it forward; nothing moves
it back but a reset. It is a clock in `rpl.clock`'s sense (it has `now()`).
"""

from __future__ import annotations


class Clock:
    """Simulated seconds; moved forward by the operations, back to zero by `reset`."""

    def __init__(self) -> None:
        self._time = 0.0

    def now(self) -> float:
        """Simulated seconds since the start."""
        return self._time

    def advance(self, seconds: float) -> None:
        """Let `seconds` of simulated time pass."""
        self._time += seconds

    def advance_to(self, time: float) -> None:
        """Move the clock to `time` (a timed motion's own timestamps, not a sum of steps)."""
        if time < self._time:
            raise ValueError(f"the clock cannot go back from {self._time} s to {time} s")
        self._time = time

    def reset(self) -> None:
        """Back to zero: what happened so far is not on the clock."""
        self._time = 0.0
