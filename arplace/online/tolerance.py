"""The grasp's tolerance of estimate errors: the explicit grasp-time term of an ARPlace.

The Generalized Success Model is learned from trials in which the robot knows where the object
is. In the projection it does not: at its stand the robot looks at the object once more with the
head camera and grasps the pose it estimated, whose error grows with the camera's distance
(`projection.perception`: position std `pos_std + pos_std_per_m · d`, yaw std
`yaw_std + yaw_std_per_m · d`). The robot's own localization error cancels in that grasp (the
object is measured relative to the robot and the arm moves relative to it), so the error that
matters is the measurement's.

A `GraspTolerance` is the probability that a grasp succeeds, from a base pose where it succeeds
with an exact estimate, when the estimate is off by e = (e_u, e_v, e_ψ) (position error along
and across the object's handle direction, yaw error): a logistic regression on the second-order
polynomial features of e, learned from trials with injected errors
(`arplace.acquisition.tolerance`, `arplace.learning.tolerance`). `expected(pos_std, yaw_std)`
integrates it over a Gaussian error, and `apply` multiplies each cell of an ARPlace by the
expected tolerance of the look the robot would take from that cell:

    P(success | cell) = P_GSM(cell) · E_e~N(0, Σ(d(cell))) [ p(e) ]

which treats the grasp-time error as independent of the pose uncertainty the GSM integrates.

A grasp near the arm's reach is less forgiving than one close to the edge: a tolerance learned
with the object's distance from the edge Δx_obj (`pose_terms`) adds Δx_obj and its products with
the squared errors to the features, and `apply` uses the belief's mean Δx_obj. A tolerance
without them (older model files) is the same for every object pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from arplace.online.place import ARPlace

DRAWS = 512
"""Standard-normal draws of the error that `expected` averages over (fixed: the same every call)."""

EYE_HEIGHT = 1.4
"""Height (m) of the default robot's head camera above the floor (projection.camera.HEAD_POSITION),
over the base centre: `camera_distance`'s default (a Perception carries its robot's)."""

MUG_CENTRE = 0.05
"""Height (m) of a mug's centre above the table top, where the camera measures its distance to."""

DISTANCES = np.linspace(0.0, 4.0, 81)
"""The camera distances (m) at which `apply` tabulates the expected tolerance."""

_Z = np.random.default_rng(20120101).standard_normal((DRAWS, 3))


ERROR_FEATURES = 9
"""Features of the error alone: the second-order polynomial of (e_u, e_v, e_ψ)."""

POSE_FEATURES = 13
"""Features with the object's distance from the edge: the error's, Δx_obj, and Δx_obj times each
squared error."""

DX_STEP = 0.05
"""Spacing (m) of the Δx_obj values at which `apply` tabulates a tolerance with pose terms."""


def features(errors: np.ndarray, dx_obj: np.ndarray | float | None = None) -> np.ndarray:
    """Features of errors (n, 3) = (e_u, e_v, e_ψ): the second-order polynomial (n, 9) (the
    linear terms, the squares, the products); with `dx_obj` (one value or n) also Δx_obj and its
    products with the squares (n, 13)."""
    e = np.asarray(errors, dtype=float).reshape(-1, 3)
    u, v, w = e[:, 0], e[:, 1], e[:, 2]
    cols = [u, v, w, u * u, v * v, w * w, u * v, u * w, v * w]
    if dx_obj is not None:
        x = np.broadcast_to(np.asarray(dx_obj, dtype=float), u.shape)
        cols += [x, x * u * u, x * v * v, x * w * w]
    return np.column_stack(cols)


