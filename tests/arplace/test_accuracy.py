"""Held-out accuracy: cross-validation and the learning curve (figure 18)."""

import numpy as np
import pytest

from arplace.learning.accuracy import cross_validated, learning_curve


def test_cross_validation_predicts_every_trial_out_of_fold(datasets):
    d = datasets["right"].at_object_pose((0.2, 0.5))
    pred = cross_validated(d.bases, d.success, folds=5, seed=0)
    assert pred.shape == d.success.shape and np.mean(pred == d.success) > 0.9
    assert cross_validated(d.bases, np.zeros(len(d), bool)) is None


def test_learning_curve_rises_with_the_training_set(datasets):
    c = learning_curve(datasets["right"], sizes=[5, 20, 80], repeats=4, seed=1)
    assert c.poses == 16 and list(c.sizes) == [5, 20, 80]
    assert c.all_mean[0] < c.all_mean[-1] and c.all_mean[-1] > 0.9
    assert np.all((0 <= c.all_mean) & (c.all_mean <= 1))
    # With the pre-filtered trials free, fewer executed trials reach the same accuracy.
    assert c.filtered_mean[1] > c.all_mean[1]
    assert np.isnan(c.filtered_mean[2])          # fewer than 80 executed trials per pose


def test_learning_curve_checks_its_arguments(datasets):
    with pytest.raises(ValueError, match="test_fraction"):
        learning_curve(datasets["right"], test_fraction=1.5)
    with pytest.raises(ValueError, match="no training-set size"):
        learning_curve(datasets["right"], sizes=[10000])
    with pytest.raises(ValueError, match="no trials at object pose"):
        learning_curve(datasets["right"], pose=(9.0, 9.0))
