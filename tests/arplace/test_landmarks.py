"""Landmarks in correspondence (appendix B): the greedy search on (2 - e)·l²."""

import numpy as np
import pytest

from arplace.learning.landmarks import LandmarkParams, pdm_cost, place_landmarks, resample

T = np.linspace(0.0, 2 * np.pi, 240, endpoint=False)
BLOB = np.column_stack([(1 + 0.3 * np.cos(2 * T) + 0.15 * np.sin(3 * T)) * np.cos(T) * 0.3,
                        (1 + 0.3 * np.cos(2 * T) + 0.15 * np.sin(3 * T)) * np.sin(T) * 0.4])


def family(values):
    """One-parameter family: the blob scaled by 1 + 0.4a and shifted by (-0.1a, 0.2a)."""
    return [BLOB * (1 + 0.4 * a) + [-0.7 - 0.1 * a, 0.2 * a] for a in values]


def test_shifted_and_scaled_shapes_get_corresponding_landmarks():
    values = np.linspace(-1, 1, 7)
    contours = family(values)
    # The contours come with different first vertices and orientations: resampling normalises.
    contours = [np.roll(c, 37 * k, axis=0)[::(-1 if k % 2 else 1)] for k, c in enumerate(contours)]
    found = place_landmarks(contours, LandmarkParams(landmarks=20, resolution=8))
    lm = found.landmarks
    ref = (lm[3] - [-0.7, 0.0])                                 # a = 0: the blob itself
    for k, a in enumerate(values):
        expected = ref * (1 + 0.4 * a) + [-0.7 - 0.1 * a, 0.2 * a]
        assert np.abs(lm[k] - expected).max() < 1e-3
    assert found.d == 1 and found.energy > 0.999
    assert found.cost < 1e-8


def stretched(a):
    """A shape whose upper half stretches with a: arc-length spacing does not correspond."""
    x, y = 0.3 * np.cos(T), 0.4 * np.sin(T)
    y = np.where(y > 0, y * (1 + a), y)
    x = np.where(y > 0, x * (1 + 0.5 * a), x)
    return np.column_stack([x - 0.7, y])


def test_search_lowers_the_cost_and_keeps_landmarks_on_the_boundaries():
    contours = [stretched(a) for a in np.linspace(0.0, 1.5, 8)]
    params = LandmarkParams(landmarks=20, resolution=8)
    found = place_landmarks(contours, params)
    assert found.cost < 0.5 * found.initial_cost
    assert found.energy >= 0.95
    for c, lm in zip(contours, found.landmarks):
        dense = resample(c, 4000)
        dist = np.sqrt(((lm[:, None, :] - dense[None]) ** 2).sum(-1)).min(axis=1)
        assert dist.max() < 2e-3
    # The reported cost is the cost of the landmarks returned.
    assert pdm_cost(found.landmarks[None], found.d)[0][0] == pytest.approx(found.cost)


def test_gaps_stay_within_their_bounds():
    contours = [stretched(a) for a in np.linspace(0.0, 1.5, 6)]
    params = LandmarkParams(landmarks=12, resolution=8, min_gap=0.5, max_gap=1.5)
    found = place_landmarks(contours, params)
    for c, lm in zip(contours, found.landmarks):
        dense = resample(c, 12 * 8)
        idx = np.array([int(np.argmin(((dense - p) ** 2).sum(1))) for p in lm])
        gaps = np.diff(np.concatenate([idx, idx[:1] + 96])) % 96
        assert gaps.min() >= 4 and gaps.max() <= 12


def test_energy_target_raises_the_modes():
    rng = np.random.default_rng(0)
    contours = [BLOB * (1 + 0.3 * rng.normal()) + rng.normal(scale=0.1, size=2) for _ in range(8)]
    found = place_landmarks(contours, LandmarkParams(landmarks=12, resolution=4))
    assert found.d >= 2 and found.energy >= 0.95
    assert [h[0] for h in found.history] == list(range(1, found.d + 1))


def test_too_few_boundaries_or_landmarks():
    with pytest.raises(ValueError, match="at least 2 boundaries"):
        place_landmarks([BLOB])
    with pytest.raises(ValueError, match="at least 3 landmarks"):
        place_landmarks([BLOB, BLOB], LandmarkParams(landmarks=2))
