"""The situations a model was learned in: the robot, the noise of its trials, the table heights.

The table heights are those of the trials the boundary models were learned from; a model with a
height term (`arplace.online.height`) also records the span of heights its height trials drew
(`height_span`), and it knows every table within it.

A model file records them (`rpl learn` writes them from the acquisition's trial conditions);
a file written before they were recorded reads as the conditions every model of this project
was then learned under (`LEGACY`): the two-armed Panda robot, noiseless trials, one table
0.75 m high. A run compares its world with them (`rpl.arplace_locations`) and says where the
model's probabilities are not calibrated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from projection.robots import DEFAULT_ROBOT

HEIGHT_TOLERANCE = 0.03
"""How far (m) a table's height may differ from every learned height before a run warns that
the places' probabilities are not calibrated for it."""


@dataclass(frozen=True)
class LearnedConditions:
    """The robot (its description's name), the noise profile of the trials (`noise["profile"]`
    and its standard deviations), the table heights (m) a model was learned at, and the span
    (m) of its height trials (None without them)."""

    robot: str = DEFAULT_ROBOT
    noise: dict = field(default_factory=lambda: {"profile": "noiseless"})
    table_heights: tuple[float, ...] = (0.75,)
    height_span: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not self.table_heights:
            raise ValueError("a model is learned at one table height at least")
        object.__setattr__(self, "table_heights", tuple(float(h) for h in self.table_heights))
        if self.height_span is not None:
            lo, hi = (float(v) for v in self.height_span)
            if not lo <= hi:
                raise ValueError(f"height span {lo}..{hi} m is empty")
            object.__setattr__(self, "height_span", (lo, hi))

    def height_gap(self, height: float) -> float:
        """How far (m) `height` lies from the nearest learned table height."""
        return min(abs(height - h) for h in self.table_heights)

    def knows_height(self, height: float, tolerance: float = HEIGHT_TOLERANCE) -> bool:
        """Whether a table of `height` is within `tolerance` of a learned height, or within the
        span of the height trials."""
        if self.height_span is not None and self.height_span[0] - 1e-9 <= height <= self.height_span[1] + 1e-9:
            return True
        return self.height_gap(height) <= tolerance + 1e-9

    def describe_heights(self) -> str:
        """The heights the model knows, for messages: "0.75 m", "0.75 m (0.30-1.20 m with the
        height term)"."""
        text = ", ".join(f"{h:.2f}" for h in self.table_heights) + " m"
        if self.height_span is not None:
            text += f" ({self.height_span[0]:.2f}-{self.height_span[1]:.2f} m with the height term)"
        return text

    def to_dict(self) -> dict:
        """Plain data for the model file."""
        out = {"robot": self.robot, "noise": dict(self.noise), "table_heights": list(self.table_heights)}
        if self.height_span is not None:
            out["height_span"] = list(self.height_span)
        return out

    @classmethod
    def from_dict(cls, data: dict | None) -> "LearnedConditions":
        """The conditions of `to_dict`; missing entries (older model files) take the defaults."""
        data = dict(data or {})
        legacy = cls()
        span = data.get("height_span")
        return cls(str(data.get("robot", legacy.robot)), dict(data.get("noise", legacy.noise)),
                   tuple(data.get("table_heights", legacy.table_heights)),
                   None if span is None else tuple(span))


LEGACY = LearnedConditions()
"""What a model file without a record of its conditions was learned under."""
