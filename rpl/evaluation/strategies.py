"""Where the robot decides to stand, from its belief about the object: ARPLACE, FIXED or FIXED-BEST.

- ARPLACE: the best cell (`ARPlace.best`) of the ARPlace of the belief N(perceived, Σ_obj),
  conditioned on Σ_rob (the paper's section 6.2).
- FIXED: `projection.locations.fixed_base_pose` of the perceived object: a fixed offset from the
  foot of the object on its nearest edge (`fixed_offset`, from the arm's mount and reach),
  pushed back to keep clear of the table.
  It depends on the perceived position along the edge only, not on Δx_obj or Δψ_obj.
- FIXED-BEST: the same with the best constant offset read off the training data
  (`best_fixed_offset`), a stronger baseline than the paper's hand-picked one.

Both strategies use the same arm, chosen without the model: the right arm when the perceived
handle is turned towards the robot's right (Δψ_obj >= 0), else the left (`choose_arm`), so that a
comparison measures where the base goes and not which arm grasps.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from arplace.errors import ExtrapolationWarning
from arplace.online.model import Model
from projection.locations import (MIN_EDGE_CLEARANCE, Edge, base_features, fixed_base_pose,
                                  object_pose_from_features)
from projection.specs import WorldSpec
from rpl.evaluation.decisions import Uncertainty

STRATEGIES = ("arplace", "fixed", "fixed-best")
"""The strategies compared, in the order tables list them."""

SAMPLES = 100
"""Monte Carlo samples of an ARPlace (the paper's)."""


def choose_arm(dpsi: float) -> str:
    """The arm for a perceived handle direction: right if Δψ_obj >= 0 (turned to the right)."""
    return "right" if math.remainder(dpsi, 2 * math.pi) >= 0.0 else "left"


@dataclass(frozen=True)
class Decision:
    """A commanded base position (Δx_rob, Δy_rob) and the model's success probability there
    (the ARPlace's, conditioned on Σ_rob); `clamped` samples of the ARPlace were held at the
    edge of the learned range."""

    base: tuple[float, float]
    predicted: float
    clamped: int = 0


OFFSET_STEP = 0.01
"""The spacing (m) of the candidate offsets of `best_fixed_offset`."""


def training_success_map(model: Model, step: float = OFFSET_STEP
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Δx_rob values, Δy_rob values, success share): for each constant offset of the right arm
    (the left arm's mirrored, Δy_rob -> -Δy_rob), the share of the training object poses of
    every arm whose success region holds it.

    The model file does not carry the acquisition trials; a training pose's success region is
    the SVM boundary learned from that pose's trials (`ArmModel.contours`), so the share is
    that of the model's own success maps at the training poses. Offsets closer to the edge
    than FIXED may stand (`MIN_EDGE_CLEARANCE`) are not candidates.
    """
    from matplotlib.path import Path

    rects = [m.rect if arm != "left" else (m.rect[0], m.rect[1], -m.rect[3], -m.rect[2])
             for arm, m in model.arms.items()]
    x1 = min(max(r[1] for r in rects), -MIN_EDGE_CLEARANCE)
    xs = np.arange(min(r[0] for r in rects), x1 + 1e-9, step)
    ys = np.arange(min(r[2] for r in rects), max(r[3] for r in rects) + 1e-9, step)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    inside, poses = np.zeros(len(grid)), 0
    for arm, m in model.arms.items():
        points = grid * (1.0, -1.0) if arm == "left" else grid
        for contour in m.contours:
            inside += Path(contour).contains_points(points)
            poses += 1
    return xs, ys, (inside / poses).reshape(len(xs), len(ys))


TIE_SIGMA = 0.05
"""The spread (m) of the neighbourhood that breaks ties between offsets of the same share: the
experiments' default localization error."""


def best_fixed_offset(model: Model, step: float = OFFSET_STEP) -> tuple[float, float]:
    """FIXED-BEST's offset (Δx_rob, Δy_rob) from the object's foot for the right arm (the left
    arm's is its mirror, (Δx_rob, -Δy_rob)): of the offsets with the highest success share over
    the training poses (`training_success_map`), the one whose neighbourhood (the share smoothed
    by a Gaussian of TIE_SIGMA) succeeds most."""
    from scipy.ndimage import gaussian_filter

    xs, ys, share = training_success_map(model, step)
    smooth = gaussian_filter(share, TIE_SIGMA / step, mode="constant")
    i, j = np.unravel_index(np.argmax(np.where(share >= share.max() - 1e-9, smooth, -1.0)),
                            share.shape)
    return round(float(xs[i]), 6), round(float(ys[j]), 6)


def mirrored(offset: tuple[float, float], arm: str) -> tuple[float, float]:
    """A right-arm offset for `arm`: Δy_rob mirrored for the left arm, as FIXED's."""
    return (offset[0], -offset[1]) if arm == "left" else offset


def decide(model: Model, perceived: tuple[float, float, float], uncertainty: Uncertainty,
           arm: str, seed: int, spec: WorldSpec, edge: Edge,
           samples: int = SAMPLES, best_offset: tuple[float, float] | None = None
           ) -> dict[str, Decision]:
    """Each strategy's decision for the belief N(perceived, Σ_obj), keyed by strategy name;
    FIXED-BEST's with `best_offset` (the right arm's; default `best_fixed_offset(model)`)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)  # counted as `clamped` instead
        place = model.arplace(perceived, uncertainty.obj_cov, uncertainty.rob_cov,
                              samples=samples, seed=seed, arm=arm)
    x, y, p = place.best()
    dx, along, dpsi = perceived
    obj = object_pose_from_features(edge, dx, dpsi, along)
    offset = mirrored(best_fixed_offset(model) if best_offset is None else best_offset, arm)
    fixed = base_features(edge, fixed_base_pose(spec, obj, arm))
    best = base_features(edge, fixed_base_pose(spec, obj, arm, offset=offset))
    return {"arplace": Decision((x, y), p, place.outside),
            "fixed": Decision((float(fixed[0]), float(fixed[1])), place.at(*fixed), place.outside),
            "fixed-best": Decision((float(best[0]), float(best[1])), place.at(*best),
                                   place.outside)}
