"""The grid of an acquisition: object poses times base positions, per arm, as cells.

Object poses are (Δx_obj, Δψ_obj), base positions (Δx_rob, Δy_rob), both in the table-edge frame
of `projection.locations`; the left arm's base positions mirror the right arm's. Object poses
that the world would reject (a handle hanging over the edge, a mug nearer to another edge) are
skipped, never run.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Iterable, Sequence

import numpy as np

from arplace.acquisition.cells import Cell, TrialConditions
from arplace.acquisition.store import key_value
from projection.locations import nearest_edge, object_features
from rpl.sexp import InputError


def parse_size(text: str | Sequence[int], what: str = "size") -> tuple[int, int]:
    """'4x4' (or a pair) as (4, 4); InputError naming the value otherwise."""
    if isinstance(text, str):
        parts = text.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise InputError(f"{what} {text!r} is not of the form NxM (e.g. 4x4)")
        pair = (int(parts[0]), int(parts[1]))
    else:
        pair = tuple(text)
        if len(pair) != 2 or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool)
                                     for v in pair):
            raise InputError(f"{what} {text!r} is not a pair of integers")
        pair = (int(pair[0]), int(pair[1]))
    if min(pair) < 1:
        raise InputError(f"{what} {pair[0]}x{pair[1]} needs at least one value on each axis")
    return pair


@dataclass(frozen=True)
class TrialGrid:
    """The object poses and base positions of an acquisition, as sizes and ranges.

    `poses` = (number of Δx_obj values, number of Δψ_obj values), `bases` = (number of Δx_rob
    values, number of Δy_rob values), each spread evenly over its range (a single value is the
    range's start). `dy_rob` is the right arm's range; the left arm's is its mirror image.

    The shipped model's Δx_obj reaches 0.85 m, beyond the far edge of a deep kitchen counter. The bases' rectangle holds every
    base the capability map passes, with failing rows around it: for a mug 0.6 m in, Δx_rob
    -0.30 to -0.52 m (trials succeed from -0.34 and -0.43 m; for the right arm with Δψ_obj
    -1.5 rad none of those tried did), for one 0.1 m in, back to -0.97 m.
    """

    poses: tuple[int, int] = (4, 4)
    bases: tuple[int, int] = (11, 17)
    dx_obj: tuple[float, float] = (0.10, 0.60)
    dpsi_obj: tuple[float, float] = (-1.5, 1.5)
    dx_rob: tuple[float, float] = (-1.15, -0.25)
    dy_rob: tuple[float, float] = (-0.75, 1.25)

    def __post_init__(self) -> None:
        object.__setattr__(self, "poses", parse_size(self.poses, "object poses"))
        object.__setattr__(self, "bases", parse_size(self.bases, "base grid"))
        counts = {"dx_obj": self.poses[0], "dpsi_obj": self.poses[1], "dx_rob": self.bases[0],
                  "dy_rob": self.bases[1]}
        for name, n in counts.items():
            lo, hi = _pair(getattr(self, name), name)
            if lo == hi and n > 1:
                raise InputError(f"{name} range ({lo}, {hi}) is one value but {n} were asked for")
            object.__setattr__(self, name, (lo, hi))

    @classmethod
    def from_sizes(cls, poses: str | Sequence[int] = "4x4",
                   bases: str | Sequence[int] = "11x17") -> "TrialGrid":
        """The default ranges with the given sizes ('4x4', '11x17' as on the command line)."""
        return cls(parse_size(poses, "object poses"), parse_size(bases, "base grid"))

    def object_poses(self) -> np.ndarray:
        """(N, 2) object poses (Δx_obj, Δψ_obj), Δx_obj the slow axis."""
        xs = np.linspace(*self.dx_obj, self.poses[0])
        psis = np.linspace(*self.dpsi_obj, self.poses[1])
        return np.array([(x, p) for x in xs for p in psis])

    def base_positions(self, mirrored: bool = False) -> np.ndarray:
        """(M, 2) base positions (Δx_rob, Δy_rob), Δx_rob the slow axis; `mirrored` (an arm on the
        base's left) turns Δy_rob's range about 0."""
        xs = np.linspace(*self.dx_rob, self.bases[0])
        ys = np.linspace(*self.dy_rob, self.bases[1])
        if mirrored:
            ys = -ys[::-1]
        return np.array([(x, y) for x in xs for y in ys])

    def describe(self) -> dict[str, object]:
        """Plain data for the configuration hash."""
        return {k: list(v) for k, v in asdict(self).items()}


def _pair(value: Sequence[float], name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"{name} range {value!r} is not a pair of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise InputError(f"{name} range {value!r} must be two finite numbers, low to high")
    return lo, hi


@dataclass(frozen=True)
class SkippedPose:
    """An object pose of the grid that the world would reject, and why."""

    dx_obj: float
    dpsi_obj: float
    reason: str


def object_pose_problem(conditions: TrialConditions, dx_obj: float, dpsi_obj: float) -> str:
    """Why the world would reject an object pose ('' if it accepts it)."""
    spec = conditions.spec(dx_obj, dpsi_obj)
    try:
        spec.validate()
    except ValueError as e:
        return str(e)
    obj = spec.objects[0]
    edge = nearest_edge(spec.table(obj.table), obj.x, obj.y)
    ref = conditions.edge()
    if max(abs(a - b) for a, b in zip(edge.frame, ref.frame)) > 1e-9:
        return f"the object at {dx_obj:.3f} m is nearer to another edge of {obj.table}"
    got = object_features(edge, obj.pose)
    if abs(got[0] - dx_obj) > 1e-9 or abs(math.remainder(got[1] - dpsi_obj, 2 * math.pi)) > 1e-9:
        return f"features do not round-trip: ({dx_obj}, {dpsi_obj}) became {got}"
    return ""


def plan_cells(grid: TrialGrid, arms: Sequence[str],
               conditions: TrialConditions = TrialConditions()) -> tuple[list[Cell], list[SkippedPose]]:
    """All cells of the grid for the arms (grid order), and the object poses skipped."""
    poses = grid.object_poses()
    skipped, valid = [], []
    for i, (dx, dpsi) in enumerate(poses):
        problem = object_pose_problem(conditions, float(dx), float(dpsi))
        if problem:
            skipped.append(SkippedPose(float(dx), float(dpsi), problem))
        else:
            valid.append(i)
    cells = []
    for arm in arms:
        bases = grid.base_positions(conditions.on_left(arm))
        for i in valid:
            obj = (key_value(poses[i][0]), key_value(poses[i][1]))
            for j, (bx, by) in enumerate(bases):
                cells.append(Cell(arm, i, j, obj, (key_value(bx), key_value(by))))
    if len({c.key for c in cells}) != len(cells):
        raise InputError("the grid has cells closer than 1e-9 to each other: use fewer values")
    return cells, skipped


def check_arms(arms: str | Iterable[str], known: tuple[str, ...]) -> tuple[str, ...]:
    """Arms as a tuple ('both' for every arm of the robot, `known`); InputError for an arm the
    robot does not have."""
    if isinstance(arms, str):
        arms = known if arms == "both" else (arms,)
    arms = tuple(dict.fromkeys(arms))
    for arm in arms:
        if arm not in known:
            raise InputError(f"unknown arm {arm!r} (arms: {', '.join(known)}, both)")
    if not arms:
        raise InputError("no arm to acquire")
    return arms
