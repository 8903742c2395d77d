"""Put-down locations resolved with ARPlace, alone and composed with pick-ups.

`(a location (to put-down) (the location ?place) (arm A))` resolves to the best cell of the
put-down ARPlace of the target (the pose the mug is to stand at, in the frame of a table edge):
every edge of the target's table within the model's reach is considered, cells where the base
would touch a table or wall, or that it cannot drive to, are removed (as for pick-ups, see
`rpl.arplace_locations`). A target given as a pose in the plan has no uncertainty; one given
relative to an object, `(a location (pose DX DY YAW) (relative-to O))`, has the uncertainty of
the robot's belief about where O stands (see `rpl.locations.ExplicitPose`). The model
is the one of the arm's put-down with the other hand as it will be then: "holding" if the other
arm holds something at that moment, else "free".

A location may name several actions to be done from one base pose, each `(to PURPOSE)` opening
a group in which every object (pick-up) or target location (put-down) is followed by its arm,
the groups in the order the actions are done; its ARPlace is the merged ARPlace (section 4.4):

    (a location (to put-down) (the location ?place-1) (arm left) (the location ?place-2) (arm right))
    (a location (to pick-up) (the object ?cup) (arm right) (to put-down) (the location ?place) (arm right))

(two put-downs, one per arm; pick here and place there without moving the base). Pick-up-only
locations are left to `rpl.arplace_locations`. Actions done already (an object in hand, a
put-down whose arm holds nothing and picks nothing up before it) are left out.

The robot sets the mug down where it believes the target is, from where it believes it stands:
its localization error at the stand (the world's noise model: forward, left, yaw) moves the mug
by that error and the yaw error times the reach, and a mug farther than the put-down's tolerance
from its target is misplaced. The put-down trials the model was learned from are noiseless, so
each cell of a put-down place is multiplied by the probability that this error stays within the
tolerance (`with_placement_error`), as a pick-up place carries its grasp tolerance.

Near a wall or another table, a place's best cells are checked for the arms first, the
put-down planned by the arm that holds the mug for a few target poses drawn from the target's
belief, as pick-ups are (`rpl.arplace_locations.checked_pose`).

`(avoid X Y YAW)` in a location (repeatable) rules out the cells within `AVOID_RADIUS` of that
base position: the repair of a put-down that failed where it stood (`rules/library`) resolves
the location again without the place that failed, so that the next best cell, on the same edge
or another side of the table, answers.

Where ARPlace has no place, the resolver says so per action with the note `(arplace-unavailable
TASK OBJECT REASON)` (OBJECT: the object picked up, or the one put down) and the next strategy
(FIXED) answers; FIXED has no answer for a location of several actions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Iterable, Sequence

from projection.belief import Belief
from rpl.arplace_locations import (REASONS, UNAVAILABLE, PickUp, PlaceResolver, PlaceSearch, height_notes,
                                  search_place)
from rpl.designators import Designator
from rpl.failures import PlanFailure
from rpl.locations import ExplicitPose, FixedLocation, Note, anchor_belief
from rpl.process import ProcessModules
from rpl.sexp import List, Symbol

if TYPE_CHECKING:
    from arplace.online.model import ArmModel, Model
    from arplace.online.place import ARPlace
    from projection.geometry import Pose2D
    from projection.locations import Edge
    from projection.specs import WorldSpec

PICK_UP, PUT_DOWN = "pick-up", "put-down"
AVOID_RADIUS = 0.15
"""Cells whose centre lies this close (m) to an avoided base position are ruled out."""
ZERO_COV = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
PLACEMENT_SAMPLES = 512
"""Localization errors sampled (with a fixed generator) for the placement term of each cell."""


@dataclass(frozen=True)
class Action:
    """One action a location is for: a pick-up of an object (`belief` of the object) or a
    put-down at a target (`belief` of the target pose); `name` the object picked up or put down,
    `other_hand` the other hand's load during a put-down ("free" or "holding")."""

    kind: str
    name: str
    belief: Belief
    arm: str
    other_hand: str = "free"

    def describe(self) -> str:
        """`cup-2 (picked up with the right arm)` or `cup-2 (put down at (0.80, -0.60) with the
        right arm, other hand free)`, for notes."""
        if self.kind == PICK_UP:
            return f"{self.name} (picked up with the {self.arm} arm)"
        x, y = self.belief.mean[0], self.belief.mean[1]
        return f"{self.name} (put down at ({x:.2f}, {y:.2f}) with the {self.arm} arm, other hand {self.other_hand})"


