"""The plan interpreter and its task tree, against the in-memory process modules."""

import pytest

from rpl.checker import check_plan_files
from rpl.designators import Designator
from rpl.failures import PlanError
from rpl.interpreter import Interpreter
from rpl.program import program_of
from rpl.sexp import List, Symbol, read, read_all, to_text
from rpl.testing import InMemoryProcessModules
from tests.conftest import CUPS


def kinds(task):
    return [child.kind.name for child in task.children]


def test_plan_a_task_tree(run_plan_a):
    result, pm = run_plan_a()
    assert result.success and result.failure is None
    [plan] = result.tree.roots
    assert plan.kind is Symbol("plan") and to_text(plan.goal) == "(fetch-two-cups)"
    assert kinds(plan) == ["achieve", "achieve"]
    for achieve, (cup, arm) in zip(plan.children, [("cup-1", "left"), ("cup-2", "right")]):
        assert to_text(achieve.goal) == f"(achieve (entity-picked-up (an object (type cup) (name {cup})) {arm}))"
        assert kinds(achieve) == ["perceive", "at-location"]
        at_location = achieve.children[1]
        assert kinds(at_location) == ["achieve", "perform"]
        navigate, pick_up = at_location.children
        assert to_text(navigate.goal).startswith("(achieve (loc robot (pose ")
        assert kinds(navigate) == ["perform"]
        assert to_text(pick_up.goal) == (
            f"(perform (an action (type pick-up) (an object (type cup) (name {cup})) (arm {arm})))")
    assert [a[1] for a in pm.log] == ["perceive", "navigate", "pick-up"] * 2
    assert pm.holding() == {"left": "cup-1", "right": "cup-2"}


def test_statuses_and_times(run_plan_a):
    result, _ = run_plan_a()
    for task in result.tree.tasks():
        assert [s for s, _ in task.statuses] == ["created", "running", "done"]
        times = [t for _, t in task.statuses]
        assert times == sorted(times)
        if task.parent:
            assert task.parent.time_of("running") <= times[0]
            assert times[-1] <= task.parent.time_of("done")
    d = InMemoryProcessModules.DURATIONS
    assert result.tree.roots[0].time_of("done") == 2 * (d["perceive"] + d["navigate"] + d["pick-up"])


def test_at_location_goal_has_the_papers_shape(run_plan_a):
    result, _ = run_plan_a()
    at_location = result.tree.roots[0].children[0].children[1]
    goal = at_location.goal
    assert goal[0] is Symbol("at-location") and len(goal[1]) == 1
    assert to_text(goal[1][0]) == "(a location (to pick-up) (an object (type cup) (name cup-1)) (arm left))"
    assert to_text(goal.rest(2)) == "((perform (an action (type pick-up) (object ?obj) (arm ?arm))))"
    assert at_location.code.span is not None and at_location.code.span.line == 17


def test_paths_are_stable_across_runs(run_plan_a):
    first, _ = run_plan_a()
    second, _ = run_plan_a()
    paths = [to_text(t.path) for t in first.tree.tasks()]
    assert paths == [to_text(t.path) for t in second.tree.tasks()]
    assert len(set(paths)) == len(paths)
    assert paths[0] == "((plan fetch-two-cups 1))"
    assert paths[1] == "((achieve (entity-picked-up ?cup-1 left) 1) (plan fetch-two-cups 1))"


def test_failing_perform_fails_its_ancestors(run_plan_a):
    result, pm = run_plan_a(outcomes={"pick-up": [None, "grasp-failed"]})
    assert not result.success and result.failure.kind == "grasp-failed"
    plan = result.tree.roots[0]
    first, second = plan.children
    assert first.status == "done"
    pick_up = second.children[1].children[1]
    chain = [pick_up, pick_up.parent, pick_up.parent.parent, plan]
    assert [t.status for t in chain] == ["failed"] * 4
    for task in chain:
        assert task.error[0] is Symbol("grasp-failed") and "pick-up cup-2 right failed" in task.error[1]
    assert [t.status for t in second.children] == ["done", "failed"]
    assert pm.holding() == {"left": "cup-1"}


GOALS = """
(def-goal (achieve (entity-picked-up ?obj ?arm))
  (perceive ?obj)
  (at-location ((a location (to pick-up) (the object ?obj) (arm ?arm)))
    (perform (an action (type pick-up) (object ?obj) (arm ?arm)))))
"""


def test_retry_after_failure(run_text):
    result, pm = run_text(GOALS + """
(def-plan p ()
  (with-designators ((?cup (an object (type cup))))
    (with-failure-handling ((manipulation-failed ?e (retry 2)))
      (achieve (entity-picked-up ?cup left)))))""", outcomes={"pick-up": ["grasp-failed", "grasp-failed"]})
    assert result.success
    achieves = result.tree.roots[0].children
    assert [a.status for a in achieves] == ["failed", "failed", "done"]
    assert len({to_text(a.path) for a in achieves}) == 3
    assert [to_text(a.path[0]) for a in achieves][-1].endswith(" 3)")


