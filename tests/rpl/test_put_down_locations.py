"""Put-down locations resolved with ARPlace (alone, two per base pose, with a pick-up), the
query predicates and rules over them, and `rpl place --to put-down`.

The put-down models are the synthetic ones (`arplace.acquisition.synthetic`), beside the
shipped pick-up models."""

from __future__ import annotations

import dataclasses
import functools
import json
import math

import numpy as np
import pytest

from arplace.online.modelfile import save_model, shared_model
from projection.belief import Belief
from projection.worldfile import load_world
from reasoning import Engine
from rpl.cli import main
from rpl.designators import Designator
from rpl.locations import FixedLocation, ResolverChain
from rpl.place_predicates import PlaceReasoner
from rpl.program import load_program
from rpl.put_down_locations import (AVOID_RADIUS, PICK_UP, PUT_DOWN, PutDownLocation, actions_of, parts,
                                    search, still_to_do)
from rpl.runs import location_strategy, run_plan
from rpl.sexp import Symbol, to_text
from rpl.testing import InMemoryProcessModules
from tests.conftest import EXAMPLES

S = Symbol
WORLD = EXAMPLES / "worlds" / "two-cups.rpl"
TARGET = (0.75, -0.5, 1.5708)   # 0.3 m from cup-2, handle towards the robot


@functools.cache
def model():
    """The shipped pick-up models with synthetic put-downs (other hand free and holding)."""
    from tests.arplace.conftest import _put_down_model

    return dataclasses.replace(shared_model(), put_downs=_put_down_model().put_downs)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "with-put-downs.npz"
    save_model(model(), path, command="tests: shipped pick-ups, synthetic put-downs")
    return path


def location(*props) -> Designator:
    return Designator(S("location"), tuple((S(k), tuple(v)) for k, v in props))


def place(x: float, y: float, yaw: float) -> Designator:
    return location(("pose", (x, y, yaw)))


def cup(name: str, x: float, y: float, yaw: float) -> Designator:
    return Designator(S("object"), ((S("type"), (S("cup"),)), (S("name"), (S(name),))),
                      belief=Belief(name, (x, y, yaw), ((1e-4, 0, 0), (0, 1e-4, 0), (0, 0, 1e-3))))


def put_down(target: Designator, arm: str = "right") -> Designator:
    return location(("to", (S("put-down"),)), ("location", (target,)), ("arm", (S(arm),)))


def robot(holding: dict[str, str], pose=(-0.2, -0.3, 0.0)) -> InMemoryProcessModules:
    pm = InMemoryProcessModules({}, robot_pose=pose, spec=load_world(WORLD), seed=3)
    pm.holding_arms = dict(holding)
    return pm


def test_a_location_is_read_as_its_parts_each_followed_by_its_arm():
    items = parts([("to", "pick-up"), ("object", "o1"), ("arm", "left"), ("to", "put-down"),
                   ("location", "l1"), ("arm", "left"), ("location", "l2"), ("arm", "right")])
    assert [(p.kind, p.item, p.arm) for p in items] == [
        (PICK_UP, "o1", "left"), (PUT_DOWN, "l1", "left"), (PUT_DOWN, "l2", "right")]


def test_the_other_hand_is_holding_while_it_still_holds_a_mug():
    target = Belief("target", TARGET, ((0,) * 3,) * 3)
    acts = still_to_do([(PUT_DOWN, "", target, "right"), (PUT_DOWN, "", target, "left")],
                       {"left": "cup-1", "right": "cup-2"})
    assert [(a.name, a.arm, a.other_hand) for a in acts] == [("cup-2", "right", "holding"),
                                                            ("cup-1", "left", "free")]
    # Picked up here, put down there: the put-down carries what the pick-up took.
    acts = still_to_do([(PICK_UP, "cup-2", target, "right"), (PUT_DOWN, "", target, "right")], {})
    assert [(a.kind, a.name, a.other_hand) for a in acts] == [(PICK_UP, "cup-2", "free"), (PUT_DOWN, "cup-2", "free")]
    # Done already: the mug is down (its arm holds nothing).
    assert still_to_do([(PUT_DOWN, "", target, "right")], {"left": "cup-1"}) == []


