"""The planner loop: flaws found, rules applied, candidates kept only when they project better."""

from __future__ import annotations

import json


from reasoning.trace import Trace
from rpl.cli import main
from rpl.interpreter import Interpreter
from rpl.locations import ExplicitPose, ResolverChain
from rpl.program import program_from_forms
from rpl.recorder import TraceRecorder
from rpl.sexp import read_all, to_text
from rpl.testing import InMemoryProcessModules, OffsetFromObjects
from rules.loading import load_rules
from rules.planner import Planner, SeedRun
from tests.conftest import EXAMPLES

PICK = """
(def-plan fetch ()
  (with-designators ((?cup (an object (type cup) (name cup-1))))
    (achieve (entity-picked-up ?cup left))))
(def-goal (achieve (entity-picked-up ?obj ?arm))
  (perceive ?obj)
  (at-location ((a location (to pick-up) (the object ?obj) (arm ?arm)))
    (perform (an action (type pick-up) (object ?obj) (arm ?arm)))))
"""


class ScriptedRunner:
    """Runs in memory: on every seed the first grasp fails, the second succeeds."""

    def __init__(self, program):
        self.program, self.calls = program, 0

    def __call__(self, replacements, seed):
        self.calls += 1
        trace = Trace({"seed": seed})
        pm = InMemoryProcessModules({"cup-1": {"type": "cup", "pose": (1.0, 0.0, 0.0)}}, trace=trace,
                                    outcomes={"pick-up": ["grasp-failed", None]})
        interpreter = Interpreter(self.program, pm, ResolverChain([ExplicitPose(), OffsetFromObjects()]),
                                  [TraceRecorder(trace)], replacements=replacements)
        result = interpreter.run()
        trace.end(pm.clock.now())
        return SeedRun(trace, result.success, pm.clock.now(), result.why_failed())

    def places(self, trace):
        return None


def test_a_failed_grasp_is_repaired_and_kept_because_it_succeeds_more_often():
    program = program_from_forms(read_all(PICK, "pick.rpl"))
    runner = ScriptedRunner(program)
    result = Planner(program, load_rules(), runner, seeds=(0, 1)).run()
    assert result.before.success == 0.0 and result.after.success == 1.0
    [step] = result.applied
    assert step.match.rule.name.name == "perceive-again-and-retry-grasp"
    assert "kept" in step.why and "2/2 succeeded" in step.why
    [(path, code)] = result.replacements.items()
    assert to_text(path).startswith("((at-location (a location (to pick-up) (the object ?obj) (arm ?arm)) 1)")
    assert "(with-failure-handling ((grasp-failed ?failure (perceive ?obj) (retry 2)))" in to_text(code)
    assert runner.calls == 2 + 2 + 0  # before, the candidate; no flaw is left after it


def test_a_candidate_that_is_not_better_is_rejected_and_says_why():
    program = program_from_forms(read_all(PICK, "pick.rpl"))

    class AlwaysFails(ScriptedRunner):
        def __call__(self, replacements, seed):
            run = super().__call__(replacements, seed)
            return SeedRun(run.trace, False, run.duration, "grasp-failed")
    result = Planner(program, load_rules(), AlwaysFails(program), seeds=(0,)).run()
    assert not result.applied and result.replacements == {}
    assert any("rejected" in s.why for s in result.steps)


def test_a_transformation_computes_bindings_in_hy(tmp_path):
    rules_file = tmp_path / "r.rpl"
    rules_file.write_text("""
(def-flaw slow-grasp (and (task-goal ?t (perform (an action (type pick-up) . ?_))) (task-outcome ?t failed)))
(def-tr-rule retry-with-count :flaw slow-grasp
  :input-schema ((and (task-goal ?loc (at-location (?l) . ?code)) (parent-task ?t ?loc)))
  :transformation (dict :?tries (+ 1 2))
  :output-plan ((at-location (?l) (with-failure-handling ((grasp-failed ?e (retry ?tries))) . ?code))))
""")
    program = program_from_forms(read_all(PICK, "pick.rpl"))
    result = Planner(program, load_rules([rules_file], library=False), ScriptedRunner(program), seeds=(0,)).run()
    [(_, code)] = result.replacements.items()
    assert "(retry 3)" in to_text(code)