def test_retry_budget_exhausted(run_text):
    result, _ = run_text(GOALS + """
(def-plan p ()
  (with-designators ((?cup (an object (type cup))))
    (with-failure-handling ((grasp-failed ?e (retry 1)))
      (achieve (entity-picked-up ?cup left)))))""", outcomes={"pick-up": ["grasp-failed"] * 3})
    assert not result.success and result.failure.kind == "grasp-failed"
    assert len(result.tree.roots[0].children) == 2


def test_handler_return_and_unhandled_class(run_text):
    result, _ = run_text("""
(def-plan p ()
  (let ((?v (with-failure-handling ((object-not-found ?e (return ?e)))
              (perceive (an object (type bowl))))))
    ?v))""")
    assert result.success and result.value[0] is Symbol("object-not-found")
    result, _ = run_text("""
(def-plan p ()
  (with-failure-handling ((grasp-failed ?e (return 1)))
    (fail my-failure "nope")))""")
    assert result.failure.kind == "my-failure" and result.failure.message == "nope"
    assert result.why_failed() == "my-failure: nope"


def test_first_matching_def_goal_in_file_order(run_text):
    result, pm = run_text("""
(def-goal (achieve (greeted ?who)) (fail wrong "not this one"))
(def-goal (achieve (greeted world)) (seq 1))
(def-plan p () (achieve (greeted world)))""")
    assert result.failure.kind == "wrong"
    result, _ = run_text("""
(def-goal (achieve (greeted world)) (seq 1))
(def-goal (achieve (greeted ?who)) (fail wrong "not this one"))
(def-plan p () (achieve (greeted world)))""")
    assert result.success and result.value == 1


def test_no_matching_goal_at_run_time_is_a_plan_error():
    forms = read_all("(def-plan p (?g) (achieve ?g))", "t.rpl")
    interpreter = Interpreter(program_of([forms]), InMemoryProcessModules({}))
    result = interpreter.run(args=[read("(fly)")])
    assert isinstance(result.error, PlanError) and not result.success
    assert str(result.error) == "t.rpl:1:27: no def-goal matches (achieve (fly))"
    assert result.why_failed() == "plan error: no def-goal matches (achieve (fly))"
    assert interpreter.tree.roots[0].status == "failed"


def test_at_location_skips_navigation_when_there(run_text):
    result, pm = run_text("""
(def-plan p ()
  (with-designators ((?here (a location (pose 1.0 2.0 0.5))))
    (at-location (?here) (seq 1))
    (at-location (?here) (seq 2))))""")
    assert result.success and result.value == 2
    assert [a[1] for a in pm.log] == ["navigate"]
    first, second = result.tree.roots[0].children
    assert kinds(first) == ["achieve"] and kinds(second) == []
    assert pm.robot_pose() == (1.0, 2.0, 0.5)


def test_designators_nest_and_repeat_keys(run_text):
    result, _ = run_text("""
(def-plan p ()
  (with-designators ((?c1 (an object (type cup) (name cup-1)))
                     (?c2 (an object (type cup) (name cup-2))))
    (a location (to pick-up) (the object ?c1) (the object ?c2) (the object (type cup)))))""")
    loc = result.value
    assert isinstance(loc, Designator) and loc.kind is Symbol("location")
    objects = list(loc.get_all("object"))
    assert [o.name for o in objects[:2]] == ["cup-1", "cup-2"] and objects[2].get("type") is Symbol("cup")
    assert to_text(loc.description()) == (
        "(a location (to pick-up) (an object (type cup) (name cup-1)) "
        "(an object (type cup) (name cup-2)) (the object (type cup)))")


def test_perceive_updates_the_designator_and_resolution_uses_it(run_text):
    result, pm = run_text(GOALS + """
(def-plan p ()
  (with-designators ((?cup (an object (type cup) (name cup-2))))
    (achieve (entity-picked-up ?cup right))
    ?cup))""")
    cup = result.value
    assert cup.belief.name == "cup-2" and cup.belief.mean == (1.0, -0.2, 0.0)
    navigate = [a for a in pm.log if a[1] == "navigate"][0]
    assert navigate[2][0][:2] == pytest.approx((0.4, -0.2))


def test_let_if_seq_par_and_plan_calls(run_text):
    result, _ = run_text("""
(def-plan p ()
  (let ((?a 1) (?b (double ?a)))
    (if () (fail never) (par (seq ?b)))))
(def-plan double (?x) (let ((?r (list ?x ?x))) ?r))""")
    assert result.success and to_text(result.value) == "(list 1 1)"
    plan_tasks = [t for t in result.tree.tasks() if t.kind is Symbol("plan")]
    assert [to_text(t.goal) for t in plan_tasks] == ["(p)", "(double 1)"]