def test_a_put_down_stands_where_its_arplace_is_best():
    resolver = PutDownLocation(model())
    pm = robot({"right": "cup-2"})
    answer = resolver.resolve(put_down(place(*TARGET)), pm)
    assert answer.strategy == "arplace" and answer.probability > 0.9
    x, y, yaw = answer.pose
    assert x < 0.6 - 0.25 and abs(yaw) < 1e-6     # in front of table-1's near edge, facing it
    [action] = actions_of(put_down(place(*TARGET)), pm)
    found = search(model(), pm.spec, [action], 0)
    assert found.best[0].at(*found.best[0].best()[:2]) == pytest.approx(found.best[0].best()[2])
    # A pick-up location is left to the pick-up strategy.
    pick = location(("to", (S("pick-up"),)), ("object", (cup("cup-2", 0.75, -0.2, 2.07),)), ("arm", (S("right"),)))
    assert resolver.resolve(pick, pm) is None


def test_the_other_hand_chooses_the_model():
    calls = []

    class Spy:
        def __getattr__(self, name):
            return getattr(model(), name)

        def arplace(self, *args, **kw):
            calls.append(kw.get("other_hand"))
            return model().arplace(*args, **kw)

    PutDownLocation(Spy()).resolve(put_down(place(*TARGET)), robot({"right": "cup-2", "left": "cup-1"}))
    assert set(calls) == {"holding"}
    calls.clear()
    PutDownLocation(Spy()).resolve(put_down(place(*TARGET)), robot({"right": "cup-2"}))
    assert set(calls) == {"free"}


def test_without_an_answer_it_says_why_and_fixed_stands_in():
    pm = robot({"right": "cup-2"})
    away = put_down(place(0.75, -0.5, 1.5708 + math.pi))          # handle straight away from the edge
    chain = ResolverChain([PutDownLocation(model()), FixedLocation()])
    answer = chain.resolve(away, pm)
    assert answer.strategy == "fixed"
    [note] = answer.notes
    assert (note.kind, note.obj, note.reason) == ("arplace-unavailable", "cup-2", "outside-learned-range")
    assert "put down at (0.75, -0.50)" in chain.warnings[0] and "FIXED" in chain.warnings[0]
    # A model without put-downs says so, once per kind of put-down.
    bare = ResolverChain([PutDownLocation(dataclasses.replace(shared_model(), put_downs={})), FixedLocation()])
    assert bare.resolve(put_down(place(*TARGET)), pm).notes[0].reason == "no-put-down-model"


def test_an_avoided_base_position_is_not_chosen_again():
    pm = robot({"right": "cup-2"})
    first = PutDownLocation(model()).resolve(put_down(place(*TARGET)), pm).pose
    props = put_down(place(*TARGET)).properties + ((S("avoid"), first),)
    again = PutDownLocation(model()).resolve(Designator(S("location"), props), pm).pose
    assert math.hypot(again[0] - first[0], again[1] - first[1]) >= AVOID_RADIUS - 0.02


def test_pick_here_place_there_and_two_put_downs_merge():
    pm = robot({})
    cup_2 = cup("cup-2", 0.75, -0.2, 2.0708)
    both = location(("to", (S("pick-up"),)), ("object", (cup_2,)), ("arm", (S("right"),)),
                    ("to", (S("put-down"),)), ("location", (place(*TARGET),)), ("arm", (S("right"),)))
    resolver = PutDownLocation(model())
    merged = resolver.resolve(both, pm)
    alone = resolver.resolve(put_down(place(*TARGET)), robot({"right": "cup-2"}))
    assert merged.strategy == "arplace" and 0.5 < merged.probability <= alone.probability + 1e-9
    # FIXED has no answer for a location of two actions.
    assert FixedLocation().resolve(both, pm) is None
    two = location(("to", (S("put-down"),)), ("location", (place(0.75, 0.1, 1.5708),)), ("arm", (S("left"),)),
                   ("location", (place(0.75, -0.2, 1.5708),)), ("arm", (S("right"),)))
    answer = resolver.resolve(two, robot({"left": "cup-1", "right": "cup-2"}))
    assert answer.strategy == "arplace" and answer.probability > 0.5


def test_pick_up_only_plans_resolve_as_before():
    """The two-cups plan resolves through the pick-up strategy alone (no put-down in it)."""
    spec = load_world(WORLD)
    resolvers = location_strategy("arplace")
    assert [type(r).__name__ for r in resolvers] == ["ExplicitPose", "PutDownLocation", "ARPlaceLocation",
                                                      "FixedLocation"]
    with run_plan(load_program([EXAMPLES / "two-cups.rpl"]), spec, 1, resolvers=resolvers) as run:
        assert run.result.success and run.warnings == []


