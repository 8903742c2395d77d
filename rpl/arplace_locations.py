"""Locations resolved with ARPlace: stand where the learned model says the grasp succeeds.

`(a location (to pick-up) (the object O) (arm A))` resolves to the best cell of the ARPlace of
O's current belief; a location naming several pick-ups, each object followed by its arm,

    (a location (to pick-up) (the object ?cup-1) (arm left) (the object ?cup-2) (arm right))

resolves through the merged ARPlace (section 4.4.1): one base pose for all the grasps. Beliefs
are converted from the world frame into the frame of a table edge (covariance included), the
robot's position uncertainty comes from the localization model, and cells where the base would
touch another table or a wall are ruled out, and so are those it cannot drive to: the point from
which navigation approaches a cell (backing off from it until the driving clearance) must have
that clearance and, when the robot's believed pose is known, connect to it through the free
floor.

Where ARPlace has no place (an object outside the learned range, no table edge within reach,
no free cell), the resolver says so per object (`(arplace-unavailable TASK OBJECT REASON)`) and
the next strategy (FIXED) answers; where ARPlace's map shows that no base pose succeeds (the
object lies where the trials found no base that works, every cell that could succeed is
blocked, or no cell serves every grasp), FIXED's pose carries P = 0; a table whose height the
model was not learned at gets the note `(arplace-uncalibrated TASK OBJECT table-height)`, once
per run a warning.

A pick-up's belief is first conditioned on its object standing on its table (`on_its_table`).
The model was learned with nothing but the faced table near the arm, and without the look a
pick-up takes before it grasps. So a place's best cells are checked in turn (`checked_pose`, for
pick-ups and, through `rpl.put_down_locations`, put-downs), each for a few poses drawn from the
robot's belief: that the pick-up's look would see the object past the robot's own arms and what
stands around, and, where another table or a wall stands near, that each action's arm motion
plans. A cell where not every pose passes is passed over for the next best; if none of them
passes every pose, the place's P is the model's times the share that passes, with the note
`(arplace-uncalibrated TASK OBJECT view-blocked)` or `(... arm-blocked)`.
"""

from __future__ import annotations

import math
import warnings
import zlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Sequence

from projection.belief import Belief
from projection.geometry import relative
from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.locations import FixedLocation, Note, Resolution, Unavailable, is_pick_up_location
from rpl.process import ProcessModules

if TYPE_CHECKING:
    import numpy as np

    from arplace.online.model import ArmModel, Model
    from arplace.online.place import ARPlace
    from arplace.online.tolerance import Perception
    from projection.geometry import Pose2D
    from projection.locations import Edge
    from projection.specs import WorldSpec

RANGE_SLACK = 0.05
"""How far (m, rad) outside the model's learned range of object poses it is still trusted."""

NEGLIGIBLE = 1e-4
"""A probability below this promises nothing: what is left of the kernels' tails in a cell far
from every success region (a place whose best cell is no better is no place)."""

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


ON_TABLE_SAMPLES = 400
"""Samples of a belief that `on_its_table` conditions on the object standing on its table."""


def on_its_table(belief: Belief, spec: "WorldSpec", seed: int) -> Belief:
    """The belief conditioned on what the robot knows: the object stands on its table (the one
    nearest the belief's mean). Where some of ON_TABLE_SAMPLES samples of it lie off that
    table, the Gaussian of the samples on it (their mean and covariance) replaces it; a belief
    wholly on the table, or wholly off it, is returned as it is."""
    import numpy as np

    from arplace.online.model import gaussian_samples

    mean, cov = np.asarray(belief.mean, float), np.asarray(belief.cov, float)
    table = min(spec.tables, key=lambda t: t.distance(mean[0], mean[1]))
    pts = gaussian_samples(mean, cov, ON_TABLE_SAMPLES, np.random.default_rng([seed, 0x7AB1E]))
    on = table.gaps(pts[:, 0], pts[:, 1]) <= 0.0
    if on.all() or on.sum() < 3:
        return belief
    kept = pts[on]
    kept_cov = np.cov(kept, rowvar=False)
    return Belief(belief.name, tuple(float(v) for v in kept.mean(axis=0)),
                  tuple(tuple(float(v) for v in row) for row in (kept_cov + kept_cov.T) / 2))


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


