"""Labelled trials of one arm and action: the data the Generalized Success Model is learned from.

A pick-up trial puts an object at a pose relative to its table edge (Δx_obj, Δψ_obj), the robot
base at (Δx_rob, Δy_rob) in the same edge frame (see `projection.locations`), and records whether
the navigate-reach-grasp-lift sequence succeeded; a put-down trial puts the mug held in the arm
down at a target pose (Δx_obj, Δψ_obj), the other hand free or holding a mug. Trials that a pre-filter (capability map, robot
radius against the table) ruled out are failures without a physics run, marked `prefiltered`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Dataset:
    """T trials of one arm as parallel arrays, in the order they were acquired.

    `objects` (T, 2): Δx_obj (m), Δψ_obj (rad); `bases` (T, 2): Δx_rob, Δy_rob (m);
    `success` (T,) bool; `reasons` (T,) failure reason strings ("" on success, e.g.
    "unreachable", "collision", "blocked"); `prefiltered` (T,) bool; `action` "pick-up" or
    "put-down", `other_hand` "free" or "holding" (a mug, during a put-down).
    """

    arm: str
    objects: np.ndarray
    bases: np.ndarray
    success: np.ndarray
    reasons: np.ndarray
    prefiltered: np.ndarray
    action: str = "pick-up"
    other_hand: str = "free"

    def __post_init__(self) -> None:
        n = len(self.success)
        shapes = {"objects": (n, 2), "bases": (n, 2), "reasons": (n,), "prefiltered": (n,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"dataset {name} has shape {np.shape(getattr(self, name))}, "
                                 f"expected {shape}")

    def __len__(self) -> int:
        return len(self.success)

    def object_poses(self) -> np.ndarray:
        """The distinct object poses (K, 2), in order of first appearance."""
        _, first = np.unique(self.objects, axis=0, return_index=True)
        return self.objects[np.sort(first)]

    def at_object_pose(self, pose: np.ndarray | tuple[float, float]) -> "Dataset":
        """The trials of one object pose."""
        return self.subset(np.all(self.objects == np.asarray(pose, dtype=float), axis=1))

    def subset(self, mask: np.ndarray) -> "Dataset":
        """The trials selected by a boolean mask or an index array."""
        return Dataset(self.arm, self.objects[mask], self.bases[mask], self.success[mask],
                       self.reasons[mask], self.prefiltered[mask], self.action, self.other_hand)

    @property
    def kind(self) -> tuple[str, str, str]:
        """(arm, action, other_hand): what model the trials are of."""
        return (self.arm, self.action, self.other_hand)
