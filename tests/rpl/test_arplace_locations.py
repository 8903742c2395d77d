"""Pick-up locations resolved with ARPlace, and the ARPlace predicates over a trace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from projection.belief import Belief
from projection.locations import nearest_edge
from projection.worldfile import load_world
from reasoning import Engine
from rpl.arplace_locations import edge_belief
from rpl.cli import main
from rpl.place_predicates import PlaceReasoner
from rpl.program import load_program
from rpl.runs import location_strategy, run_plan
from rpl.sexp import to_text
from tests.conftest import EXAMPLES

WORLD = EXAMPLES / "worlds" / "two-cups.rpl"
LISTING_1 = """(and (task-goal ?task-1 (achieve (entity-picked-up ?object-1 . ?_)))
                   (task-goal ?task-2 (achieve (entity-picked-up ?object-2 . ?_)))
                   (not (== ?task-1 ?task-2))
                   (optimized-action-location ?object-1 ?object-2 ?optimized-location))"""


def answers(engine, goal):
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


@pytest.fixture(scope="module")
def plan_a():
    spec = load_world(WORLD)
    with run_plan(load_program([EXAMPLES / "two-cups.rpl"]), spec, 0) as run:
        return run, spec


def engine_for(trace, spec, threshold=0.85):
    from arplace.online.modelfile import load_model

    engine = Engine()
    engine.use_trace(trace)
    PlaceReasoner(load_model, lambda: spec, threshold).install(engine)
    return engine


def test_a_belief_in_the_edge_frame_keeps_its_uncertainty():
    spec = load_world(WORLD)
    edge = nearest_edge(spec.table("table-1"), 0.75, 0.2)
    cov = ((0.01, 0.002, 0.0), (0.002, 0.04, 0.0), (0.0, 0.0, 0.09))
    (dx, y, dpsi), c = edge_belief(edge, Belief("cup-1", (0.75, 0.2, math.pi / 2 - 0.5), cov))
    assert dx == pytest.approx(0.15) and y == pytest.approx(0.0, abs=1e-9) and dpsi == pytest.approx(-0.5)
    (_, y_other, _), _ = edge_belief(edge, Belief("cup-2", (0.75, -0.2, 0.0), cov))
    assert y_other == pytest.approx(-0.4)
    assert np.allclose(np.linalg.eigvalsh(c), np.linalg.eigvalsh(np.array(cov)))
    assert c[2, 2] == pytest.approx(0.09)


def test_plan_a_stands_where_arplace_says_and_records_why(plan_a):
    run, _ = plan_a
    assert run.result.success
    engine = Engine()
    engine.use_trace(run.trace)
    resolved = answers(engine, "(occurs (location-resolved ?t ?pose ?p ?strategy) ?time)")
    assert {r["?strategy"] for r in resolved} == {"arplace"} and len(resolved) >= 2
    assert all(0.85 < float(r["?p"]) <= 1.0 for r in resolved)


def test_fixed_stays_the_baseline(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    assert main(["project", str(EXAMPLES / "two-cups.rpl"), "--strategy", "fixed", "--trace-out", str(trace)]) == 0
    capsys.readouterr()
    assert main(["query", "--trace", str(trace), "(occurs (location-resolved ?t ?pose unknown fixed) ?time)"]) == 0
    assert capsys.readouterr().out.count("?t =") >= 2


def test_listing_1_finds_the_merged_location_of_plan_a(plan_a):
    run, spec = plan_a
    found = answers(engine_for(run.trace, spec), LISTING_1)
    assert len(found) == 2
    assert found[0]["?optimized-location"] == (
        "(a location (to pick-up) (an object (type cup) (name cup-1)) (arm left) "
        "(an object (type cup) (name cup-2)) (arm right))")


def test_listing_1_fails_above_the_threshold(plan_a):
    run, spec = plan_a
    assert answers(engine_for(run.trace, spec, threshold=1.0), LISTING_1) == []


def test_a_merged_place_is_never_better_than_either_pick_up(plan_a):
    run, spec = plan_a
    engine = engine_for(run.trace, spec)
    one = "(a location (to pick-up) (an object (type cup) (name cup-1)) (arm left))"
    two = "(a location (to pick-up) (an object (type cup) (name cup-2)) (arm right))"
    both = ("(a location (to pick-up) (an object (type cup) (name cup-1)) (arm left) "
            "(an object (type cup) (name cup-2)) (arm right))")
    p = {}
    for name, loc in (("one", one), ("two", two), ("both", both)):
        [s] = engine.query(f"(and (arplace {loc} ?place) (arplace-best ?place ?pose ?p))")
        p[name] = s["?p"]
    assert p["both"] <= min(p["one"], p["two"]) + 1e-9


def test_a_location_for_two_pick_ups_runs(tmp_path):
    plan = tmp_path / "b.rpl"
    plan.write_text(f"""(use-world "{WORLD}")
(def-plan plan-b ()
  (with-designators ((?c1 (an object (type cup) (name cup-1))) (?c2 (an object (type cup) (name cup-2))))
    (perceive ?c1) (perceive ?c2)
    (at-location ((a location (to pick-up) (the object ?c1) (arm left) (the object ?c2) (arm right)))
      (perform (an action (type pick-up) (object ?c1) (arm left)))
      (perform (an action (type pick-up) (object ?c2) (arm right))))))""")
    spec = load_world(WORLD)
    with run_plan(load_program([plan]), spec, 0, resolvers=location_strategy("arplace")) as run:
        arrivals = [t for t in run.result.tree.tasks() if to_text(t.goal).startswith("(achieve (loc robot")]
        assert run.result.success and len(arrivals) == 1
        engine = Engine()
        engine.use_trace(run.trace)
        resolved = answers(engine, "(occurs (location-resolved ?t ?pose ?p arplace) ?time)")
        assert float(resolved[-1]["?p"]) > 0.5