UNAVAILABLE = "arplace-unavailable"
"""The trace event of an object ARPlace has no place for: `(arplace-unavailable TASK OBJECT REASON)`."""

UNCALIBRATED = "arplace-uncalibrated"
"""The trace event of an ARPlace whose probability the model does not vouch for:
`(arplace-uncalibrated TASK OBJECT WHY)`, WHY `table-height` (a table the model was not learned
at), `perception-noise` (a look that errs more than the grasp tolerance's trials did),
`arm-blocked` (no checked cell lets the arm's grasp be planned) or `view-blocked` (from no checked
cell does the look before the grasp see the object)."""

REASONS = {
    "outside-learned-range": "its pose lies outside the model's learned range of object poses "
                             "from every table edge within reach",
    "no-edge": "no edge of its table lies within the model's reach",
    "out-of-reach": "its pose lies where the model's trials found no base position from which "
                    "the grasp succeeds",
    "no-free-cell": "every base position from which the grasp can succeed touches a table or wall "
                    "or cannot be driven to",
    "no-common-cell": "no base position lets every grasp of the location succeed",
}
"""Why ARPlace has no place for an object, by the REASON of its `arplace-unavailable` event."""


@dataclass(frozen=True)
class PlaceSearch:
    """The best merged place over the candidate edges (`best`: (place, edge), None if no edge
    has every object within the learned range) and, if it promises nothing, why: (object,
    REASON) pairs."""

    best: tuple["ARPlace", "Edge"] | None
    unavailable: tuple[tuple[str, str], ...] = ()
    candidates: tuple[tuple["ARPlace", "Edge"], ...] = ()
    """Every edge's place that promises something, obstacles removed, best first."""
    actions: tuple = ()
    """The actions as searched: pick-ups with their beliefs conditioned on their tables."""


def pick_up_place(model: "Model", grasp: PickUp, mean, cov, rob_cov, samples: int, seed,
                  edge: "Edge", look: "Perception", table_height: float,
                  loc_std: Sequence[float] = (0.0, 0.0, 0.0)) -> "ARPlace":
    """The ARPlace of one grasp in an edge frame, with the look before it."""
    return model.arplace(mean, cov, rob_cov, samples=samples, seed=seed, arm=grasp.arm,
                         frame=edge.frame, perception=look, table_height=table_height)