@dataclass(frozen=True)
class Part:
    """One item of a location as written: the purpose, the object's name or the target, the arm
    (None if the location leaves it to the robot)."""

    kind: str
    item: Any
    arm: str | None


def parts(items: Iterable[tuple[str, Any]]) -> list[Part]:
    """The parts of a location from its properties in written order, (key, value) with keys
    `to`, `object`, `location`, `arm` (others ignored): each object or location followed by its
    arm, in the purpose of the `(to ...)` before it."""
    out: list[Part] = []
    purpose = None
    for key, value in items:
        if key == "to":
            purpose = value
        elif key in ("object", "location") and purpose in (PICK_UP, PUT_DOWN):
            if (key == "object") == (purpose == PICK_UP):
                out.append(Part(purpose, value, None))
        elif key == "arm" and out and out[-1].arm is None:
            out[-1] = Part(out[-1].kind, out[-1].item, value)
    return out


def has_put_down(items: Sequence[Part]) -> bool:
    """True if some part of a location is a put-down."""
    return any(p.kind == PUT_DOWN for p in items)


def still_to_do(items: Sequence[tuple[str, str, Belief | None, str]],
                held: dict[str, str]) -> list[Action]:
    """The actions (kind, name, belief, arm) still to do, in order, with the other hand's load
    of each put-down; a pick-up of an object in hand is done, and so is a put-down whose arm
    holds nothing and picks nothing up before it. `held`: object names by the arm holding them."""
    hands = dict(held)
    picked = {name for name in held.values()}
    out = []
    for kind, name, belief, arm in items:
        if kind == PICK_UP:
            if name in picked:
                continue
            hands[arm] = name
        else:
            if arm not in hands:
                continue
            name = hands.pop(arm)
        if belief is None:
            raise PlanFailure("location-not-resolved", f"{name} has not been perceived")
        out.append(Action(kind, name, belief, arm, "holding" if set(hands) - {arm} and kind == PUT_DOWN else "free"))
    return out


def target_belief(place: Any, pm: ProcessModules) -> Belief | None:
    """The target of a put-down as a belief: a location designator `(a location (pose X Y
    YAW))` (or one resolved already) is that pose, without uncertainty; one given `(relative-to
    O)` is where the robot believes O is now plus the offset, with the position uncertainty of
    that belief; None for anything else."""
    if not isinstance(place, Designator):
        return None
    if place.pose is not None:
        return Belief("target", tuple(float(v) for v in place.pose), ZERO_COV)  # type: ignore[arg-type]
    resolved = ExplicitPose().resolve(place, pm)
    if resolved is None:
        return None
    anchor = anchor_belief(place, pm)
    cov = ZERO_COV if anchor is None else (
        (anchor.cov[0][0], anchor.cov[0][1], 0.0), (anchor.cov[1][0], anchor.cov[1][1], 0.0), (0.0, 0.0, 0.0))
    return Belief("target", tuple(float(v) for v in resolved.pose), cov)  # type: ignore[arg-type]


def actions_of(location: Designator, pm: ProcessModules) -> list[Action] | None:
    """The actions still to do of a location that names a put-down, in order; None for a
    location without one (pick-ups only: `rpl.arplace_locations`) or whose target is no pose."""
    props = [(key.name, value) for key, values in location.properties for value in values]
    items = parts((k, v.name if k in ("to", "arm") and isinstance(v, Symbol) else v) for k, v in props)
    if not has_put_down(items):
        return None
    if len(items) > 1 and any(p.arm is None for p in items):
        raise PlanFailure("location-not-resolved", f"{location}: a location for several actions "
                                                   "names the arm of each")
    out = []
    for part in items:
        arm = part.arm or FixedLocation.arm(location, pm)
        if part.kind == PICK_UP:
            obj = part.item
            if not isinstance(obj, Designator):
                return None
            belief = pm.known_belief(obj)
            out.append((PICK_UP, belief.name if belief is not None else str(obj.name), belief, arm))
        else:
            target = target_belief(part.item, pm)
            if target is None:
                return None
            out.append((PUT_DOWN, "", target, arm))
    return still_to_do(out, pm.holding())


