"""A plan run recorded into a trace, and the paper's queries over it."""

import pytest

from reasoning import Engine, Trace
from rpl.sexp import to_text


@pytest.fixture
def recorded_plan_a(run_plan_a):
    def run(**pm_options):
        trace = Trace({"plan": "two-cups.rpl"})
        result, _ = run_plan_a(trace=trace, **pm_options)
        return result, trace
    return run


def solutions(engine, goal):
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


def test_trace_mirrors_the_task_tree(recorded_plan_a):
    result, trace = recorded_plan_a()
    tasks = list(result.tree.tasks())
    assert list(trace.tasks) == [t.id for t in tasks]
    for task in tasks:
        record = trace.tasks[task.id]
        assert record.parent == (task.parent.id if task.parent else None)
        assert record.path == task.path and record.goal == task.goal and record.code == task.code
        assert record.statuses == task.statuses


def test_trace_round_trips_through_a_file(recorded_plan_a, tmp_path):
    _, trace = recorded_plan_a()
    trace.save(tmp_path / "run.jsonl")
    loaded = Trace.load(tmp_path / "run.jsonl")
    assert loaded.meta == {"plan": "two-cups.rpl"}
    assert [(t.goal, t.statuses) for t in loaded.tasks.values()] == [(t.goal, t.statuses) for t in trace.tasks.values()]


def test_listing_1_pattern_matches_the_two_pick_ups(recorded_plan_a):
    _, trace = recorded_plan_a()
    engine = Engine()
    engine.use_trace(trace)
    found = solutions(engine, """
        (and (task-goal ?task-1 (achieve (entity-picked-up ?object-1 . ?_)))
             (task-goal ?task-2 (achieve (entity-picked-up ?object-2 . ?_)))
             (thnot (== ?task-1 ?task-2)))""")
    assert [(s["?object-1"], s["?object-2"]) for s in found] == [
        ("(an object (type cup) (name cup-1))", "(an object (type cup) (name cup-2))"),
        ("(an object (type cup) (name cup-2))", "(an object (type cup) (name cup-1))"),
    ]


def test_listing_3_input_schema_matches_the_at_location_tasks(recorded_plan_a):
    _, trace = recorded_plan_a()
    engine = Engine()
    engine.use_trace(trace)
    found = solutions(engine, """
        (and (task-goal ?task-1 (achieve (entity-picked-up ?object-1 left)))
             (task-goal ?location-task-1 (at-location (?location-1) . ?code-1))
             (sub-task ?location-task-1 ?task-1))""")
    assert len(found) == 1
    assert found[0]["?code-1"] == "((perform (an action (type pick-up) (object ?obj) (arm ?arm))))"
    assert found[0]["?location-1"].startswith("(a location (to pick-up) (an object (type cup) (name cup-1))")


LISTING_2 = """
    (and (task-goal ?task (achieve (loc robot ?goal-loc)))
         (task-status ?task done ?t)
         (holds (loc robot ?robot-loc) (at ?t))
         (not (== ?goal-loc ?robot-loc)))"""


def test_listing_2_finds_no_flaw_when_the_robot_arrives_exactly(recorded_plan_a):
    _, trace = recorded_plan_a()
    engine = Engine()
    engine.use_trace(trace)
    navigations = solutions(engine, "(and (task-goal ?task (achieve (loc robot ?goal-loc))) (task-status ?task done ?t))")
    assert len(navigations) == 2
    arrived = solutions(engine, "(and (task-goal ?task (achieve (loc robot ?goal-loc))) (task-status ?task done ?t)"
                                " (holds (loc robot ?robot-loc) (at ?t)))")
    assert [s["?robot-loc"] for s in arrived] == [s["?goal-loc"] for s in navigations]
    assert solutions(engine, LISTING_2) == []


def test_listing_2_finds_every_navigation_that_missed_its_goal(recorded_plan_a):
    _, trace = recorded_plan_a(arrival_error=(0.02, 0.0, 0.0))
    engine = Engine()
    engine.use_trace(trace)
    flaws = solutions(engine, LISTING_2)
    assert len(flaws) == 2
    assert all(f["?goal-loc"] != f["?robot-loc"] for f in flaws)


def test_achieved_goals_hold_afterwards_and_failures_are_recorded(recorded_plan_a):
    _, trace = recorded_plan_a(outcomes={"pick-up": [None, "grasp-failed"]})
    engine = Engine()
    engine.use_trace(trace)
    [first_done] = solutions(engine, "(and (task-goal ?t (achieve (entity-picked-up ?o left))) (task-ended-at ?t ?end))")
    held = solutions(engine, f"(holds (achieved (entity-picked-up ?o ?arm)) (at {first_done['?end']}))")
    assert [s["?arm"] for s in held] == ["left"]
    failed = solutions(engine, "(and (task-outcome ?t failed) (task-goal ?t (perform ?a)))")
    assert len(failed) == 1
    errors = solutions(engine, "(and (task-outcome ?t failed) (task-error ?t ?e) (task ?t))")
    assert {s["?e"].split(" ")[0] for s in errors} == {"(grasp-failed"}


def test_tasks_a_failure_passed_through_fail_and_tasks_left_by_return_evaporate(run_text):
    trace = Trace()
    result, _ = run_text("""
(def-plan p ()
  (with-failure-handling ((grasp-failed ?e (retry 1)))
    (at-location ((a location (pose 0 0 0)))
      (fail grasp-failed "no"))))""", trace=trace)
    engine = Engine()
    engine.use_trace(trace)
    outcomes = [(to_text(s["?k"]), to_text(s["?o"])) for s in engine.query("(and (task-kind ?t ?k) (task-outcome ?t ?o))")]
    assert outcomes == [("plan", "failed"), ("at-location", "failed"), ("at-location", "failed")]
    result, _ = run_text("""
(def-plan p ()
  (with-failure-handling ((grasp-failed ?e (at-location ((a location (pose 0 0 0))) (return 1))))
    (fail grasp-failed "no")))""", trace=(trace := Trace()))
    engine.use_trace(trace)
    outcomes = [to_text(s["?o"]) for s in engine.query("(and (task-kind ?t at-location) (task-outcome ?t ?o))")]
    assert outcomes == ["evaporated"] and result.success
