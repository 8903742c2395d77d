"""ARPlace as reasoning predicates over an execution trace (the paper's Listing 1).

    (arplace ?location ?place)              ; the ARPlace of a location designator
    (arplace-best ?place ?pose ?p)          ; its best base pose and probability of success
    (optimized-action-location ?object-1 ?object-2 ?location)
    (optimized-action-location ?location-1 ?location-2 ?location)

`arplace` takes a pick-up, a put-down, or a location of several actions (see
`rpl.put_down_locations`). Object beliefs come from the trace: the last `object-perceived`
event of the object before it was lifted (the robot's best estimate of where it stood); a
put-down's target is its pose, and the other hand's load is what the robot held when the
location's first at-location started (the actions before it in the same location included).

`optimized-action-location` of two objects takes the arms they were picked up with from the
trace's `(achieve (entity-picked-up O ARM))` tasks (two different arms: one hand cannot hold
both) and binds `?location` to `(a location (to pick-up) O1 (arm A1) O2 (arm A2))`, the object
picked up first first (so both orders of the question give the same location). Of two location
designators (pick-up, put-down, or several actions each), done in that order, it binds the
location of both their actions, written in order (`(to pick-up) O (arm A) (to put-down) L (arm
A)` for a pick here and a put-down there); a hand picking up while it holds something cannot.
Either succeeds only if the merged ARPlace's best probability exceeds the threshold (0.85 by
default). Every answer is kept in `evaluations`, so that a planner can say why it did not merge.
A place is a handle term `(arplace-map N)` valid in the engine that made it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable

from projection.belief import Belief
from rpl.arplace_locations import PickUp, merged_place, model_robot_mismatch
from rpl.process import numbers, pose_term
from rpl.put_down_locations import PICK_UP, PUT_DOWN, ZERO_COV, Action, Part, has_put_down, parts, search
from rpl.sexp import NIL, List, Symbol, Term, to_text

if TYPE_CHECKING:
    from arplace.online.model import Model
    from arplace.online.place import ARPlace
    from projection.specs import WorldSpec
    from reasoning.engine import Engine

S = Symbol
THRESHOLD = 0.85
"""Merged best probability above which two pick-ups share one location (the paper's 0.85)."""


def one_arm(robot: str) -> str:
    """Why no merge of two grasps applies on a robot with one arm."""
    return f"one arm (robot {robot} holds one object at a time; the merge needs two hands)"


@dataclass(frozen=True)
class MergeEvaluation:
    """One question `optimized-action-location` answered: the actions (objects picked up or put
    down, the arms, and `kinds`, "pick-up" or "put-down" each; empty: pick-ups), their merged
    ARPlace's best probability, the threshold, and so the answer; `not_applicable` says why
    the actions cannot be done from one place at all (a hand that would pick up while it
    holds something: the robot has one arm, or the plan names one arm for both)."""

    objects: tuple[str, ...]
    arms: tuple[str, ...]
    probability: float | None
    threshold: float
    kinds: tuple[str, ...] = ()
    not_applicable: str = ""

    @property
    def merged(self) -> bool:
        """True if one base pose serves both pick-ups well enough."""
        return self.probability is not None and self.probability > self.threshold

    @property
    def pick_ups_only(self) -> bool:
        """True if every action is a pick-up."""
        return all(k == PICK_UP for k in self.kinds)

    def describe(self) -> str:
        """One line for explanations."""
        kinds = self.kinds or (PICK_UP,) * len(self.objects)
        named = [f"{o} ({a} arm)" if k == PICK_UP else f"{o} put down ({a} arm)"
                 for o, a, k in zip(self.objects, self.arms, kinds)]
        pair = ", ".join(named[:-1]) + " and " + named[-1] if len(named) > 1 else named[0]
        if self.not_applicable:
            return f"{pair}: not applicable: {self.not_applicable}"
        if self.probability is None:
            return f"{pair}: no merged ARPlace (an object or target outside the model's range, or unseen)"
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
        """The ARPlace model; a ValueError if it was learned for another robot than the world's."""
        model = self.load_model()
        why = model_robot_mismatch(model, self.spec.robot.model)
        if why:
            raise ValueError(why)
        return model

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
        """`(arplace LOCATION ?place)`: LOCATION must be a pick-up or put-down location
        designator (or one of several actions)."""
        location, _ = args
        if location is None:
            raise ValueError("arplace needs a location designator as its first argument")
        found, _ = self.merged(engine, location)
        if not found:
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
        if is_location(o1) or is_location(o2):
            return self.optimized_location(engine, o1, o2)
        arms = picked_up_with(engine.trace)
        a1, a2 = arms.get(o1), arms.get(o2)
        if a1 is None or a2 is None or o1 == o2:
            return []
        if a1 is a2:  # one hand cannot hold both
            self.evaluate(MergeEvaluation((_name(o1), _name(o2)), (a1.name, a2.name), None, self.threshold,
                                          not_applicable=self.one_hand()))
            return []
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

    def optimized_location(self, engine: "Engine", l1: Term, l2: Term) -> list[tuple]:
        """`(optimized-action-location L1 L2 ?location)` of two location designators: the
        actions of both, in order, from one base pose."""
        p1, p2 = location_parts(l1), location_parts(l2)
        if p1 is None or p2 is None:
            raise ValueError("optimized-action-location takes two objects or two location designators")
        if not p1 or not p2 or any(p.arm is None for p in p1 + p2):
            return []
        # One location for both (merged already): its place is weighed, nothing to merge.
        location = l1 if l1 == l2 else location_term(p1 + p2)
        found, actions = self.merged(engine, location, since=l1)
        kinds = tuple(a.kind for a in actions)
        kinds = () if all(k == PICK_UP for k in kinds) else kinds
        if found is False:  # a hand would pick up while it holds something
            if actions:
                self.evaluate(MergeEvaluation(tuple(a.name for a in actions), tuple(a.arm for a in actions),
                                              None, self.threshold, kinds, self.one_hand()))
            return []
        p = found[0].best_pose()[1] if found is not None else None
        evaluation = MergeEvaluation(tuple(a.name for a in actions), tuple(a.arm for a in actions), p,
                                     self.threshold, kinds)
        self.evaluate(evaluation)
        return [(None, None, location)] if evaluation.merged and l1 != l2 else []

    # -- helpers

    def evaluate(self, evaluation: MergeEvaluation) -> None:
        """Keep an answer (once) for the planner's explanation."""
        if evaluation not in self.evaluations:
            self.evaluations.append(evaluation)

    def one_hand(self) -> str:
        """Why one hand cannot do both: the robot has one arm, or the plan gives both to one."""
        robot = self.spec.robot_description
        if len(robot.arms) == 1:
            return one_arm(robot.name)
        return "one hand for both (the plan names the same arm twice; the merge needs two hands)"

    def merged(self, engine: "Engine", location: Term, since: Term | None = None) -> tuple[Any, list[Action]]:
        """The (place, edge) of a location term's merged ARPlace (None if it has none, False
        if its actions cannot be done in order: a hand full at a pick-up), and its actions.
        The other hand's load is taken at the first at-location of `since` (default: the
        location)."""
        found_parts = location_parts(location)
        if not found_parts:
            raise ValueError(f"{to_text(location)} is not a pick-up or put-down location designator")
        if not has_put_down(found_parts):
            grasps = self.grasps(engine, location)
            actions = [Action(PICK_UP, g.name, g.belief, g.arm) for g in grasps]
            if len({g.arm for g in grasps}) < len(grasps):
                return False, actions
            return (merged_place(self.model, self.spec, grasps, self.seed) if grasps else None), actions
        actions = self.actions(engine, found_parts, since if since is not None else location)
        if actions is None:
            return False, []
        if not actions:
            return None, actions
        return search(self.model, self.spec, actions, self.seed).best, actions

    def actions(self, engine: "Engine", found_parts: list[Part], since: Term) -> list[Action] | None:
        """The actions of a location's parts with beliefs from the trace ([] if an object was
        not seen), None if a hand would pick up while it holds something."""
        if any(p.arm is None for p in found_parts):
            raise ValueError("a location of several actions names the arm of each")
        beliefs = last_beliefs(engine.trace)
        hands = held_at(engine.trace, first_start(engine.trace, since))
        out = []
        for part in found_parts:
            if part.kind == PICK_UP:
                name = object_name(part.item) or to_text(part.item)
                if part.arm in hands:
                    return None
                hands[part.arm] = name
                if name not in beliefs:
                    return []
                out.append(Action(PICK_UP, name, beliefs[name], part.arm))
                continue
            target = target_of(part.item, beliefs)
            if target is None:
                return []
            name = hands.pop(part.arm, None) or put_down_object(engine.trace, part.arm, part.item)
            out.append(Action(PUT_DOWN, name, target, part.arm, "holding" if set(hands) - {part.arm} else "free"))
        return out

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


def is_location(term: Term) -> bool:
    """True for a location designator term `(a location ...)`."""
    return isinstance(term, List) and len(term) >= 2 and term[1] is S("location")


def location_parts(location: Term) -> list[Part] | None:
    """The parts (pick-ups, put-downs) of a location designator term, None if it is none."""
    if not is_location(location):
        return None
    props: list[tuple[str, Term]] = []
    for item in list(location)[2:]:
        if not isinstance(item, List) or len(item) < 2:
            continue
        if item[0] in (S("to"), S("arm")) and len(item) == 2 and isinstance(item[1], Symbol):
            props.append((item[0].name, item[1].name))
        elif item[1] in (S("object"), S("location")):
            props.append((item[1].name, item))
    return parts(props)


def location_term(found_parts: list[Part]) -> List:
    """The location designator term of parts in order: each purpose's `(to ...)` once per run
    of parts of that purpose, each object or target followed by its arm."""
    items: list[Term] = [S("a"), S("location")]
    purpose = None
    for part in found_parts:
        if part.kind != purpose:
            items.append(List((S("to"), S(part.kind))))
            purpose = part.kind
        items += [part.item, List((S("arm"), S(part.arm)))]
    return List(tuple(items))


def target_of(place: Term, beliefs: dict[str, Belief]) -> Belief | None:
    """A put-down's target as a belief: `(a location (pose X Y YAW))` without uncertainty,
    `(a location (pose DX DY YAW) (relative-to O))` from O's last belief (None if O was not
    seen); a ValueError for any other term."""
    pose, anchor = None, None
    for item in list(place)[2:] if is_location(place) else []:
        if isinstance(item, List) and len(item) == 4 and item[0] is S("pose") \
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in item[1:]):
            pose = (float(item[1]), float(item[2]), float(item[3]))
        elif isinstance(item, List) and len(item) == 2 and item[0] is S("relative-to"):
            anchor = object_name(item[1]) if isinstance(item[1], List) else None
    if pose is None:
        raise ValueError(f"{to_text(place)}: a put-down's target is (a location (pose X Y YAW) "
                         "[(relative-to O)])")
    if anchor is None:
        return Belief("target", pose, ZERO_COV)
    if anchor not in beliefs:
        return None
    b = beliefs[anchor]
    cov = ((b.cov[0][0], b.cov[0][1], 0.0), (b.cov[1][0], b.cov[1][1], 0.0), (0.0, 0.0, 0.0))
    return Belief("target", (b.mean[0] + pose[0], b.mean[1] + pose[1], pose[2]), cov)


