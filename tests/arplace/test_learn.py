"""Learning from a synthetic acquisition whose true success region is known."""

import dataclasses

import numpy as np
import pytest
from tests.arplace.conftest import FAST

from arplace.acquisition.dataset import Dataset
from arplace.acquisition.synthetic import GRID_Y, in_region, synthetic_dataset
from arplace.errors import EmptyRegionError
from arplace.learning.learn import LearnParams, dataset_hash, learn

OFF_GRID = [(0.17, 0.8), (0.33, -0.9), (0.25, 0.0), (0.12, 1.2), (0.38, -1.3)]


def dense_bases(arm, step=0.01):
    gx, gy = np.meshgrid(np.arange(-1.15, -0.25, step), np.arange(*GRID_Y[arm][:2], step))
    return np.column_stack([gx.ravel(), gy.ravel()])


@pytest.mark.parametrize("arm", ["right", "left"])
def test_the_model_recovers_the_region_between_training_poses(model, arm):
    # The SVM boundaries of the 9 x 12.5 cm acquisition grid reach an IoU of 0.84-0.91 with the
    # true region at the training poses themselves (they lie near the outermost successes).
    bases = dense_bases(arm)
    ious = []
    for dx, dpsi in OFF_GRID:
        truth = in_region(arm, dx, dpsi, bases)
        pred = model.arm(arm).contains(dx, dpsi, bases)
        ious.append((truth & pred).sum() / (truth | pred).sum())
    assert min(ious) > 0.75 and np.mean(ious) > 0.82, ious


def test_held_out_trials_are_predicted_accurately(model):
    rng = np.random.default_rng(7)
    n = 3000
    objs = np.column_stack([rng.uniform(0.1, 0.4, n), rng.uniform(-1.5, 1.5, n)])
    bases = np.column_stack([rng.uniform(-1.15, -0.25, n), rng.uniform(-0.75, 1.25, n)])
    truth = np.array([in_region("right", *o, b)[0] for o, b in zip(objs, bases)])
    arm = model.arm("right")
    pred = np.array([arm.contains(*o, b)[0] for o, b in zip(objs, bases)])
    assert truth.sum() > 300
    assert np.mean(pred == truth) > 0.95
    # The SVM boundaries lie near the outermost successes of the grid: the model is cautious,
    # it rarely promises a success that is not there and misses some near the region's rim.
    assert np.mean(truth[pred]) > 0.95 and np.mean(pred[truth]) > 0.8


def test_report_counts_energy_and_r2(model, datasets):
    rep = model.report.arms["right"]
    data = datasets["right"]
    assert (rep.trials, rep.successes) == (len(data), int(data.success.sum()))
    assert rep.prefiltered == int(data.prefiltered.sum())
    assert rep.executed + rep.prefiltered == rep.trials
    assert len(rep.poses) == 16 and not rep.excluded
    assert 1 <= rep.d <= 3 and sum(rep.energy[:rep.d]) >= 0.95
    assert sum(rep.energy[:rep.d - 1]) < 0.95
    assert len(rep.r2) == rep.d and min(rep.r2) > 0.9
    assert rep.svm_cv_accuracy > 0.9 and rep.gsm_accuracy > 0.9 and rep.lopo_accuracy > 0.9
    assert all(p.lobes == 1 and not p.clipped for p in rep.poses)
    text = str(model.report)
    assert "arm right" in text and "arm left" in text and "R²" in text and "mode 1" in text


def test_the_left_arm_mirrors_the_right(model):
    for dx, dpsi in OFF_GRID:
        right = model.boundary(dx, dpsi, "right")
        left = model.boundary(dx, -dpsi, "left")
        bases = dense_bases("right")
        from matplotlib.path import Path
        a = Path(right).contains_points(bases)
        b = Path(left * [1, -1]).contains_points(bases)
        assert (a & b).sum() / (a | b).sum() > 0.85


def emptied(data: Dataset, pose) -> Dataset:
    at = np.all(data.objects == pose, axis=1)
    return dataclasses.replace(data, success=data.success & ~at,
                               reasons=np.where(at & data.success, "collision", data.reasons))


def test_an_empty_region_is_an_error_naming_the_pose_or_excluded():
    data = emptied(synthetic_dataset("right"), (0.4, 1.5))
    with pytest.raises(EmptyRegionError, match=r"Δx_obj 0.400 m, Δψ_obj 1.500 rad.*exclude"):
        learn(data, params=FAST)
    m = learn(data, params=dataclasses.replace(FAST, empty="exclude"))
    rep = m.report.arms["right"]
    assert rep.excluded == [(0.4, 1.5)] and len(rep.poses) == 15
    assert len(m.arm("right").object_poses) == 15
    assert "1 excluded" in str(m.report)


def test_too_few_poses_and_bad_datasets():
    small = synthetic_dataset("right", poses=(2, 2))
    with pytest.raises(ValueError, match="needs at least 6"):
        learn(small, params=FAST)
    with pytest.raises(ValueError, match="at least one dataset"):
        learn()
    data = synthetic_dataset("right", poses=(3, 3))
    with pytest.raises(ValueError, match="one dataset per arm"):
        learn(data, data, params=FAST)
    bad = dataclasses.replace(data, objects=np.where(np.arange(len(data))[:, None] == 0, np.nan,
                                                      data.objects))
    with pytest.raises(ValueError, match="objects must be finite"):
        learn(bad, params=FAST)
    with pytest.raises(ValueError, match="empty must be"):
        learn(data, params=dataclasses.replace(FAST, empty="skip"))


def test_dataset_hash_tracks_the_data():
    a, b = synthetic_dataset("right"), synthetic_dataset("right", noise=0.05, seed=1)
    assert dataset_hash(a) == dataset_hash(synthetic_dataset("right"))
    assert dataset_hash(a) != dataset_hash(b) and len(dataset_hash(a)) == 64


def test_learn_params_round_trip():
    p = LearnParams()
    assert LearnParams.from_dict(p.to_dict()) == p
    assert p.svm.gamma == pytest.approx(50.0) and p.svm.C == 40.0 and p.svm.success_weight == 2.0
    assert p.landmarks.landmarks == 20 and p.landmarks.energy == 0.95