def arm_model(model: "Model", action: Action) -> "ArmModel | None":
    """The model of an action's arm: its pick-up, or its put-down with the other hand's load
    (None if the model has no such put-down)."""
    if action.kind == PICK_UP:
        return model.arm(action.arm)
    if not model.has_put_down(action.arm, action.other_hand):
        return None
    return model.put_down(action.arm, action.other_hand)


def avoided(location: Designator) -> tuple[tuple[float, float], ...]:
    """The base positions a location's `(avoid X Y YAW)` properties rule out."""
    out = []
    for value in location.get_all("avoid"):
        items = tuple(value) if isinstance(value, List) else (value,)
        if len(items) == 3 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            out.append((float(items[0]), float(items[1])))
        else:
            raise PlanFailure("location-not-resolved", f"{location}: (avoid X Y YAW) takes a base pose")
    return tuple(out)


def without_positions(place: "ARPlace", edge: "Edge", positions: Sequence[tuple[float, float]],
                      radius: float = AVOID_RADIUS) -> "ARPlace":
    """The place with the cells within `radius` of the world positions removed."""
    import dataclasses

    import numpy as np

    if not positions:
        return place
    fx, fy, fyaw = edge.frame
    c, s = np.cos(fyaw), np.sin(fyaw)
    ex, ey = np.meshgrid(np.asarray(place.xs), np.asarray(place.ys), indexing="ij")
    wx, wy = fx + c * ex - s * ey, fy + s * ex + c * ey
    near = np.zeros(wx.shape, dtype=bool)
    for x, y in positions:
        near |= np.hypot(wx - x, wy - y) < radius
    return dataclasses.replace(place, probabilities=np.where(near, 0.0, place.probabilities))


def search(model: "Model", spec: "WorldSpec", actions: Sequence[Action], seed: int,
           samples: int = 100, start: "Pose2D | None" = None,
           avoid: Sequence[tuple[float, float]] = ()) -> PlaceSearch:
    """The best merged ARPlace of the actions over the candidate edges of their objects and
    targets, cells where the base would touch an obstacle, that it cannot drive to from
    `start` or near an `avoid` position removed, and why it promises nothing if it does not
    (`rpl.arplace_locations.search_place`; the reason `no-put-down-model` for a put-down the
    model has no model of)."""
    models = [arm_model(model, a) for a in actions]
    missing = tuple((a.name, "no-put-down-model") for a, m in zip(actions, models) if m is None)
    if missing:
        return PlaceSearch(None, missing)
    return search_place(model, spec, actions, seed, samples, start, models=models, place_of=place_of,
                        mask=lambda place, edge: without_positions(place, edge, avoid))


def place_of(model: "Model", action: Action, mean, cov, rob_cov, samples: int, seed, edge: "Edge",
             look, table_height: float, loc_std: Sequence[float] = (0.0, 0.0, 0.0)) -> "ARPlace":
    """The ARPlace of one action in an edge frame: a pick-up's with the look before the grasp,
    a put-down's with the other hand's load and the placement error of the robot's
    localization (`loc_std`: forward, left, yaw)."""
    if action.kind == PICK_UP:
        return model.arplace(mean, cov, rob_cov, samples=samples, seed=seed, arm=action.arm,
                             frame=edge.frame, perception=look, table_height=table_height)
    place = model.arplace(mean, cov, rob_cov, samples=samples, seed=seed, arm=action.arm,
                          frame=edge.frame, action=PUT_DOWN, other_hand=action.other_hand)
    return with_placement_error(place, (mean[0], mean[1]), loc_std)