def search_place(model: "Model", spec: "WorldSpec", grasps: Sequence, seed: int,
                 samples: int = 100, start: "Pose2D | None" = None, *,
                 models: Sequence["ArmModel"] | None = None, place_of: Callable = pick_up_place,
                 mask: Callable[["ARPlace", "Edge"], "ARPlace"] | None = None) -> PlaceSearch:
    """The best merged ARPlace of the grasps over their candidate edges, cells where the base
    would touch an obstacle or that it cannot drive to from `start` (the robot's believed pose,
    if known) removed, and why it promises nothing if it does not.

    The grasps are pick-ups by default; other actions (`rpl.put_down_locations`) bring their
    arm models (`models`, one per action: range and reach), the function computing each one's
    place in an edge frame (`place_of`, called as `pick_up_place` is) and cells to rule out
    (`mask`)."""
    import dataclasses

    import numpy as np

    from arplace.errors import ExtrapolationWarning
    from arplace.online.place import merge

    models = list(models) if models is not None else [model.arm(g.arm) for g in grasps]
    grasps = [dataclasses.replace(g, belief=on_its_table(g.belief, spec, seed))
              if getattr(g, "kind", "pick-up") == "pick-up" else g for g in grasps]
    rob_std = spec.noise.loc_std
    rob_cov = np.diag([rob_std[0] ** 2, rob_std[1] ** 2])
    look = perception_of(spec)
    best = None
    reach = max(m.object_range[0][1] for m in models) + RANGE_SLACK
    near = [False] * len(grasps)       # some edge within reach
    inside = [False] * len(grasps)     # in the learned range from some edge
    empty = [False] * len(grasps)      # in it, where the trials found no base that works
    unknown = [False] * len(grasps)    # within reach of an edge, outside the learned range
    blocked = disjoint = False
    promising: list[tuple["ARPlace", "Edge"]] = []
    for edge in candidate_edges(spec, [g.belief for g in grasps], reach):
        beliefs = [edge_belief(edge, g.belief) for g in grasps]
        for k, (mean, _) in enumerate(beliefs):
            near[k] |= -RANGE_SLACK <= mean[0] <= reach
        places = []
        for k, (g, m, (mean, cov)) in enumerate(zip(grasps, models, beliefs)):
            if not m.covers(mean[0], mean[2], RANGE_SLACK):
                unknown[k] |= -RANGE_SLACK <= mean[0] <= reach
                break
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExtrapolationWarning)
                places.append(place_of(model, g, mean, cov, rob_cov, samples, [seed, k], edge, look,
                                       spec.table(edge.table).height, rob_std))
            inside[k] |= places[-1].probabilities.max() > NEGLIGIBLE   # not every sample outside
            empty[k] |= places[-1].empty * 2 > places[-1].samples
        else:
            merged = merge(*places) if len(places) > 1 else places[0]
            disjoint |= (merged.probabilities.max() <= NEGLIGIBLE
                         and all(p.probabilities.max() > NEGLIGIBLE for p in places))
            if merged.probabilities.max() <= NEGLIGIBLE and best is not None:
                continue
            place = without_obstacles(merged if mask is None else mask(merged, edge), spec, edge, start)
            blocked |= merged.probabilities.max() > NEGLIGIBLE >= place.probabilities.max()
            if place.probabilities.max() > NEGLIGIBLE:
                promising.append((place, edge))
            if best is None or place.probabilities.max() > best[0].probabilities.max():
                best = (place, edge)
    if best is not None and best[0].probabilities.max() > NEGLIGIBLE:
        promising.sort(key=lambda c: -c[0].probabilities.max())
        return PlaceSearch(best, candidates=tuple(promising), actions=tuple(grasps))
    if blocked:
        why = [(g.name, "no-free-cell") for g in grasps]
    else:
        why = [(g.name, "no-edge" if not near[k] else "out-of-reach" if empty[k] and not unknown[k]
                else "outside-learned-range")
               for k, g in enumerate(grasps) if not inside[k]]
        if not why and disjoint:
            why = [(g.name, "no-common-cell") for g in grasps]
    return PlaceSearch(best, tuple(why) or tuple((g.name, "outside-learned-range") for g in grasps))


NOTHING_SUCCEEDS = ("out-of-reach", "no-free-cell", "no-common-cell")
"""The reasons for which ARPlace knows that no base pose succeeds: the object lies where the
trials found no base that works, every cell that could succeed is blocked, or no cell serves
every grasp."""


def knows_nothing_succeeds(found: PlaceSearch) -> float | None:
    """0.0 if the search's map shows that no base pose lets the grasps succeed, else None (the
    model does not speak for the objects)."""
    reasons = {reason for _, reason in found.unavailable}
    return 0.0 if reasons and reasons <= set(NOTHING_SUCCEEDS) else None


def merged_place(model: "Model", spec: "WorldSpec", grasps: Sequence[PickUp], seed: int,
                 samples: int = 100, start: "Pose2D | None" = None) -> tuple["ARPlace", "Edge"] | None:
    """The best merged ARPlace of the grasps over their candidate edges, cells where the base
    would touch an obstacle or cannot drive to removed; None if no edge has every object within
    the learned range (`search_place` says why a place promises nothing)."""
    return search_place(model, spec, grasps, seed, samples, start).best


def unavailable_notes(unavailable: Sequence[tuple[str, str]]) -> tuple[Note, ...]:
    """The notes of objects ARPlace has no place for: (object, REASON) pairs."""
    return tuple(Note(UNAVAILABLE, obj, reason, f"ARPlace has no place for {obj}: {reason} "
                                                f"({REASONS[reason]})")
                 for obj, reason in unavailable)


def height_notes(model: "Model", spec: "WorldSpec", grasps: Sequence,
                 edge: "Edge", action: str = "pick-up") -> tuple[Note, ...]:
    """Notes for the actions (each with a `name`) of a place at a table whose height the model
    does not know for `action`."""
    height = spec.table(edge.table).height
    if model.knows_height(height, action):
        return ()
    text = (f"ARPlace's probabilities are not calibrated for {edge.table}: it is {height:.2f} m "
            f"high, the model was learned at {model.conditions.describe_heights()}")
    return tuple(Note(UNCALIBRATED, g.name, "table-height", text) for g in grasps)


