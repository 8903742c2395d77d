"""A decision trial: where the object is, what the robot perceives, where it arrives, what it believes.

As in the paper's section 6.2, the robot decides on perceived values and the physics decides on
the true ones. All poses are edge-frame features of the trial world (`projection.locations`):
the object at (Δx_obj, y, Δψ_obj), Δx_obj its distance from the edge, y its place along the
edge, Δψ_obj its handle direction; base positions (Δx_rob, Δy_rob), the base facing the edge.

- The object's perceived pose is its true pose plus N(0, Σ_obj), Σ_obj = diag(σ_Δx², σ_y², σ_Δψ²);
  the robot's belief about the object is N(perceived, Σ_obj).
- The robot commands a base position; it arrives at commanded + N(0, Σ_rob), Σ_rob = σ_rob²·I
  over (Δx_rob, Δy_rob) (localization error; no yaw error, as Σ_rob is 2x2 in the model), and
  believes it stands where it commanded.
- When it grasps, it plans the arm on a belief about the object (`GRASP_BELIEFS`):
  "reperceived" (default): it looks again from where it stands and sees the object exactly,
  relative to itself, so its belief is the true relative pose composed with its believed base
  pose (the projection's perception model, `projection.perception`, without measurement noise):
  the arm reaches the right place relative to the base, while the table in its planning scene
  is off by the localization error;
  "true": it knows both true poses (the learning trials' conditions, for diagnosis);
  "decision": it grasps at the perceived pose it chose the base from (no second look; with
  σ_obj of centimetres the grasp misses whatever the base).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from projection.geometry import compose, relative
from projection.locations import Edge, base_pose_from_features, object_pose_from_features
from rpl.evaluation.physical_trials import PhysicalTrial

GRASP_BELIEFS = ("reperceived", "true", "decision")
"""What the robot believes about the object (and its base) when it plans the grasp."""


@dataclass(frozen=True)
class Uncertainty:
    """Standard deviations of the object belief (Δx_obj m, y m, Δψ_obj rad) and of the robot's
    position (m, each axis)."""

    obj_sigma: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rob_sigma: float = 0.0

    def __post_init__(self) -> None:
        sig = tuple(float(s) for s in self.obj_sigma)
        if len(sig) != 3 or not all(math.isfinite(s) and s >= 0 for s in sig):
            raise ValueError(f"obj_sigma must be three non-negative numbers, got {self.obj_sigma!r}")
        if not (math.isfinite(float(self.rob_sigma)) and self.rob_sigma >= 0):
            raise ValueError(f"rob_sigma must be a non-negative number, got {self.rob_sigma!r}")
        object.__setattr__(self, "obj_sigma", sig)
        object.__setattr__(self, "rob_sigma", float(self.rob_sigma))

    @property
    def obj_cov(self) -> np.ndarray:
        """Σ_obj (3x3 over Δx_obj, y, Δψ_obj)."""
        return np.diag(np.square(self.obj_sigma))

    @property
    def rob_cov(self) -> np.ndarray:
        """Σ_rob (2x2 over Δx_rob, Δy_rob)."""
        return np.eye(2) * self.rob_sigma ** 2


@dataclass(frozen=True)
class DecisionTrial:
    """The sampled state of one trial: the true object pose, the perceived one, the arrival
    error of the base (Δx, Δy), and the seed of the robot's own sampling (the ARPlace's)."""

    truth: tuple[float, float, float]
    perceived: tuple[float, float, float]
    arrival_error: tuple[float, float]
    seed: int


def sample_decision(rng: np.random.Generator, truth: tuple[float, float, float],
                    uncertainty: Uncertainty) -> DecisionTrial:
    """A decision trial for a true object pose: perception and arrival errors drawn from `rng`."""
    truth = tuple(float(v) for v in truth)
    noise = rng.standard_normal(3) * np.array(uncertainty.obj_sigma)
    perceived = tuple(float(t + n) for t, n in zip(truth, noise))
    error = rng.standard_normal(2) * uncertainty.rob_sigma
    seed = int(rng.integers(0, 2 ** 63 - 1))
    return DecisionTrial(truth, perceived, (float(error[0]), float(error[1])), seed)


def physical_trial(decision: DecisionTrial, arm: str, commanded: tuple[float, float], edge: Edge,
                   grasp_belief: str = "reperceived") -> PhysicalTrial:
    """The physical trial of a decision trial when the robot commands the base `commanded`."""
    if grasp_belief not in GRASP_BELIEFS:
        raise ValueError(f"unknown grasp belief {grasp_belief!r} (one of {', '.join(GRASP_BELIEFS)})")
    dx, y, dpsi = decision.truth
    obj = object_pose_from_features(edge, dx, dpsi, y)
    cx, cy = commanded
    ex, ey = decision.arrival_error
    believed_base = base_pose_from_features(edge, cx, cy)
    base = base_pose_from_features(edge, cx + ex, cy + ey)
    if grasp_belief == "reperceived":
        believed_obj = compose(believed_base, relative(base, obj))
    elif grasp_belief == "true":
        believed_obj, believed_base = obj, base
    else:
        pdx, py, pdpsi = decision.perceived
        believed_obj = object_pose_from_features(edge, pdx, pdpsi, py)
    return PhysicalTrial(arm, obj, base, believed_obj, believed_base)