def first_start(trace: Any, location: Term) -> float | None:
    """When the first at-location task of `location` started (None if none did)."""
    for task in trace.tasks.values():
        goal = task.goal
        if isinstance(goal, List) and len(goal) >= 2 and goal[0] is S("at-location") \
                and goal[1] == List((location,)):
            return next((t for status, t in task.statuses if status == "running"), None)
    return None


def held_at(trace: Any, time: float | None) -> dict[str, str]:
    """Object names by the arm holding them at `time` (nothing at None)."""
    if time is None:
        return {}
    out = {}
    for interval in trace.intervals():
        f = interval.fluent
        if isinstance(f, List) and len(f) == 3 and f[0] is S("object-in-hand") \
                and interval.start <= time and (interval.end is None or interval.end > time):
            out[f[2].name] = f[1].name
    return out


def put_down_object(trace: Any, arm: str, place: Term) -> str:
    """The name of the object a trace's put-down with `arm` at `place` puts down ("target" if
    no task does)."""
    for task in trace.tasks.values():
        goal = task.goal
        if isinstance(goal, List) and len(goal) == 2 and goal[0] is S("perform") and isinstance(goal[1], List):
            items = list(goal[1])
            if List((S("type"), S("put-down"))) in items and List((S("arm"), S(arm))) in items \
                    and place in items:
                obj = next((i for i in items if isinstance(i, List) and len(i) >= 2 and i[1] is S("object")), None)
                if obj is not None and object_name(obj):
                    return object_name(obj)
    return "target"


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