LOOK_DISTANCE = 1.2
"""The camera distance (m) of a close-range look that `look_notes` checks the model's grasp
tolerance against (a stand in front of the table sees its mug from about 0.7 to 1.2 m)."""


def look_notes(model: "Model", spec: "WorldSpec", grasps: Sequence[PickUp]) -> tuple[Note, ...]:
    """Notes for the grasps whose arm's grasp tolerance does not cover the world's perception
    noise (no tolerance at all, or a look that errs more than its trials ever did)."""
    look = perception_of(spec)
    if look.exact:
        return ()
    out = []
    for g in grasps:
        tolerance = model.tolerances.get(g.arm)
        if tolerance is None:
            text = (f"ARPlace's probabilities for {g.name} leave out the error of the look before "
                    f"the grasp: the model has no grasp tolerance for the {g.arm} arm")
        elif tolerance.extrapolates(look, LOOK_DISTANCE):
            pos, yaw = look.std(LOOK_DISTANCE)
            text = (f"ARPlace's probabilities for {g.name} are not calibrated for this world's "
                    f"perception noise: a look errs up to {pos:.3f} m, {yaw:.2f} rad, the {g.arm} "
                    f"arm's grasp tolerance was learned up to {tolerance.trained[0]:.3f} m, "
                    f"{tolerance.trained[1]:.2f} rad (`rpl learn --world FILE` learns a model "
                    f"made for it)")
        else:
            continue
        out.append(Note(UNCALIBRATED, g.name, "perception-noise", text))
    return tuple(out)


def perception_of(spec: "WorldSpec") -> "Perception":
    """The noise of the look a pick-up takes at its stand, from the world's noise model, and the
    height of the robot's camera (with its arms idle)."""
    from arplace.online.tolerance import Perception
    from projection.camera import idle_offset

    n = spec.noise
    return Perception(n.pos_std, n.pos_std_per_m, n.yaw_std, n.yaw_std_per_m,
                      float(idle_offset(spec.robot_description)[2]))


def without_obstacles(place: "ARPlace", spec: "WorldSpec", edge: "Edge",
                      start: "Pose2D | None" = None) -> "ARPlace":
    """The place with the cells removed where the base would touch a table or wall, or that it
    cannot drive to from `start` (see `projection.floor_grid.reachable`; without a start only
    the clearance of the cells' approach is checked)."""
    import dataclasses

    import numpy as np

    from projection.floor_grid import reachable

    prob = place.probabilities.copy()
    i, j = np.nonzero(prob > 0)
    fx, fy, fyaw = edge.frame
    c, s = math.cos(fyaw), math.sin(fyaw)
    ex, ey = np.asarray(place.xs)[i], np.asarray(place.ys)[j]
    xs, ys = fx + c * ex - s * ey, fy + s * ex + c * ey
    gaps = np.full(xs.shape, np.inf)
    for obstacle in spec.obstacles():
        gaps = np.minimum(gaps, obstacle.gaps(xs, ys))
    blocked = gaps < spec.robot_radius + CLEARANCE_MARGIN
    free = ~blocked
    if free.any():
        yaws = fyaw + (0.0 if place.yaw is None else place.yaw[i[free], j[free]])
        poses = np.stack([xs[free], ys[free], np.broadcast_to(yaws, xs[free].shape)], axis=1)
        blocked[free] = ~reachable(spec, start, poses)
    prob[i[blocked], j[blocked]] = 0.0
    return dataclasses.replace(place, probabilities=prob)


CHECKED_CELLS = 8
"""How many cells of a place, best first, are checked for the grasps' arm motions."""

CHECK_SPACING = 0.10
"""Cells within this (m) of a checked cell that failed are not checked."""

CHECK_SAMPLES = 5
"""Object poses per grasp a cell is checked with: the belief's mean and draws from it."""

ARM_SWEEP = 1.1
"""A table or wall (other than the one faced) within this (m) of a cell may meet the arm there."""

MAX_PLANS = 40
"""The most arm motions one resolution plans; the cells beyond are not checked."""


