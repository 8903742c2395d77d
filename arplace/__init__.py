"""Action-Related Places: where to stand to grasp an object, learned from simulated trials.

The paper's Generalized Success Model (sections 3-4, appendix B): for each object pose relative
to a table edge, an SVM separates base positions from which the grasp succeeded from the others;
its boundary, as 20 landmarks in correspondence, feeds a Point Distribution Model whose mode
weights a quadratic regression predicts from the object pose. On-line, sampling the object's
pose belief and reconstructing a boundary per sample gives the probability of success per cell
(an ARPlace), conditioned on the robot's own position uncertainty.

The package in three parts, by what they need (the on-line path needs neither the simulator nor
scikit-learn):

- `arplace.acquisition`: labelled trials in the projection (the simulator), stored in SQLite.
- `arplace.learning`: the model learned from them (scikit-learn).
- `arplace.online`: the model, its file, and the ARPlaces it computes (numpy only).
- `arplace.plots`, `arplace.textmap`: pictures (matplotlib, imported when drawing) and text maps;
  `arplace.errors`, `arplace.files`: the errors and the atomic file writer all parts share.

Public API (imported lazily, so `import arplace` loads neither numpy nor scikit-learn):

- Data: `Dataset` (labelled trials of one arm and action), `acquire` and `load_dataset` (trials
  in the projection, stored in SQLite), `TrialGrid`, `synthetic_dataset` (a known region, for
  tests), `synthetic_model` (pick-ups and put-downs of both arms learned from it in seconds).
- Learning: `learn(*datasets) -> Model`, `LearnParams`, `SVMParams`, `LandmarkParams`,
  `learning_curve`, `dataset_hash`; reports `LearnReport`, `ArmReport`.
- Model files: `save_model`, `load_model(path=None)` (the default model ships with the package),
  `shared_model(path=None)` (loaded once per file and shared).
- On-line: `Model.arplace(obj_mean, obj_cov, rob_cov, samples, seed, cell, arm, ...,
  action="pick-up", other_hand="free")` (action "put-down": the belief is the target pose's),
  `Model.arplace_from_particles`, `Model.put_down(arm, other_hand)`, `ARPlace` (`probabilities`, `xs`, `ys`, `best()`), `merge`,
  `union`, `with_cost`, `CostMap`, `text_map`.
- Errors: `ExtrapolationWarning`, `EmptyRegionError`, `ModelFileError`.
- Pictures: `arplace.plots` (figures 1, 6, 8, 12, 18 of the paper).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Dataset": "arplace.acquisition.dataset", "acquire": "arplace.acquisition.acquire",
    "load_dataset": "arplace.acquisition.acquire",
    "AcquisitionError": "arplace.acquisition.acquire",
    "TrialGrid": "arplace.acquisition.grid", "synthetic_dataset": "arplace.acquisition.synthetic",
    "synthetic_model": "arplace.acquisition.synthetic",
    "learn": "arplace.learning.learn", "LearnParams": "arplace.learning.learn",
    "dataset_hash": "arplace.learning.learn", "SVMParams": "arplace.learning.svm",
    "LandmarkParams": "arplace.learning.landmarks", "learning_curve": "arplace.learning.accuracy",
    "LearningCurve": "arplace.learning.accuracy",
    "LearnReport": "arplace.online.learning_report", "ArmReport": "arplace.online.learning_report",
    "Model": "arplace.online.model", "ArmModel": "arplace.online.model",
    "save_model": "arplace.online.modelfile", "load_model": "arplace.online.modelfile",
    "shared_model": "arplace.online.modelfile",
    "ARPlace": "arplace.online.place", "CostMap": "arplace.online.place",
    "merge": "arplace.online.place", "union": "arplace.online.place",
    "with_cost": "arplace.online.place", "text_map": "arplace.textmap",
    "ExtrapolationWarning": "arplace.errors", "EmptyRegionError": "arplace.errors",
    "ModelFileError": "arplace.errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'arplace' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value
