"""Locations resolved with ARPlace: stand where the learned model says the grasp succeeds.

`(a location (to pick-up) (the object O) (arm A))` resolves to the best cell of the ARPlace of
O's current belief; a location naming several pick-ups, each object followed by its arm,

    (a location (to pick-up) (the object ?cup-1) (arm left) (the object ?cup-2) (arm right))

resolves through the merged ARPlace (section 4.4.1): one base pose for all the grasps. Beliefs
are converted from the world frame into the frame of a table edge (covariance included), the
robot's position uncertainty comes from the localization model, and cells where the base would
touch another table or a wall are ruled out.
"""

from __future__ import annotations

import math
import warnings
import zlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

from projection.belief import Belief
from projection.geometry import relative, wrap_angle
from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.locations import FixedLocation, Resolution, is_pick_up_location
from rpl.process import ProcessModules

if TYPE_CHECKING:
    import numpy as np

    from arplace.online.model import Model
    from arplace.online.place import ARPlace
    from arplace.online.tolerance import Perception
    from projection.locations import Edge
    from projection.specs import WorldSpec

RANGE_SLACK = 0.05
"""How far (m, rad) outside the model's learned range of object poses it is still trusted."""

CLEARANCE_MARGIN = 0.02
"""Extra clearance (m) beyond the robot's radius kept from tables other than the one faced."""


@dataclass(frozen=True)
class PickUp:
    """One grasp a location is for: the object's name and belief, and the arm."""

    name: str
    belief: Belief
    arm: str


def pick_ups(location: Designator, pm: ProcessModules) -> list[PickUp] | None:
    """The (object, arm) pairs of a pick-up location, objects paired with the arms that follow
    them; None if it is not a pick-up location. An object not yet perceived is a failure."""
    if not is_pick_up_location(location):
        return None
    objects = [o for o in location.get_all("object") if isinstance(o, Designator)]
    arms = [a.name for a in location.get_all("arm") if hasattr(a, "name")]
    if not objects:
        return None
    if len(arms) < len(objects):
        if len(objects) > 1:
            raise PlanFailure("location-not-resolved", f"{location}: a location for several pick-ups "
                                                       "names the arm of each object")
        arms = [FixedLocation.arm(location, pm)]
    out = []
    held = set(pm.holding().values())
    for obj, arm in zip(objects, arms):
        if obj.name is not None and obj.name in held:
            continue  # picked up already: the place is for the grasps still to do
        belief = pm.known_belief(obj)
        if belief is None:
            raise PlanFailure("location-not-resolved", f"{obj} has not been perceived")
        out.append(PickUp(belief.name, belief, arm))
    return out


def edge_belief(edge: "Edge", belief: Belief) -> tuple[tuple[float, float, float], "np.ndarray"]:
    """A world-frame belief as (Δx_obj, y, Δψ_obj) in an edge frame, with its covariance."""
    import numpy as np

    from projection.locations import object_features

    rel = relative(edge.frame, belief.mean)
    dx, dpsi = object_features(edge, belief.mean)
    c, s = math.cos(edge.frame[2]), math.sin(edge.frame[2])
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    cov = rot @ np.asarray(belief.cov) @ rot.T
    return (dx, rel[1], dpsi), (cov + cov.T) / 2


def candidate_edges(spec: "WorldSpec", beliefs: Sequence[Belief], reach: float) -> list["Edge"]:
    """The table edges a robot could face to grasp the objects: for each object, the nearest
    edge of the table it stands on and every other edge of that table within `reach`, each
    edge once."""
    from projection.locations import edges_near

    edges: list = []
    for b in beliefs:
        table = min(spec.tables, key=lambda t: t.distance(b.mean[0], b.mean[1]))
        for edge in edges_near(table, b.mean[0], b.mean[1], reach):
            if not any(e.table == edge.table and e.start == edge.start and e.end == edge.end for e in edges):
                edges.append(edge)
    return edges