def checked_pose(found: PlaceSearch, actions: Sequence, pm: ProcessModules,
                 seed: int) -> tuple["Pose2D", float, "Edge", str]:
    """The world pose, P and edge of the best cell, over the search's places, from which the
    actions (pick-ups and put-downs, each with a name, an arm and a belief of the object or
    target pose) can be done as the model assumes, and "" if its P is the model's, else why
    not ("view-blocked", "arm-blocked").

    The model was learned with nothing but the faced table near the arm, and without the
    close-range look a pick-up takes first. So each pick-up's look is checked from the cell
    (`ProcessModules.can_see_from`): for its belief's mean and, if that is seen, for
    CHECK_SAMPLES - 1 more poses drawn from the belief. Near another table or a wall, each
    action's arm motion is also planned from the cell for the same poses
    (`ProcessModules.can_pick_from`, `can_put_down_from`). The cell counts only if every pose
    is seen and plans. Of each place the CHECKED_CELLS best cells (CHECK_SPACING apart) are
    tried, places in the order of their best P, until no better cell can be found or MAX_PLANS
    motions have been planned. If no cell counts, the checked cell with the best P times the
    share of poses that pass (0 where the mean does not) is taken with that product (an
    estimate made on-line, not the learned model's). The best cell, where it passes or the
    process modules can tell nothing, is taken as before."""
    if found.best is None:
        raise ValueError("checked_pose needs a search that found a place")
    place, edge = found.best
    best = place.best_pose()
    if not actions:
        return best[0], best[1], edge, ""
    import numpy as np

    rng = np.random.default_rng([seed, 0xC0FFEE])
    poses = [[a.belief.mean] + [tuple(v) for v in rng.multivariate_normal(
                 a.belief.mean, a.belief.cov, CHECK_SAMPLES - 1, check_valid="ignore")]
             for a in actions]
    budget = [MAX_PLANS]
    first = _cell_verdict(pm, edge, actions, poses, best[0], budget)
    if first is None or first[0] == 1.0:
        return best[0], best[1], edge, ""
    chosen: tuple | None = None
    estimate = (best[0], best[1] * first[0], edge, first[1])
    for place, edge in found.candidates or (found.best,):
        for pose, p, verdict in _checked_cells(place, edge, actions, poses, pm, budget,
                                               {tuple(best[0]): first}):
            if chosen is not None and p <= chosen[1]:
                break
            if verdict is None:
                return best[0], best[1], found.best[1], ""
            share, why = verdict
            if share == 1.0:
                chosen = (pose, p, edge)
                break
            if p * share > estimate[1]:
                estimate = (pose, p * share, edge, why)
    if chosen is not None:
        return chosen[0], chosen[1], chosen[2], ""
    return estimate


def _checked_cells(place: "ARPlace", edge: "Edge", actions: Sequence, poses: Sequence[Sequence],
                   pm: ProcessModules, budget: list[int], known: dict):
    """The place's CHECKED_CELLS best cells, CHECK_SPACING apart, best first, each as (world pose,
    P, verdict: (the share of poses that pass from it, why the others do not), None if the
    process modules can tell nothing; `known` holds verdicts by pose already found), while
    `budget` (plans left, counted down) lasts."""
    import dataclasses

    import numpy as np

    prob = place.probabilities.copy()
    for _ in range(CHECKED_CELLS):
        if prob.max() <= NEGLIGIBLE or budget[0] <= 0:
            return
        candidate = dataclasses.replace(place, probabilities=prob)
        pose, p = candidate.best_pose()
        verdict = known[tuple(pose)] if tuple(pose) in known else _cell_verdict(pm, edge, actions, poses,
                                                                                pose, budget)
        yield pose, p, verdict
        i, j = candidate.best_cell()
        dist = np.hypot(*np.meshgrid(place.xs - place.xs[i], place.ys - place.ys[j], indexing="ij"))
        prob[dist < CHECK_SPACING] = 0.0


