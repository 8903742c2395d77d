"""Learning the Generalized Success Model from labelled trials (section 3, appendix B).

Per arm: one SVM per object pose, its boundary, 20 landmarks in correspondence over all
boundaries, the PDM keeping the modes with 95 % of the energy, and the second-order regression
from the object pose to the mode weights; plus the accuracies of each stage on the trials.
"""

from __future__ import annotations

import hashlib
import logging
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from arplace.acquisition.dataset import Dataset
from arplace.errors import EmptyRegionError
from arplace.learning.boundary import Boundary, Rect, success_boundary
from arplace.learning.landmarks import LandmarkParams, LandmarkSearch, place_landmarks
from arplace.learning.svm import PoseClassifier, SVMParams, fit_classifier
from arplace.online.conditions import LearnedConditions
from arplace.online.learning_report import ArmReport, PoseReport
from arplace.online.model import ArmModel, Model, check_action
from arplace.online.pdm import PointDistributionModel
from arplace.online.regression import FEATURES, QuadraticRegression

log = logging.getLogger(__name__)

FORMAT_FRAME = "table-edge (projection.locations): x from the edge into the table, y along it"
"""The frame every coordinate of a model is in."""


@dataclass(frozen=True)
class LearnParams:
    """All learning settings; the defaults are the paper's.

    `contour_step` (m) is the grid on which a boundary is traced, `folds` the cross-validation
    folds of the held-out SVM accuracy, `empty` what to do with an object pose without successes:
    "error" (EmptyRegionError) or "exclude" (left out of the boundary model, listed in the report
    and kept in the model as an empty pose: object poses nearest it count as failures).
    """

    svm: SVMParams = field(default_factory=SVMParams)
    landmarks: LandmarkParams = field(default_factory=LandmarkParams)
    contour_step: float = 0.01
    folds: int = 5
    seed: int = 0
    empty: str = "error"

    def to_dict(self) -> dict:
        """A JSON-able dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "LearnParams":
        """The parameters of `to_dict`."""
        data = dict(data)
        return cls(SVMParams(**data.pop("svm")), LandmarkParams(**data.pop("landmarks")), **data)


def dataset_hash(data: Dataset) -> str:
    """SHA-256 over a dataset's arm, action (put-downs only: a pick-up dataset hashes as
    before actions existed) and arrays, in trial order."""
    h = hashlib.sha256(data.arm.encode())
    if data.action != "pick-up":
        h.update(f"\0{data.action}\0{data.other_hand}".encode())
    for arr in (data.objects, data.bases):
        h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    for arr in (data.success, data.prefiltered):
        h.update(np.ascontiguousarray(arr, dtype=bool).tobytes())
    h.update("\0".join(str(r) for r in data.reasons).encode())
    return h.hexdigest()


def learn(*datasets: Dataset, params: LearnParams = LearnParams(), grasp: str = "side",
          command: str | None = None, conditions: LearnedConditions | None = None) -> Model:
    """The model of the datasets (one per arm and action: pick-up datasets give `Model.arms`,
    put-down datasets `Model.put_downs`); its `report` says how it went.

    `conditions` (robot, trial noise, table heights) are recorded in the model's metadata;
    None records the defaults (`arplace.online.conditions.LEGACY`)."""
    if not datasets:
        raise ValueError("learn needs at least one dataset")
    kinds = [d.kind for d in datasets]
    if len(set(kinds)) != len(kinds):
        raise ValueError(f"one dataset per arm and action, got {kinds}")
    for d in datasets:
        check_action(d.action, d.other_hand)
    if params.empty not in ("error", "exclude"):
        raise ValueError(f"empty must be 'error' or 'exclude', got {params.empty!r}")
    models = {d.arm: learn_arm(d, params, grasp) for d in datasets if d.action == "pick-up"}
    put_downs = {(d.arm, d.other_hand): learn_arm(d, params, grasp)
                 for d in datasets if d.action == "put-down"}
    meta = {"command": command, "grasp": grasp, "frame": FORMAT_FRAME,
            "conditions": (conditions or LearnedConditions()).to_dict()}
    return Model(models, meta, put_downs=put_downs)


def learn_arm(data: Dataset, params: LearnParams = LearnParams(), grasp: str = "side") -> ArmModel:
    """The model of one arm and action from its trials."""
    start = time.perf_counter()
    _check(data)
    check_action(data.action, data.other_hand)
    rect = _rect(data.bases)
    poses, boundaries, classifiers, excluded = [], [], [], []
    for pose in data.object_poses():
        trials = data.at_object_pose(pose)
        what = (f"{_name(data)}, {'object' if data.action == 'pick-up' else 'target'} pose "
                f"Δx_obj {pose[0]:.3f} m, Δψ_obj {pose[1]:.3f} rad")
        try:
            if not trials.success.any():
                raise EmptyRegionError(f"{what}: no successful trial")
            clf = fit_classifier(trials.bases, trials.success, params.svm)
            boundary = success_boundary(clf.decision, rect, params.contour_step)
        except EmptyRegionError as e:
            if params.empty == "error":
                raise EmptyRegionError(f"{e if what in str(e) else what + ': ' + str(e)}; narrow "
                                       "the object poses' range or learn with empty='exclude'"
                                       ) from None
            log.warning("%s excluded: %s", what, e)
            excluded.append((float(pose[0]), float(pose[1])))
            continue
        if boundary.clipped:
            log.warning("%s: the success region reaches the acquisition rectangle", what)
        poses.append(pose)
        boundaries.append(boundary)
        classifiers.append(clf)
    if len(poses) < len(FEATURES):
        raise ValueError(f"{_name(data)}: {len(poses)} object poses with a success region, the "
                         f"second-order regression needs at least {len(FEATURES)}")
    poses = np.array(poses)
    search = place_landmarks([b.contour for b in boundaries], params.landmarks)
    pdm = PointDistributionModel.fit(search.landmarks, params.landmarks.energy)
    weights = pdm.weights(search.landmarks, pdm.d)
    regression = QuadraticRegression.fit(poses, weights)
    model = ArmModel(data.arm, grasp, pdm, regression, poses, search.landmarks,
                     tuple(b.contour for b in boundaries), rect, None, params.to_dict(),
                     dataset_hash(data), _grid(data), np.array(excluded, dtype=float).reshape(-1, 2),
                     data.action, data.other_hand)
    report = _report(data, model, classifiers, boundaries, search, params, excluded,
                     time.perf_counter() - start)
    object.__setattr__(model, "report", report)
    return model


def _name(data: Dataset) -> str:
    """How messages name the model of a dataset."""
    if data.action == "pick-up":
        return f"{data.arm} arm"
    return f"{data.arm} arm's put-down (other hand {data.other_hand})"


def _check(data: Dataset) -> None:
    if not isinstance(data.arm, str) or not data.arm:
        raise ValueError(f"dataset arm must be a name, got {data.arm!r}")
    if len(data) == 0:
        raise ValueError(f"{data.arm} arm: the dataset has no trials")
    for name in ("objects", "bases"):
        if not np.all(np.isfinite(np.asarray(getattr(data, name), dtype=float))):
            raise ValueError(f"{data.arm} arm: dataset {name} must be finite")


def _grid(data: Dataset) -> dict:
    return {"object_poses": len(data.object_poses()),
            "base_x": len(np.unique(data.bases[:, 0])), "base_y": len(np.unique(data.bases[:, 1])),
            "trials": len(data)}


def _rect(bases: np.ndarray) -> Rect:
    lo, hi = bases.min(axis=0), bases.max(axis=0)
    if np.any(hi - lo <= 0):
        raise ValueError(f"the trials' bases span no area ({lo.tolist()} .. {hi.tolist()})")
    return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))


def _report(data: Dataset, model: ArmModel, classifiers: list[PoseClassifier],
            boundaries: list[Boundary], search: LandmarkSearch, params: LearnParams,
            excluded: list[tuple[float, float]], seconds: float) -> ArmReport:
    from matplotlib.path import Path

    from arplace.learning.accuracy import cross_validated, leave_one_pose_out

    lopo = leave_one_pose_out(model)
    pose_reports, cv_hits, all_hits = [], [], []
    for k, pose in enumerate(model.object_poses):
        t = data.at_object_pose(pose)
        cv = cross_validated(t.bases, t.success, params.svm, params.folds, params.seed)
        poly = Path(model.landmarks[k]).contains_points(t.bases)
        gsm = model.contains(pose[0], pose[1], t.bases)
        svm = classifiers[k].predict(t.bases)
        b = boundaries[k]
        pose_reports.append(PoseReport(
            float(pose[0]), float(pose[1]), len(t), int(t.success.sum()),
            int(t.prefiltered.sum()), None if cv is None else float(np.mean(cv == t.success)),
            float(np.mean(svm == t.success)), classifiers[k].support_vectors, b.area, b.lobes,
            b.dropped_area, b.holes, b.clipped, float(np.mean(poly == t.success)),
            float(np.mean(gsm == t.success)),
            None if lopo is None else float(np.mean(lopo[k](t.bases) == t.success))))
        executed = ~t.prefiltered
        cv_hits.append((cv == t.success) if cv is not None else np.full(len(t), np.nan))
        all_hits.append((gsm == t.success, poly == t.success, executed))
    cv_all = np.concatenate(cv_hits)
    gsm_all = np.concatenate([h[0] for h in all_hits])
    poly_all = np.concatenate([h[1] for h in all_hits])
    ex = np.concatenate([h[2] for h in all_hits])
    lopo_all = None if lopo is None else float(np.average(
        [p.lopo_accuracy for p in pose_reports], weights=[p.trials for p in pose_reports]))
    lm = {"landmarks": params.landmarks.landmarks, "d": search.d, "energy": search.energy,
          "mean_distance": search.mean_distance, "cost": search.cost,
          "initial_cost": search.initial_cost, "sweeps": search.sweeps,
          "area_ratio": search.area_ratio}
    return ArmReport(
        data.arm, len(data), int(data.success.sum()), int((~data.prefiltered).sum()),
        int(data.prefiltered.sum()), pose_reports, excluded, float(np.nanmean(cv_all)),
        float(np.nanmean(cv_all[ex])) if ex.any() else float("nan"), float(poly_all.mean()),
        float(gsm_all.mean()), float(gsm_all[ex].mean()) if ex.any() else float("nan"), lopo_all,
        [float(e) for e in model.pdm.energy], model.pdm.d,
        [float(r) for r in model.regression.r2], lm, seconds)