def merged_place(model: "Model", spec: "WorldSpec", grasps: Sequence[PickUp], seed: int,
                 samples: int = 100) -> tuple["ARPlace", "Edge"] | None:
    """The best merged ARPlace of the grasps over their candidate edges, cells where the base
    would touch an obstacle removed; None if no edge has an object within the learned range."""
    import numpy as np

    from arplace.errors import ExtrapolationWarning
    from arplace.online.place import merge

    rob_std = spec.noise.loc_std
    rob_cov = np.diag([rob_std[0] ** 2, rob_std[1] ** 2])
    look = perception_of(spec)
    best = None
    reach = max(model.arm(g.arm).object_range[0][1] for g in grasps) + RANGE_SLACK
    for edge in candidate_edges(spec, [g.belief for g in grasps], reach):
        places = []
        for k, g in enumerate(grasps):
            mean, cov = edge_belief(edge, g.belief)
            if not in_range(model, g.arm, mean):
                break
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExtrapolationWarning)
                places.append(model.arplace(mean, cov, rob_cov, samples=samples, seed=[seed, k],
                                            arm=g.arm, frame=edge.frame, perception=look,
                                            table_height=spec.table(edge.table).height))
        else:
            place = without_obstacles(merge(*places) if len(places) > 1 else places[0], spec, edge)
            if best is None or place.probabilities.max() > best[0].probabilities.max():
                best = (place, edge)
    return best


def perception_of(spec: "WorldSpec") -> "Perception":
    """The noise of the look a pick-up takes at its stand, from the world's noise model."""
    from arplace.online.tolerance import Perception

    n = spec.noise
    return Perception(n.pos_std, n.pos_std_per_m, n.yaw_std, n.yaw_std_per_m)


def in_range(model: "Model", arm: str, mean: tuple[float, float, float]) -> bool:
    """True if an object pose in an edge frame lies within the arm's learned range (a little
    slack), so that the model speaks for it."""
    (xlo, xhi), (plo, phi) = model.arm(arm).object_range
    dpsi = wrap_angle(mean[2])
    return (xlo - RANGE_SLACK <= mean[0] <= xhi + RANGE_SLACK
            and plo - RANGE_SLACK <= dpsi <= phi + RANGE_SLACK)


def without_obstacles(place: "ARPlace", spec: "WorldSpec", edge: "Edge") -> "ARPlace":
    """The place with the cells removed where the base would touch a table or wall."""
    import dataclasses

    import numpy as np

    from projection.specs import ROBOT_RADIUS

    prob = place.probabilities.copy()
    i, j = np.nonzero(prob > 0)
    fx, fy, fyaw = edge.frame
    c, s = math.cos(fyaw), math.sin(fyaw)
    ex, ey = np.asarray(place.xs)[i], np.asarray(place.ys)[j]
    xs, ys = fx + c * ex - s * ey, fy + s * ex + c * ey
    gaps = np.full(xs.shape, np.inf)
    for obstacle in spec.obstacles():
        gaps = np.minimum(gaps, obstacle.gaps(xs, ys))
    blocked = gaps < ROBOT_RADIUS + CLEARANCE_MARGIN
    prob[i[blocked], j[blocked]] = 0.0
    return dataclasses.replace(place, probabilities=prob)


class ARPlaceLocation:
    """Resolves pick-up locations to the best cell of their (merged) ARPlace.

    `model` is an `arplace.Model`; `samples` Monte Carlo samples per object. The random choices
    are seeded from the world's seed and the location, so a run is repeatable. Pick-up
    locations whose objects lie outside the model's learned range are left to the next strategy.
    """

    def __init__(self, model: "Model", samples: int = 100):
        self.model = model
        self.samples = samples

    def resolve(self, location: Designator, pm: ProcessModules) -> Resolution | None:
        """The best base pose of the location's ARPlace and its probability of success."""
        if pm.spec is None:
            return None
        grasps = pick_ups(location, pm)
        if grasps is None:
            return None
        if not grasps:  # every object named is in a hand already: nowhere else to go
            return Resolution(pm.robot_pose(), 1.0, strategy="arplace")
        seed = zlib.crc32(str(location).encode()) ^ (pm.seed & 0xFFFFFFFF)
        found = merged_place(self.model, pm.spec, grasps, seed, self.samples)
        if found is None:
            return None
        place, _ = found
        pose, p = place.best_pose()
        if p <= 0.0:
            raise PlanFailure("location-not-resolved", f"{location}: no base pose from which the "
                                                       "grasp can succeed (ARPlace is empty)")
        return Resolution(tuple(float(v) for v in pose), p, strategy="arplace")  # type: ignore[arg-type]


def default_strategy(model_path: str | None = None) -> ARPlaceLocation:
    """ARPlace with the model at `model_path` (default: the model shipped with the package)."""
    from arplace.online.modelfile import shared_model

    return ARPlaceLocation(shared_model(model_path))

