"""From the object pose to the deformation weights: a second-order polynomial (section 3.4).

b_j(Δx_obj, Δψ_obj) = q·W_j·qᵀ with q = [Δx_obj, Δψ_obj, 1] and W_j upper triangular: six
coefficients per mode over the features [1, Δx, Δψ, Δx², Δx·Δψ, Δψ²], fitted by least squares
(scikit-learn's PolynomialFeatures and LinearRegression) and evaluated on-line in plain numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FEATURES = ("1", "dx", "dpsi", "dx^2", "dx*dpsi", "dpsi^2")
"""The order of the polynomial's coefficients."""


@dataclass(frozen=True)
class QuadraticRegression:
    """Coefficients (d, 6) in FEATURES order and the R² of each of the d outputs on its data."""

    coefficients: np.ndarray
    r2: np.ndarray

    @classmethod
    def fit(cls, poses: np.ndarray, weights: np.ndarray) -> "QuadraticRegression":
        """Fit weights (n, d) on object poses (n, 2) = (Δx_obj, Δψ_obj)."""
        from sklearn.linear_model import LinearRegression
        from sklearn.metrics import r2_score
        from sklearn.preprocessing import PolynomialFeatures

        poses = np.asarray(poses, dtype=float)
        weights = np.asarray(weights, dtype=float).reshape(len(poses), -1)
        if len(poses) < len(FEATURES):
            raise ValueError(f"a second-order regression needs at least {len(FEATURES)} object "
                             f"poses, got {len(poses)}")
        feats = PolynomialFeatures(degree=2, include_bias=False).fit_transform(poses)
        lin = LinearRegression().fit(feats, weights)
        coef = np.column_stack([np.atleast_1d(lin.intercept_), np.atleast_2d(lin.coef_)])
        r2 = np.atleast_1d(r2_score(weights, lin.predict(feats), multioutput="raw_values"))
        return cls(coef, r2)

    def predict(self, poses: np.ndarray) -> np.ndarray:
        """Weights (S, d) at object poses (S, 2)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 2)
        return features(poses) @ self.coefficients.T

    def matrices(self) -> np.ndarray:
        """The paper's upper-triangular W_j (d, 3, 3), with q = [Δx, Δψ, 1]: b_j = q·W_j·qᵀ."""
        c = self.coefficients
        w = np.zeros((len(c), 3, 3))
        w[:, 0, 0], w[:, 0, 1], w[:, 1, 1] = c[:, 3], c[:, 4], c[:, 5]
        w[:, 0, 2], w[:, 1, 2], w[:, 2, 2] = c[:, 1], c[:, 2], c[:, 0]
        return w


def features(poses: np.ndarray) -> np.ndarray:
    """The polynomial features (S, 6) of object poses (S, 2), in FEATURES order."""
    x, p = poses[:, 0], poses[:, 1]
    return np.column_stack([np.ones(len(x)), x, p, x * x, x * p, p * p])
