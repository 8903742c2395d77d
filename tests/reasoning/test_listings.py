"""The paper's Listings 1 and 2 and the Listing 3 input schema, as written, on a hand-built trace."""

from reasoning import Engine, Trace
from rpl.sexp import List, Symbol, read, to_text

LISTING_1 = """
(and
  (task-goal ?task-1 (achieve (entity-picked-up ?object-1)))
  (task-goal ?task-2 (achieve (entity-picked-up ?object-2))) (thnot
  (== ?task-1 ?task-2)) (optimized-action-location ?object-1
  ?object-2 ?optimized-location))
"""

LISTING_2 = """
(and
  (task-goal ?task (achieve (loc Robot ?goal-loc)))
  (task-status ?task Done ?t)
  (holds (loc Robot ?robot-loc) (at ?t))
  (not (== ?goal-loc ?robot-loc)))
"""

INPUT_SCHEMA = """
((and (task-goal ?location-task-1
       (at-location (?location-1) . ?code-1))
      (sub-task ?location-task-1 ?task-1))
 (and (task-goal ?location-task-2
       (at-location (?location-2) . ?code))
      (sub-task ?location-task-2 ?task-2)))
"""


def R(text):
    return read(text)


def fetch_trace() -> Trace:
    """Two pick-ups at two places, a navigation that ended short of its goal."""
    t = Trace({"plan": "fetch-two-cups"})
    t.add_task(1, None, R("((top-level fetch-two-cups))"), R("(top-level fetch-two-cups)"), R("(seq)"))
    time = 0.0
    for n, (cup, arm, loc) in enumerate([("cup-1", "left", "(pose 1 2 0)"),
                                         ("cup-2", "right", "(pose 3 2 0)")]):
        pick, at_loc, nav = 10 * n + 2, 10 * n + 3, 10 * n + 4
        code = R(f"(perform (an action (type pick-up) (object {cup}) (arm {arm})))")
        location = R(f"(a location (to pick-up) (the object {cup}) (arm {arm}))")
        t.add_task(pick, 1, R(f"((goal (achieve (entity-picked-up {cup}))))"),
                   R(f"(achieve (entity-picked-up {cup}))"), R("(at-location)"))
        t.add_task(at_loc, pick, R("((goal-context (at-location)))"),
                   List([Symbol("at-location"), List([location]), code]), code)
        t.add_task(nav, at_loc, R("((goal (achieve (loc robot))))"),
                   R(f"(achieve (loc robot {loc}))"), R("(perform (an action (type navigate)))"))
        for task in (pick, at_loc, nav):
            t.set_status(task, "created", time)
            t.set_status(task, "running", time)
        time += 10.0
        reached = R(loc) if n == 0 else R("(pose 3 1.6 0)")
        t.set_value(R("(loc robot)"), reached, time)
        for task in (nav, at_loc, pick):
            t.set_status(task, "done", time)
    t.end(time + 1.0)
    return t


def engine_for(trace: Trace) -> Engine:
    e = Engine()
    e.use_trace(trace)

    def optimized_action_location(engine, args):  # stand-in for the ARPlace merge
        a, b, _ = args
        if a is not None and b is not None and a != b:
            yield (None, None, List([Symbol("merged-location"), a, b]))

    e.register_predicate("optimized-action-location", 3, optimized_action_location)
    return e


def test_listing_1_finds_two_different_pick_up_tasks():
    e = engine_for(fetch_trace())
    got = [(s["?task-1"], s["?task-2"], to_text(s["?optimized-location"])) for s in e.query(LISTING_1)]
    assert got == [(2, 12, "(merged-location cup-1 cup-2)"),
                   (12, 2, "(merged-location cup-2 cup-1)")]


def test_listing_2_finds_the_navigation_that_missed_its_goal():
    e = engine_for(fetch_trace())
    got = [{k: to_text(v) for k, v in s.items()} for s in e.query(LISTING_2)]
    assert got == [{"?task": "14", "?goal-loc": "(pose 3 2 0)", "?t": "20.0",
                    "?robot-loc": "(pose 3 1.6 0)"}]


def test_listing_3_input_schema_matches_the_at_location_tasks():
    e = engine_for(fetch_trace())
    first, second = R(INPUT_SCHEMA)
    [s1] = e.query(List([Symbol("and"), first, R("(== ?task-1 2)")]))
    assert s1["?location-task-1"] == 3
    assert to_text(s1["?location-1"]) == "(a location (to pick-up) (the object cup-1) (arm left))"
    assert to_text(s1["?code-1"]) == "((perform (an action (type pick-up) (object cup-1) (arm left))))"
    found = [(s["?location-task-2"], s["?task-2"]) for s in e.query(second)]
    assert found == [(3, 2), (3, 1), (13, 12), (13, 1)]


def test_flaw_and_schema_together_bind_the_rule_variables():
    e = engine_for(fetch_trace())
    first, second = R(INPUT_SCHEMA)
    goal = List([Symbol("and"), R(LISTING_1), first, second, R("(cut)")])
    [s] = e.query(goal)
    assert (s["?task-1"], s["?location-task-1"], s["?task-2"], s["?location-task-2"]) == (2, 3, 12, 13)
    assert to_text(s["?optimized-location"]) == "(merged-location cup-1 cup-2)"
