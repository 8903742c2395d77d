"""The Point Distribution Model and the second-order regression, on synthetic numbers."""

import numpy as np
import pytest

from arplace.online.pdm import PointDistributionModel, from_rows, to_columns
from arplace.online.regression import FEATURES, QuadraticRegression, features


def random_landmarks(seed=0, n=12, m=20):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, m, 2))


def test_pdm_reconstructs_its_inputs_with_all_modes():
    lm = random_landmarks()
    pdm = PointDistributionModel.fit(lm)
    w = pdm.weights(lm)
    assert w.shape == (12, 11)                       # rank n - 1 after removing the mean
    assert np.allclose(pdm.reconstruct(w), lm, atol=1e-10)


def test_pdm_layout_is_x_then_y():
    lm = random_landmarks(n=3, m=4)
    h = to_columns(lm)
    assert h.shape == (8, 3)
    assert np.array_equal(h[:4, 1], lm[1, :, 0]) and np.array_equal(h[4:, 1], lm[1, :, 1])
    assert np.array_equal(from_rows(h.T), lm)


def test_energy_and_the_modes_kept():
    rng = np.random.default_rng(4)
    base = rng.normal(size=(20, 2))
    modes = rng.normal(size=(2, 20, 2))
    weights = rng.normal(size=(30, 2)) * [3.0, 1.0]
    lm = base + np.einsum("nk,kmj->nmj", weights, modes) + 0.01 * rng.normal(size=(30, 20, 2))
    pdm = PointDistributionModel.fit(lm, energy=0.95)
    assert pdm.d == 2
    assert pdm.energy.sum() == pytest.approx(1.0)
    assert np.all(np.diff(pdm.eigenvalues) <= 1e-12)
    # Truncated to d modes, the squared residual is the energy left in the other modes.
    rec = pdm.reconstruct(pdm.weights(lm, pdm.d))
    resid = ((rec - lm) ** 2).sum() / (len(lm) - 1)
    assert resid == pytest.approx(pdm.eigenvalues[2:].sum(), rel=1e-9)
    # Modes are orthonormal.
    assert np.allclose(pdm.modes.T @ pdm.modes, np.eye(pdm.modes.shape[1]), atol=1e-10)


def test_pdm_rejects_a_single_boundary_and_too_many_modes():
    with pytest.raises(ValueError, match="at least 2 boundaries"):
        PointDistributionModel.fit(random_landmarks(n=1))
    with pytest.raises(ValueError, match="modes requested"):
        PointDistributionModel.fit(random_landmarks(n=4), d=5)


def known_polynomial(poses):
    x, p = poses[:, 0], poses[:, 1]
    return np.column_stack([0.5 - 2.0 * x + 0.3 * p + 4.0 * x * x - 0.7 * x * p + 0.05 * p * p,
                            -1.0 + 0.1 * x - 0.9 * p + 0.2 * p * p])


def test_regression_recovers_a_known_polynomial():
    poses = np.array([(x, p) for x in np.linspace(0.1, 0.4, 4) for p in np.linspace(-1.5, 1.5, 4)])
    reg = QuadraticRegression.fit(poses, known_polynomial(poses))
    assert reg.coefficients == pytest.approx(np.array([[0.5, -2.0, 0.3, 4.0, -0.7, 0.05],
                                                       [-1.0, 0.1, -0.9, 0.0, 0.0, 0.2]]), abs=1e-9)
    assert reg.r2 == pytest.approx([1.0, 1.0])
    new = np.array([[0.17, 0.4], [0.33, -1.1]])
    assert reg.predict(new) == pytest.approx(known_polynomial(new))
    # The paper's form: b_j = q W_j qᵀ with q = [Δx, Δψ, 1] and W_j upper triangular.
    w = reg.matrices()
    q = np.column_stack([new, np.ones(2)])
    assert np.einsum("si,jik,sk->sj", q, w, q) == pytest.approx(reg.predict(new))
    assert np.allclose(np.tril(w, -1), 0.0)
    assert FEATURES[0] == "1" and features(new).shape == (2, 6)


def test_regression_r2_falls_with_noise_and_needs_six_poses():
    rng = np.random.default_rng(5)
    poses = rng.random((16, 2))
    noisy = known_polynomial(poses) + rng.normal(scale=0.5, size=(16, 2))
    assert QuadraticRegression.fit(poses, noisy).r2.max() < 0.99
    with pytest.raises(ValueError, match="at least 6 object poses"):
        QuadraticRegression.fit(poses[:5], noisy[:5])
