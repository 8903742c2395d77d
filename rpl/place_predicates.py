"""ARPlace as reasoning predicates over an execution trace (the paper's Listing 1).

    (arplace ?location ?place)              ; the ARPlace of a pick-up location designator
    (arplace-best ?place ?pose ?p)          ; its best base pose and probability of success
    (optimized-action-location ?object-1 ?object-2 ?location)

Object beliefs come from the trace: the last `object-perceived` event of the object before it
was lifted (the robot's best estimate of where it stood). `optimized-action-location` takes
the arms the objects were picked up with from the trace's `(achieve (entity-picked-up O ARM))`
tasks (two different arms: one hand cannot hold both), and succeeds only if the merged
ARPlace's best probability exceeds the threshold (0.85 by default), binding `?location` to a
location designator the plan can run: `(a location (to pick-up) O1 (arm A1) O2 (arm A2))`, the
object picked up first first (so both orders of the question give the same location). Every
answer is kept in `evaluations`, so that a planner can say why it did not merge. A place is a handle term
`(arplace-map N)` valid in the engine that made it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable

from projection.belief import Belief
from rpl.arplace_locations import PickUp, merged_place
from rpl.process import numbers, pose_term
from rpl.sexp import NIL, List, Symbol, Term, to_text

if TYPE_CHECKING:
    from arplace.online.model import Model
    from arplace.online.place import ARPlace
    from projection.specs import WorldSpec
    from reasoning.engine import Engine

S = Symbol
THRESHOLD = 0.85
"""Merged best probability above which two pick-ups share one location (the paper's 0.85)."""


@dataclass(frozen=True)
class MergeEvaluation:
    """One question `optimized-action-location` answered: two pick-ups, their merged ARPlace's
    best probability, the threshold, and so the answer."""

    objects: tuple[str, str]
    arms: tuple[str, str]
    probability: float | None
    threshold: float

    @property
    def merged(self) -> bool:
        """True if one base pose serves both pick-ups well enough."""
        return self.probability is not None and self.probability > self.threshold

    def describe(self) -> str:
        """One line for explanations."""
        pair = f"{self.objects[0]} ({self.arms[0]} arm) and {self.objects[1]} ({self.arms[1]} arm)"
        if self.probability is None:
            return f"{pair}: no merged ARPlace (an object outside the model's range, or unseen)"
        relation = ">" if self.merged else "<="
        return (f"{pair}: merged ARPlace best P {self.probability:.2f} {relation} threshold "
                f"{self.threshold:.2f}: {'one place serves both' if self.merged else 'not merged'}")


@dataclass
class PlaceReasoner:
    """The ARPlace predicates of one engine: the model, the world's map, the places made.

    `model` and `spec` are loaded on first use by `load_model` and `load_spec` (each returns
    the thing or raises a ValueError saying why it cannot), so that an engine can offer the
    predicates before it knows whether a query will use them.
    """

    load_model: Callable[[], "Model"]
    load_spec: Callable[[], "WorldSpec"]
    threshold: float = THRESHOLD
    seed: int = 0
    places: list["ARPlace"] = field(default_factory=list)
    evaluations: list[MergeEvaluation] = field(default_factory=list)

    @cached_property
    def model(self) -> "Model":
        """The ARPlace model."""
        return self.load_model()

    @cached_property
    def spec(self) -> "WorldSpec":
        """The world whose tables the places are relative to."""
        return self.load_spec()

    def install(self, engine: "Engine") -> None:
        """Register the predicates with `engine`."""
        engine.register_predicate("arplace", 2, self.arplace)
        engine.register_predicate("arplace-best", 3, self.arplace_best)
        engine.register_predicate("optimized-action-location", 3, self.optimized_action_location)

    # -- predicates

    def arplace(self, engine: "Engine", args: tuple) -> list[tuple]:
        """`(arplace LOCATION ?place)`: LOCATION must be a pick-up location designator."""
        location, _ = args
        if location is None:
            raise ValueError("arplace needs a location designator as its first argument")
        grasps = self.grasps(engine, location)
        found = merged_place(self.model, self.spec, grasps, self.seed) if grasps else None
        if found is None:
            return []
        self.places.append(found[0])
        return [(None, List((S("arplace-map"), len(self.places))))]

    def arplace_best(self, engine: "Engine", args: tuple) -> list[tuple]:
        """`(arplace-best PLACE ?pose ?p)`."""
        place = self.place(args[0])
        pose, p = place.best_pose()
        return [(None, pose_term(pose), numbers([p])[0])]

    def optimized_action_location(self, engine: "Engine", args: tuple) -> list[tuple]:
        """`(optimized-action-location O1 O2 ?location)`: both objects from one base pose."""
        o1, o2, _ = args
        if o1 is None or o2 is None:
            raise ValueError("optimized-action-location needs both objects bound")
        arms = picked_up_with(engine.trace)
        a1, a2 = arms.get(o1), arms.get(o2)
        if a1 is None or a2 is None or a1 is a2 or o1 == o2:
            return []  # one hand cannot hold both
        first, second = sorted(((o1, a1), (o2, a2)), key=lambda pair: picked_first(engine.trace, pair[0]))
        location = List((S("a"), S("location"), List((S("to"), S("pick-up"))), first[0],
                         List((S("arm"), first[1])), second[0], List((S("arm"), second[1]))))
        grasps = self.grasps(engine, location)
        found = merged_place(self.model, self.spec, grasps, self.seed) if grasps else None
        p = found[0].best_pose()[1] if found is not None else None
        evaluation = MergeEvaluation((_name(first[0]), _name(second[0])), (first[1].name, second[1].name),
                                     p, self.threshold)
        if evaluation not in self.evaluations:
            self.evaluations.append(evaluation)
        return [(None, None, location)] if evaluation.merged else []

    # -- helpers

    def place(self, term: Term) -> "ARPlace":
        """The ARPlace a handle term names."""
        if isinstance(term, List) and len(term) == 2 and term[0] is S("arplace-map") \
                and isinstance(term[1], int) and 1 <= term[1] <= len(self.places):
            return self.places[term[1] - 1]
        raise ValueError(f"{to_text(term) if term is not None else 'an unbound variable'} is not a "
                         "place made by (arplace ?location ?place)")

    def grasps(self, engine: "Engine", location: Term) -> list[PickUp]:
        """The pick-ups a location designator term names, with beliefs from the trace."""
        items = list(location) if isinstance(location, List) else []
        if len(items) < 3 or items[1] is not S("location") or \
                List((S("to"), S("pick-up"))) not in items:
            raise ValueError(f"{to_text(location)} is not a pick-up location designator")
        beliefs = last_beliefs(engine.trace)
        objects = [i for i in items[2:] if isinstance(i, List) and len(i) >= 2 and i[1] is S("object")]
        arms = [i[1] for i in items[2:] if isinstance(i, List) and len(i) == 2 and i[0] is S("arm")]
        if len(arms) != len(objects):
            raise ValueError(f"{to_text(location)}: name the arm of each object")
        out = []
        for obj, arm in zip(objects, arms):
            belief = beliefs.get(object_name(obj))
            if belief is None:
                return []
            out.append(PickUp(belief.name, belief, arm.name))
        return out


def _name(description: Term) -> str:
    return object_name(description) or to_text(description)


def picked_first(trace: Any, obj: Term) -> int:
    """The id of the first task that achieves picking `obj` up (order of the pick-ups)."""
    for task in trace.tasks.values():
        goal = task.goal
        if isinstance(goal, List) and len(goal) == 2 and goal[0] is S("achieve") \
                and isinstance(goal[1], List) and len(goal[1]) == 3 and goal[1][0] is S("entity-picked-up") \
                and goal[1][1] == obj:
            return task.id
    return 0


def object_name(description: Term) -> str | None:
    """The `(name N)` of an object designator term."""
    for item in description:
        if isinstance(item, List) and len(item) == 2 and item[0] is S("name") and isinstance(item[1], Symbol):
            return item[1].name
    return None


def last_beliefs(trace: Any) -> dict[str, Belief]:
    """Each object's last perceived belief before it was lifted (or the last one at all)."""
    if trace is None:
        raise ValueError("no execution trace is loaded")
    lifted: set[str] = set()
    out: dict[str, Belief] = {}
    for event in trace.events:
        term = event.term
        if term[0] is S("object-lifted"):
            lifted.add(term[1].name)
        elif term[0] is S("object-perceived") and term[1].name not in lifted:
            _, name, pose, cov = term
            out[name.name] = Belief(name.name, tuple(float(v) for v in pose[1:4]),
                                    tuple(tuple(float(v) for v in row) for row in cov))
    return out


def picked_up_with(trace: Any) -> dict[Term, Symbol]:
    """The arm each object (as its designator term) was to be picked up with, from the goals
    `(achieve (entity-picked-up O ARM))` of the trace's tasks."""
    arms: dict[Term, Symbol] = {}
    for task in trace.tasks.values():
        goal = task.goal
        if isinstance(goal, List) and len(goal) == 2 and goal[0] is S("achieve"):
            inner = goal[1]
            if isinstance(inner, List) and len(inner) == 3 and inner[0] is S("entity-picked-up") \
                    and isinstance(inner[2], Symbol) and inner[2] is not NIL:
                arms.setdefault(inner[1], inner[2])
    return arms
