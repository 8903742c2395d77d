"""The shipped rules for put-downs: a put-down that failed where it stood is resolved again
elsewhere, and kept because projection shows it succeeds; two consecutive put-downs share a place."""

from __future__ import annotations

from reasoning.trace import Trace
from rpl.failures import PlanFailure
from rpl.interpreter import Interpreter
from rpl.locations import ExplicitPose, Resolution, ResolverChain
from rpl.program import program_from_forms
from rpl.recorder import TraceRecorder
from rpl.sexp import Symbol, read_all, to_text
from rpl.testing import InMemoryProcessModules, OffsetFromObjects
from rules.loading import load_rules
from rules.planner import Planner, SeedRun

PLAN = """
(def-plan carry ()
  (with-designators ((?cup (an object (type cup) (name cup-1)))
                     (?place (a location (pose 3.0 0.0 0.0))))
    (perceive ?cup)
    (at-location ((a location (to pick-up) (the object ?cup) (arm left)))
      (perform (an action (type pick-up) (object ?cup) (arm left))))
    (at-location ((a location (to put-down) (the location ?place) (arm left)))
      (perform (an action (type put-down) (object ?cup) (arm left) (location ?place))))))
"""

BAD, GOOD = (2.0, 0.0, 0.0), (2.4, 0.6, 0.0)


class AvoidingPlaces:
    """Put-down locations stand at BAD unless the location avoids it, then at GOOD."""

    def resolve(self, location, pm):
        if location.get("to") is not Symbol("put-down"):
            return None
        avoided = [tuple(v) for v in location.get_all("avoid")]
        return Resolution(GOOD if BAD in avoided else BAD, 0.9, strategy="test")


class BlockedAtBad(InMemoryProcessModules):
    """A put-down from BAD is blocked."""

    def put_down(self, obj, arm, pose):
        if self.pose == BAD:
            self._act("put-down", obj.name, arm, pose)
            raise PlanFailure("put-down-failed", f"put-down {obj.name} from the {arm} arm: blocked")
        super().put_down(obj, arm, pose)


class Runner:
    def __init__(self, program):
        self.program = program

    def __call__(self, replacements, seed):
        trace = Trace({"seed": seed})
        pm = BlockedAtBad({"cup-1": {"type": "cup", "pose": (1.0, 0.0, 0.0)}}, trace=trace)
        resolver = ResolverChain([ExplicitPose(), AvoidingPlaces(), OffsetFromObjects()])
        result = Interpreter(self.program, pm, resolver, [TraceRecorder(trace)], replacements=replacements).run()
        trace.end(pm.clock.now())
        return SeedRun(trace, result.success, pm.clock.now(), result.why_failed())

    def places(self, trace):
        return NoMerges()


class NoMerges:
    """ARPlace predicates that never merge (a world without tables)."""

    evaluations: list = []

    def install(self, engine):
        engine.register_predicate("optimized-action-location", 3, lambda engine, args: [])


def test_a_blocked_put_down_is_resolved_again_elsewhere_and_kept():
    program = program_from_forms(read_all(PLAN, "carry.rpl"))
    result = Planner(program, load_rules(), Runner(program), seeds=(0, 1)).run()
    assert result.before.success == 0.0 and "blocked" in result.before.failures[0]
    [step] = result.applied
    assert step.match.rule.name.name == "put-down-elsewhere" and "kept" in step.why
    assert result.after.success == 1.0
    [code] = [to_text(c) for c in result.replacements.values()]
    assert code.startswith("(at-location ((a location (avoid 2.0 0.0 0.0) (to put-down)")