def _cell_verdict(pm: ProcessModules, edge: "Edge", actions: Sequence, poses: Sequence[Sequence],
                  base: "Pose2D", budget: list[int]) -> tuple[float, str] | None:
    """The share of the poses that the pick-ups' looks see and (near an obstacle) the arms'
    motions plan from `base`, and why not all do; None if the process modules can tell
    nothing where they are asked."""
    seen = _seen_share(pm, actions, poses, base)
    if seen == 0.0:
        return 0.0, "view-blocked"
    near = _obstacles_near(pm.spec, edge, base)
    planned = _plannable_share(pm, actions, poses, base, budget) if near else 1.0
    if seen is None and planned is None:
        return None
    seen, planned = (1.0 if seen is None else seen), (1.0 if planned is None else planned)
    return seen * planned, "view-blocked" if seen < 1.0 and planned == 1.0 else "arm-blocked"


def _obstacles_near(spec: "WorldSpec", edge: "Edge", pose: "Pose2D") -> bool:
    """Whether a table or wall other than the edge's comes within ARM_SWEEP of the pose."""
    import numpy as np

    x, y = np.array([pose[0]]), np.array([pose[1]])
    return any(float(o.gaps(x, y)[0]) < ARM_SWEEP for o in spec.obstacles() if o.name != edge.table)


def _seen_share(pm: ProcessModules, actions: Sequence, poses: Sequence[Sequence],
                base: "Pose2D") -> float | None:
    """The share of the poses (the mean first) that every pick-up's look sees from `base`: the
    product over pick-ups, 0 as soon as one's mean is not seen. None if the process modules
    can tell about none."""
    return _share(actions, poses, lambda a, pose: None if getattr(a, "kind", "pick-up") != "pick-up"
                  else pm.can_see_from(a.name, base, pose))


def _plannable_share(pm: ProcessModules, actions: Sequence, poses: Sequence[Sequence],
                     base: "Pose2D", budget: list[int]) -> float | None:
    """The share of the poses (the mean first) from which every action plans from `base`: the
    product over actions, 0 as soon as an action's mean does not plan; an action the process
    modules cannot tell about counts as planned. None if they can tell about none."""
    def plans(a, pose):
        budget[0] -= 1
        return _can_do(pm, a, base, pose)
    return _share(actions, poses, plans)


def _share(actions: Sequence, poses: Sequence[Sequence], verdict: Callable) -> float | None:
    """The product over actions of the share of their poses (the mean first) for which
    `verdict(action, pose)` is True, the mean's False ending an action's tries; actions it
    answers None for are left out, and None if it answers None for all."""
    share, told = 1.0, False
    for a, tries in zip(actions, poses):
        verdicts = []
        for t in tries:
            verdicts.append(verdict(a, tuple(float(v) for v in t)))
            if verdicts[0] is not True:
                break
        if verdicts[0] is None:
            continue
        told = True
        share *= sum(verdicts) / len(tries)
    return share if told else None


def _can_do(pm: ProcessModules, action, base: "Pose2D", pose: "Pose2D") -> bool | None:
    """Whether the action (a pick-up of its object at `pose`, or a put-down at target `pose`)
    plans from `base`."""
    if getattr(action, "kind", "pick-up") == "put-down":
        return pm.can_put_down_from(action.name, action.arm, base, pose)
    return pm.can_pick_from(action.name, action.arm, base, pose)


def blocked_notes(actions: Sequence, why: str = "arm-blocked") -> tuple[Note, ...]:
    """Notes for actions whose place's best cells all fail the check for some of the poses
    (`why`: "arm-blocked", the arm's motion does not plan; "view-blocked", the look before a
    pick-up does not see the object): the place's P is the model's times the share that pass."""
    out = []
    for a in actions:
        putting = getattr(a, "kind", "pick-up") == "put-down"
        what, poses = ("put-down", "target poses") if putting else ("grasp", "object poses")
        if why == "view-blocked":
            text = (f"ARPlace's probability for {a.name} is the model's times the share of its "
                    f"object poses that the look before the grasp sees past the robot's own arms and "
                    f"what stands around, which the model was not learned with: from none of its "
                    f"{CHECKED_CELLS} best base positions is every pose seen")
        else:
            text = (f"ARPlace's probability for {a.name} is the model's times the share of its "
                    f"{poses} for which the {a.arm} arm's {what} can be planned past the "
                    f"tables and walls near it, which the model was not learned with: from none "
                    f"of its {CHECKED_CELLS} best base positions does every pose plan")
        out.append(Note(UNCALIBRATED, a.name, why, text))
    return tuple(out)


