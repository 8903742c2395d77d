"""One classifier per object pose: where the base may stand (section 3.2, equation 4).

A Support Vector Machine with a Gaussian kernel of width σ (gamma = 1 / (2σ²)), cost C, and
successes weighted more than failures, trained on the base positions (Δx_rob, Δy_rob) of the
trials of one object pose. A pose whose trials all have one outcome gets a constant classifier
(its decision is +1 or -1 everywhere), so that subsets in a learning curve never crash.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SVMParams:
    """The paper's SVM settings: σ = 0.1 m, C = 40, successes weighted 2."""

    sigma: float = 0.1
    C: float = 40.0
    success_weight: float = 2.0

    @property
    def gamma(self) -> float:
        """The RBF gamma of scikit-learn for this σ."""
        return 1.0 / (2.0 * self.sigma ** 2)


class PoseClassifier:
    """A trained classifier over base positions (Δx_rob, Δy_rob) for one object pose."""

    def __init__(self, svc: object | None, constant: bool | None = None):
        self._svc = svc
        self._constant = constant

    @property
    def constant(self) -> bool | None:
        """The outcome of a one-class classifier, None for a real SVM."""
        return self._constant

    @property
    def support_vectors(self) -> int:
        """Number of support vectors (0 for a constant classifier)."""
        return 0 if self._svc is None else int(self._svc.support_vectors_.shape[0])

    def decision(self, points: np.ndarray) -> np.ndarray:
        """Signed decision values at points (n, 2): positive predicts success."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if self._svc is None:
            return np.full(len(points), 1.0 if self._constant else -1.0)
        return self._svc.decision_function(points)

    def predict(self, points: np.ndarray) -> np.ndarray:
        """Predicted success (bool) at points (n, 2)."""
        return self.decision(points) > 0.0


def fit_classifier(bases: np.ndarray, success: np.ndarray,
                   params: SVMParams = SVMParams()) -> PoseClassifier:
    """Train the classifier of one object pose from its trials' bases (T, 2) and outcomes (T,)."""
    from sklearn.svm import SVC

    bases = np.asarray(bases, dtype=float)
    success = np.asarray(success, dtype=bool)
    if len(success) == 0:
        raise ValueError("no trials to train a classifier on")
    if success.all() or not success.any():
        return PoseClassifier(None, bool(success[0]))
    svc = SVC(kernel="rbf", gamma=params.gamma, C=params.C,
              class_weight={1: params.success_weight, 0: 1.0})
    svc.fit(bases, success.astype(int))
    return PoseClassifier(svc)
