"""The Generalized Success Model (section 3.4) and the on-line ARPlace computation it serves.

Per arm, an `ArmModel` holds the mean boundary H̄, the PDM's modes P and the regression from
(Δx_obj, Δψ_obj) to the mode weights b: a boundary is H̄ + P·b(Δx_obj, Δψ_obj), 20 landmarks in the
edge frame with the object at (Δx_obj, 0). A `Model` holds the arms and computes ARPlaces.

The Monte Carlo computation (sections 4.1 and 4.2): each sample (Δx_obj, y, Δψ_obj) of the
object's belief gives a boundary, shifted by y along the edge; the boundaries are rasterised onto
a grid of cells, the (weighted) count divided by the total weight is the success probability of
each cell given the object's uncertainty, and the map is then conditioned on the robot's position
uncertainty. A sample whose (Δx_obj, Δψ_obj) lies outside the learned range (beyond
`SAMPLE_TOLERANCE`) contributes no success: the model does not know that its grasp succeeds, and
a quadratic extrapolated beyond its data is not a boundary model. The probability shrinks towards
zero with the share of such samples, whose number the place records (`ARPlace.outside`); samples
within the tolerance are held at the range's edge.

The handle's angle Δψ_obj is periodic. When the training poses' angles go round the circle but
for one step of their grid (e.g. -2.7 to 2.7 rad in steps of 0.9), the gap across ±π is no wider
than the model's own resolution inside the range: a sample in that gap is held at the nearer of
the two ends (`ArmModel.yaw_slack`), as a sample between two training angles is interpolated.

A model learned at one table height may carry a height term per action (`Model.heights`,
`arplace.online.height`): at another table's height, a place's probabilities are scaled by the
chance that the action still succeeds there from a stand that works at the learned height.

A model may also hold put-down arm models (`Model.put_downs`, keyed by arm and whether the other
hand holds a mug): the same kind of boundary model, learned with the TARGET pose of a held mug
in place of the object's pose; `arplace(..., action="put-down")` computes their places.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from arplace.errors import ExtrapolationWarning
from arplace.online import validate
from arplace.online.conditions import HEIGHT_TOLERANCE, LearnedConditions
from arplace.online.conditioning import condition_on_robot, kernel_radius
from arplace.online.height import HeightTerm
from arplace.online.learning_report import ArmReport, LearnReport
from arplace.online.pdm import PointDistributionModel
from arplace.online.place import ARPlace
from arplace.online.raster import centres, lattice, rasterise
from arplace.online.regression import QuadraticRegression
from arplace.online.tolerance import GraspTolerance, Perception, apply

Rect = tuple[float, float, float, float]
"""An axis-aligned rectangle (x_min, x_max, y_min, y_max) in the edge frame."""

RANGE_TOLERANCE = 1e-9
"""How far (m or rad) an object pose may lie outside the learned range without a warning."""

ACTIONS = ("pick-up", "put-down")
"""The actions an arm model can be of."""

OTHER_HAND = ("free", "holding")
"""What the other hand does during a put-down: free, or holding a mug."""

SAMPLE_TOLERANCE = (0.02, 0.05)
"""How far (m, rad) a sample's (Δx_obj, Δψ_obj) may lie outside the learned range and still be
held at its edge; a sample beyond contributes probability 0."""


@dataclass(frozen=True, eq=False)
class ArmModel:
    """The learned model of one arm and action, with the data it was learned from (for figures).

    `action` is "pick-up" (the object's pose) or "put-down" (the target pose of the mug held in
    this arm; `other_hand` "free" or "holding" a mug, always "free" for pick-ups).
    `object_poses` (n, 2) are the training poses, `landmarks` (n, m, 2) their boundaries'
    landmarks, `contours` their SVM boundaries, `rect` the acquisition rectangle of the bases,
    `grid` the acquisition grid's counts, `params` the learning parameters, `data_hash` the
    SHA-256 of the dataset it was learned from.
    """

    arm: str
    grasp: str
    pdm: PointDistributionModel
    regression: QuadraticRegression
    object_poses: np.ndarray
    landmarks: np.ndarray
    contours: tuple[np.ndarray, ...]
    rect: Rect
    report: ArmReport | None = None
    params: dict = field(default_factory=dict)
    data_hash: str = ""
    grid: dict = field(default_factory=dict)
    empty_poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    action: str = "pick-up"
    other_hand: str = "free"

    def __post_init__(self) -> None:
        check_action(self.action, self.other_hand)
        d = self.pdm.d
        if self.regression.coefficients.shape != (d, 6):
            raise ValueError(f"regression has {self.regression.coefficients.shape[0]} outputs, "
                             f"the PDM keeps {d} modes")
        # The fast path of `boundary`: plain arrays, no attribute chains.
        object.__setattr__(self, "_mean", np.ascontiguousarray(self.pdm.mean))
        object.__setattr__(self, "_modes", np.ascontiguousarray(self.pdm.modes[:, :d]))
        object.__setattr__(self, "_coef", np.ascontiguousarray(self.regression.coefficients))
        object.__setattr__(self, "_m", self.pdm.landmarks)

    @property
    def object_range(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((Δx_obj min, max), (Δψ_obj min, max)) of the training poses, those without a success
        region (`empty_poses`) included."""
        poses = np.vstack([self.object_poses, np.asarray(self.empty_poses, dtype=float).reshape(-1, 2)])
        lo, hi = poses.min(axis=0), poses.max(axis=0)
        return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))

    @property
    def yaw_slack(self) -> float:
        """How far (rad) beyond the learned range of Δψ_obj a sample is held at the range's
        nearer end: half the gap across ±π when the training angles go round the circle but
        for one grid step, else `SAMPLE_TOLERANCE`'s."""
        poses = np.vstack([self.object_poses, np.asarray(self.empty_poses, dtype=float).reshape(-1, 2)])
        angles = np.unique(np.round(poses[:, 1], 9))
        if len(angles) < 3:
            return SAMPLE_TOLERANCE[1]
        gap = 2 * math.pi - (angles[-1] - angles[0])
        if gap <= 1.05 * float(np.max(np.diff(angles))):
            return max(SAMPLE_TOLERANCE[1], gap / 2 + 1e-9)
        return SAMPLE_TOLERANCE[1]

    def held(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Object poses (S, 2) = (Δx_obj, Δψ_obj) held inside the learned range, and whether each
        lay within the tolerance of it (`SAMPLE_TOLERANCE` in Δx_obj, `yaw_slack` in Δψ_obj,
        the angle's distance measured round the circle)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 2)
        (xlo, xhi), (plo, phi) = self.object_range
        psi = np.mod(poses[:, 1] + np.pi, 2 * np.pi) - np.pi
        below = np.mod(plo - psi, 2 * np.pi)     # how far to turn up to the range's low end
        above = np.mod(psi - phi, 2 * np.pi)     # how far beyond its high end
        outside = (psi < plo) | (psi > phi)
        held_psi = np.where(outside, np.where(below <= above, plo, phi), psi)
        yaw_gap = np.where(outside, np.minimum(below, above), 0.0)
        held_x = np.clip(poses[:, 0], xlo, xhi)
        inside = (np.abs(held_x - poses[:, 0]) <= SAMPLE_TOLERANCE[0]) & (yaw_gap <= self.yaw_slack)
        return np.column_stack([held_x, held_psi]), inside

    def covers(self, dx_obj: float, dpsi_obj: float, slack: float = 0.0) -> bool:
        """Whether an object pose lies within the learned range, `slack` (m, rad) beyond its
        edges allowed, and the angle's gap across ±π within `yaw_slack`."""
        (xlo, xhi), (plo, phi) = self.object_range
        psi = math.remainder(dpsi_obj, 2 * math.pi)
        yaw_gap = 0.0 if plo <= psi <= phi else min((plo - psi) % (2 * math.pi), (psi - phi) % (2 * math.pi))
        return xlo - slack <= dx_obj <= xhi + slack and yaw_gap <= max(slack, self.yaw_slack)

    def in_empty_region(self, poses: np.ndarray) -> np.ndarray:
        """Whether each object pose (S, 2) is nearer a training pose without a success region
        than any pose with one (distances scaled by the range): where no base is known to work."""
        empty = np.asarray(self.empty_poses, dtype=float).reshape(-1, 2)
        if len(empty) == 0:
            return np.zeros(len(poses), dtype=bool)
        (xlo, xhi), (plo, phi) = self.object_range
        scale = np.array([max(xhi - xlo, 1e-9), max(phi - plo, 1e-9)])
        q = np.asarray(poses, dtype=float).reshape(-1, 2) / scale

        def nearest(ref: np.ndarray) -> np.ndarray:
            return np.min(np.sum((q[:, None, :] - ref[None, :, :] / scale) ** 2, axis=2), axis=1)

        return nearest(empty) < nearest(self.object_poses)

    def boundary(self, dx_obj: float, dpsi_obj: float) -> np.ndarray:
        """The boundary (m, 2) of base positions for an object at (Δx_obj, 0) turned by Δψ_obj."""
        x, p = dx_obj, dpsi_obj
        b = self._coef @ np.array((1.0, x, p, x * x, x * p, p * p))
        return (self._mean + self._modes @ b).reshape(2, self._m).T

    def boundaries(self, poses: np.ndarray) -> np.ndarray:
        """Boundaries (S, m, 2) for object poses (S, 2) = (Δx_obj, Δψ_obj)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 2)
        x, p = poses[:, 0], poses[:, 1]
        feats = np.column_stack([np.ones(len(x)), x, p, x * x, x * p, p * p])
        h = self._mean + (feats @ self._coef.T) @ self._modes.T
        return h.reshape(len(x), 2, self._m).transpose(0, 2, 1)

    def contains(self, dx_obj: float, dpsi_obj: float, bases: np.ndarray) -> np.ndarray:
        """Whether the model predicts success from each base (n, 2) for this object pose."""
        from matplotlib.path import Path

        bases = np.asarray(bases, dtype=float).reshape(-1, 2)
        return Path(self.boundary(dx_obj, dpsi_obj)).contains_points(bases)


def check_action(action: str, other_hand: str = "free") -> None:
    """ValueError unless (action, other_hand) names a kind of arm model."""
    if action not in ACTIONS:
        raise ValueError(f"unknown action {action!r} (actions: {', '.join(ACTIONS)})")
    if other_hand not in OTHER_HAND:
        raise ValueError(f"unknown other_hand {other_hand!r} (one of: {', '.join(OTHER_HAND)})")
    if action == "pick-up" and other_hand != "free":
        raise ValueError("a pick-up model is learned with the other hand free (other_hand 'free')")


@dataclass(frozen=True, eq=False)
class Model:
    """A Generalized Success Model for one or more arms, and the ARPlaces it computes.

    `arms` are the pick-up models by arm, `put_downs` the put-down models by (arm, other_hand).
    `metadata` holds what the model file records besides the arms: the command that made it,
    the frame, the learned conditions (`conditions`). `tolerances` are the grasp tolerances by
    arm, `heights` the height terms by action.
    """

    arms: dict[str, ArmModel]
    metadata: dict = field(default_factory=dict)
    tolerances: dict[str, GraspTolerance] = field(default_factory=dict)
    put_downs: dict[tuple[str, str], ArmModel] = field(default_factory=dict)
    heights: dict[str, HeightTerm] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for action, term in self.heights.items():
            check_action(action)
            if term.action != action:
                raise ValueError(f"heights[{action!r}] holds the height term of a {term.action}")
        for (arm, other), m in self.put_downs.items():
            if m.action != "put-down" or m.arm != arm or m.other_hand != other:
                raise ValueError(f"put_downs[{arm!r}, {other!r}] holds a {m.action} model of the "
                                 f"{m.arm} arm (other hand {m.other_hand})")

    def arm(self, arm: str) -> ArmModel:
        """The model of one arm."""
        if not isinstance(arm, str) or arm not in self.arms:
            raise ValueError(f"unknown arm {arm!r} (arms: {', '.join(self.arms)})")
        return self.arms[arm]

    def has_put_down(self, arm: str, other_hand: str = "free") -> bool:
        """Whether the model holds a put-down model of `arm` with the other hand so."""
        return (arm, other_hand) in self.put_downs

    def put_down(self, arm: str, other_hand: str = "free") -> ArmModel:
        """The put-down model of `arm` with the other hand `other_hand` ("free" or "holding")."""
        check_action("put-down", other_hand)
        if (arm, other_hand) in self.put_downs:
            return self.put_downs[(arm, other_hand)]
        if not self.put_downs:
            raise ValueError("the model holds no put-down model (learn one with `rpl learn "
                             "--actions put-down`)")
        have = ", ".join(f"{a} arm with the other hand {o}" for a, o in self.put_downs)
        raise ValueError(f"the model holds no put-down model of the {arm} arm with the other "
                         f"hand {other_hand} (it holds: {have})")

    def action_model(self, arm: str, action: str = "pick-up", other_hand: str = "free") -> ArmModel:
        """The arm model of one arm and action (`arm` or `put_down`)."""
        check_action(action, other_hand)
        return self.arm(arm) if action == "pick-up" else self.put_down(arm, other_hand)

    @property
    def conditions(self) -> LearnedConditions:
        """The robot, trial noise and table heights the model was learned under (metadata
        "conditions"; the defaults for a model that does not record them)."""
        return LearnedConditions.from_dict(self.metadata.get("conditions"))

    def knows_height(self, height: float, action: str = "pick-up") -> bool:
        """Whether the model's places are calibrated at a table `height` m high for `action`:
        near a height it was learned at, or within the span of its height term."""
        term = self.heights.get(action)
        if term is not None and term.covers(height):
            return True
        return self.conditions.height_gap(height) <= HEIGHT_TOLERANCE + 1e-9  # the span is per term

    @property
    def report(self) -> LearnReport:
        """The learning report of every arm model that has one, the put-downs' too."""
        return LearnReport({a: m.report for a, m in self.arms.items() if m.report is not None},
                           {k: m.report for k, m in self.put_downs.items() if m.report is not None})

    def boundary(self, dx_obj: float, dpsi_obj: float, arm: str = "right") -> np.ndarray:
        """The boundary (m, 2) for an object pose, as `ArmModel.boundary`."""
        return self.arm(arm).boundary(dx_obj, dpsi_obj)

    def arplace(self, obj_mean: tuple[float, float, float], obj_cov: np.ndarray | None = None,
                rob_cov: np.ndarray | None = None, samples: int = 100,
                seed: int | np.random.Generator | None = None, cell: float = 0.025,
                arm: str = "right", frame: tuple[float, float, float] | None = None,
                perception: Perception | None = None, table_height: float = 0.75,
                action: str = "pick-up", other_hand: str = "free") -> ARPlace:
        """The ARPlace of an object belief N(obj_mean, obj_cov) over (Δx_obj, y, Δψ_obj).

        For `action` "put-down" the belief is the target pose's (of the mug held in `arm`, the
        other hand `other_hand`), and `perception` does not apply (nothing is looked at).

        y is the object's position along the edge; `rob_cov` (2x2, edge frame) is the robot's
        position uncertainty; None covariances are zero. `frame` is the world pose of the edge
        frame, kept on the place for `best_pose` and `union`. With `perception` (the noise of
        the look the robot takes at its stand) each cell also carries the grasp's tolerance of
        that look's error (`arplace.online.tolerance`; the object on a table `table_height` m
        high; with a height term for the action (`heights`), the table's height scales every
        cell). Warns (ExtrapolationWarning) when the mean lies outside the learned range of
        (Δx_obj, Δψ_obj).
        """
        model = self.action_model(arm, action, other_hand)
        mean = validate.vector(obj_mean, 3, "obj_mean")
        cov = validate.covariance(obj_cov, 3, "obj_cov")
        rcov = validate.covariance(rob_cov, 2, "rob_cov")
        samples = validate.count(samples, "samples")
        cell = validate.positive(cell, "cell")
        frame = None if frame is None else validate.pose(frame, "frame")
        table_height = validate.positive(table_height, "table_height")
        self._check_range(model, mean[0], mean[2])
        pts = gaussian_samples(mean, cov, samples, np.random.default_rng(seed))
        place = place_from_objects(model, pts, None, rcov, cell, frame, tuple(mean))
        place = self.at_height(place, action, table_height, mean[0], mean[2])
        if action == "put-down":
            return place
        return self.at_grasp_time(place, arm, perception, (mean[0], mean[1]), table_height)

    def arplace_from_particles(self, particles: np.ndarray, weights: np.ndarray | None = None,
                               rob_cov: np.ndarray | None = None, cell: float = 0.025,
                               arm: str = "right",
                               frame: tuple[float, float, float] | None = None,
                               perception: Perception | None = None,
                               table_height: float = 0.75, action: str = "pick-up",
                               other_hand: str = "free") -> ARPlace:
        """The ARPlace of a particle belief (S, 3) over (Δx_obj, y, Δψ_obj), each particle one
        Monte Carlo sample (section 4.4.3), optionally weighted (S,); `action` and `other_hand`
        as for `arplace`."""
        model = self.action_model(arm, action, other_hand)
        try:
            pts = np.asarray(particles, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"particles must be an (S, 3) array, got {particles!r}") from None
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
            raise ValueError(f"particles must have shape (S, 3) with S >= 1, got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("particles must be finite")
        w = None
        if weights is not None:
            w = validate.vector(weights, len(pts), "weights")
            if np.any(w < 0) or w.sum() <= 0:
                raise ValueError("weights must be non-negative with a positive sum")
        rcov = validate.covariance(rob_cov, 2, "rob_cov")
        cell = validate.positive(cell, "cell")
        frame = None if frame is None else validate.pose(frame, "frame")
        table_height = validate.positive(table_height, "table_height")
        mean = np.average(pts, axis=0, weights=w)
        self._check_range(model, mean[0], mean[2])
        place = place_from_objects(model, pts, w, rcov, cell, frame, tuple(mean))
        place = self.at_height(place, action, table_height, mean[0], mean[2])
        if action == "put-down":
            return place
        return self.at_grasp_time(place, arm, perception, (mean[0], mean[1]), table_height)

    def at_height(self, place: ARPlace, action: str, table_height: float, dx_obj: float,
                  dpsi_obj: float) -> ARPlace:
        """`place` at a table `table_height` m high: scaled by the action's height term
        (unchanged without one, or at the learned height)."""
        term = self.heights.get(action)
        if term is None:
            return place
        factor = term.factor(float(table_height), float(dx_obj), float(dpsi_obj))
        return place if factor == 1.0 else replace(place, probabilities=place.probabilities * factor)

    def at_grasp_time(self, place: ARPlace, arm: str, perception: Perception | None,
                      obj_xy: tuple[float, float], table_height: float) -> ARPlace:
        """`place` with the grasp's tolerance of the look at the stand (unchanged without
        `perception`); a model without a tolerance for the arm cannot promise that part."""
        if perception is None or perception.exact:
            return place
        tolerance = self.tolerances.get(arm)
        if tolerance is None:
            warnings.warn(f"the model has no grasp tolerance for the {arm} arm: its places do not "
                          "account for the error of the look before the grasp",
                          ExtrapolationWarning, stacklevel=3)
            return place
        return apply(place, tolerance, perception, obj_xy, table_height)

    @staticmethod
    def _check_range(model: ArmModel, dx: float, dpsi: float) -> None:
        if not model.covers(dx, dpsi, RANGE_TOLERANCE):
            (xlo, xhi), (plo, phi) = model.object_range
            dpsi = math.remainder(dpsi, 2 * math.pi)
            what = "object pose" if model.action == "pick-up" else "put-down target"
            whose = (f"the {model.arm} arm's learned range" if model.action == "pick-up" else
                     f"the learned range of the {model.arm} arm's put-down (other hand "
                     f"{model.other_hand})")
            warnings.warn(f"{what} (Δx_obj {dx:.3f} m, Δψ_obj {dpsi:.3f} rad) is outside "
                          f"{whose} (Δx_obj {xlo:.3f}..{xhi:.3f} m, "
                          f"Δψ_obj {plo:.3f}..{phi:.3f} rad): samples outside it count as "
                          f"failures", ExtrapolationWarning, stacklevel=3)


def gaussian_samples(mean: np.ndarray, cov: np.ndarray, n: int,
                     rng: np.random.Generator) -> np.ndarray:
    """n samples (n, k) of N(mean, cov); cov may be singular."""
    vals, vecs = np.linalg.eigh(cov)
    factor = vecs * np.sqrt(np.clip(vals, 0.0, None))
    return mean + rng.standard_normal((n, len(mean))) @ factor.T


def place_from_objects(arm_model: ArmModel, objects: np.ndarray,
                       weights: np.ndarray | None, rob_cov: np.ndarray, cell: float,
                       frame: tuple[float, float, float] | None,
                       mean: tuple[float, float, float]) -> ARPlace:
    """The ARPlace of object samples (S, 3) = (Δx_obj, y, Δψ_obj), optionally weighted (S,);
    samples outside the learned range (beyond `ArmModel.held`'s tolerance), or nearest a training pose
    without a success region, count as failures."""
    held, inside = arm_model.held(objects[:, [0, 2]])
    empty = inside & arm_model.in_empty_region(held)
    inside &= ~empty
    polys = arm_model.boundaries(held)
    polys[:, :, 1] += objects[:, 1:2]
    rx, ry = kernel_radius(rob_cov, cell)
    lo, hi = polys.reshape(-1, 2).min(axis=0), polys.reshape(-1, 2).max(axis=0)
    x0, x1 = lattice(lo[0] - (rx + 1) * cell, hi[0] + (rx + 1) * cell, cell)
    y0, y1 = lattice(lo[1] - (ry + 1) * cell, hi[1] + (ry + 1) * cell, cell)
    xs, ys = centres(x0, x1 - x0, cell), centres(y0, y1 - y0, cell)
    total = len(objects) if weights is None else float(weights.sum())
    counted = rasterise(polys[inside], xs, ys, None if weights is None else weights[inside])
    prob = condition_on_robot(counted / total, cell, rob_cov)
    return ARPlace(prob, xs, ys, arm_model.arm, cell, frame, None, len(objects),
                   int(np.count_nonzero(~inside)), (tuple(float(v) for v in mean),),
                   int(np.count_nonzero(empty)))