@pytest.fixture(scope="module")
def pick_and_place(model_file):
    spec = load_world(WORLD)
    resolvers = location_strategy("arplace", str(model_file))
    with run_plan(load_program([EXAMPLES / "pick-and-place.rpl"]), spec, 0, resolvers=resolvers) as run:
        return run, spec


def engine_for(trace, spec, threshold=0.85):
    engine = Engine()
    engine.use_trace(trace)
    PlaceReasoner(model, lambda: spec, threshold).install(engine)
    return engine


def answers(engine, goal):
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


PICK = "(a location (to pick-up) (an object (type cup) (name cup-2)) (arm right))"
PUT = "(a location (to put-down) (a location (pose 0.75 -0.5 1.5708)) (arm right))"


def test_the_put_down_is_resolved_by_arplace_in_the_run(pick_and_place):
    run, spec = pick_and_place
    assert run.result.success and run.warnings == []
    found = answers(engine_for(run.trace, spec), "(occurs (location-resolved ?t ?pose ?p ?s) ?time)")
    assert [r["?s"] for r in found] == ["arplace", "arplace", "pose"]


def test_the_predicates_take_put_down_locations(pick_and_place):
    run, spec = pick_and_place
    engine = engine_for(run.trace, spec)
    p = {}
    for name, loc in (("pick", PICK), ("put", PUT)):
        [s] = engine.query(f"(and (arplace {loc} ?place) (arplace-best ?place ?pose ?p))")
        p[name] = s["?p"]
    [s] = engine.query(f"(optimized-action-location {PICK} {PUT} ?location)")
    assert to_text(s["?location"]) == ("(a location (to pick-up) (an object (type cup) (name cup-2)) (arm right) "
                                       "(to put-down) (a location (pose 0.75 -0.5 1.5708)) (arm right))")
    [s] = engine.query(f"(and (arplace {to_text(s['?location'])} ?place) (arplace-best ?place ?pose ?p))")
    assert 0.85 < s["?p"] <= min(p.values()) + 1e-9
    assert answers(engine_for(run.trace, spec, threshold=1.0),
                   f"(optimized-action-location {PICK} {PUT} ?location)") == []
    # A hand cannot pick up twice.
    assert answers(engine, f"(optimized-action-location {PICK} {PICK.replace('cup-2', 'cup-1')} ?l)") == []


def test_the_flaw_pairs_consecutive_at_locations(pick_and_place):
    from rules import load_rules
    from rules.matching import find_flaws, reasoner

    run, spec = pick_and_place
    rules = load_rules()
    places = PlaceReasoner(model, lambda: spec, 0.85)
    found = [f for f in find_flaws(reasoner(run.trace, places, rules), rules)
             if f.flaw.name.name == "unoptimized-locations"]
    assert [(to_text(f.bindings["?location-1"]), to_text(f.bindings["?location-2"])) for f in found] == [(PICK, PUT)]
    [evaluation] = places.evaluations
    assert evaluation.kinds == (PICK_UP, PUT_DOWN) and not evaluation.pick_ups_only
    assert "cup-2 (right arm) and cup-2 put down (right arm): merged ARPlace best P" in evaluation.describe()


