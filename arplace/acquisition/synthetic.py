"""A synthetic acquisition: labelled trials from a known success region, for tests and benchmarks.

In the package rather than the tests because it lets everything downstream of learning (the
benchmark, the location resolution and the planner's tests, a user's first try) build a model in
about a second, without the minutes of simulated trials. The region is shaped like the measured
one: an ellipse in front of the table, cut flat on the table side, whose centre, size
and orientation vary smoothly with (Δx_obj, Δψ_obj), on the default acquisition grid; the left
arm's region is the mirror image of the right's. The truth is available as `in_region`.

Put-down datasets (`action="put-down"`, the target pose in place of the object's) have a region
5 cm nearer the table and 20 % narrower along the edge, and with the other hand holding a mug
another 20 % narrower and 5 cm farther along the edge: enough unlike the pick-up's that a test
can tell which model a place came from. `synthetic_model` learns all of them in a few seconds.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np

from arplace.acquisition.dataset import Dataset
from arplace.online.model import check_action

if TYPE_CHECKING:
    from arplace.learning.learn import LearnParams
    from arplace.online.model import Model

GRID_X = (-1.15, -0.25, 11)
"""The issue's Δx_rob grid (start, stop, count)."""

GRID_Y = {"right": (-0.75, 1.25, 17), "left": (-1.25, 0.75, 17)}
"""The issue's Δy_rob grid per arm (start, stop, count)."""

OBJECT_DX = (0.10, 0.40)
"""The range of Δx_obj (m) of the synthetic object poses."""

OBJECT_DPSI = (-1.5, 1.5)
"""The range of Δψ_obj (rad) of the synthetic object poses."""

TABLE_CUT = -0.40
"""Bases with Δx_rob above this fail (the robot would touch the table)."""

ROBOT_RADIUS = 0.3
"""Bases closer to the edge than this are pre-filtered (the paper's robot-radius bound)."""


def ellipse(dx_obj: float, dpsi_obj: float, action: str = "pick-up",
            other_hand: str = "free") -> tuple[float, float, float, float, float]:
    """The right arm's success ellipse (centre x, centre y, semi-axis x, semi-axis y, yaw)."""
    cx, cy = -0.68 + 0.5 * (dx_obj - 0.25), 0.30 + 0.12 * dpsi_obj
    a, b = 0.26 - 0.2 * (dx_obj - 0.25), 0.50 - 0.06 * dpsi_obj ** 2
    if action == "put-down":
        cx, b = cx + 0.05, 0.8 * b
        if other_hand == "holding":
            cy, b = cy + 0.05, 0.8 * b
    return (cx, cy, a, b, 0.12 * dpsi_obj)


def in_region(arm: str, dx_obj: float, dpsi_obj: float, bases: np.ndarray,
              grow: float = 0.0, action: str = "pick-up", other_hand: str = "free") -> np.ndarray:
    """Whether each base (n, 2) is in the true success region (grown by `grow` metres) of the
    action (`other_hand` during a put-down)."""
    bases = np.asarray(bases, dtype=float).reshape(-1, 2)
    x, y = bases[:, 0], bases[:, 1]
    if arm == "left":
        y, dpsi_obj = -y, -dpsi_obj
    elif arm != "right":
        raise ValueError(f"unknown arm {arm!r} (arms: left, right)")
    cx, cy, a, b, yaw = ellipse(dx_obj, dpsi_obj, action, other_hand)
    c, s = math.cos(yaw), math.sin(yaw)
    u, v = c * (x - cx) + s * (y - cy), -s * (x - cx) + c * (y - cy)
    inside = (u / (a + grow)) ** 2 + (v / (b + grow)) ** 2 <= 1.0
    return inside & (x <= TABLE_CUT + grow)


def synthetic_dataset(arm: str = "right", poses: tuple[int, int] = (4, 4),
                      grid: tuple[int, int] = (11, 17), noise: float = 0.0,
                      seed: int = 0, action: str = "pick-up", other_hand: str = "free") -> Dataset:
    """Trials of `arm` on the issue's grid: poses (Δx_obj count, Δψ_obj count) x bases, of
    `action` ("pick-up", or "put-down" with the other hand `other_hand`).

    Outcomes come from `in_region`; bases outside the region grown by 0.15 m or closer to the
    edge than the robot radius are pre-filtered failures; `noise` flips executed outcomes with
    that probability (seeded).
    """
    if arm not in GRID_Y:
        raise ValueError(f"unknown arm {arm!r} (arms: left, right)")
    check_action(action, other_hand)
    region = functools.partial(in_region, action=action, other_hand=other_hand)
    rng = np.random.default_rng(seed)
    gx = np.linspace(GRID_X[0], GRID_X[1], grid[0])
    gy = np.linspace(GRID_Y[arm][0], GRID_Y[arm][1], grid[1])
    bases = np.array([(x, y) for x in gx for y in gy])
    objects, all_bases, success, reasons, pre = [], [], [], [], []
    for dx in np.linspace(*OBJECT_DX, poses[0]):
        for dpsi in np.linspace(*OBJECT_DPSI, poses[1]):
            ok = region(arm, dx, dpsi, bases)
            filtered = ~region(arm, dx, dpsi, bases, grow=0.15) | (bases[:, 0] > -ROBOT_RADIUS)
            filtered &= ~ok
            flip = (rng.random(len(bases)) < noise) & ~filtered
            ok = ok ^ flip
            objects.append(np.tile([dx, dpsi], (len(bases), 1)))
            all_bases.append(bases)
            success.append(ok)
            reasons.append(np.where(ok, "", np.where(filtered, "unreachable", "collision")))
            pre.append(filtered)
    return Dataset(arm, np.vstack(objects), np.vstack(all_bases), np.concatenate(success),
                   np.concatenate(reasons), np.concatenate(pre), action, other_hand)


def synthetic_model(arms: tuple[str, ...] = ("right", "left"), put_downs: bool = True,
                    params: "LearnParams | None" = None) -> "Model":
    """A model learned from synthetic datasets: the pick-up of each arm and, with `put_downs`,
    its put-downs with the other hand free and holding (`Model.put_downs`).

    `params` default to quick learning settings (coarse landmarks and contours, a few seconds
    for both arms); the tests' fixtures and the planner's tests build their models here."""
    from arplace.learning.landmarks import LandmarkParams
    from arplace.learning.learn import LearnParams, learn

    params = params or LearnParams(landmarks=LandmarkParams(resolution=4, max_sweeps=3),
                                   contour_step=0.02)
    data = [synthetic_dataset(arm) for arm in arms]
    if put_downs:
        data += [synthetic_dataset(arm, action="put-down", other_hand=other)
                 for arm in arms for other in ("free", "holding")]
    return learn(*data, params=params, command="synthetic_model")