def test_rpl_transform_merges_the_two_pick_ups_of_plan_a(tmp_path, capsys):
    out = tmp_path / "plan-b.rpl"
    assert main(["transform", "--json", str(EXAMPLES / "two-cups.rpl"), "--seeds", "2", "-o", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [a["rule"] for a in report["applied"]] == ["fix-unoptimized-locations"]
    assert report["after"]["success"] >= report["before"]["success"] == 1.0
    assert report["after"]["duration_s"] <= 0.85 * report["before"]["duration_s"]
    assert "+(replace-task-code" in report["diff"]
    assert main(["check", str(out)]) == 0
    assert "2 replacements" in capsys.readouterr().out
    assert main(["project", str(out)]) == 0
    tree = capsys.readouterr().out
    assert tree.count("(type navigate)") == 1


def test_the_output_is_checked_before_any_projection(capsys):
    code = main(["transform", str(EXAMPLES / "two-cups.rpl"), "-o", "/dev/null/x.rpl"])
    assert code == 2 and "no such directory" in capsys.readouterr().err


def test_cups_too_far_apart_are_not_merged_and_the_explanation_says_why(tmp_path, capsys):
    out = tmp_path / "same.rpl"
    code = main(["transform", "--json", str(EXAMPLES / "two-cups.rpl"), "--seeds", "1", "--set", "cup-1.y=1.0",
                 "--set", "cup-2.y=-1.0", "--set", "robot.y=0.1", "-o", str(out)])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["applied"] == [] and "replace-task-code" not in report["diff"]
    [note] = report["notes"]
    assert note.startswith("cup-1 (left arm) and cup-2 (right arm): merged ARPlace best P ")
    assert "<= threshold 0.85: not merged" in note
    assert main(["check", str(out)]) == 0


def test_a_replaced_task_keeps_its_path_and_its_original_code_in_the_trace(tmp_path):
    from reasoning import Engine

    program = program_from_forms(read_all(PICK, "pick.rpl"))
    result = Planner(program, load_rules(), ScriptedRunner(program), seeds=(0,)).run()
    trace = result.after.traces[0]
    trace.save(tmp_path / "b.jsonl")
    engine = Engine()
    engine.use_trace(Trace.load(tmp_path / "b.jsonl"))
    [s] = engine.query("(and (task-original-code ?t ?old) (task-code ?t ?new) (task-kind ?t ?kind))")
    assert to_text(s["?kind"]) == "at-location"
    assert to_text(s["?old"]).startswith("(at-location ((a location (to pick-up) (the object ?obj)")
    assert "with-failure-handling" in to_text(s["?new"])
    # the grasp that failed and was retried is failed; the retried body's tasks are not "evaporated"
    picks = "(and (task-kind ?t perform) (task-goal ?t (perform (an action (type pick-up) . ?_))) (task-outcome ?t ?o))"
    assert [to_text(x["?o"]) for x in engine.query(picks)] == ["failed", "done"]


def test_of_three_cups_the_close_pair_and_the_put_down_beside_cup_3_are_merged(tmp_path, capsys):
    out = tmp_path / "three-b.rpl"
    args = ["transform", "--json", str(EXAMPLES / "three-cups.rpl"), "--seed", "1", "--seeds", "1", "-o", str(out)]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    counter, side = (a["bindings"]["?optimized-location"] for a in report["applied"])
    assert "cup-1" in counter and "cup-2" in counter and "cup-3" not in counter
    # cup-2 is put down on the side table and cup-3 taken from it without moving the base
    assert side.startswith("(a location (to put-down)") and "(to pick-up) (an object (type cup) (name cup-3))" in side
    assert any(n.startswith("cup-1 (left arm), cup-2 (right arm), cup-2 put down (right arm) and cup-3")
               and "one place serves both" not in n for n in report["notes"])
    assert report["after"]["duration_s"] < report["before"]["duration_s"]
    assert report["after"]["success"] == report["before"]["success"] == 1.0
    assert main(["check", str(out)]) == 0



def test_a_flaw_whose_tasks_did_not_all_run_on_one_seed_is_matched_on_another():
    from rpl.program import load_program
    from rpl.evaluation import plan_ab
    from rules.planner import WorldRunner

    # cups 15 cm apart, handles facing the robot: on seed 1 cup-1 hides cup-2 from the camera,
    # so cup-2's pick-up fails before its location is asked for and the rule's input schema
    # has no solution on that trace; on seed 3 it has
    program = load_program([str(EXAMPLES / "two-cups.rpl")])
    with WorldRunner(program, plan_ab.world(0.15, "facing")) as runner:
        result = Planner(program, load_rules(), runner, seeds=(1, 3), max_iterations=1).run()
    assert result.before.successes == (False, True) and "occluded" in result.before.failures[0]
    merges = [s for s in result.steps if s.match.rule.name.name == "fix-unoptimized-locations"]
    assert any(not s.match.why_not and s.outcome is not None for s in merges)


def test_three_cups_merges_the_counter_pick_ups_the_carrying_arm_leaving_the_other_room():
    from projection.worldfile import load_world
    from rpl.program import load_program
    from rules.planner import WorldRunner

    # Plan B picks cup-1 (left) and cup-2 (right) from one base, then puts cup-2 down: where
    # the left arm carries cup-1 decides whether the right arm can still reach the side table
    program = load_program([str(EXAMPLES / "three-cups.rpl")])
    with WorldRunner(program, load_world(str(EXAMPLES / "worlds" / "three-cups.rpl"))) as runner:
        result = Planner(program, load_rules(), runner, seeds=(0,), max_iterations=1).run()
    merges = [s for s in result.steps if s.match.rule.name.name == "fix-unoptimized-locations"]
    assert any(s.accepted for s in merges), [s.why for s in merges]
    assert result.after.successes == (True,) and result.after.duration < result.before.duration
