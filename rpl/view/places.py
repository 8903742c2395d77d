"""The ARPlace behind each `(location-resolved TASK POSE P arplace)` of a trace, computed again
as the run computed it: from the trace's world, the model, and the beliefs the robot held then
(each object's last perception before the event, objects in a hand left out), with the run's
seed for that location. The trace keeps beliefs to six digits, so on a plateau of equal P the
best cell found again may lie a cell or two from the one the run chose; the page shows both."""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from typing import TYPE_CHECKING

from reasoning.trace import Trace
from rpl.sexp import List, Symbol, Term, to_text

if TYPE_CHECKING:
    from arplace.online.model import Model
    from projection.specs import WorldSpec

S = Symbol
MAX_PLACES = 40
"""At most this many places are computed for one page (the first ones of the run)."""


@dataclass(frozen=True)
class PlaceMap:
    """One location's ARPlace on the world's map: the grid (world coordinates; probabilities
    with NaN where P = 0), the pose the run chose and the best pose computed again."""

    task: int
    time: float
    grasps: list[tuple[str, str]]
    chosen: tuple[float, float, float]
    chosen_p: float | None
    best: tuple[float, float, float]
    best_p: float
    xs: list[float]
    ys: list[float]
    z: list[list[float | None]]
    """z[j][i]: P at (xs[i], ys[j]), None where it is 0 (a regular grid in the world frame when
    the table edge is axis-aligned; else xs, ys and z[0] list the cells one by one)."""
    regular: bool


@dataclass(frozen=True)
class Places:
    """The places of a trace, and the locations left out (not ARPlace's, or beyond MAX_PLACES)."""

    maps: list[PlaceMap]
    skipped: list[str]


def places(trace: Trace, spec: "WorldSpec | None", model: "Model | None",
           limit: int = MAX_PLACES) -> Places:
    """The ARPlace of every pick-up `location-resolved` of the trace resolved with ARPlace."""
    maps: list[PlaceMap] = []
    skipped: list[str] = []
    seed = trace.meta.get("seed", 0)
    seed = seed if isinstance(seed, int) and not isinstance(seed, bool) else 0
    beliefs: dict[str, object] = {}
    hands: dict[str, str] = {}  # object -> arm
    for event in trace.events:
        term = event.term
        head = term[0] if isinstance(term, List) and term else None
        if head is S("object-perceived") and len(term) == 4:
            beliefs[term[1].name] = term
        elif head is S("object-lifted") and len(term) == 3:
            hands[term[1].name] = term[2].name
        elif head is S("object-dropped") and len(term) >= 2:
            hands.pop(term[1].name, None)
        elif head is S("location-resolved") and len(term) == 5:
            if term[4] is not S("arplace"):
                continue
            if spec is None or model is None:
                skipped.append(f"task {term[1]}: no world or model to compute its ARPlace with")
            elif len(maps) >= limit:
                skipped.append(f"task {term[1]}: beyond the first {limit} places")
            else:
                found = place_map(trace, spec, model, term, event.time, beliefs, hands, seed)
                if isinstance(found, str):
                    skipped.append(f"task {term[1]}: {found}")
                else:
                    maps.append(found)
    return Places(maps, skipped)


