"""A plan run recorded into a trace, and the paper's queries over it."""

from pathlib import Path

from reasoning import Engine, Trace
from rpl.interpreter import Interpreter
from rpl.locations import ExplicitPose, OffsetFromObjects, ResolverChain
from rpl.process import InMemoryProcessModules
from rpl.program import load_program
from rpl.recorder import TraceRecorder
from rpl.sexp import to_text

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CUPS = {"cup-1": {"type": "cup", "pose": (1.0, 0.2, 0.0)}, "cup-2": {"type": "cup", "pose": (1.0, -0.2, 0.0)}}


def recorded_plan_a(**pm_options):
    trace = Trace({"plan": "two-cups.rpl"})
    pm = InMemoryProcessModules(CUPS, **pm_options)
    interpreter = Interpreter(load_program([EXAMPLES / "two-cups.rpl"]), pm,
                              ResolverChain([ExplicitPose(), OffsetFromObjects()]), [TraceRecorder(trace)])
    result = interpreter.run()
    trace.end(pm.clock.now())
    return result, trace


def solutions(engine, goal):
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


def test_trace_mirrors_the_task_tree():
    result, trace = recorded_plan_a()
    tasks = list(result.tree.tasks())
    assert list(trace.tasks) == [t.id for t in tasks]
    for task in tasks:
        record = trace.tasks[task.id]
        assert record.parent == (task.parent.id if task.parent else None)
        assert record.path == task.path and record.goal == task.goal and record.code == task.code
        assert record.statuses == task.statuses


def test_trace_round_trips_through_a_file(tmp_path):
    _, trace = recorded_plan_a()
    trace.save(tmp_path / "run.jsonl")
    loaded = Trace.load(tmp_path / "run.jsonl")
    assert loaded.meta == {"plan": "two-cups.rpl"}
    assert [(t.goal, t.statuses) for t in loaded.tasks.values()] == [(t.goal, t.statuses) for t in trace.tasks.values()]


def test_listing_1_pattern_matches_the_two_pick_ups():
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


def test_listing_3_input_schema_matches_the_at_location_tasks():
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


def test_listing_2_finds_no_flaw_when_the_robot_arrives_exactly():
    _, trace = recorded_plan_a()
    engine = Engine()
    engine.use_trace(trace)
    navigations = solutions(engine, "(and (task-goal ?task (achieve (loc robot ?goal-loc))) (task-status ?task done ?t))")
    assert len(navigations) == 2
    # the in-memory process modules record no robot fluent, so Listing 2 has nothing to compare
    # with and finds no flaw; the projection test checks it against real localization error
    assert solutions(engine, """
        (and (task-goal ?task (achieve (loc robot ?goal-loc)))
             (task-status ?task done ?t)
             (holds (loc robot ?robot-loc) (at ?t))
             (not (== ?goal-loc ?robot-loc)))""") == []


def test_achieved_goals_hold_afterwards_and_failures_are_recorded():
    _, trace = recorded_plan_a(outcomes={"pick-up": [None, "grasp-failed"]})
    engine = Engine()
    engine.use_trace(trace)
    held = solutions(engine, "(holds (achieved (entity-picked-up ?o ?arm)) (at 29.0))")
    assert [s["?arm"] for s in held] == ["left"]
    failed = solutions(engine, "(and (task-outcome ?t failed) (task-goal ?t (perform ?a)))")
    assert len(failed) == 1
    errors = solutions(engine, "(and (task-outcome ?t failed) (task-error ?t ?e) (task ?t))")
    assert {s["?e"].split(" ")[0] for s in errors} == {"(grasp-failed"}