def with_placement_error(place: "ARPlace", target: tuple[float, float], loc_std: Sequence[float],
                         tolerance: float | None = None) -> "ARPlace":
    """The put-down place with each cell times the probability that the robot's localization
    error there (N(0, diag(loc_std)²) in the base's frame: forward, left, yaw) leaves the mug
    within `tolerance` (default: the put-down's, `manipulation.PLACE_TOLERANCE`) of the target
    at `target` (the grid's frame, in which the base faces along x)."""
    import dataclasses

    import numpy as np

    if not any(loc_std):
        return place
    if tolerance is None:
        from projection.arm.manipulation import PLACE_TOLERANCE as tolerance
    prob = place.probabilities.copy()
    i, j = np.nonzero(prob > 0)
    if len(i) == 0:
        return place
    yaw = np.zeros(len(i)) if place.yaw is None else place.yaw[i, j]
    dx, dy = target[0] - np.asarray(place.xs)[i], target[1] - np.asarray(place.ys)[j]
    c, s = np.cos(yaw), np.sin(yaw)
    u, v = c * dx + s * dy, -s * dx + c * dy                  # the target in the base's frame
    z = np.random.default_rng(0).standard_normal((PLACEMENT_SAMPLES, 3)) * np.asarray(loc_std, dtype=float)
    ex = z[:, :1] - z[:, 2:] * v[None, :]                      # a small turn moves the reach
    ey = z[:, 1:2] + z[:, 2:] * u[None, :]
    prob[i, j] *= np.mean(ex * ex + ey * ey < tolerance * tolerance, axis=0)
    return dataclasses.replace(place, probabilities=prob)


PUT_DOWN_REASONS = {
    **REASONS,
    "no-put-down-model": "the model has no put-down model of that arm with the other hand so loaded",
}
"""Why ARPlace has no place for an action, by the REASON of its `arplace-unavailable` event."""


def unavailable_notes(actions: Sequence[Action], unavailable: Sequence[tuple[str, str]]) -> tuple[Note, ...]:
    """The one-line notes of the actions ARPlace has no place for: (object, REASON) pairs."""
    by_name = {a.name: a for a in actions}
    return tuple(Note(UNAVAILABLE, obj, reason,
                      f"ARPlace has no place for {by_name[obj].describe() if obj in by_name else obj}: "
                      f"{reason} ({PUT_DOWN_REASONS[reason]})")
                 for obj, reason in unavailable)


class PutDownLocation(PlaceResolver):
    """Resolves locations that name a put-down (alone, two of them, or with a pick-up) to the
    best cell of their (merged) ARPlace; pick-up-only locations are left to the next strategy.

    `model` is an `arplace.Model` with put-down models; `samples` Monte Carlo samples per
    action. Seeded from the world's seed and the location, as pick-ups are.
    """

    def actions(self, location: Designator, pm: ProcessModules) -> list[Action] | None:
        """The location's actions still to do."""
        return actions_of(location, pm)

    def search(self, location: Designator, pm: ProcessModules, actions: list, seed: int) -> PlaceSearch:
        """The best merged place of the actions, away from the location's `(avoid ...)` poses."""
        return search(self.model, pm.spec, actions, seed, self.samples, pm.robot_pose(), avoided(location))

    def unavailable(self, actions: list, why: Sequence[tuple[str, str]]) -> tuple[Note, ...]:
        """The notes of the actions ARPlace has no place for, a put-down's naming its target."""
        return unavailable_notes(actions, why)

    def notes(self, pm: ProcessModules, actions: list, edge: "Edge") -> tuple[Note, ...]:
        """The height and look notes of the location's pick-ups, the height notes of its
        put-downs."""
        grasps = [PickUp(a.name, a.belief, a.arm) for a in actions if a.kind == PICK_UP]
        put_downs = [a for a in actions if a.kind == PUT_DOWN]
        return super().notes(pm, grasps, edge) + (
            height_notes(self.model, pm.spec, put_downs, edge, PUT_DOWN) if put_downs else ())


def default_strategy(model_path: str | None = None) -> PutDownLocation:
    """Put-downs with the model at `model_path` (default: the model shipped with the package)."""
    from arplace.online.modelfile import shared_model

    return PutDownLocation(shared_model(model_path))