@dataclass(frozen=True)
class Perception:
    """The measurement noise of the look at the stand, as the world's noise model gives it, and
    the height (m) of the camera that takes it."""

    pos_std: float
    pos_std_per_m: float
    yaw_std: float
    yaw_std_per_m: float
    eye_height: float = 1.4

    def std(self, distance: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(position std, yaw std) of a look from `distance` (m) to the object."""
        d = np.asarray(distance, dtype=float)
        return self.pos_std + self.pos_std_per_m * d, self.yaw_std + self.yaw_std_per_m * d

    @property
    def exact(self) -> bool:
        """Whether the look has no error at all."""
        return not any((self.pos_std, self.pos_std_per_m, self.yaw_std, self.yaw_std_per_m))


@dataclass(frozen=True, eq=False)
class GraspTolerance:
    """p(success | estimate error e) of one arm's grasp, as a logistic regression.

    The features are standardized by `offset` and `scale` before the weights apply; `trained`
    is the largest (position std, yaw std) of the errors its trials drew, beyond which
    `expected` extrapolates; `report` holds the learning figures.
    """

    arm: str
    intercept: float
    weights: np.ndarray
    offset: np.ndarray
    scale: np.ndarray
    trained: tuple[float, float]
    report: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = np.asarray(self.weights).shape
        if n not in ((ERROR_FEATURES,), (POSE_FEATURES,)):
            raise ValueError(f"grasp tolerance weights must be {ERROR_FEATURES} or {POSE_FEATURES} "
                             f"numbers, got {n}")
        for name in ("weights", "offset", "scale"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != n or not np.all(np.isfinite(a)):
                raise ValueError(f"grasp tolerance {name} must be {n[0]} finite numbers, got {a.shape}")
            object.__setattr__(self, name, a)
        if not math.isfinite(self.intercept) or np.any(self.scale <= 0):
            raise ValueError("grasp tolerance intercept must be finite and its scales positive")
        object.__setattr__(self, "_tables", {})  # (perception, table height) -> tabulated

    @property
    def pose_terms(self) -> bool:
        """Whether the tolerance depends on the object's distance from the edge Δx_obj."""
        return len(self.weights) == POSE_FEATURES

    def success(self, errors: np.ndarray, dx_obj: np.ndarray | float | None = None) -> np.ndarray:
        """p(success) (n,) for estimate errors (n, 3) = (e_u, e_v, e_ψ) of a grasp of an object
        Δx_obj from the edge (needed by a tolerance with `pose_terms`, ignored by one without)."""
        if self.pose_terms and dx_obj is None:
            raise ValueError(f"the {self.arm} arm's grasp tolerance depends on Δx_obj: pass dx_obj")
        z = (features(errors, dx_obj if self.pose_terms else None) - self.offset) / self.scale
        return 1.0 / (1.0 + np.exp(-np.clip(z @ self.weights + self.intercept, -50.0, 50.0)))

    def expected(self, pos_std: np.ndarray | float, yaw_std: np.ndarray | float,
                 dx_obj: float | None = None) -> np.ndarray:
        """E[p(success)] under a Gaussian error N(0, diag(pos², pos², yaw²)), for each pair (for
        an object Δx_obj from the edge, see `success`)."""
        pos, yaw = np.broadcast_arrays(np.asarray(pos_std, float), np.asarray(yaw_std, float))
        scaled = _Z[None, :, :] * np.stack([pos.ravel(), pos.ravel(), yaw.ravel()], axis=1)[:, None, :]
        p = self.success(scaled.reshape(-1, 3), dx_obj).reshape(pos.size, DRAWS)
        return p.mean(axis=1).reshape(pos.shape)

    def extrapolates(self, perception: Perception, distance: float) -> bool:
        """Whether a look from `distance` errs more than the tolerance trials ever did."""
        pos, yaw = perception.std(distance)
        return bool(pos > self.trained[0] * 1.05 or yaw > self.trained[1] * 1.05)


def camera_distance(horizontal: np.ndarray, table_height: float, eye_height: float = EYE_HEIGHT) -> np.ndarray:
    """The head camera's distance (m), `eye_height` above the floor, to a mug's centre at a
    horizontal distance from the base."""
    dz = eye_height - (table_height + MUG_CENTRE)
    return np.hypot(np.asarray(horizontal, dtype=float), dz)


def tolerance_map(tolerance: GraspTolerance, perception: Perception, place: ARPlace,
                  obj_xy: tuple[float, float], table_height: float) -> np.ndarray:
    """The expected tolerance (nx, ny) of the look from each cell of `place` at an object whose
    mean is at `obj_xy` in the place's frame."""
    if perception.exact:
        return np.ones(place.shape)
    at = camera_distance(DISTANCES, table_height, perception.eye_height)
    table = expected_table(tolerance, perception, table_height, obj_xy[0])
    dx = place.xs[:, None] - obj_xy[0]
    dy = place.ys[None, :] - obj_xy[1]
    return np.interp(camera_distance(np.hypot(dx, dy), table_height, perception.eye_height), at, table)


def expected_table(tolerance: GraspTolerance, perception: Perception, table_height: float,
                   dx_obj: float) -> np.ndarray:
    """The expected tolerance at each of DISTANCES' camera distances, for an object Δx_obj from
    the edge (interpolated between DX_STEP's values; tabulated once per perception and height)."""
    at = camera_distance(DISTANCES, table_height, perception.eye_height)
    key = (perception, float(table_height))   # exact: a rounded key would share one height's table
    tables = tolerance._tables  # noqa: SLF001 (its own cache)
    if not tolerance.pose_terms:
        if key not in tables:
            tables[key] = tolerance.expected(*perception.std(at))
        return tables[key]
    k = min(max(float(dx_obj), 0.0), 2.0) / DX_STEP
    lo = int(math.floor(k))
    rows = []
    for i in (lo, lo + 1):
        if (key, i) not in tables:
            tables[(key, i)] = tolerance.expected(*perception.std(at), dx_obj=i * DX_STEP)
        rows.append(tables[(key, i)])
    return rows[0] + (k - lo) * (rows[1] - rows[0])


def apply(place: ARPlace, tolerance: GraspTolerance, perception: Perception,
          obj_xy: tuple[float, float], table_height: float) -> ARPlace:
    """`place` with each cell's probability multiplied by the grasp's expected tolerance of the
    look from that cell."""
    factor = tolerance_map(tolerance, perception, place, obj_xy, table_height)
    return replace(place, probabilities=place.probabilities * factor)
