"""Shared fixtures of the ARPlace tests: the synthetic trials and a model learned from them.

The fixtures are session-scoped and the data and learning cached per process, so every test
that asks for them shares one learning run; `FAST` and the covariances are imported by tests
elsewhere too (tests/rpl). The learning settings trade landmark resolution for speed (about 2 s).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from arplace.acquisition.synthetic import synthetic_dataset
from arplace.learning.landmarks import LandmarkParams
from arplace.learning.learn import LearnParams, learn

FAST = LearnParams(landmarks=LandmarkParams(resolution=4, max_sweeps=3), contour_step=0.02)
"""Learning settings for tests: coarse landmark positions, few sweeps, a coarse contour grid."""

PAPER_OBJ_COV = np.diag([0.03 ** 2, 0.03 ** 2, 0.30 ** 2])
PAPER_ROB_COV = np.diag([0.05 ** 2, 0.05 ** 2])


@functools.cache
def _datasets():
    return {arm: synthetic_dataset(arm) for arm in ("right", "left")}


@functools.cache
def _model():
    data = _datasets()
    return learn(data["right"], data["left"], params=FAST, command="pytest")


@functools.cache
def _put_down_model():
    from arplace.acquisition.synthetic import synthetic_model

    return synthetic_model(params=FAST)


@pytest.fixture(scope="session")
def put_down_model():
    """A model of both arms with their put-downs (other hand free and holding), learned from
    synthetic trials (`arplace.acquisition.synthetic.synthetic_model`; treat as read-only)."""
    return _put_down_model()


@pytest.fixture(scope="session")
def datasets():
    """Synthetic trials of both arms on the issue's grid (4 x 4 poses x 11 x 17 bases)."""
    return _datasets()


@pytest.fixture(scope="session")
def model():
    """A model of both arms learned from the synthetic trials (treat as read-only)."""
    return _model()