def test_rpl_place_draws_a_put_down_and_a_pick_and_place(model_file, tmp_path, capsys):
    png = tmp_path / "merge.png"
    assert main(["place", "--to", "put-down", "--object", "0.2,0", "--y", "-0.3", "--pick", "0.15,0,0.3",
                 "--model", str(model_file), "--png", str(png), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["to"] == "put-down" and png.stat().st_size > 0
    assert report["best"][2] <= min(report["put_down_best"][2], report["pick_up_best"][2]) + 1e-9
    assert main(["place", "--to", "put-down", "--object", "0.2,0", "--other-hand", "holding",
                 "--model", str(model_file)]) == 0
    assert "put-down, other hand holding" in capsys.readouterr().out
    assert main(["place", "--object", "0.2,0", "--pick", "0.1,0,0"]) == 2
    assert "--pick and --other-hand go with --to put-down" in capsys.readouterr().err


def test_a_target_given_relative_to_an_object_carries_its_uncertainty():
    from rpl.locations import ExplicitPose
    from rpl.put_down_locations import target_belief

    plate = cup("cup-1", 0.75, 0.2, 1.0708)
    beside = location(("pose", (0.0, -0.3, 1.5708)), ("relative-to", (plate,)))
    target = target_belief(beside, robot({}))
    assert target.mean == pytest.approx((0.75, -0.1, 1.5708))
    assert target.cov[0][0] == pytest.approx(1e-4) and target.cov[2][2] == 0.0
    assert ExplicitPose().resolve(beside, robot({})).pose == pytest.approx((0.75, -0.1, 1.5708))
    answer = PutDownLocation(model()).resolve(put_down(beside), robot({"right": "cup-2"}))
    exact = PutDownLocation(model()).resolve(put_down(place(0.75, -0.1, 1.5708)), robot({"right": "cup-2"}))
    assert answer.strategy == "arplace" and answer.probability <= exact.probability + 1e-9
    unseen = Designator(S("object"), ((S("name"), (S("cup-9"),)),))
    with pytest.raises(Exception, match="has not been perceived"):
        ExplicitPose().resolve(location(("pose", (0.0, 0.1, 0.0)), ("relative-to", (unseen,))), robot({}))


def test_a_plan_puts_a_mug_down_beside_another(tmp_path, model_file):
    plan = tmp_path / "beside.rpl"
    plan.write_text(f"""(use-world "{WORLD}")
(def-plan beside ()
  (with-designators ((?c1 (an object (type cup) (name cup-1))) (?c2 (an object (type cup) (name cup-2)))
                     (?place (a location (pose 0.0 -0.7 1.5708) (relative-to ?c1))))
    (perceive ?c1) (perceive ?c2)
    (at-location ((a location (to pick-up) (the object ?c2) (arm right)))
      (perform (an action (type pick-up) (object ?c2) (arm right))))
    (at-location ((a location (to put-down) (the location ?place) (arm right)))
      (perform (an action (type put-down) (object ?c2) (arm right) (location ?place))))))""")
    spec = load_world(WORLD)
    with run_plan(load_program([plan]), spec, 0, resolvers=location_strategy("arplace", str(model_file))) as run:
        assert run.result.success, run.result.why_failed()
        found = answers(engine_for(run.trace, spec), "(occurs (location-resolved ?t ?pose ?p ?s) ?time)")
        assert [r["?s"] for r in found] == ["arplace", "arplace", "pose"]
        x, y = (float(v) for v in found[-1]["?pose"].split()[1:3])
        assert abs(x - 0.75) < 0.05 and abs(y - (0.2 - 0.7)) < 0.05


def test_two_put_downs_are_one_location_with_both_targets(pick_and_place):
    run, spec = pick_and_place
    engine = engine_for(run.trace, spec, threshold=0.0)
    one = "(a location (to put-down) (a location (pose 0.75 -0.6 1.5708)) (arm right))"
    two = "(a location (to put-down) (a location (pose 0.75 -0.3 1.5708)) (arm left))"
    [s] = engine.query(f"(optimized-action-location {one} {two} ?location)")
    assert to_text(s["?location"]) == ("(a location (to put-down) (a location (pose 0.75 -0.6 1.5708)) (arm right) "
                                       "(a location (pose 0.75 -0.3 1.5708)) (arm left))")
    # One location given twice is weighed, not merged with itself.
    assert answers(engine, f"(optimized-action-location {one} {one} ?location)") == []


def test_the_localization_error_at_the_stand_can_misplace_the_mug():
    from rpl.put_down_locations import with_placement_error

    place = model().arplace((0.2, 0.0, 0.0), None, None, arm="right", action="put-down")
    assert with_placement_error(place, (0.2, 0.0), (0.0, 0.0, 0.0)) is place
    # 5 cm std forward and left, no turn: P(|error| < 5 cm) = 1 - exp(-1/2) = 0.39
    shifted = with_placement_error(place, (0.2, 0.0), (0.05, 0.05, 0.0), tolerance=0.05)
    inside = place.probabilities > 0
    assert shifted.probabilities[inside] / place.probabilities[inside] == pytest.approx(0.393, abs=0.05)
    # A turn moves the mug by its reach: cells farther from the target lose more.
    turned = with_placement_error(place, (0.2, 0.0), (0.0, 0.0, 0.1), tolerance=0.05)
    i, j = np.nonzero(inside)
    reach = np.hypot(0.2 - place.xs[i], place.ys[j])
    ratio = turned.probabilities[i, j] / place.probabilities[i, j]
    assert ratio[reach.argmin()] > ratio[reach.argmax()]