def test_every_special_form_documents_its_shape():
    from rpl.forms import FORMS

    for head, form in FORMS.items():
        assert form.usage.startswith(f"({head.name}") and form.name == head.name
        assert form.run.__doc__.startswith(f"`({head.name}"), head


def test_task_results_are_values(run_plan_a):
    result, _ = run_plan_a()
    perceive = result.tree.roots[0].children[0].children[0]
    assert isinstance(perceive.result, Designator)
    assert isinstance(result.tree.roots[0].goal, List)


def test_endless_recursion_is_a_plan_error_not_a_crash():
    forms = read_all("(def-plan p () (p))", "r.rpl")
    interpreter = Interpreter(program_of([forms]), InMemoryProcessModules({}))
    result = interpreter.run()
    assert str(result.error).startswith("r.rpl:1:16: tasks nest deeper than 10000 levels")
    assert all(t.status == "failed" for t in interpreter.tree.tasks())


def test_an_action_without_an_arm_takes_a_free_one(run_text):
    result, pm = run_text("""
(def-plan p ()
  (with-designators ((?c1 (an object (name cup-1))) (?c2 (an object (name cup-2))))
    (perceive ?c1) (perceive ?c2)
    (perform (an action (type pick-up) (object ?c1)))
    (perform (an action (type pick-up) (object ?c2)))
    (perform (an action (type put-down) (object ?c1) (location (a location (pose 1 1 0)))))
    (perform (an action (type pick-up) (object ?c1)))
    (perform (an action (type pick-up) (object ?c2)))))""")
    assert result.failure.kind == "grasp-failed" and "both arms are full" in result.failure.message
    assert [a[2] for a in pm.log if a[1] in ("pick-up", "put-down")] == [
        ("cup-1", "right"), ("cup-2", "left"), ("cup-1", "right", (1.0, 1.0, 0.0)), ("cup-1", "right")]


def test_fail_with_a_caught_failure_raises_it_again(run_text):
    result, _ = run_text("""
(def-plan p ()
  (with-failure-handling ((plan-failure ?e (fail ?e)))
    (fail grasp-failed "slipped")))""")
    assert result.failure.kind == "grasp-failed" and result.failure.message == "slipped"


def test_return_from_inside_a_task_leaves_the_task_cleanly(run_text):
    result, _ = run_text("""
(def-plan p ()
  (with-failure-handling ((plan-failure ?e (at-location ((a location (pose 0.0 0.0 0.0))) (return 5))))
    (fail grasp-failed)))""")
    assert result.success and result.value == 5
    [at_location] = result.tree.roots[0].children
    assert at_location.status == "evaporated" and to_text(at_location.error) == "(left-by return)"


def test_plan_arguments_are_evaluated_like_code():
    forms = read_all("(def-plan p (?cup) (perceive ?cup))", "a.rpl")
    interpreter = Interpreter(program_of([forms]), InMemoryProcessModules(CUPS))
    result = interpreter.run(args=[read("(an object (name cup-2))")])
    assert result.success and result.value.belief.name == "cup-2"


def test_dotted_forms_are_check_errors():
    for text, column in [("(def-plan p () . x)", 1), ("(def-plan p () (perceive (an object . ?x)))", 26)]:
        [error] = check_plan_files([read_all(text, "d.rpl")])
        assert error.span.column == column and "dotted tail" in error.message


def test_two_runs_of_one_interpreter_give_the_same_paths():
    from rpl.program import load_program
    from rpl.locations import ExplicitPose, ResolverChain
    from rpl.testing import OffsetFromObjects
    from tests.conftest import EXAMPLES

    interpreter = Interpreter(load_program([EXAMPLES / "two-cups.rpl"]), InMemoryProcessModules(CUPS),
                              ResolverChain([ExplicitPose(), OffsetFromObjects()]))
    first = interpreter.run()
    interpreter.pm.holding_arms.clear()
    second = interpreter.run()
    assert first.success and second.success and first.tree is not second.tree
    paths = [[to_text(t.path) for t in run.tree.tasks()] for run in (first, second)]
    assert paths[0] == paths[1] and paths[0][0] == "((plan fetch-two-cups 1))"


def test_plans_may_nest_deeper_than_pythons_recursion_limit(run_text):
    chain = "\n".join(f"(def-plan p{i} () (p{i + 1}))" for i in range(400))
    result, _ = run_text(chain + "\n(def-plan p400 () (seq 42))")
    assert result.success and result.value == 42
    assert max(len(t.path) for t in result.tree.tasks()) == 401


def test_deeply_nested_data_checks_and_runs(run_text):
    data = "(b " * 3000 + "x" + ")" * 3000
    result, _ = run_text(f"(def-plan p () (let ((?d {data})) (seq ?d)))")
    assert result.success and to_text(result.value) == data


def test_deeply_nested_code_checks_and_runs(run_text):
    code = "(seq " * 2000 + "7" + ")" * 2000
    result, _ = run_text(f"(def-plan p () {code})")
    assert result.success and result.value == 7
