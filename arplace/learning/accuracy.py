"""Accuracy on held-out trials: cross-validation, leave-one-pose-out, and the learning curve.

- `cross_validated`: out-of-fold predictions of one pose's SVM (stratified k-fold, seeded).
- `leave_one_pose_out`: for each training pose, the boundary predicted by a PDM and regression
  learned without it (the landmarks stay those found on all boundaries): accuracy at object poses
  the model has not seen, extrapolation for the poses at the corners of the range.
- `learning_curve`: accuracy against training-set size (the paper's figure 18). Per pose a
  stratified test set is held out; from the rest, random training sets of each size are drawn
  (`repeats` times, seeded) and scored on the test set, once drawing from all trials and once
  with the pre-filtered trials given for free (the capability map's labels cost no trial), so
  that the size counts executed trials only.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from arplace.acquisition.dataset import Dataset
from arplace.learning.svm import SVMParams, fit_classifier
from arplace.online.pdm import PointDistributionModel
from arplace.online.regression import FEATURES, QuadraticRegression

if TYPE_CHECKING:
    from arplace.online.model import ArmModel


def cross_validated(bases: np.ndarray, success: np.ndarray, params: SVMParams = SVMParams(),
                    folds: int = 5, seed: int = 0) -> np.ndarray | None:
    """Out-of-fold predictions (T,) of the SVM; None if a class has fewer than 2 trials."""
    from sklearn.model_selection import StratifiedKFold

    success = np.asarray(success, dtype=bool)
    minority = min(int(success.sum()), int((~success).sum()))
    if minority < 2:
        return None
    splitter = StratifiedKFold(n_splits=min(folds, minority), shuffle=True, random_state=seed)
    out = np.zeros(len(success), dtype=bool)
    for train, test in splitter.split(bases, success):
        out[test] = fit_classifier(bases[train], success[train], params).predict(bases[test])
    return out


def leave_one_pose_out(model: ArmModel) -> list[Callable[[np.ndarray], np.ndarray]] | None:
    """Per training pose, a predictor of success at bases (n, 2) from a model without that pose."""
    from matplotlib.path import Path

    n, d = len(model.object_poses), model.pdm.d
    if n - 1 < len(FEATURES) or d > n - 2:
        return None
    out = []
    for k in range(n):
        keep = np.arange(n) != k
        pdm = PointDistributionModel.fit(model.landmarks[keep], d=d)
        weights = pdm.weights(model.landmarks[keep], d)
        reg = QuadraticRegression.fit(model.object_poses[keep], weights)
        poly = pdm.reconstruct(reg.predict(model.object_poses[k]))[0]
        out.append(Path(poly).contains_points)
    return out


@dataclass(frozen=True)
class LearningCurve:
    """Mean and standard deviation of held-out accuracy per training-set size (figure 18).

    `all_*`: training sets drawn from all trials; `filtered_*`: the pre-filtered trials added
    for free, the size counting executed trials (NaN where a pose has too few of them).
    """

    sizes: np.ndarray
    all_mean: np.ndarray
    all_std: np.ndarray
    filtered_mean: np.ndarray
    filtered_std: np.ndarray
    test_trials: int
    poses: int


def learning_curve(data: Dataset, sizes: list[int] | None = None, test_fraction: float = 0.3,
                   repeats: int = 10, params: SVMParams = SVMParams(), seed: int = 0,
                   pose: tuple[float, float] | None = None) -> LearningCurve:
    """Held-out SVM accuracy against training-set size, for one object pose or averaged over all."""
    from sklearn.model_selection import train_test_split

    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test_fraction must be in (0, 1), got {test_fraction}")
    poses = [np.asarray(pose, dtype=float)] if pose is not None else list(data.object_poses())
    rng = np.random.default_rng(seed)
    splits = []
    for p in poses:
        t = data.at_object_pose(p)
        if len(t) == 0:
            raise ValueError(f"no trials at object pose {tuple(p)}")
        strat = t.success if min(t.success.sum(), (~t.success).sum()) >= 2 else None
        train, test = train_test_split(np.arange(len(t)), test_size=test_fraction,
                                       random_state=seed, stratify=strat)
        splits.append((t, train, test))
    pool = min(len(s[1]) for s in splits)
    if sizes is None:
        sizes = sorted({int(v) for v in np.unique(np.geomspace(4, pool, 12).astype(int))})
    sizes = np.array([s for s in sizes if 1 <= s <= pool])
    if len(sizes) == 0:
        raise ValueError(f"no training-set size between 1 and {pool}")
    acc_all = np.full((len(sizes), len(splits), repeats), np.nan)
    acc_filt = np.full_like(acc_all, np.nan)
    for si, size in enumerate(sizes):
        for pi, (t, train, test) in enumerate(splits):
            free = train[t.prefiltered[train]]
            executed = train[~t.prefiltered[train]]
            for r in range(repeats):
                pick = rng.choice(train, size, replace=False)
                acc_all[si, pi, r] = _score(t, pick, test, params)
                if size <= len(executed):
                    pick = np.concatenate([free, rng.choice(executed, size, replace=False)])
                    acc_filt[si, pi, r] = _score(t, pick, test, params)
    per_size_all = acc_all.reshape(len(sizes), -1)
    per_size_filt = acc_filt.reshape(len(sizes), -1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN sizes give NaN, as meant
        filt_mean, filt_std = np.nanmean(per_size_filt, axis=1), np.nanstd(per_size_filt, axis=1)
    return LearningCurve(sizes, per_size_all.mean(axis=1), per_size_all.std(axis=1), filt_mean,
                         filt_std, int(sum(len(s[2]) for s in splits)), len(splits))


def _score(t: Dataset, train: np.ndarray, test: np.ndarray, params: SVMParams) -> float:
    clf = fit_classifier(t.bases[train], t.success[train], params)
    return float(np.mean(clf.predict(t.bases[test]) == t.success[test]))