class PlaceResolver:
    """What every ARPlace resolver does: the actions a location asks for, their best merged
    place, and the pose of its best cell with its P, or why there is none.

    `model` is an `arplace.Model`; `samples` Monte Carlo samples per action. The random choices
    are seeded from the world's seed and the location, so a run is repeatable. A subclass says
    which actions a location names (`actions`: None if it does not handle it), how their place is
    searched (`search`) and what its notes are (`unavailable`, `notes`).
    """

    def __init__(self, model: "Model", samples: int = 100):
        self.model = model
        self.samples = samples

    def resolve(self, location: Designator, pm: ProcessModules) -> Resolution | Unavailable | None:
        """The best base pose of the location's ARPlace and its probability of success."""
        if pm.spec is None:
            return None
        actions = self.actions(location, pm)
        if actions is None:
            return None
        if not actions:  # every action done already: nowhere else to go
            return Resolution(pm.robot_pose(), 1.0, strategy="arplace")
        seed = zlib.crc32(str(location).encode()) ^ (pm.seed & 0xFFFFFFFF)
        found = self.search(location, pm, actions, seed)
        if found.unavailable or found.best is None:
            return Unavailable(self.unavailable(actions, found.unavailable), knows_nothing_succeeds(found))
        pose, p, edge, why = checked_pose(found, found.actions or actions, pm, seed)
        notes = self.notes(pm, actions, edge) + (blocked_notes(actions, why) if why else ())
        return Resolution(tuple(float(v) for v in pose), p, strategy="arplace",  # type: ignore[arg-type]
                          notes=notes)

    def actions(self, location: Designator, pm: ProcessModules) -> list | None:
        """The actions still to do at the location; None if this resolver does not handle it."""
        raise NotImplementedError

    def search(self, location: Designator, pm: ProcessModules, actions: list, seed: int) -> PlaceSearch:
        """The best merged place of the actions, or why there is none."""
        raise NotImplementedError

    def unavailable(self, actions: list, why: Sequence[tuple[str, str]]) -> tuple[Note, ...]:
        """The notes of the actions ARPlace has no place for."""
        return unavailable_notes(why)

    def notes(self, pm: ProcessModules, actions: list, edge: "Edge") -> tuple[Note, ...]:
        """What the place's probability does not account for."""
        grasps = [a for a in actions if isinstance(a, PickUp)]
        if not grasps:
            return ()
        return height_notes(self.model, pm.spec, grasps, edge) + look_notes(self.model, pm.spec, grasps)


class ARPlaceLocation(PlaceResolver):
    """Resolves pick-up locations to the best cell of their (merged) ARPlace.

    A pick-up location ARPlace has no place for (an object outside the learned range or beyond
    the reach of every table edge, out of reach within it, no free cell, no cell common to all
    its grasps) is `Unavailable`, with the reason per object, and left to the next strategy; a
    place at a table whose height the model was not learned at carries a note that its
    probabilities are not calibrated.
    """

    def actions(self, location: Designator, pm: ProcessModules) -> list[PickUp] | None:
        """The location's grasps still to do."""
        return pick_ups(location, pm)

    def search(self, location: Designator, pm: ProcessModules, actions: list, seed: int) -> PlaceSearch:
        """The best merged place of the grasps."""
        return search_place(self.model, pm.spec, actions, seed, self.samples, pm.robot_pose())


def model_robot_mismatch(model: "Model | None", robot: str) -> str | None:
    """Why the ARPlace `model` (or None) does not serve a world whose robot is `robot`: it was
    learned for another robot; None if it serves."""
    if model is None or model.conditions.robot == robot:
        return None
    from projection.robots import shipped_names

    source = robot if robot in shipped_names() else "FILE (the file that defines it)"
    return (f"the ARPlace model was learned for robot {model.conditions.robot}, the world's robot is "
            f"{robot}: learn one with `rpl learn --robot {source}` and pass it with --model, "
            f"or use --strategy fixed")


def default_strategy(model_path: str | None = None) -> ARPlaceLocation:
    """ARPlace with the model at `model_path` (default: the model shipped with the package)."""
    from arplace.online.modelfile import shared_model

    return ARPlaceLocation(shared_model(model_path))

