"""Where the robot decides to stand, from its belief about the object: ARPLACE or FIXED.

- ARPLACE: the best cell (`ARPlace.best`) of the ARPlace of the belief N(perceived, Σ_obj),
  conditioned on Σ_rob (the paper's section 6.2).
- FIXED: `projection.locations.fixed_base_pose` of the perceived object: a fixed offset from the
  foot of the object on its nearest edge (FIXED_OFFSETS), pushed back to keep clear of the table.
  It depends on the perceived position along the edge only, not on Δx_obj or Δψ_obj.

Both strategies use the same arm, chosen without the model: the right arm when the perceived
handle is turned towards the robot's right (Δψ_obj >= 0), else the left (`choose_arm`), so that a
comparison measures where the base goes and not which arm grasps.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from arplace.errors import ExtrapolationWarning
from arplace.online.model import Model
from projection.locations import Edge, base_features, fixed_base_pose, object_pose_from_features
from projection.specs import WorldSpec
from rpl.evaluation.decisions import Uncertainty

STRATEGIES = ("arplace", "fixed")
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


def decide(model: Model, perceived: tuple[float, float, float], uncertainty: Uncertainty,
           arm: str, seed: int, spec: WorldSpec, edge: Edge,
           samples: int = SAMPLES) -> dict[str, Decision]:
    """Each strategy's decision for the belief N(perceived, Σ_obj), keyed by strategy name."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)  # counted as `clamped` instead
        place = model.arplace(perceived, uncertainty.obj_cov, uncertainty.rob_cov,
                              samples=samples, seed=seed, arm=arm)
    x, y, p = place.best()
    dx, along, dpsi = perceived
    fixed = base_features(edge, fixed_base_pose(spec, object_pose_from_features(edge, dx, dpsi, along),
                                                arm))
    return {"arplace": Decision((x, y), p, place.outside),
            "fixed": Decision((float(fixed[0]), float(fixed[1])), place.at(*fixed), place.outside)}