def place_map(trace: Trace, spec: "WorldSpec", model: "Model", event: Term, time: float,
              beliefs: dict, hands: dict[str, str], seed: int) -> "PlaceMap | str":
    """The ARPlace of one location-resolved event, or why it cannot be computed."""
    from projection.belief import Belief
    from rpl.arplace_locations import PickUp, merged_place

    task = trace.tasks.get(event[1]) if isinstance(event[1], int) else None
    goal = task.goal if task is not None else None
    if not (isinstance(goal, List) and len(goal) >= 2 and isinstance(goal[1], List) and goal[1]):
        return "its task is not an at-location"
    location = goal[1][0]
    items = list(location) if isinstance(location, List) else []
    if List((S("to"), S("pick-up"))) not in items or List((S("to"), S("put-down"))) in items:
        return "not a pick-up location"
    objects = [_name(i) for i in items[2:] if isinstance(i, List) and len(i) >= 2 and i[1] is S("object")]
    arms = [i[1].name for i in items[2:] if isinstance(i, List) and len(i) == 2 and i[0] is S("arm")
            and isinstance(i[1], Symbol)]
    if len(arms) < len(objects):
        busy = set(hands.values())
        order = spec.robot_description.arms_by_side
        arms += [next((a for a in order if a not in busy), order[0])] * (len(objects) - len(arms))
    grasps = []
    for name, arm in zip(objects, arms):
        if name in hands:
            continue
        seen = beliefs.get(name)
        if seen is None:
            return f"no perception of {name} before it"
        _, _, pose, cov = seen
        grasps.append(PickUp(name, Belief(name, tuple(float(v) for v in pose[1:4]),
                                          tuple(tuple(float(v) for v in row) for row in cov)), arm))
    if not grasps:
        return "every object it names was in a hand"
    found = merged_place(model, spec, grasps, zlib.crc32(to_text(location).encode()) ^ (seed & 0xFFFFFFFF))
    if found is None:
        return "its objects are outside the model's range"
    place, edge = found
    best, best_p = place.best_pose()
    chosen = tuple(float(v) for v in event[2][1:4]) if isinstance(event[2], List) else best
    xs, ys, z, regular = world_grid(place, edge.frame)
    p = event[3] if isinstance(event[3], (int, float)) and not isinstance(event[3], bool) else None
    return PlaceMap(event[1], time, [(g.name, g.arm) for g in grasps], chosen, p,
                    tuple(float(v) for v in best), best_p, xs, ys, z, regular)


def merged_map(trace: Trace, spec: "WorldSpec", model: "Model", objects: tuple[str, ...],
               arms: tuple[str, ...]) -> PlaceMap | None:
    """The merged ARPlace of picking up `objects` with `arms` from one base pose, from the
    trace's last beliefs before each was lifted, as the planner's `optimized-action-location`
    computes it; None if an object was never seen or is out of the model's range."""
    from rpl.arplace_locations import PickUp, merged_place
    from rpl.place_predicates import last_beliefs

    beliefs = last_beliefs(trace)
    if any(name not in beliefs for name in objects):
        return None
    seed = trace.meta.get("seed", 0)
    found = merged_place(model, spec, [PickUp(n, beliefs[n], a) for n, a in zip(objects, arms)],
                         seed if isinstance(seed, int) and not isinstance(seed, bool) else 0)
    if found is None:
        return None
    place, edge = found
    best, p = place.best_pose()
    xs, ys, z, regular = world_grid(place, edge.frame)
    best = tuple(float(v) for v in best)
    return PlaceMap(0, trace.end_time or 0.0, list(zip(objects, arms)), best, p, best, p, xs, ys, z, regular)


def _name(description: Term) -> str:
    for item in description:
        if isinstance(item, List) and len(item) == 2 and item[0] is S("name") and isinstance(item[1], Symbol):
            return item[1].name
    return to_text(description)


def world_grid(place, frame: tuple[float, float, float]):
    """The place's cells in the world frame: (xs, ys, z, regular) as PlaceMap holds them."""
    import numpy as np

    prob = np.asarray(place.probabilities, dtype=float)
    ex, ey = np.asarray(place.xs, dtype=float), np.asarray(place.ys, dtype=float)
    fx, fy, fyaw = frame
    quarter = round(fyaw / (math.pi / 2))
    if abs(fyaw - quarter * math.pi / 2) < 1e-6:
        c, s = round(math.cos(fyaw)), round(math.sin(fyaw))
        if s == 0:   # edge x along world x (c = 1) or against it (c = -1)
            wx, wy, z = fx + c * ex, fy + c * ey, prob.T
        else:        # edge x along world y
            wx, wy, z = fx - s * ey, fy + s * ex, prob
        ix, iy = np.argsort(wx), np.argsort(wy)
        z = z[np.ix_(iy, ix)]
        return _rounded(wx[ix]), _rounded(wy[iy]), _cells(z), True
    i, j = np.nonzero(prob > 0)
    c, s = math.cos(fyaw), math.sin(fyaw)
    wx = fx + c * ex[i] - s * ey[j]
    wy = fy + s * ex[i] + c * ey[j]
    return _rounded(wx), _rounded(wy), [_rounded(prob[i, j])], False


def _rounded(values) -> list[float]:
    return [round(float(v), 4) for v in values]


def _cells(z) -> list[list[float | None]]:
    return [[round(float(v), 3) if v > 0 else None for v in row] for row in z]
